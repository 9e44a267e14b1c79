#include "experiments/log_tools.h"

#include <algorithm>
#include <fstream>

#include <nlohmann/json.hpp>

#include "experiments/config_file.h"
#include "experiments/error.h"
#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "io/file.h"
#include "io/lock.h"
#include "io/zstd.h"
#include "nn/checkpoint.h"
#include "selfplay/trainer.h"

namespace experiments {

namespace fs = std::filesystem;

fs::path log_argument(const fs::path& run_or_file) {
  std::error_code ec;
  if (fs::is_directory(run_or_file, ec)) {
    fs::path log = run_log_path(run_or_file);  // not const: returned by move
    if (!fs::exists(log, ec)) throw InputError(run_or_file.string() + " has no log (log.jsonl.zst or log.jsonl)");
    return log;
  }
  if (!fs::exists(run_or_file, ec)) throw InputError(run_or_file.string() + ": no such file or run folder");
  return run_or_file;
}

std::int64_t cat_log(const fs::path& file, std::ostream& out) {
  std::int64_t n = 0;
  if (!io::is_zstd_file(file)) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw LogError("cannot read " + file.string());
    std::string buf(1 << 16, '\0');
    while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0) {
      out.write(buf.data(), in.gcount());
      n += in.gcount();
    }
    return n;
  }
  try {
    io::ZstdFileReader reader(file);
    std::string piece;
    while (reader.read(piece)) {
      out.write(piece.data(), static_cast<std::streamsize>(piece.size()));
      n += static_cast<std::int64_t>(piece.size());
      piece.clear();
    }
  } catch (const io::Error& e) {
    throw LogError(e.what());
  }
  return n;
}

namespace {

void count_lines(const std::string& text, LogCheck& c) {
  std::size_t begin = 0;
  for (std::size_t nl = text.find('\n'); nl != std::string::npos; nl = text.find('\n', begin)) {
    ++c.lines;
    if (text.compare(begin, 16, "{\"kind\":\"target\"") == 0) ++c.target_lines;
    begin = nl + 1;
  }
}

// Every frame decoded on its own: its checksum verified, the lines before
// the checkpoint's offset counted.
void check_frames(const std::string& bytes, LogCheck& c) {
  const io::FrameWalk w = io::walk_frames(bytes);
  c.torn_bytes = static_cast<std::int64_t>(bytes.size()) - w.complete;
  for (const io::FrameSpan& f : w.frames) {
    std::string text;
    try {
      text = io::zstd_decompress(
          std::string_view(bytes).substr(static_cast<std::size_t>(f.offset), static_cast<std::size_t>(f.size)),
          "frame");
    } catch (const io::Error& e) {
      c.corrupt = "the frame at byte " + std::to_string(f.offset) + " does not decode: " + e.what();
      return;
    }
    ++c.frames;
    count_lines(text, c);
    if (f.offset + f.size == c.checkpoint_offset) c.checkpoint_lines = c.lines;
  }
  if (c.checkpoint_offset == 0) c.checkpoint_lines = 0;
}

void check_plain(const std::string& bytes, LogCheck& c) {
  const std::size_t end = bytes.rfind('\n');
  const std::size_t complete = end == std::string::npos ? 0 : end + 1;
  c.torn_bytes = static_cast<std::int64_t>(bytes.size() - complete);
  count_lines(bytes.substr(0, complete), c);
  if (c.checkpoint_offset >= 0 && c.checkpoint_offset <= static_cast<std::int64_t>(bytes.size())) {
    LogCheck before;
    count_lines(bytes.substr(0, static_cast<std::size_t>(c.checkpoint_offset)), before);
    c.checkpoint_lines = before.lines;
  }
}

// The newest valid checkpoint's log offset (into c), through a scratch
// trainer of the run's own configuration.
void read_checkpoint(const fs::path& run, LogCheck& c) {
  const nn::LatestCheckpoint latest = nn::find_latest_checkpoint((run / "checkpoints").string());
  if (!latest.checkpoint) return;
  c.checkpoint = fs::path(latest.checkpoint->source()).filename().string();
  selfplay::Trainer probe(read_run_config(run));
  const auto extra = probe.load_checkpoint(*latest.checkpoint);
  const auto it = extra.find("log_bytes");
  if (it != extra.end()) c.checkpoint_offset = it->second;
  c.checkpoint_format =
      latest.checkpoint->has_blob("run.log_format") ? latest.checkpoint->blob("run.log_format") : "jsonl";
}

}  // namespace

