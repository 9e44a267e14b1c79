#include "bin/run_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "bin/config_file.h"
#include "nn/checkpoint.h"
#include "selfplay/trainer.h"

namespace msp_cli {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void io_error(const std::string& what, const fs::path& p) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(errno));
}

// An append-only file written in whole batches of lines with one write(2)
// each, so a crash leaves at most a missing tail, never a torn line inside.
class AppendFile {
 public:
  AppendFile(const fs::path& path, std::int64_t truncate_to) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT, 0644);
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

// Collects the JSON lines of one batch and keeps the running reward.
class BatchLog : public selfplay::Observer {
 public:
  void on_target(const selfplay::TargetRecord& r) override {
    pending_ += selfplay::to_json_line(r);
    pending_ += '\n';
    recent_.push_back(r.reward);
    recent_sum_ += r.reward;
    if (recent_.size() > 1000) {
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
    pending_ += selfplay::to_json_line(r);
    pending_ += '\n';
  }
  std::string take() { return std::exchange(pending_, {}); }
  double recent_mean() const { return recent_.empty() ? 0.0 : recent_sum_ / static_cast<double>(recent_.size()); }
  std::int64_t session_episodes() const { return session_episodes_; }

 private:
  std::string pending_;
  std::deque<double> recent_;
  double recent_sum_ = 0.0;
  std::int64_t session_episodes_ = 0;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) io_error("cannot read", p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text_atomically(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) io_error("cannot write", tmp);
    out << text;
    out.flush();
    if (!out) io_error("cannot write", tmp);
  }
  fs::rename(tmp, p);
}

fs::path checkpoint_path(const fs::path& dir, std::int64_t batch) {
  return dir / "checkpoints" / ("ckpt-" + std::to_string(batch) + ".safetensors");
}

}  // namespace

bool run_finished(const fs::path& dir) { return fs::exists(dir / "summary.json"); }

selfplay::Config read_run_config(const fs::path& dir) { return load_config_file(dir / "config.toml"); }

RunStatus run_in_dir(const fs::path& dir, const selfplay::Config& config, const RunOptions& options) {
  config.validate();
  const std::string resolved = to_toml(config);
  fs::create_directories(dir / "checkpoints");
  const fs::path config_path = dir / "config.toml";
  if (fs::exists(config_path)) {
    if (read_text(config_path) != resolved) {
      throw ConfigFileError(dir.string() + " holds a run with a different configuration (" +
                            config_path.string() + "); use another --out folder or delete it");
    }
    if (run_finished(dir)) return RunStatus::AlreadyFinished;
  } else {
    write_text_atomically(config_path, resolved);
  }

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
  AppendFile timing(dir / "timing.jsonl", fs::exists(dir / "timing.jsonl") ? fs::file_size(dir / "timing.jsonl") : 0);

  BatchLog batch_log;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  const int every = config.checkpoint_every > 0 ? config.checkpoint_every : options.default_checkpoint_every;
  std::int64_t last_checkpoint_update = trainer.progress().bob_updates;
  std::deque<fs::path> kept;

  auto checkpoint = [&](selfplay::Trainer& t) {
    log.append(batch_log.take());
    log.sync();
    const fs::path p = checkpoint_path(dir, t.progress().batches);
    t.save_checkpoint(p, {{"log_bytes", log.size()}});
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
    if (t.progress().bob_updates - last_checkpoint_update >= every) checkpoint(t);
    report(t);
    return true;
  });
  checkpoint(trainer);
  report(trainer);

  // Alice's (s0, sT) reservoir for the exploration analysis (spec §8).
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
  summary["final_recent_reward"] = batch_log.recent_mean();
  write_text_atomically(dir / "summary.json", summary.dump(2) + "\n");
  nlohmann::ordered_json j;
  j["kind"] = "finished";
  j["elapsed_s"] = elapsed();
  timing.append(j.dump() + "\n");
  timing.sync();
  return RunStatus::Finished;
}

}  // namespace msp_cli
