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
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "experiments/error.h"
#include "io/file.h"
#include "selfplay/config.h"
#include "selfplay/records.h"

namespace experiments {

/// The log file of the run folder `dir`: DIR/log.jsonl.zst if it exists,
/// else DIR/log.jsonl (which may not exist either).
std::filesystem::path run_log_path(const std::filesystem::path& dir);
/// The same for Alice's pairs: exploration.jsonl.zst or exploration.jsonl.
std::filesystem::path run_exploration_path(const std::filesystem::path& dir);

/// Note [one log reader]: every reader of a run's log (report, status,
/// --finished-only, the Python module) reads its text through this class,
/// whatever the file's format, one line at a time.
class LogLineReader {
 public:
  /// Opens `path`: plain JSON Lines, zstd frames (msp's compressed logs) or
  /// one frame made by the `zstd` tool, told apart by the zstd magic number.
  /// LogError if it exists but cannot be read; a missing file reads as empty
  /// (exists() false).
  explicit LogLineReader(const std::filesystem::path& path);
  LogLineReader(const LogLineReader&) = delete;
  LogLineReader& operator=(const LogLineReader&) = delete;
  ~LogLineReader();
  /// The next line without its '\n'; false at the end. A last line with no
  /// '\n' (a run being written, or torn by a crash) is returned too, with
  /// terminated() false.
  bool next(std::string& line);
  /// Whether the line next() returned last ended in '\n' (always, in a
  /// compressed log: a torn frame is not read at all, see torn_tail()).
  bool terminated() const { return terminated_; }
  /// Compressed: whether bytes after the last complete frame were left
  /// unread (a run being written, or a crash).
  bool torn_tail() const { return torn_tail_; }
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
  bool torn_tail_ = false;
  std::int64_t line_ = 0;
};

/// What for_each_log_line saw of a log file.
struct LogLines {
  bool exists = false;        ///< the file is there
  bool partial_tail = false;  ///< an unterminated last line that does not parse was skipped
  /// The SHA-256 of the decompressed text read (every line with its end, a skipped tail included):
  /// what `zstdcat log.jsonl.zst | sha256sum` prints for a complete log. Empty when it does not exist.
  std::string sha256;
};

/// Calls `on_line` with every line of the log at `path` (LogLineReader:
/// plain or compressed), in order, parsed, with its 1-based line number.
/// Every line must be a JSON object with a string "kind": otherwise a
/// LogError naming the file and the line, except that when
/// `allow_partial_tail` (the run has not finished) an unterminated last line
/// that does not parse is skipped: the run may be writing it right now.
/// A line's keys keep the order they were written in (ordered_json).
/// The one rule of read_run_log and of the Python module's msp.read_log.
LogLines for_each_log_line(const std::filesystem::path& path, bool allow_partial_tail,
                           const std::function<void(const nlohmann::ordered_json&, std::int64_t)>& on_line);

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
  /// Optimizer updates of both agents logged before target episode i + 1's line: the largest
  /// "update" number of each agent's update lines so far, so thinned update lines
  /// (log.update_every = N) undercount by at most N - 1 per agent.
  std::vector<std::int64_t> updates;
  std::int64_t selfplay_episodes = 0;   ///< self-play lines seen
  std::int64_t target_solved = 0;       ///< target episodes whose line says "solved": true (the env's goal reached)
  std::vector<SelfPlayEntry> selfplay;  ///< the self-play lines that carry tA, tB, rA, rB, success
  std::int64_t last_env_steps = 0;      ///< the largest env_steps of any line
  bool partial_tail = false;            ///< an unterminated last line was skipped (a run being written)
  std::string sha256;                   ///< of the decompressed text read (LogLines::sha256; report-data.json)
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
  /// first; `update_every` / `selfplay_every`: write updates N, 2N, ... of
  /// each agent (log.update_every) and self-play episodes N, 2N, ...
  /// (log.selfplay_every), by the record's own count, so that a resumed run
  /// thins exactly as an uninterrupted one.
  BatchLog(std::deque<double> recent, int update_every, int selfplay_every = 1);
  void on_target(const selfplay::TargetRecord& r) override;
  void on_selfplay(const selfplay::SelfPlayRecord& r) override;
  void on_update(const selfplay::UpdateRecord& r) override;
  /// The lines collected since the last take().
  std::string take() { return std::exchange(pending_, {}); }
  /// A running mean, for progress lines (its rounding depends on history).
  double recent_mean() const { return recent_.empty() ? 0.0 : recent_sum_ / static_cast<double>(recent_.size()); }
  /// The mean summed afresh in episode order: the same bytes whether or not
  /// the run was interrupted (summary.json).
  double exact_recent_mean() const;
  /// The recent target rewards, oldest first (a checkpoint keeps them).
  const std::deque<double>& recent() const { return recent_; }
  std::int64_t session_episodes() const { return session_episodes_; }