LogCheck check_log(const fs::path& run) {
  std::error_code ec;
  if (!fs::exists(run / "config.toml", ec)) throw InputError(run.string() + " is not a run folder (no config.toml)");
  LogCheck c;
  c.file = log_argument(run);
  read_checkpoint(run, c);
  const std::string bytes = io::read_file(c.file);
  c.bytes = static_cast<std::int64_t>(bytes.size());
  c.compressed = io::starts_like_zstd(bytes);
  if (!c.checkpoint.empty() && c.checkpoint_format != (c.compressed ? "jsonl.zst" : "jsonl")) {
    // Compressed after it finished (`msp log compress`): the offset is the plain file's.
    c.notes.push_back("the checkpoint " + c.checkpoint + " was written with a " + c.checkpoint_format +
                      " log; its offset is not this file's");
    c.checkpoint_offset = -1;
  }
  if (c.compressed) {
    check_frames(bytes, c);
  } else {
    check_plain(bytes, c);
  }
  if (!c.corrupt.empty()) c.problems.push_back(c.corrupt);
  if (c.torn_bytes > 0) {
    c.problems.push_back(std::to_string(c.torn_bytes) + " bytes after the last complete " +
                         (c.compressed ? "frame" : "line") +
                         " (a torn tail: a run being written, or a crash; a "
                         "resume cuts it)");
  }
  if (c.checkpoint_offset > c.bytes) {
    c.problems.push_back("the checkpoint " + c.checkpoint + " accounts for " + std::to_string(c.checkpoint_offset) +
                         " bytes, more than the file's " + std::to_string(c.bytes));
  } else if (c.checkpoint_offset > 0 && c.checkpoint_lines < 0 && c.corrupt.empty()) {
    c.problems.push_back("the checkpoint " + c.checkpoint + "'s offset " + std::to_string(c.checkpoint_offset) +
                         " is not a frame boundary");
  }
  if (const auto n = summary_target_episodes(run); n && *n != c.target_lines) {
    c.problems.push_back("summary.json says " + std::to_string(*n) + " target episodes, the log holds " +
                         std::to_string(c.target_lines));
  }
  return c;
}

namespace {

// Note [compressing in place]: a plain file is compressed into a new one
// (the one atomic writer: a temporary renamed over the target), which is
// decompressed and compared with the plain file before the plain file is
// removed; a folder where both exist (an interrupted compress) is finished
// the same way. Each run folder's lock is taken first, so a running run is
// left alone; unfinished runs are left alone too, since their checkpoints
// record offsets in the plain file.
bool compress_file(const fs::path& plain, CompressReport& report) {
  std::error_code ec;
  if (!fs::exists(plain, ec)) return false;
  const fs::path zst = plain.string() + ".zst";
  const std::string text = io::read_file(plain);
  bool have = false;
  if (fs::exists(zst, ec)) {
    try {
      have = io::zstd_decompress(io::read_file(zst), zst.string()) == text;
    } catch (const io::Error&) {
      have = false;
    }
  }
  if (!have) {
    const std::string framed = encode_log_text(text, selfplay::LogFormat::Zstd);
    if (io::zstd_decompress(framed, zst.string()) != text) {
      throw Error(plain.string() + ": the compressed text does not decompress to the plain file; nothing replaced");
    }
    io::write_text_atomically(zst, framed);
  }
  if (io::zstd_decompress(io::read_file(zst), zst.string()) != text) {
    throw Error(zst.string() + ": written, but does not read back as " + plain.string() + "; the plain file is kept");
  }
  report.bytes_before += static_cast<std::int64_t>(text.size());
  report.bytes_after += static_cast<std::int64_t>(fs::file_size(zst));
  fs::remove(plain);
  return true;
}

}  // namespace

CompressReport compress_logs(const fs::path& dir) {
  CompressReport report;
  std::vector<fs::path> runs;
  std::error_code ec;
  const auto is_plain_run = [](const fs::path& p) {
    return fs::exists(p / "config.toml") && (fs::exists(p / "log.jsonl") || fs::exists(p / "exploration.jsonl"));
  };
  if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + " is not a folder");
  if (is_plain_run(dir)) runs.push_back(dir);
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_directory(ec) && is_plain_run(it->path())) runs.push_back(it->path());
  }
  if (ec) throw InputError("cannot list " + dir.string() + ": " + ec.message());
  std::sort(runs.begin(), runs.end());
  for (const fs::path& run : runs) {
    io::FileLock lock(run / ".lock", false);
    if (!lock.held()) {
      ++report.skipped_running;
      report.notes.push_back(run.string() + ": in use by a running msp; left alone");
      continue;
    }
    if (!run_finished(run)) {
      ++report.skipped_unfinished;
      report.notes.push_back(run.string() +
                             ": unfinished, left plain (its checkpoints record plain offsets; it keeps its format "
                             "when resumed)");
      continue;
    }
    remove_stale_temporaries(run);  // of an earlier compress that was killed
    const bool log = compress_file(run / "log.jsonl", report);
    const bool expl = compress_file(run / "exploration.jsonl", report);
    if (log || expl) ++report.compressed;
  }
  return report;
}

}  // namespace experiments
