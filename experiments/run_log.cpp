#include "experiments/run_log.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>

#include "io/error.h"
#include "io/sha256.h"
#include "io/zstd.h"

namespace experiments {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string at(const fs::path& path, std::int64_t line) { return path.string() + ":" + std::to_string(line); }

// Json: nlohmann::json or nlohmann::ordered_json (for_each_log_line's lines).
template <class Json>
std::int64_t require_int(const Json& j, const char* key, const fs::path& path, std::int64_t line, const char* kind) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_integer()) {
    throw LogError(at(path, line) + ": " + kind + " line has no integer \"" + key + "\"");
  }
  return it->template get<std::int64_t>();
}

}  // namespace

fs::path run_log_path(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / "log.jsonl.zst", ec)) return dir / "log.jsonl.zst";
  return dir / "log.jsonl";
}

fs::path run_exploration_path(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / "exploration.jsonl.zst", ec)) return dir / "exploration.jsonl.zst";
  return dir / "exploration.jsonl";
}

fs::path log_file(const fs::path& dir, selfplay::LogFormat format) {
  return dir / (format == selfplay::LogFormat::Zstd ? "log.jsonl.zst" : "log.jsonl");
}

fs::path exploration_file(const fs::path& dir, selfplay::LogFormat format) {
  return dir / (format == selfplay::LogFormat::Zstd ? "exploration.jsonl.zst" : "exploration.jsonl");
}

selfplay::LogFormat run_log_format(const fs::path& dir, selfplay::LogFormat wanted) {
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir / "log.jsonl.zst", ec))) return selfplay::LogFormat::Zstd;
  if (fs::exists(fs::symlink_status(dir / "log.jsonl", ec))) return selfplay::LogFormat::Plain;
  return wanted;
}

std::string encode_log_text(const std::string& text, selfplay::LogFormat format) {
  if (format == selfplay::LogFormat::Plain) return text;
  std::string out;
  std::size_t begin = 0;
  while (begin < text.size()) {
    // Whole lines, at least 32 KiB of them (the last frame: what is left).
    std::size_t end = std::min(text.size(), begin + kFrameText);
    if (end < text.size()) {
      const std::size_t nl = text.find('\n', end - 1);
      end = nl == std::string::npos ? text.size() : nl + 1;
    }
    out += io::zstd_frame(std::string_view(text).substr(begin, end - begin), kLogLevel);
    begin = end;
  }
  return out;
}

// ---------------------------------------------------------------------------
// Writing

BatchLog::BatchLog(std::deque<double> recent, int update_every, int selfplay_every)
    : recent_(std::move(recent)), update_every_(update_every), selfplay_every_(selfplay_every) {
  for (double r : recent_) recent_sum_ += r;
}

void BatchLog::on_target(const selfplay::TargetRecord& r) {
  pending_ += selfplay::to_json_line(r);
  pending_ += '\n';
  recent_.push_back(r.reward);
  recent_sum_ += r.reward;
  if (recent_.size() > kRecentWindow) {
    recent_sum_ -= recent_.front();
    recent_.pop_front();
  }
  ++session_episodes_;
}

void BatchLog::on_selfplay(const selfplay::SelfPlayRecord& r) {
  if (r.episode % selfplay_every_ != 0) return;
  pending_ += selfplay::to_json_line(r);
  pending_ += '\n';
}

void BatchLog::on_update(const selfplay::UpdateRecord& r) {
  if (r.update % update_every_ != 0) return;
  pending_ += selfplay::to_json_line(r);
  pending_ += '\n';
}

double BatchLog::exact_recent_mean() const {
  if (recent_.empty()) return 0.0;
  double s = 0.0;
  for (double r : recent_) s += r;
  return s / static_cast<double>(recent_.size());
}

LogWriter::LogWriter(const fs::path& path, selfplay::LogFormat format, std::int64_t offset, std::string pending)
    : file_(path, offset), format_(format), pending_(std::move(pending)) {}

