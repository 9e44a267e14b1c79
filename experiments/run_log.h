#pragma once
/// A run's log, written and read in one place: BatchLog collects a batch's
/// records as JSON lines (selfplay/records.h's encoding) for the run folder
/// to append; read_run_log and read_exploration read log.jsonl and
/// exploration.jsonl back for `msp report`; the tail readers tell `status`
/// and a resume how far a log got. A malformed line is a LogError naming
/// the file and the 1-based line number.

#include <cstdint>
#include <deque>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "experiments/error.h"
#include "selfplay/records.h"

namespace experiments {

/// The log file of the run folder `dir` (DIR/log.jsonl).
std::filesystem::path run_log_path(const std::filesystem::path& dir);

/// Note [one log reader]: every reader of a run's log (report, status,
/// --finished-only, the Python module) reads its text through this class,
/// whatever the file's format, one line at a time.
class LogLineReader {
 public:
  /// Opens `path` (a log.jsonl). LogError if it exists but cannot be read;
  /// a missing file reads as empty (exists() false).
  explicit LogLineReader(const std::filesystem::path& path);
  LogLineReader(const LogLineReader&) = delete;
  LogLineReader& operator=(const LogLineReader&) = delete;
  ~LogLineReader();
  /// The next line without its '\n'; false at the end. A last line with no
  /// '\n' (a run being written, or torn by a crash) is returned too, with
  /// terminated() false.
  bool next(std::string& line);
  /// Whether the line next() returned last ended in '\n'.
  bool terminated() const { return terminated_; }
  /// Whether the file exists.
  bool exists() const { return exists_; }
  /// 1-based number of the line next() returned last.
  std::int64_t line_number() const { return line_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Impl;
  std::filesystem::path path_;
  Impl* impl_ = nullptr;
  bool exists_ = false;
  bool terminated_ = true;
  std::int64_t line_ = 0;
};

/// One self-play episode of a log.jsonl, for the curriculum diagnostics.
struct SelfPlayEntry {
  std::int64_t target_before = 0;  ///< target episodes the log had recorded before this line
  std::int32_t tA = 0;             ///< Alice's steps, STOP included
  std::int32_t tB = 0;             ///< Bob's steps
  float rA = 0.0F;                 ///< Alice's self-play reward
  float rB = 0.0F;                 ///< Bob's self-play reward
  bool success = false;            ///< Bob reached Alice's end state
  bool alice_stopped = false;      ///< Alice chose STOP
};

/// What `msp report` needs from a log.jsonl.
struct RunLog {
  bool exists = false;                  ///< the file is there
  std::vector<double> reward;           ///< target reward of episode i + 1
  std::vector<std::int64_t> env_steps;  ///< env_steps after target episode i + 1 (self-play included)
  std::int64_t selfplay_episodes = 0;   ///< self-play lines seen
  std::vector<SelfPlayEntry> selfplay;  ///< the self-play lines that carry tA, tB, rA, rB, success
  std::int64_t last_env_steps = 0;      ///< the largest env_steps of any line
  bool partial_tail = false;            ///< an unterminated last line was skipped (a run being written)
};

/// Reads `path`. Every line must be a JSON object with a string "kind";
/// "target" lines need consecutive 1-based "episode"s, a finite numeric
/// "reward" and a non-decreasing integer "env_steps". A "selfplay" line with
/// integer "tA", "tB", finite "rA", "rB" and boolean "success" is kept in
/// `selfplay` ("alice_stopped" is optional); one without them is only
/// counted, so logs of older versions still read. Unknown kinds are
/// skipped (newer msp versions may add some). When `allow_partial_tail` (the
/// run has not finished), an unterminated last line that does not parse is
/// skipped instead of rejected: the run may be writing it right now.
/// A missing file gives `exists = false`.
RunLog read_run_log(const std::filesystem::path& path, bool allow_partial_tail);

/// One of Alice's (s0, sT) pairs.
struct ExplorationPair {
  std::int64_t episode = 0;
  std::vector<double> start, end;                  ///< dense observations
  std::vector<std::int32_t> start_ones, end_ones;  ///< sparse 0/1 observations: indices of the ones
};

/// Everything in an exploration.jsonl; all pairs are dense or all sparse.
struct Exploration {
  bool exists = false;
  bool sparse = false;
  std::vector<ExplorationPair> pairs;
};

/// Reads `path` ({"episode", "start", "end"} or {"episode", "start_indices",
/// "end_indices"} per line). LogError with file:line for a malformed
/// line, mixed dense and sparse lines, dense vectors of different lengths, or
/// indices that are negative, unsorted or repeated.
Exploration read_exploration(const std::filesystem::path& path);

/// The window of "recent" target rewards (summary.json, progress lines).
inline constexpr std::size_t kRecentWindow = 1000;

/// Collects the JSON lines of one batch and keeps the recent target rewards.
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

/// The last `n` target rewards among the complete lines of log bytes
/// [0, end), oldest first, read backwards in chunks (a resumed run's recent
/// window). IoError if the file cannot be read.
std::deque<double> last_target_rewards(const std::filesystem::path& log, std::int64_t end, std::size_t n);

/// The target episodes of the last update or target record of DIR/log.jsonl
/// (0 if none in its last 64 KiB), finished or not.
std::int64_t log_target_episodes(const std::filesystem::path& dir);

/// DIR/summary.json's "target_episodes", or nullopt when the file is missing
/// or does not read back.
std::optional<std::int64_t> summary_target_episodes(const std::filesystem::path& dir);

}  // namespace experiments