 private:
  std::string pending_;
  std::deque<double> recent_;
  double recent_sum_ = 0.0;
  int update_every_ = 1;
  int selfplay_every_ = 1;
  std::int64_t session_episodes_ = 0;
};

/// Text collected up to 32 KiB before a frame is written (Note [compressed
/// logs]).
inline constexpr std::size_t kFrameText = std::size_t{32} * 1024;
/// The zstd level of log frames: 6, whose 32 KiB frames are 12% smaller
/// than level 3's on a self-play log (the 6x6 Light Key control: 18.0 MB
/// against 20.5 MB); with the checkpoints', compression takes 1.0-1.7% of a
/// run's CPU time (docs/performance.md, "Compressed logs").
inline constexpr int kLogLevel = 6;

/// Note [compressed logs]: a run's log is written by one LogWriter. In the
/// zstd format (log.jsonl.zst, the default) whole lines wait until 32 KiB of
/// text are pending or a scheduled checkpoint comes, then go to disk as one
/// zstd frame in one write(2) (io/zstd.h); never by time, so the compressed
/// bytes are a function of the text and the checkpoint schedule alone, the
/// same after kill and resume and on every backend. A checkpoint records the
/// offset, a frame boundary, and, for a stop between scheduled checkpoints
/// (SIGINT, SIGTERM), the text still pending, so that not even that stop
/// moves a frame boundary. The plain format (log.jsonl) writes each batch's
/// lines at once. Both decompress to the same text.
class LogWriter {
 public:
  /// Opens `path` in `format` and truncates it to `offset` (what a
  /// checkpoint recorded; 0 for a new run), with `pending` text to write
  /// before anything added (what that checkpoint kept unframed).
  LogWriter(const std::filesystem::path& path, selfplay::LogFormat format, std::int64_t offset,
            std::string pending = {});
  /// Adds whole lines; written when the format says (above). IoError when a
  /// write fails: the file is rolled back to its last whole frame or line.
  void add(const std::string& lines);
  /// Writes everything pending (a frame, in the zstd format) and fsyncs:
  /// what a scheduled checkpoint or the end of the run records.
  void flush_and_sync();
  /// fsync(2) of what is written, pending text left pending (a stop).
  void sync();
  /// The bytes on disk: a frame (or line) boundary.
  std::int64_t offset() const;
  /// The text added but not yet written.
  const std::string& pending() const { return pending_; }
  selfplay::LogFormat format() const { return format_; }

 private:
  void write_frame();
  io::AppendFile file_;
  selfplay::LogFormat format_;
  std::string pending_;
};

/// The format of the log in run folder `dir`: the format of the file there
/// (a folder keeps the format it was started in), else `wanted`.
selfplay::LogFormat run_log_format(const std::filesystem::path& dir, selfplay::LogFormat wanted);

/// DIR/log.jsonl.zst or DIR/log.jsonl, for a log of `format`.
std::filesystem::path log_file(const std::filesystem::path& dir, selfplay::LogFormat format);
/// DIR/exploration.jsonl.zst or DIR/exploration.jsonl.
std::filesystem::path exploration_file(const std::filesystem::path& dir, selfplay::LogFormat format);

/// `text` (whole lines) in `format`: as it is, or as zstd frames of up to
/// 32 KiB of text each.
std::string encode_log_text(const std::string& text, selfplay::LogFormat format);

/// The last `n` target rewards among the complete lines of a plain log's
/// bytes [0, end), oldest first, read backwards in chunks (the recent window
/// of a run resumed from a checkpoint written before checkpoints kept it).
/// IoError if the file cannot be read.
std::deque<double> last_target_rewards(const std::filesystem::path& log, std::int64_t end, std::size_t n);

/// The end of a log's text (its last 64 KiB or so): `whole_lines` when it
/// starts at a line start (a compressed log's tail is whole frames).
struct LogTail {
  std::string text;
  bool whole_lines = false;
};
LogTail log_tail(const std::filesystem::path& log);

/// The last complete, non-empty line of a log, plain or compressed ("" if
/// none).
std::string log_last_line(const std::filesystem::path& log);

/// The target episodes of the last update or target record of the run's log
/// (0 if none in its last 64 KiB of text), finished or not.
std::int64_t log_target_episodes(const std::filesystem::path& dir);

/// DIR/summary.json's "target_episodes", or nullopt when the file is missing
/// or does not read back.
std::optional<std::int64_t> summary_target_episodes(const std::filesystem::path& dir);

/// DIR/summary.json's integer `key` (e.g. "env_steps"), or nullopt when the
/// file is missing, does not read back or lacks the key.
std::optional<std::int64_t> summary_counter(const std::filesystem::path& dir, const std::string& key);

}  // namespace experiments