void LogWriter::write_frame() {
  if (pending_.empty()) return;
  // Note [append-only files] (io/file.h): one write(2); a failure is rolled
  // back to the previous frame and leaves the text pending.
  file_.append(io::zstd_frame(pending_, kLogLevel));
  pending_.clear();
}

void LogWriter::add(const std::string& lines) {
  if (format_ == selfplay::LogFormat::Plain) {
    if (!pending_.empty()) {
      file_.append(pending_);
      pending_.clear();
    }
    file_.append(lines);
    return;
  }
  pending_ += lines;
  if (pending_.size() >= kFrameText) write_frame();
}

void LogWriter::flush_and_sync() {
  if (format_ == selfplay::LogFormat::Plain) {
    if (!pending_.empty()) file_.append(pending_);
    pending_.clear();
  } else {
    write_frame();
  }
  file_.sync();
}

void LogWriter::sync() { file_.sync(); }

std::int64_t LogWriter::offset() const { return file_.size(); }

// ---------------------------------------------------------------------------
// Reading

// Note [one log reader] (run_log.h): a plain file is read by lines; a
// compressed one frame by frame (io::ZstdFileReader), its text split into
// lines. A frame always ends at a line end, so every line of a compressed
// log is terminated; a torn frame is not read.
struct LogLineReader::Impl {
  std::ifstream plain;
  std::unique_ptr<io::ZstdFileReader> zstd;
  std::string text;     ///< decompressed text not yet handed out
  std::size_t pos = 0;  ///< the next line's start in `text`
  bool done = false;
};

LogLineReader::LogLineReader(const fs::path& path) : path_(path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  impl_ = new Impl;
  try {
    if (io::is_zstd_file(path)) {
      impl_->zstd = std::make_unique<io::ZstdFileReader>(path);
    } else {
      impl_->plain.open(path, std::ios::binary);
      if (!impl_->plain) throw LogError("cannot read " + path.string());
    }
  } catch (const io::Error& e) {
    delete impl_;
    impl_ = nullptr;
    throw LogError(e.what());
  } catch (...) {
    delete impl_;
    impl_ = nullptr;
    throw;
  }
  exists_ = true;
}

LogLineReader::~LogLineReader() { delete impl_; }

bool LogLineReader::next(std::string& line) {
  if (impl_ == nullptr) return false;
  Impl& m = *impl_;
  if (!m.zstd) {
    if (!std::getline(m.plain, line)) return false;
    ++line_;
    terminated_ = !m.plain.eof();
    return true;
  }
  for (;;) {
    const std::size_t nl = m.text.find('\n', m.pos);
    if (nl != std::string::npos) {
      line.assign(m.text, m.pos, nl - m.pos);
      m.pos = nl + 1;
      ++line_;
      terminated_ = true;
      return true;
    }
    if (m.done) break;
    m.text.erase(0, m.pos);
    m.pos = 0;
    try {
      if (!m.zstd->read(m.text)) {
        m.done = true;
        torn_tail_ = m.zstd->torn();
      }
    } catch (const io::Error& e) {
      throw LogError(e.what());
    }
  }
  if (m.pos < m.text.size()) {  // text after the last line end (a file of the zstd tool)
    line.assign(m.text, m.pos, std::string::npos);
    m.pos = m.text.size();
    ++line_;
    terminated_ = false;
    return true;
  }
  return false;
}

