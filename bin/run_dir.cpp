#include "bin/run_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "bin/config_file.h"
#include "nn/checkpoint.h"
#include "nn/safetensors.h"
#include "selfplay/trainer.h"

namespace msp_cli {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void io_error(const std::string& what, const fs::path& p) {
  throw IoError(what + " " + p.string() + ": " + std::strerror(errno));
}

// Note [append-only logs]
// A log is written in whole batches of lines, one write(2) each, after a
// truncation to the last checkpoint's offset on resume; a crash leaves at
// most a missing tail. A write that fails midway (full disk, file size
// limit) is rolled back to the previous line end before the error is thrown,
// so the file never keeps a torn line. (SIGKILL can in principle stop a
// large write(2) at a page boundary; readers stop at an unterminated last
// line and resume truncates it away.)
class AppendFile {
 public:
  AppendFile(const fs::path& path, std::int64_t truncate_to) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) io_error("cannot open", path);
    if (::ftruncate(fd_, truncate_to) != 0) io_error("cannot truncate", path);
    if (::lseek(fd_, truncate_to, SEEK_SET) < 0) io_error("cannot seek", path);
    size_ = truncate_to;
  }
  ~AppendFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void append(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        const int err = errno;
        // Roll back to the last complete line (Note [append-only logs]).
        if (::ftruncate(fd_, size_) == 0) (void)::lseek(fd_, size_, SEEK_SET);
        errno = err;
        io_error("cannot write", path_);
      }
      done += static_cast<std::size_t>(n);
    }
    size_ += static_cast<std::int64_t>(bytes.size());
  }
  void sync() {
    if (::fsync(fd_) != 0) io_error("cannot sync", path_);
  }
  std::int64_t size() const { return size_; }

 private:
  fs::path path_;
  int fd_ = -1;
  std::int64_t size_ = 0;
};

// The window of "recent" target rewards (summary.json, progress lines).
constexpr std::size_t kRecentWindow = 1000;

// Collects the JSON lines of one batch and keeps the recent rewards.
class BatchLog : public selfplay::Observer {
 public:
  /// `recent`: the last target rewards of earlier sessions (resume), oldest
  /// first; `update_every`: write updates N, 2N, ... of each agent
  /// (log.update_every).
  explicit BatchLog(std::deque<double> recent, int update_every)
      : recent_(std::move(recent)), update_every_(update_every) {
    for (double r : recent_) recent_sum_ += r;
  }
  void on_target(const selfplay::TargetRecord& r) override {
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
  void on_selfplay(const selfplay::SelfPlayRecord& r) override {
    pending_ += selfplay::to_json_line(r);
    pending_ += '\n';
  }
  void on_update(const selfplay::UpdateRecord& r) override {
    // By the record's own count, so a resumed run thins exactly as an
    // uninterrupted one.
    if (r.update % update_every_ != 0) return;
    pending_ += selfplay::to_json_line(r);
    pending_ += '\n';
  }
  std::string take() { return std::exchange(pending_, {}); }
  /// A running mean, for progress lines (its rounding depends on history).
  double recent_mean() const { return recent_.empty() ? 0.0 : recent_sum_ / static_cast<double>(recent_.size()); }
  /// The mean summed afresh in episode order: the same bytes whether or not
  /// the run was interrupted (summary.json).
  double exact_recent_mean() const {
    if (recent_.empty()) return 0.0;
    double s = 0.0;
    for (double r : recent_) s += r;
    return s / static_cast<double>(recent_.size());
  }
  std::int64_t session_episodes() const { return session_episodes_; }

 private:
  std::string pending_;
  std::deque<double> recent_;
  double recent_sum_ = 0.0;
  int update_every_ = 1;
  std::int64_t session_episodes_ = 0;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) io_error("cannot read", p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The last `n` target rewards among the complete lines of log bytes [0, end),
// oldest first, read backwards in chunks (a resumed run's recent window).
std::deque<double> last_target_rewards(const fs::path& p, std::int64_t end, std::size_t n) {
  std::deque<double> out;
  if (end <= 0 || n == 0) return out;
  std::ifstream in(p, std::ios::binary);
  if (!in) io_error("cannot read", p);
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
    if (!in) io_error("cannot read", p);
    tail = chunk + tail;
  }
  return out;
}

// The size of a file up to its last complete line (0 if it does not exist),
// so an append never continues a line torn by a crash.
std::int64_t complete_lines_size(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return 0;
  in.seekg(0, std::ios::end);
  std::int64_t size = in.tellg();
  while (size > 0) {
    const std::int64_t len = std::min<std::int64_t>(4096, size);
    std::string buf(static_cast<std::size_t>(len), '\0');
    in.seekg(size - len);
    in.read(buf.data(), len);
    if (!in) io_error("cannot read", p);
    const auto k = buf.rfind('\n');
    if (k != std::string::npos) return size - len + static_cast<std::int64_t>(k) + 1;
    size -= len;
  }
  return 0;
}

// Note [fault injection]
// A testing aid, not a feature: MSP_TEST_POISON=<agent>:<batch> (agent alice
// or bob) sets every value of that agent's first parameter to NaN right
// after batch <batch> was logged, before its checkpoint (if one is due). The
// real checks then have to catch it: the checkpoint guard below, or the
// trainer at the agent's next update (the NaN reaches the loss). Used by the
// non-finite tests of test/cli/reliability_cli_test.cpp; see docs/reliability.md.
struct FaultInjection {
  std::string agent;
  std::int64_t batch = 0;  // 0: off
};

FaultInjection fault_injection_from_env() {
  FaultInjection f;
  const char* v = std::getenv("MSP_TEST_POISON");
  if (v == nullptr || *v == '\0') return f;
  const std::string s(v);
  const auto colon = s.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    f.agent = s.substr(0, colon);
    std::size_t used = 0;
    f.batch = std::stoll(s.substr(colon + 1), &used);
    if (used != s.size() - colon - 1 || f.batch < 1 || (f.agent != "alice" && f.agent != "bob")) {
      throw std::invalid_argument("bad value");
    }
  } catch (const std::exception&) {
    throw ConfigFileError("MSP_TEST_POISON=" + s + ": expected alice:<batch> or bob:<batch> (batch >= 1)");
  }
  return f;
}

