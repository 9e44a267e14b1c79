#pragma once
/// Experiments: a grid of settings x seeds over one base configuration.
///
/// An experiment file is a TOML config (the keys of `msp train`) plus:
///
///   [experiment]
///   name = "demo"
///   settings = ["no-selfplay", "selfplay", "memory"]
///   seeds = [1, 2, 3]
///   [experiment.set.memory]        # optional: keys set for one setting only
///   "memory.kind" = "lstm"
///
/// A label need not be a setting name when its table sets `setting`, and its
/// table may name a preset: `[experiment.set.memory-ref]` with
/// `setting = "memory"` and `preset = "reference-code"`. A run's keys are the
/// file's keys, then its label's; the last `preset` among them (the label's
/// if it has one) is applied first, every explicit key over it. So keys the
/// preset sets belong in the label tables, not the base, when settings of
/// one experiment use different presets.
///
///   [report]                       # read by `msp report`
///   window = 1000                  # running-mean window (target episodes)
///   checkpoints = [2000, 4000]     # table columns (target episodes)
///   threshold = -4.5               # reward for "episodes to threshold"
///   paper = "mazebase"             # which paper table to print beside ours
///   compare = "all"                # or "baseline", or [["selfplay", "no-selfplay"], ...]
///   baseline = "no-selfplay"       # with compare = "baseline" (default: the first label)
///   solve_threshold = -100         # a seed "solves" when a solve_window mean reaches it
///   solve_window = 100
///
/// The folder it runs in:
///
///   DIR/experiment.toml            a copy of the experiment file
///   DIR/experiment.json            the runs: setting, seed, folder
///   DIR/runs/<setting>/seed-<n>/   one run folder each (see run_folder.h)
///   DIR/.lock                      held while `msp experiment` runs or submits
///   DIR/slurm.sbatch, DIR/slurm/   the Slurm backend's job script, task
///                                  outputs and job ids (backend_slurm.cpp)

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "selfplay/config.h"

namespace experiments {

struct ExperimentRun {
  std::string name;     ///< "<setting>/seed-<n>"
  std::string setting;  ///< the setting's label (a Setting name, or a custom label)
  std::uint64_t seed = 0;
  std::filesystem::path dir;  ///< relative to the experiment folder
  selfplay::Config config;
};

struct ReportSpec {
  std::int64_t window = 1000;
  std::vector<std::int64_t> checkpoints;
  double threshold = 0.0;
  bool has_threshold = false;
  std::string paper;  ///< "mazebase", "acrobot" or empty
  /// Which settings the comparison tables pair up: "all" (every pair, later
  /// label minus earlier), "baseline" (every label minus `baseline`) or
  /// "pairs" (`pairs`, first minus second).
  std::string compare = "all";
  std::string baseline;  ///< the label of compare = "baseline" (the first label when unset)
  std::vector<std::pair<std::string, std::string>> pairs;  ///< compare = [[a, b], ...]: a - b
  double solve_threshold = 0.0;  ///< the reward a solve_window mean must reach to count as solved
  bool has_solve_threshold = false;
  std::int64_t solve_window = 100;  ///< target episodes of that mean
};

struct Experiment {
  std::string name;
  std::filesystem::path source;  ///< the experiment file
  std::string text;              ///< its contents
  std::vector<ExperimentRun> runs;
  ReportSpec report;
};

/// Reads and validates an experiment file; ConfigFileError naming the file,
/// the key and what is allowed otherwise. Every run's config is validated.
Experiment load_experiment(const std::filesystem::path& path);

/// Reads the experiment stored in a folder by `msp experiment`.
Experiment load_experiment_dir(const std::filesystem::path& dir);

/// ConfigFileError unless every run folder of `e` lies inside `dir` once
/// every symbolic link is resolved (names.h, inside()).
void check_runs_inside(const Experiment& e, const std::filesystem::path& dir);

/// An experiment laid out in its folder: every run's folder exists with its
/// resolved config.toml, whichever backend will run it.
struct Plan {
  Experiment experiment;
  std::filesystem::path dir;  ///< the experiment folder
  /// The folder of run `i` (dir / runs[i].dir).
  std::filesystem::path run_dir(std::size_t i) const { return dir / experiment.runs.at(i).dir; }
};

/// Lays `e` out in `dir` (created if missing): DIR/experiment.toml (written,
/// or replaced by `e`'s text when `e` keeps every run of the copy, adding
/// labels or seeds at most: Exit 2 if another experiment's),
/// DIR/experiment.json, and every run folder with its config.toml (a run
/// folder whose config.toml means another configuration is ConfigFileError
/// naming the run, checked for all runs before any folder is written).
/// The caller holds DIR/.lock.
Plan plan_experiment(const Experiment& e, const std::filesystem::path& dir);

}  // namespace experiments
