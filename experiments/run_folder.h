#pragma once
/// One training run in a folder: the resolved config, the JSON Lines log,
/// checkpoints, a timing file and a summary. Shared by `msp train` and
/// `msp experiment`.
///
///   DIR/config.toml          resolved configuration (every field)
///   DIR/log.jsonl            every record, one JSON object per line
///   DIR/timing.jsonl         wall-clock figures (kept out of the log so logs
///                            of equal seeds compare byte for byte)
///   DIR/checkpoints/ckpt-<batch>.safetensors
///   DIR/exploration.jsonl    Alice's (s0, sT) reservoir, one pair a line
///                            ({"episode", "start", "end"}; sparse envs give
///                            "start_indices"/"end_indices"), at the end
///   DIR/summary.json         written when the run finished (last)
///   DIR/.lock                held (flock) while a process trains the run
///   DIR/slurm.log            one line per Slurm task start and exit (the
///                            Slurm backend's job script, backend_slurm.cpp)

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

#include "experiments/error.h"
#include "selfplay/config.h"
#include "selfplay/records.h"

namespace experiments {

/// Note [stopping on a signal]
/// While it lives, SIGINT and SIGTERM (Ctrl-C, `kill`, scancel, a Slurm time
/// limit) only set a flag: a training run sees it at its next batch
/// boundary, writes its log and a checkpoint, and throws Interrupted. A second
/// signal of either kind ends msp at once (as kill -9 would, which resumes
/// exactly as well). Installed by the commands that train; nested guards are
/// allowed.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
};

/// The signal that asked this process to stop (0: none).
int stop_requested();

/// Live progress of one run, for progress displays.
struct RunProgress {
  std::string label;
  std::int64_t target_episodes = 0;
  std::int64_t total_episodes = 0;
  std::int64_t env_steps = 0;
  std::int64_t env_step_budget = 0;         ///< the run's env_step_budget (0: none)
  std::int64_t env_steps_this_session = 0;  ///< for the ETA of a run with a step budget
  double recent_reward = 0.0;               ///< mean target reward of the last (up to) 1000 episodes
  double elapsed_s = 0.0;                   ///< this session's wall time
  std::int64_t episodes_this_session = 0;
};

struct RunOptions {
  /// Shown in progress lines.
  std::string label;
  /// Called after every batch with the current progress (throttling is the
  /// callee's business); may be empty.
  std::function<void(const RunProgress&)> on_progress;
  /// Asked after every batch, beside the signal flag (Note [stopping on a
  /// signal]): true stops the run at this batch boundary with a checkpoint,
  /// as SIGINT does (Interrupted with SIGINT's number). An embedding program
  /// (the Python module's Ctrl-C) sets it; may be empty.
  std::function<bool()> should_stop;
  /// When another process holds the run folder's lock: wait for it (true;
  /// a duplicated Slurm task then finds the run finished, or resumes it if
  /// the holder died) or refuse at once with ConfigFileError (false).
  bool wait_for_lock = false;
  /// Checkpoint every this many Bob updates when the config says 0.
  int default_checkpoint_every = 50;
};

/// How a run ended.
enum class RunStatus { Finished, AlreadyFinished };

/// Runs (or resumes) the run in `dir` with `config`: a fresh folder starts
/// from scratch; a folder with checkpoints continues from the newest valid
/// one (a damaged newest checkpoint is skipped with a warning), truncating
/// the log to what that checkpoint had seen, so the finished log is
/// byte-identical to an uninterrupted run's. A log shorter than that (or
/// missing) is never extended: DamagedRunError (exit 2). Temporaries of
/// interrupted writes are removed on start, and checkpoints beyond
/// the config's `checkpoint.keep` are pruned across sessions. A folder whose config.toml
/// differs from `config` is refused. Throws selfplay::NonFiniteError (exit
/// 3; also when a checkpoint would hold a non-finite parameter, which is then
/// not written), ConfigFileError / selfplay::ConfigError (exit 2), IoError
/// naming the path (exit 4), or Interrupted once a StopOnSignals guard saw
/// SIGINT / SIGTERM. A failed log append is rolled back to the last complete
/// line first.
RunStatus run_in_dir(const std::filesystem::path& dir, const selfplay::Config& config, const RunOptions& options);

/// Creates the run folder `dir` with its resolved config.toml, or checks
/// that the config.toml already there means `config`: ConfigFileError if
/// not (exit 2), IoError if the folder cannot be written. Takes no lock.
void prepare_run_dir(const std::filesystem::path& dir, const selfplay::Config& config);

/// Why the run folder `dir` does not hold a run of `config` ("it has no
/// config.toml", "its config.toml holds a different configuration", ...), or
/// "" when its config.toml means `config` (an older msp's file lacking keys
/// added since, each at its default, means the same run).
std::string run_config_mismatch(const std::filesystem::path& dir, const selfplay::Config& config);

/// Why resuming the unfinished run in `dir` would be refused as damaged
/// (its log shorter than its newest valid checkpoint accounts for, or
/// missing, or not a file; checkpoints/ not a folder), or "" if it would
/// not. Loads that checkpoint (CRC-checked) into a scratch trainer of
/// `config`.
std::string checkpoint_damage(const std::filesystem::path& dir, const selfplay::Config& config);

/// Removes what interrupted atomic writes left in the run folder `dir` and
/// its checkpoints/ (io::is_atomic_write_temporary). The caller holds the
/// run folder's lock, so that no writer of ours is alive.
void remove_stale_temporaries(const std::filesystem::path& dir);

/// Whether `dir` holds a finished run (its summary.json exists).
bool run_finished(const std::filesystem::path& dir);

/// Note [run folder lock]: a run folder is trained by at most one process at
/// a time, whatever started it (`msp train`, a local `msp experiment`, a
/// requeued or duplicated Slurm task); the lock is the io::FileLock on
/// DIR/.lock of the run folder.

/// Whether some process holds the lock of the run folder `dir` (false when
/// the folder or its lock file does not exist).
bool run_locked(const std::filesystem::path& dir);

/// How far a run folder's log has come: the target episodes of its last
/// update or target record (0 if none in the last 64 KiB), read from the end
/// of log.jsonl; the summary's figure once the run finished.
std::int64_t logged_target_episodes(const std::filesystem::path& dir);

/// The resolved config stored in a run folder.
selfplay::Config read_run_config(const std::filesystem::path& dir);

}  // namespace experiments
