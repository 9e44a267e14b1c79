#pragma once
/// Reading a run folder's records back for `msp report`: the target rewards
/// and environment-step counts of log.jsonl, and Alice's (s0, sT) pairs of
/// exploration.jsonl. A malformed line is a ReportInputError naming the file
/// and the 1-based line number.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace msp_cli {

/// A run folder's files do not read back (exit code 2).
class ReportInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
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
/// "end_indices"} per line). ReportInputError with file:line for a malformed
/// line, mixed dense and sparse lines, dense vectors of different lengths, or
/// indices that are negative, unsorted or repeated.
Exploration read_exploration(const std::filesystem::path& path);

}  // namespace msp_cli