LogLines for_each_log_line(const fs::path& path, bool allow_partial_tail,
                           const std::function<void(const nlohmann::ordered_json&, std::int64_t)>& on_line) {
  LogLines result;
  LogLineReader reader(path);
  if (!reader.exists()) return result;
  result.exists = true;
  io::Sha256 digest;
  std::string text;
  while (reader.next(text)) {
    const std::int64_t line = reader.line_number();
    const bool terminated = reader.terminated();
    digest.update(text);
    if (terminated) digest.update("\n");
    // ordered: a line's keys in the order they were written (msp.read_log's columns)
    const auto j = nlohmann::ordered_json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object()) {
      if (!terminated && allow_partial_tail) {
        result.partial_tail = true;
        break;
      }
      throw LogError(at(path, line) + (j.is_discarded() ? ": not valid JSON" : ": not a JSON object") +
                     (terminated ? "" : " (an unterminated last line of a finished run)"));
    }
    const auto kind = j.find("kind");
    if (kind == j.end() || !kind->is_string()) {
      throw LogError(at(path, line) + ": the line has no string \"kind\"");
    }
    on_line(j, line);
  }
  result.sha256 = digest.hex();
  return result;
}

RunLog read_run_log(const fs::path& path, bool allow_partial_tail) {
  RunLog log;
  std::int64_t alice_updates = 0, bob_updates = 0;  // the largest "update" of each agent's lines so far
  const LogLines lines =
      for_each_log_line(path, allow_partial_tail, [&](const nlohmann::ordered_json& j, std::int64_t line) {
        const auto kind = j.find("kind");
        const auto steps = j.find("env_steps");
        if (steps != j.end() && steps->is_number_integer()) {
          log.last_env_steps = std::max(log.last_env_steps, steps->get<std::int64_t>());
        }
        const std::string k = kind->get<std::string>();
        if (k == "update") {
          const auto agent = j.find("agent"), n = j.find("update");
          if (agent != j.end() && agent->is_string() && n != j.end() && n->is_number_integer()) {
            std::int64_t& count = agent->get<std::string>() == "alice" ? alice_updates : bob_updates;
            count = std::max(count, n->get<std::int64_t>());
          }
        } else if (k == "selfplay") {
          ++log.selfplay_episodes;
          const auto ta = j.find("tA"), tb = j.find("tB"), ra = j.find("rA"), rb = j.find("rB"), ok = j.find("success");
          const bool complete = ta != j.end() && ta->is_number_integer() && tb != j.end() && tb->is_number_integer() &&
                                ra != j.end() && ra->is_number() && rb != j.end() && rb->is_number() && ok != j.end() &&
                                ok->is_boolean();
          if (complete && std::isfinite(ra->get<double>()) && std::isfinite(rb->get<double>())) {
            SelfPlayEntry e;
            e.target_before = static_cast<std::int64_t>(log.reward.size());
            e.tA = static_cast<std::int32_t>(ta->get<std::int64_t>());
            e.tB = static_cast<std::int32_t>(tb->get<std::int64_t>());
            e.rA = static_cast<float>(ra->get<double>());
            e.rB = static_cast<float>(rb->get<double>());
            e.success = ok->get<bool>();
            const auto st = j.find("alice_stopped");
            e.alice_stopped = st != j.end() && st->is_boolean() && st->get<bool>();
            log.selfplay.push_back(e);
          }
        } else if (k == "target") {
          const std::int64_t episode = require_int(j, "episode", path, line, "a target");
          const auto expected = static_cast<std::int64_t>(log.reward.size()) + 1;
          if (episode != expected) {
            throw LogError(at(path, line) + ": target episode " + std::to_string(episode) + " where episode " +
                           std::to_string(expected) + " was expected (target episodes must be consecutive from 1)");
          }
          const auto reward = j.find("reward");
          if (reward == j.end() || !reward->is_number() || !std::isfinite(reward->get<double>())) {
            throw LogError(at(path, line) + ": a target line has no finite numeric \"reward\"");
          }
          const std::int64_t es = require_int(j, "env_steps", path, line, "a target");
          if (!log.env_steps.empty() && es < log.env_steps.back()) {
            throw LogError(at(path, line) + ": env_steps " + std::to_string(es) +
                           " is below the previous target line's " + std::to_string(log.env_steps.back()));
          }
          log.reward.push_back(reward->get<double>());
          log.env_steps.push_back(es);
          log.updates.push_back(alice_updates + bob_updates);
          const auto solved = j.find("solved");
          if (solved != j.end() && solved->is_boolean() && solved->get<bool>()) ++log.target_solved;
        }
      });
  log.exists = lines.exists;
  log.partial_tail = lines.partial_tail;
  log.sha256 = lines.sha256;
  return log;
}

