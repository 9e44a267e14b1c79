// `msp experiment FILE.toml`: a grid of settings x seeds, one run folder
// each, run on local cores or as a Slurm job array (experiments/runner.h);
// `msp experiment status DIR`: where each run stands.
#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/core.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "bin/commands.h"
#include "experiments/disk.h"
#include "experiments/runner.h"

namespace msp_cli {

namespace fs = std::filesystem;
using experiments::RunState;
using experiments::RunStateKind;

namespace {

struct StatusArgs {
  std::string dir;
  bool quiet = false;
};

void print_states(const experiments::ExperimentStatus& st) {
  std::size_t width = 3;
  for (const auto& r : st.experiment.runs) width = std::max(width, r.name.size());
  fmt::print("{:<{}}  {:<9}  {:>17}  {:>9}  {:>4}  {:<12}  {}\n", "run", width, "state", "target episodes", "disk",
             "exit", "job", "detail / last line");
  for (std::size_t i = 0; i < st.states.size(); ++i) {
    const RunState& s = st.states[i];
    std::string tail = s.detail;
    if (s.kind != RunStateKind::Done && s.kind != RunStateKind::Damaged && !s.last_line.empty()) {
      std::string line = s.last_line;
      if (line.size() > 160) line = line.substr(0, 157) + "...";
      tail += (tail.empty() ? "" : "; ") + line;
    }
    fmt::print("{:<{}}  {:<9}  {:>17}  {:>9}  {:>4}  {:<12}  {}\n", st.experiment.runs[i].name, width,
               to_string(s.kind), fmt::format("{}/{}", s.episodes, s.total_episodes),
               s.bytes > 0 ? experiments::human_bytes(s.bytes) : "-", s.exit_code ? std::to_string(*s.exit_code) : "-",
               s.job.empty() ? "-" : s.job, tail);
  }
}

void run_status(const StatusArgs& a) {
  const fs::path dir = a.dir;
  const experiments::ExperimentStatus st = experiments::experiment_status(dir);
  if (!a.quiet) print_states(st);
  int counts[6] = {0, 0, 0, 0, 0, 0};
  for (const RunState& s : st.states) ++counts[static_cast<int>(s.kind)];
  std::cout << std::flush;
  std::cerr << fmt::format("msp: {} ({}): {} runs: {} done, {} running, {} queued, {} failed, {} unstarted{}\n",
                           st.experiment.name, st.backend, st.states.size(), counts[0], counts[1], counts[2], counts[3],
                           counts[4], counts[5] > 0 ? fmt::format(", {} damaged", counts[5]) : "");
  if (st.code == experiments::kStatusDamaged) {
    std::cerr << "msp: a damaged run cannot be finished by starting the experiment again: its line says what is "
                 "wrong and how to recover it\n";
  }
  if (st.code == experiments::kStatusNeedsResubmission) {
    std::cerr << fmt::format("msp: to finish it, start it again: msp experiment {} --out {}{}\n",
                             (dir / "experiment.toml").string(), dir.string(),
                             st.backend == "slurm" ? " --backend slurm" : "");
  }
  if (st.code != 0) throw Exit{st.code, ""};
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto args = std::make_shared<experiments::ExperimentRequest>();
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
  cmd->add_flag("--ignore-disk", args->ignore_disk,
                "Start even when the runs would write more than the disk has free (the estimate is refused otherwise)");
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
    const int code = experiments::run_experiment(*args);
    if (code != 0) throw Exit{code, ""};
  });

  auto sargs = std::make_shared<StatusArgs>();
  auto* status = cmd->add_subcommand("status", "Where each run of an experiment folder stands");
  status->add_option("dir", sargs->dir, "Experiment folder")->required();
  status->add_flag("--quiet,-q", sargs->quiet, "Only the summary line and the exit code");
  status->footer(
      "Per run: done / running / queued / failed / unstarted, target episodes logged (a run stopped by its\n"
      "environment-step budget says so), the exit code of its\n"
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
