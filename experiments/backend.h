#pragma once
/// Where an experiment's runs execute: on this machine's cores (local) or as
/// a Slurm job array (slurm). Both work on the same laid-out folder
/// (plan_experiment, experiment.h) and the same run folders (run_folder.h), so
/// `msp report` and `msp experiment status` need not know which ran it.
///
/// A backend does two things: start runs, and tell a run's state. Adding an
/// engine is one more file implementing Backend and one line in
/// make_backend().

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "experiments/experiment.h"

namespace experiments {

/// What a run is doing, as far as its folder and its engine can tell.
enum class RunStateKind {
  Done,       ///< summary.json exists
  Running,    ///< a process holds the run folder's lock, or the engine says so
  Queued,     ///< waiting in the engine's queue
  Failed,     ///< started, not finished, nothing running or queued for it
  Unstarted,  ///< nothing written yet (bar config.toml) and nothing queued
  Damaged,    ///< its files disagree with its label or its checkpoint: a person must recover it (detail says how)
};

/// "done", "running", "queued", "failed", "unstarted", "damaged".
const char* to_string(RunStateKind k);

/// One run's state.
struct RunState {
  RunStateKind kind = RunStateKind::Unstarted;
  std::int64_t episodes = 0;        ///< target episodes logged so far
  std::int64_t total_episodes = 0;  ///< the run's budget
  std::optional<int> exit_code;     ///< of the run's last process, when known
  std::string detail;               ///< e.g. the engine's state and reason: "PENDING (Priority)", "TIMEOUT"
  std::string last_line;            ///< the last line of its process's output, or of its log
  std::string job;                  ///< the engine's id of its last task, e.g. "4711_3" (Slurm)
  std::int64_t bytes = 0;           ///< what its folder holds on disk
};

/// Knobs of how runs start; each backend reads those that concern it.
struct StartOptions {
  int jobs = 0;                          ///< local: runs in parallel (0: all cores)
  bool quiet = false;                    ///< no progress display
  bool wait = false;                     ///< slurm: wait() after start()
  int max_parallel = 0;                  ///< slurm: at most this many tasks at once (0: no limit)
  std::vector<std::string> sbatch_args;  ///< slurm: passed to sbatch as #SBATCH lines
  std::size_t selected = 0;              ///< runs chosen by --only (0: the whole experiment)
};

/// Exit codes of `msp experiment status` (README.md): every run done;
/// some still running or queued and none failed; some failed or unstarted
/// with nothing queued to finish them (a new submission is needed).
inline constexpr int kStatusAllDone = 0;
inline constexpr int kStatusInProgress = 5;
inline constexpr int kStatusNeedsResubmission = 6;
/// Some run is damaged (RunStateKind::Damaged): starting again cannot finish it.
inline constexpr int kStatusDamaged = 7;

/// The status exit code for a set of run states.
int status_exit_code(const std::vector<RunState>& states);

/// An engine that runs an experiment's runs.
class Backend {
 public:
  virtual ~Backend() = default;
  /// "local", "slurm".
  virtual const char* name() const = 0;
  /// Checks that the engine can start runs at all (Slurm: sbatch on PATH),
  /// before anything is written; Exit 2 with one line if not.
  virtual void check_ready() const {}
  /// Starts the runs `todo` (indices into plan.experiment.runs, each
  /// neither done nor running nor queued). The local backend runs them to
  /// the end; the Slurm one submits them and returns. The caller holds the
  /// experiment folder's lock.
  virtual void start(const Plan& plan, const std::vector<std::size_t>& todo, const StartOptions& options) = 0;
  /// Blocks until nothing of the experiment is running or queued any more,
  /// with a progress display unless options.quiet; returns the status exit
  /// code then (status_exit_code()). The local backend's start() has
  /// already waited. Called without the experiment folder's lock, so that
  /// a second submission can go on meanwhile.
  virtual int wait(const Plan& plan, const StartOptions& /*options*/) { return status_exit_code(states(plan)); }
  /// The state of every run of the plan, in plan order.
  virtual std::vector<RunState> states(const Plan& plan) = 0;
};

/// "local" or "slurm"; Exit 2 naming the allowed values otherwise.
std::unique_ptr<Backend> make_backend(const std::string& name);

/// The backend that ran the experiment in `dir`: slurm if it holds a job
/// script (DIR/slurm.sbatch), local otherwise.
std::unique_ptr<Backend> backend_of(const std::filesystem::path& dir);

/// A run's state from its folder alone: done, running (its lock is held),
/// failed (it has a log), unstarted, or damaged (its config.toml is not its
/// label's, a file is missing or not a regular file, its log is shorter
/// than its newest valid checkpoint accounts for); episodes and last line
/// from the log.
RunState folder_state(const Plan& plan, std::size_t run);

/// Note [local experiment liveness]: while a local `msp experiment` runs, it
/// holds DIR/.lock and lists in DIR/.local-runs the runs it will still run;
/// `status` shows those that have not started yet as queued (by that
/// process) rather than unstarted or failed. The list is ignored once the
/// lock is free (its writer is gone).
void write_local_runs(const Plan& plan, const std::vector<std::size_t>& todo);

/// The runs a live local `msp experiment` on `plan.dir` will run (empty when
/// none holds the folder's lock).
std::vector<std::string> live_local_runs(const Plan& plan);

/// ConfigFileError if the Slurm job script cannot carry the experiment folder
/// `dir` (a control character or a backslash in its path) or an
/// --sbatch-arg (a control character): Note [job script quoting].
void check_slurm_inputs(const std::filesystem::path& dir, const std::vector<std::string>& sbatch_args);

/// This machine's cores (backend_local.cpp).
std::unique_ptr<Backend> make_local_backend();
/// A Slurm job array per submission (backend_slurm.cpp, docs/cluster.md).
std::unique_ptr<Backend> make_slurm_backend();

}  // namespace experiments