Exploration read_exploration(const fs::path& path) {
  Exploration ex;
  LogLineReader reader(path);
  if (!reader.exists()) return ex;
  ex.exists = true;
  std::string text;
  std::int64_t line = 0;
  std::size_t dense_dim = 0;
  bool kind_known = false;
  while (reader.next(text)) {
    line = reader.line_number();
    const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) throw LogError(at(path, line) + ": not valid JSON");
    if (!j.is_object()) throw LogError(at(path, line) + ": not a JSON object");
    ExplorationPair p;
    p.episode = require_int(j, "episode", path, line, "an exploration");
    const bool sparse = j.contains("start_indices");
    if (kind_known && sparse != ex.sparse) {
      throw LogError(at(path, line) + ": mixes dense (\"start\") and sparse (\"start_indices\") observations");
    }
    ex.sparse = sparse;
    kind_known = true;
    if (sparse) {
      for (const char* key : {"start_indices", "end_indices"}) {
        const auto it = j.find(key);
        if (it == j.end() || !it->is_array()) throw LogError(at(path, line) + ": no array \"" + key + "\"");
        auto& dst = key[0] == 's' ? p.start_ones : p.end_ones;
        for (const auto& v : *it) {
          if (!v.is_number_integer() || v.get<std::int64_t>() < 0 ||
              v.get<std::int64_t>() > std::numeric_limits<std::int32_t>::max()) {
            throw LogError(at(path, line) + ": \"" + key + "\" must hold non-negative integers");
          }
          const auto i = static_cast<std::int32_t>(v.get<std::int64_t>());
          if (!dst.empty() && i <= dst.back()) {
            throw LogError(at(path, line) + ": \"" + key + "\" must be sorted without repeats");
          }
          dst.push_back(i);
        }
      }
    } else {
      for (const char* key : {"start", "end"}) {
        const auto it = j.find(key);
        if (it == j.end() || !it->is_array() || it->empty()) {
          throw LogError(at(path, line) + ": no non-empty array \"" + key + "\"");
        }
        auto& dst = key[0] == 's' ? p.start : p.end;
        for (const auto& v : *it) {
          if (!v.is_number() || !std::isfinite(v.get<double>())) {
            throw LogError(at(path, line) + ": \"" + key + "\" must hold finite numbers");
          }
          dst.push_back(v.get<double>());
        }
      }
      if (dense_dim == 0) dense_dim = p.start.size();
      if (p.start.size() != dense_dim || p.end.size() != dense_dim) {
        throw LogError(at(path, line) + ": observations of " + std::to_string(p.start.size()) + " and " +
                       std::to_string(p.end.size()) + " values where earlier lines had " + std::to_string(dense_dim));
      }
    }
    ex.pairs.push_back(std::move(p));
  }
  return ex;
}