void poison(selfplay::Trainer& t, const FaultInjection& f) {
  auto params = (f.agent == "alice" ? t.alice() : t.bob()).named_parameters();
  params.front().second.value().setConstant(std::numeric_limits<float>::quiet_NaN());
}

// Throws NonFiniteError naming the first non-finite parameter of the trainer.
void check_finite_state(selfplay::Trainer& t) {
  const std::pair<const char*, nn::BasicModule<float>*> modules[] = {
      {"alice", &t.alice()}, {"bob", &t.bob()}, {"memory", &t.memory()}};
  for (const auto& [label, m] : modules) {
    for (const auto& [name, p] : m->named_parameters()) {
      if (!p.value().allFinite()) {
        throw selfplay::NonFiniteError("batch " + std::to_string(t.progress().batches) + ": parameter " + label + "." +
                                       name +
                                       " is not finite; the checkpoint was not written, the last good one is kept");
      }
    }
  }
}

fs::path checkpoint_path(const fs::path& dir, std::int64_t batch) {
  return dir / "checkpoints" / ("ckpt-" + std::to_string(batch) + ".safetensors");
}

}  // namespace

FileLock::FileLock(const fs::path& path, bool wait) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) io_error("cannot open", path);
  for (;;) {
    if (::flock(fd_, LOCK_EX | (wait ? 0 : LOCK_NB)) == 0) {
      held_ = true;
      return;
    }
    if (errno == EINTR) continue;
    if (errno == EWOULDBLOCK) return;
    io_error("cannot lock", path);
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);
}

bool run_locked(const fs::path& dir) {
  const fs::path p = dir / ".lock";
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool locked = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return locked;
}

std::string last_line(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::int64_t size = in.tellg();
  const std::int64_t len = std::min<std::int64_t>(size, 1 << 16);
  std::string buf(static_cast<std::size_t>(len), '\0');
  in.seekg(size - len);
  in.read(buf.data(), len);
  if (!in) return "";
  // Only complete lines: drop an unterminated tail.
  const auto end = buf.rfind('\n');
  if (end == std::string::npos) return "";
  buf.resize(end);
  while (!buf.empty()) {
    const auto k = buf.rfind('\n');
    std::string line = k == std::string::npos ? buf : buf.substr(k + 1);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) return line;
    if (k == std::string::npos) break;
    buf.resize(k);
  }
  return "";
}

