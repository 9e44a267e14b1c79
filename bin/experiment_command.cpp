// `msp experiment FILE.toml`: a grid of settings x seeds, one run folder
// each, run on local cores or as a Slurm job array (bin/backend.h);
// `msp experiment status DIR`: where each run stands.
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/core.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "bin/backend.h"
#include "bin/commands.h"
#include "bin/config_file.h"
#include "bin/experiment.h"
#include "bin/names.h"
#include "bin/run_dir.h"

namespace msp_cli {

namespace fs = std::filesystem;

namespace {

struct ExperimentArgs {
  std::string file;
  std::string out;
  std::string backend = "local";
  std::vector<std::string> only;  ///< labels to run (empty: all)
  StartOptions start;
};

// The file's labels in their order, each once: "a, b, c".
std::string setting_labels(const Experiment& e) {
  std::vector<std::string> seen;
  for (const auto& r : e.runs) {
    if (std::find(seen.begin(), seen.end(), r.setting) == seen.end()) seen.push_back(r.setting);
  }
  return fmt::format("{}", fmt::join(seen, ", "));
}

void run_experiment(const ExperimentArgs& a) {
  if (a.file.empty()) throw Exit{kBadInput, "experiment: an experiment FILE is required (see msp experiment --help)"};
  if (!fs::is_regular_file(a.file)) throw Exit{kBadInput, "experiment: " + a.file + ": no such file"};
  const std::unique_ptr<Backend> backend = make_backend(a.backend);
  if (a.backend != "slurm" && (!a.start.sbatch_args.empty() || a.start.max_parallel > 0)) {
    throw Exit{kBadInput, "experiment: --sbatch-arg and --max-parallel need --backend slurm"};
  }
  if (a.backend != "local" && a.start.jobs > 0) {
    throw Exit{kBadInput, "experiment: --jobs is for --backend local (Slurm: --max-parallel)"};
  }
  const Experiment e = load_experiment(a.file);
  // --only picks labels of the file; the folder is still laid out and checked
  // for the whole file, so that later runs of it (with or without --only)
  // resume the same folder.
  std::vector<bool> selected(e.runs.size(), a.only.empty());
  for (const std::string& label : a.only) {
    bool found = false;
    for (std::size_t i = 0; i < e.runs.size(); ++i) {
      if (e.runs[i].setting == label) selected[i] = found = true;
    }
    if (!found) {
      throw Exit{kBadInput, "experiment: --only " + label + ": no such label in " + a.file +
                                " (its labels: " + setting_labels(e) + ")"};
    }
  }
  backend->check_ready();
  const fs::path dir = a.out.empty() ? fs::path("runs") / e.name : fs::path(a.out);
  if (a.backend == "slurm") check_slurm_inputs(dir, a.start.sbatch_args);
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the experiment folder " + dir.string() + ": " + ec.message());
  }
  // Note [experiment lock]
  // Two `msp experiment` processes laying out or running the same folder
  // would interleave their writes: the first holds DIR/.lock (an flock the
  // kernel drops when the holder dies, even by SIGKILL) while it plans and
  // runs (local) or submits (Slurm), but not while it waits for a Slurm
  // array, so that a resubmission can go on meanwhile. Each run folder has
  // its own lock too (Note [run folder lock], run_dir.h).
  std::optional<FileLock> lock(std::in_place, dir / ".lock", false);
  if (!lock->held()) {
    throw Exit{kBadInput, "experiment: " + dir.string() + " is in use by another msp experiment (lock " +
                              (dir / ".lock").string() + " is held)"};
  }
  const StopOnSignals stop_on_signals;  // Note [stopping on a signal] (run_dir.h)
  const Plan plan = plan_experiment(e, dir);
  // Only what is neither finished nor on its way is started again.
  const std::vector<RunState> states =
      a.backend == "local" && !fs::exists(dir / "slurm.sbatch") ? std::vector<RunState>{} : backend->states(plan);
  std::vector<std::size_t> todo;
  std::size_t underway = 0, done = 0;
  for (std::size_t i = 0; i < e.runs.size(); ++i) {
    if (!selected[i]) continue;
    const RunStateKind k = states.empty()
                               ? (run_finished(plan.run_dir(i)) ? RunStateKind::Done : RunStateKind::Unstarted)
                               : states[i].kind;
    if (k == RunStateKind::Done) {
      ++done;
      continue;
    }
    if (k == RunStateKind::Running || k == RunStateKind::Queued) {
      ++underway;
      continue;
    }
    todo.push_back(i);
  }
  if (!a.start.quiet && a.backend == "slurm") {
    if (underway > 0) {
      std::cerr << fmt::format("msp: {} runs of {} are still queued or running: not submitted again\n", underway,
                               e.name);
    }
    if (todo.empty()) {
      std::cerr << fmt::format("msp: nothing to submit: {} of {} runs done{}\n", done, e.runs.size(),
                               underway > 0 ? ", the rest under way" : "");
    }
  }
  StartOptions start = a.start;
  if (!a.only.empty()) start.selected = static_cast<std::size_t>(std::count(selected.begin(), selected.end(), true));
  backend->start(plan, todo, start);
  lock.reset();
  if (a.start.wait) {
    const int code = backend->wait(plan, start);
    if (code != 0) throw Exit{code, ""};
  }
}

struct StatusArgs {
  std::string dir;
  bool quiet = false;
};

void run_status(const StatusArgs& a) {
  const fs::path dir = a.dir;
  if (!fs::exists(dir / "experiment.toml")) {
    throw Exit{kBadInput, "experiment status: " + dir.string() + " is not an experiment folder (no experiment.toml)"};
  }
  Experiment e;
  try {
    e = load_experiment_dir(dir);
    check_runs_inside(e, dir);
  } catch (const ConfigFileError& err) {
    throw Exit{kBadInput, std::string("experiment status: ") + err.what()};
  }
  const Plan plan{e, dir};
  const std::unique_ptr<Backend> backend = backend_of(dir);
  const std::vector<RunState> states = backend->states(plan);
  std::size_t width = 3;
  for (const auto& r : e.runs) width = std::max(width, r.name.size());
  int counts[6] = {0, 0, 0, 0, 0, 0};
  if (!a.quiet) {
    fmt::print("{:<{}}  {:<9}  {:>17}  {:>4}  {:<12}  {}\n", "run", width, "state", "target episodes", "exit", "job",
               "detail / last line");
  }
  for (std::size_t i = 0; i < states.size(); ++i) {
    const RunState& s = states[i];
    ++counts[static_cast<int>(s.kind)];
    if (a.quiet) continue;
    std::string tail = s.detail;
    if (s.kind != RunStateKind::Done && s.kind != RunStateKind::Damaged && !s.last_line.empty()) {
      std::string line = s.last_line;
      if (line.size() > 160) line = line.substr(0, 157) + "...";
      tail += (tail.empty() ? "" : "; ") + line;
    }
    fmt::print("{:<{}}  {:<9}  {:>17}  {:>4}  {:<12}  {}\n", e.runs[i].name, width, to_string(s.kind),
               fmt::format("{}/{}", s.episodes, s.total_episodes), s.exit_code ? std::to_string(*s.exit_code) : "-",
               s.job.empty() ? "-" : s.job, tail);
  }
  const int code = status_exit_code(states);
  std::cout << std::flush;
  std::cerr << fmt::format("msp: {} ({}): {} runs: {} done, {} running, {} queued, {} failed, {} unstarted{}\n", e.name,
                           backend->name(), states.size(), counts[0], counts[1], counts[2], counts[3], counts[4],
                           counts[5] > 0 ? fmt::format(", {} damaged", counts[5]) : "");
  if (code == kStatusDamaged) {
    std::cerr << "msp: a damaged run cannot be finished by starting the experiment again: its line says what is "
                 "wrong and how to recover it\n";
  }
  if (code == kStatusNeedsResubmission) {
    std::cerr << fmt::format("msp: to finish it, start it again: msp experiment {} --out {}{}\n",
                             (dir / "experiment.toml").string(), dir.string(),
                             std::string(backend->name()) == "slurm" ? " --backend slurm" : "");
  }
  if (code != 0) throw Exit{code, ""};
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto args = std::make_shared<ExperimentArgs>();
  auto* cmd = app.add_subcommand("experiment", "Run a grid of settings x seeds, locally or on Slurm, resumable");
  // Not ->required(): `msp experiment status DIR` has no FILE (checked in run_experiment).
  cmd->add_option("file", args->file, "Experiment TOML file (see configs/)");
  cmd->add_option("--out,-o", args->out, "Experiment folder (default: runs/<experiment name>)");
  cmd->add_option("--backend", args->backend, "Where the runs execute: local (this machine) or slurm (a job array)")
      ->capture_default_str();
  cmd->add_option("--only", args->only,
                  "Run only the runs of this label (repeatable); the folder is laid out for the whole file")
      ->allow_extra_args(false);
  cmd->add_option("--jobs,-j", args->start.jobs, "local: runs in parallel (default: all cores)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--sbatch-arg", args->start.sbatch_args,
                  "slurm: one sbatch option for the job script, e.g. --sbatch-arg=--time=02:00:00 (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--max-parallel", args->start.max_parallel, "slurm: at most N array tasks at once (--array=...%N)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--wait", args->start.wait,
                "slurm: after submitting, show progress until the array ends (exit code as `status`)");
  cmd->add_flag("--quiet,-q", args->start.quiet, "No progress display");
  cmd->footer(
      "Examples:\n"
      "  msp experiment configs/demo.toml --out runs/demo\n"
      "  msp experiment configs/paper-mazebase.toml -j 2\n"
      "  msp experiment configs/demo.toml --out runs/demo --backend slurm --sbatch-arg=--time=01:00:00\n"
      "  msp experiment configs/control-mountaincar.toml --only selfplay-repeat-norm --only no-selfplay\n"
      "  msp experiment status runs/demo\n"
      "  msp report runs/demo\n"
      "Started again on the same folder, it skips finished runs and resumes unfinished ones exactly\n"
      "(Slurm: submits only the runs neither finished nor queued nor running; docs/cluster.md).\n"
      "Ctrl-C (SIGINT) or SIGTERM stops every local run at its next batch boundary with a checkpoint; started\n"
      "again, the experiment resumes them byte-identically (as after kill -9).\n"
      "Exit codes: 0 done (slurm: submitted), 2 bad input (or the folder is in use, no sbatch, sbatch refused\n"
      "the script, a damaged run folder), 3 non-finite loss/gradient/parameter, 4 an output could not be written\n"
      "(unwritable folder, full disk); 130 / 143 stopped by SIGINT / SIGTERM (resumable); with --wait, 5, 6\n"
      "and 7 as `status`.");
  cmd->callback([cmd, args] {
    if (cmd->got_subcommand("status")) return;
    run_experiment(*args);
  });

  auto sargs = std::make_shared<StatusArgs>();
  auto* status = cmd->add_subcommand("status", "Where each run of an experiment folder stands");
  status->add_option("dir", sargs->dir, "Experiment folder")->required();
  status->add_flag("--quiet,-q", sargs->quiet, "Only the summary line and the exit code");
  status->footer(
      "Per run: done / running / queued / failed / unstarted, target episodes logged, the exit code of its\n"
      "last process when known, its Slurm task, and the engine's state or the last line of its output.\n"
      "States come from the run folders and, for a Slurm experiment, from squeue where it is reachable.\n"
      "A local experiment's runs that its live `msp experiment` has yet to start are queued.\n"
      "A damaged run (its config.toml not its label's, a file missing or replaced, a log shorter than its\n"
      "checkpoint accounts for) says what is wrong and how to recover it.\n"
      "Exit codes: 0 every run done, 5 some still running or queued (none failed), 6 some failed or never\n"
      "started with nothing queued for them (start the experiment again to finish them), 7 some run is\n"
      "damaged (recover it by hand first), 2 bad input.");
  status->callback([sargs] { run_status(*sargs); });
}

}  // namespace msp_cli