// The last `n` target rewards among the complete lines of log bytes [0, end),
// oldest first, read backwards in chunks (a resumed run's recent window).
std::deque<double> last_target_rewards(const fs::path& p, std::int64_t end, std::size_t n) {
  std::deque<double> out;
  if (end <= 0 || n == 0) return out;
  std::ifstream in(p, std::ios::binary);
  if (!in) throw IoError("cannot read " + p.string() + ": " + io::errno_text(errno));
  constexpr std::int64_t kChunk = 1 << 16;
  std::int64_t pos = end;
  std::string tail;  // file bytes [pos, pos + tail.size()), ending at a line end
  while (out.size() < n) {
    // Take whole lines off the end of `tail` while their start is known.
    while (out.size() < n && !tail.empty()) {
      const std::size_t last = tail.size() - 1;  // the '\n' ending the last line
      const std::size_t k = last == 0 ? std::string::npos : tail.rfind('\n', last - 1);
      if (k == std::string::npos && pos > 0) break;  // its start is in the next chunk
      const std::size_t begin = k == std::string::npos ? 0 : k + 1;
      const auto j = nlohmann::json::parse(tail.begin() + static_cast<std::ptrdiff_t>(begin),
                                           tail.begin() + static_cast<std::ptrdiff_t>(last), nullptr, false);
      if (j.is_object() && j.value("kind", "") == "target" && j.contains("reward") && j["reward"].is_number()) {
        out.push_front(j["reward"].get<double>());
      }
      tail.resize(begin);
    }
    if (pos == 0 || out.size() >= n) break;
    const std::int64_t len = std::min(kChunk, pos);
    pos -= len;
    std::string chunk(static_cast<std::size_t>(len), '\0');
    in.seekg(pos);
    in.read(chunk.data(), len);
    if (!in) throw IoError("cannot read " + p.string() + ": " + io::errno_text(errno));
    tail = chunk + tail;
  }
  return out;
}

std::optional<std::int64_t> summary_counter(const fs::path& dir, const std::string& key) {
  std::ifstream in(dir / "summary.json");
  if (!in) return std::nullopt;
  const auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_object() && j.contains(key) && j[key].is_number_integer()) return j[key].get<std::int64_t>();
  return std::nullopt;
}

std::optional<std::int64_t> summary_target_episodes(const fs::path& dir) {
  return summary_counter(dir, "target_episodes");
}

LogTail log_tail(const fs::path& log) {
  LogTail t;
  std::error_code ec;
  if (!fs::exists(log, ec)) return t;
  if (io::is_zstd_file(log)) {
    try {
      t.text = io::zstd_tail_text(log, 1 << 16);
    } catch (const io::Error&) {
      return t;  // a damaged log: `msp log check` says what is wrong
    }
    t.whole_lines = true;
    return t;
  }
  t.text = io::tail(log, 1 << 16);
  t.whole_lines = static_cast<std::int64_t>(t.text.size()) == static_cast<std::int64_t>(fs::file_size(log, ec));
  return t;
}

std::string log_last_line(const fs::path& log) {
  if (!io::is_zstd_file(log)) return io::last_line(log);
  std::string buf = log_tail(log).text;
  const auto end = buf.rfind('\n');
  if (end == std::string::npos) return "";
  buf.resize(end);
  while (!buf.empty()) {
    const auto k = buf.rfind('\n');
    std::string line = k == std::string::npos ? buf : buf.substr(k + 1);
    if (!line.empty()) return line;
    if (k == std::string::npos) break;
    buf.resize(k);
  }
  return "";
}

std::int64_t log_target_episodes(const fs::path& dir) {
  const LogTail tail = log_tail(run_log_path(dir));
  const std::string& buf = tail.text;
  if (buf.empty()) return 0;
  // The last update record (every batch ends with one, unless log.update_every
  // thins them) or target record ("episode") carries the count.
  std::size_t end = buf.rfind('\n');
  while (end != std::string::npos && end > 0) {
    const std::size_t k = buf.rfind('\n', end - 1);
    const std::size_t begin = k == std::string::npos ? 0 : k + 1;
    if (k == std::string::npos && !tail.whole_lines) break;  // the line may start before the window
    const auto j = nlohmann::json::parse(buf.begin() + static_cast<std::ptrdiff_t>(begin),
                                         buf.begin() + static_cast<std::ptrdiff_t>(end), nullptr, false);
    if (j.is_object() && j.contains("target_episodes") && j["target_episodes"].is_number_integer()) {
      return j["target_episodes"].get<std::int64_t>();
    }
    if (j.is_object() && j.contains("kind") && j["kind"] == "target" && j.contains("episode") &&
        j["episode"].is_number_integer()) {
      return j["episode"].get<std::int64_t>();
    }
    if (k == std::string::npos) break;
    end = k;
  }
  return 0;
}

}  // namespace experiments
