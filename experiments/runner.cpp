#include "experiments/runner.h"

#include <algorithm>
#include <iostream>
#include <memory>
#include <optional>

#include <fmt/core.h>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "experiments/disk.h"
#include "experiments/error.h"
#include "experiments/run_folder.h"
#include "io/lock.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

// The file's labels in their order, each once: "a, b, c".
std::string setting_labels(const Experiment& e) {
  std::vector<std::string> seen;
  for (const auto& r : e.runs) {
    if (std::find(seen.begin(), seen.end(), r.setting) == seen.end()) seen.push_back(r.setting);
  }
  return fmt::format("{}", fmt::join(seen, ", "));
}

void check_request(const ExperimentRequest& a) {
  if (a.file.empty()) throw InputError("experiment: an experiment FILE is required (see msp experiment --help)");
  if (!fs::is_regular_file(a.file)) throw InputError("experiment: " + a.file.string() + ": no such file");
  if (a.backend != "slurm" && (!a.start.sbatch_args.empty() || a.start.max_parallel > 0)) {
    throw InputError("experiment: --sbatch-arg and --max-parallel need --backend slurm");
  }
  if (a.backend != "local" && a.start.jobs > 0) {
    throw InputError("experiment: --jobs is for --backend local (Slurm: --max-parallel)");
  }
}

// --only picks labels of the file; the folder is still laid out and checked
// for the whole file, so that later runs of it (with or without --only)
// resume the same folder.
std::vector<bool> selected_runs(const Experiment& e, const ExperimentRequest& a) {
  std::vector<bool> selected(e.runs.size(), a.only.empty());
  for (const std::string& label : a.only) {
    bool found = false;
    for (std::size_t i = 0; i < e.runs.size(); ++i) {
      if (e.runs[i].setting == label) selected[i] = found = true;
    }
    if (!found) {
      throw InputError("experiment: --only " + label + ": no such label in " + a.file.string() +
                       " (its labels: " + setting_labels(e) + ")");
    }
  }
  return selected;
}

struct Todo {
  std::vector<std::size_t> runs;  ///< neither finished nor on their way
  std::size_t underway = 0, done = 0;
};

// Only what is neither finished nor on its way is started again.
Todo runs_to_start(const Plan& plan, Backend& backend, const std::vector<bool>& selected, bool local) {
  const bool ask = !local || fs::exists(plan.dir / "slurm.sbatch");
  const std::vector<RunState> states = ask ? backend.states(plan) : std::vector<RunState>{};
  Todo t;
  for (std::size_t i = 0; i < plan.experiment.runs.size(); ++i) {
    if (!selected[i]) continue;
    const RunStateKind k = states.empty()
                               ? (run_finished(plan.run_dir(i)) ? RunStateKind::Done : RunStateKind::Unstarted)
                               : states[i].kind;
    if (k == RunStateKind::Done) {
      ++t.done;
    } else if (k == RunStateKind::Running || k == RunStateKind::Queued) {
      ++t.underway;
    } else {
      t.runs.push_back(i);
    }
  }
  return t;
}

}  // namespace

int run_experiment(const ExperimentRequest& a) {
  check_request(a);
  const std::unique_ptr<Backend> backend = make_backend(a.backend);
  const Experiment e = load_experiment(a.file);
  const std::vector<bool> selected = selected_runs(e, a);
  backend->check_ready();
  const fs::path dir = a.out.empty() ? fs::path("runs") / e.name : a.out;
  if (a.backend == "slurm") check_slurm_inputs(dir, a.start.sbatch_args);
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the experiment folder " + dir.string() + ": " + ec.message());
  }
  // Note [experiment lock] (runner.h).
  std::optional<io::FileLock> lock(std::in_place, dir / ".lock", false);
  if (!lock->held()) {
    throw InputError("experiment: " + dir.string() + " is in use by another msp experiment (lock " +
                     (dir / ".lock").string() + " is held)");
  }
  const StopOnSignals stop_on_signals;  // Note [stopping on a signal] (run_folder.h)
  const Plan plan = plan_experiment(e, dir);
  const Todo todo = runs_to_start(plan, *backend, selected, a.backend == "local");
  if (!a.ignore_disk) check_disk(estimate_disk(plan, todo.runs), dir);
  if (!a.start.quiet && a.backend == "slurm") {
    if (todo.underway > 0) {
      std::cerr << fmt::format("msp: {} runs of {} are still queued or running: not submitted again\n", todo.underway,
                               e.name);
    }
    if (todo.runs.empty()) {
      std::cerr << fmt::format("msp: nothing to submit: {} of {} runs done{}\n", todo.done, e.runs.size(),
                               todo.underway > 0 ? ", the rest under way" : "");
    }
  }
  StartOptions start = a.start;
  if (!a.only.empty()) start.selected = static_cast<std::size_t>(std::count(selected.begin(), selected.end(), true));
  backend->start(plan, todo.runs, start);
  lock.reset();
  return a.start.wait ? backend->wait(plan, start) : kStatusAllDone;
}

ExperimentStatus experiment_status(const fs::path& dir) {
  if (!fs::exists(dir / "experiment.toml")) {
    throw InputError("experiment status: " + dir.string() + " is not an experiment folder (no experiment.toml)");
  }
  ExperimentStatus st;
  try {
    st.experiment = load_experiment_dir(dir);
    check_runs_inside(st.experiment, dir);
  } catch (const ConfigFileError& err) {
    throw InputError(std::string("experiment status: ") + err.what());
  }
  const Plan plan{st.experiment, dir};
  const std::unique_ptr<Backend> backend = backend_of(dir);
  st.backend = backend->name();
  st.states = backend->states(plan);
  st.code = status_exit_code(st.states);
  return st;
}

}  // namespace experiments