std::int64_t logged_target_episodes(const fs::path& dir) {
  if (run_finished(dir)) {
    std::ifstream in(dir / "summary.json");
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_object() && j.contains("target_episodes") && j["target_episodes"].is_number_integer()) {
      return j["target_episodes"].get<std::int64_t>();
    }
  }
  std::ifstream in(dir / "log.jsonl", std::ios::binary);
  if (!in) return 0;
  in.seekg(0, std::ios::end);
  const std::int64_t size = in.tellg();
  const std::int64_t len = std::min<std::int64_t>(size, 1 << 16);
  std::string buf(static_cast<std::size_t>(len), '\0');
  in.seekg(size - len);
  in.read(buf.data(), len);
  if (!in) return 0;
  // The last update record (every batch ends with one, unless log.update_every
  // thins them) or target record ("episode") carries the count.
  std::size_t end = buf.rfind('\n');
  while (end != std::string::npos && end > 0) {
    const std::size_t k = buf.rfind('\n', end - 1);
    const std::size_t begin = k == std::string::npos ? 0 : k + 1;
    if (k == std::string::npos && size > len) break;  // the line may start before the window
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

// fsync'ed temporary + rename + directory fsync (nn's atomic writer): the
// path holds the old content or the new, complete and durable.
void write_text_atomically(const fs::path& p, const std::string& text) {
  try {
    nn::safetensors::write_file_atomically(p.string(),
                                           std::span(reinterpret_cast<const unsigned char*>(text.data()), text.size()));
  } catch (const nn::Error& e) {
    throw IoError(e.what());
  }
}

void prepare_run_dir(const fs::path& dir, const selfplay::Config& config) {
  const std::string resolved = to_toml(config);
  {
    std::error_code ec;
    fs::create_directories(dir / "checkpoints", ec);
    if (ec) throw IoError("cannot create the run folder " + (dir / "checkpoints").string() + ": " + ec.message());
  }
  const fs::path config_path = dir / "config.toml";
  if (fs::exists(config_path)) {
    // The text differs also when the folder was written by an older msp
    // that lacked keys added since (each at its default, which reproduces
    // the older behaviour); what must match is the configuration it means.
    if (read_text(config_path) != resolved && load_config_file(config_path).to_key_values() != config.to_key_values()) {
      throw ConfigFileError(dir.string() + " holds a run with a different configuration (" + config_path.string() +
                            "); use another --out folder or delete it");
    }
  } else {
    write_text_atomically(config_path, resolved);
  }
}

bool run_finished(const fs::path& dir) { return fs::exists(dir / "summary.json"); }

selfplay::Config read_run_config(const fs::path& dir) { return load_config_file(dir / "config.toml"); }

RunStatus run_in_dir(const fs::path& dir, const selfplay::Config& config, const RunOptions& options) {
  config.validate();
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the run folder " + dir.string() + ": " + ec.message());
  }
  // Note [run folder lock] (run_dir.h).
  std::optional<FileLock> lock(std::in_place, dir / ".lock", false);
  if (!lock->held()) {
    if (!options.wait_for_lock) {
      throw ConfigFileError(dir.string() + " is in use by another msp (lock " + (dir / ".lock").string() + " is held)");
    }
    std::cerr << "msp: " << dir.string() << " is in use by another msp; waiting for its lock\n";
    lock.reset();
    lock.emplace(dir / ".lock", true);
  }
  prepare_run_dir(dir, config);
  if (run_finished(dir)) return RunStatus::AlreadyFinished;

  selfplay::Trainer trainer(config);
  std::int64_t log_bytes = 0;
  const nn::LatestCheckpoint latest = nn::find_latest_checkpoint((dir / "checkpoints").string());
  for (const auto& skipped : latest.skipped) {
    std::cerr << "msp: warning: skipping damaged checkpoint " << skipped.path << ": " << skipped.reason << "\n";
  }
  if (latest.checkpoint) {
    const auto extra = trainer.load_checkpoint(*latest.checkpoint);
    const auto it = extra.find("log_bytes");
    if (it == extra.end()) {
      throw std::runtime_error("checkpoint " + latest.checkpoint->source() + " has no log offset");
    }
    log_bytes = it->second;
  }
  AppendFile log(dir / "log.jsonl", log_bytes);
  AppendFile timing(dir / "timing.jsonl", complete_lines_size(dir / "timing.jsonl"));

  BatchLog batch_log(last_target_rewards(dir / "log.jsonl", log_bytes, kRecentWindow), config.log_update_every);
  const FaultInjection fault = fault_injection_from_env();
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const int every = config.checkpoint_every > 0 ? config.checkpoint_every : options.default_checkpoint_every;
  std::int64_t last_checkpoint_update = trainer.progress().bob_updates;
  std::deque<fs::path> kept;

  auto checkpoint = [&](selfplay::Trainer& t) {
    log.append(batch_log.take());
    log.sync();
    const fs::path p = checkpoint_path(dir, t.progress().batches);
    // Note [no poisoned checkpoint]: the trainer stops at the update that
    // produced a non-finite value, so this should never fire; it is the last
    // guard that keeps a bad state from replacing the last good checkpoint.
    check_finite_state(t);
    try {
      t.save_checkpoint(p, {{"log_bytes", log.size()}});
    } catch (const nn::Error& e) {
      throw IoError(e.what());
    }
    nlohmann::ordered_json j;
    j["kind"] = "checkpoint";
    j["batches"] = t.progress().batches;
    j["target_episodes"] = t.progress().target_episodes;
    j["env_steps"] = t.progress().env_steps;
    j["elapsed_s"] = elapsed();
    timing.append(j.dump() + "\n");
    kept.push_back(p);
    while (static_cast<int>(kept.size()) > options.keep_checkpoints) {
      std::error_code ec;
      fs::remove(kept.front(), ec);
      kept.pop_front();
    }
    last_checkpoint_update = t.progress().bob_updates;
  };

  auto report = [&](const selfplay::Trainer& t) {
    if (!options.on_progress) return;
    RunProgress p;
    p.label = options.label;
    p.target_episodes = t.progress().target_episodes;
    p.total_episodes = t.config().target_episodes;
    p.env_steps = t.progress().env_steps;
    p.recent_reward = batch_log.recent_mean();
    p.elapsed_s = elapsed();
    p.episodes_this_session = batch_log.session_episodes();
    options.on_progress(p);
  };

  trainer.run(batch_log, [&](selfplay::Trainer& t) {
    log.append(batch_log.take());
    if (fault.batch > 0 && t.progress().batches == fault.batch) poison(t, fault);
    if (t.progress().bob_updates - last_checkpoint_update >= every) checkpoint(t);
    report(t);
    return true;
  });
  checkpoint(trainer);
  report(trainer);

  // Alice's (s0, sT) reservoir for the exploration analysis (docs/selfplay.md, Exploration analysis).
  {
    std::string lines;
    for (const auto& pr : trainer.reservoir().pairs()) {
      nlohmann::ordered_json j;
      j["episode"] = pr.episode;
      if (!pr.start.empty()) {
        j["start"] = pr.start;
        j["end"] = pr.end;
      } else {
        j["start_indices"] = pr.start_idx;
        j["end_indices"] = pr.end_idx;
      }
      lines += j.dump() + "\n";
    }
    write_text_atomically(dir / "exploration.jsonl", lines);
  }

  nlohmann::ordered_json summary;
  summary["target_episodes"] = trainer.progress().target_episodes;
  summary["selfplay_episodes"] = trainer.progress().selfplay_episodes;
  summary["env_steps"] = trainer.progress().env_steps;
  summary["alice_updates"] = trainer.progress().alice_updates;
  summary["bob_updates"] = trainer.progress().bob_updates;
  summary["final_recent_reward"] = batch_log.exact_recent_mean();
  write_text_atomically(dir / "summary.json", summary.dump(2) + "\n");
  nlohmann::ordered_json j;
  j["kind"] = "finished";
  j["elapsed_s"] = elapsed();
  timing.append(j.dump() + "\n");
  timing.sync();
  return RunStatus::Finished;
}

}  // namespace msp_cli
