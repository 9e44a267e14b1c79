#include "experiments/backend.h"

#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "experiments/disk.h"
#include "experiments/error.h"
#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "io/file.h"

namespace experiments {

namespace fs = std::filesystem;

const char* to_string(RunStateKind k) {
  switch (k) {
    case RunStateKind::Done:
      return "done";
    case RunStateKind::Running:
      return "running";
    case RunStateKind::Queued:
      return "queued";
    case RunStateKind::Failed:
      return "failed";
    case RunStateKind::Unstarted:
      return "unstarted";
    case RunStateKind::Damaged:
      return "damaged";
  }
  return "?";
}

std::unique_ptr<Backend> make_backend(const std::string& name) {
  if (name == "local") return make_local_backend();
  if (name == "slurm") return make_slurm_backend();
  throw InputError("experiment: unknown --backend '" + name + "' (allowed: local, slurm)");
}

std::unique_ptr<Backend> backend_of(const fs::path& dir) {
  return fs::exists(dir / "slurm.sbatch") ? make_slurm_backend() : make_local_backend();
}

namespace {

bool regular_or_missing(const fs::path& p) {
  std::error_code ec;
  const auto st = fs::symlink_status(p, ec);
  return !fs::exists(st) || fs::is_regular_file(st);
}

// Why the run folder is damaged, or "" (Note [a resume never extends a log],
// run_dir.cpp; the checks a resume or a report would fail on, made ahead).
std::string damage(const fs::path& dir, const selfplay::Config& config, bool finished) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) return "";
  const fs::path log = run_log_path(dir);
  const bool has_log = fs::exists(fs::symlink_status(log, ec));
  const std::string why = run_config_mismatch(dir, config);
  if (!why.empty() && (why != "it has no config.toml" || has_log || finished)) {
    return why + ": not a run of its label; move it away or delete it";
  }
  for (const char* f :
       {"log.jsonl", "log.jsonl.zst", "summary.json", "exploration.jsonl", "exploration.jsonl.zst", "timing.jsonl"}) {
    if (!regular_or_missing(dir / f)) return std::string(f) + " is not a regular file";
  }
  if (finished) {
    const auto n = summary_target_episodes(dir);
    // A run with an environment-step budget may end before its target episodes.
    const auto steps = summary_counter(dir, "env_steps");
    const bool budget_spent = config.env_step_budget > 0 && steps && *steps >= config.env_step_budget;
    if (!n || (*n != config.target_episodes && !(budget_spent && *n < config.target_episodes))) {
      return "its summary.json does not read back as a finished run of " + std::to_string(config.target_episodes) +
             " target episodes" +
             (config.env_step_budget > 0 ? " or " + std::to_string(config.env_step_budget) + " environment steps"
                                         : std::string()) +
             "; start the run over";
    }
    if (!has_log) return "finished (summary.json) but its log is missing; start the run over";
    if (const std::int64_t logged = log_target_episodes(dir); logged != *n) {
      return "finished (summary.json) but " + log.filename().string() + " ends at target episode " +
             std::to_string(logged) + " of " + std::to_string(*n) + "; start the run over";
    }
    if (config.selfplay_enabled() && !fs::exists(run_exploration_path(dir))) {
      return "finished (summary.json) but its exploration pairs are missing; start the run over";
    }
    return "";
  }
  return checkpoint_damage(dir, config);
}

}  // namespace

RunState folder_state(const Plan& plan, std::size_t i) {
  const fs::path dir = plan.run_dir(i);
  RunState s;
  s.total_episodes = plan.experiment.runs[i].config.target_episodes;
  s.episodes = logged_target_episodes(dir);
  s.last_line = log_last_line(run_log_path(dir));
  s.bytes = folder_bytes(dir);
  const bool finished = run_finished(dir);
  const bool running = !finished && run_locked(dir);
  if (!running) {
    if (std::string why = damage(dir, plan.experiment.runs[i].config, finished); !why.empty()) {
      s.kind = RunStateKind::Damaged;
      s.detail = std::move(why);
      return s;
    }
  }
  if (finished) {
    s.kind = RunStateKind::Done;
    // A run its environment-step budget stopped shows fewer target episodes than its total: say why.
    const std::int64_t budget = plan.experiment.runs[i].config.env_step_budget;
    if (const auto steps = summary_counter(dir, "env_steps"); budget > 0 && steps && *steps >= budget) {
      s.detail = fmt::format("stopped by its environment-step budget: {} of {} env steps", *steps, budget);
    }
  } else if (running) {
    s.kind = RunStateKind::Running;
  } else if (fs::exists(run_log_path(dir))) {
    s.kind = RunStateKind::Failed;
    s.detail = "stopped";
  } else {
    s.kind = RunStateKind::Unstarted;
  }
  return s;
}

void write_local_runs(const Plan& plan, const std::vector<std::size_t>& todo) {
  std::string text;
  for (std::size_t i : todo) text += plan.experiment.runs[i].name + "\n";
  io::write_text_atomically(plan.dir / ".local-runs", text);
}

std::vector<std::string> live_local_runs(const Plan& plan) {
  std::vector<std::string> out;
  if (!run_locked(plan.dir)) return out;  // DIR/.lock: no live `msp experiment`
  std::ifstream in(plan.dir / ".local-runs");
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) out.push_back(line);
  }
  return out;
}

int status_exit_code(const std::vector<RunState>& states) {
  bool active = false;
  for (const auto& s : states) {
    if (s.kind == RunStateKind::Damaged) return kStatusDamaged;
  }
  for (const auto& s : states) {
    if (s.kind == RunStateKind::Failed || s.kind == RunStateKind::Unstarted) return kStatusNeedsResubmission;
    if (s.kind == RunStateKind::Running || s.kind == RunStateKind::Queued) active = true;
  }
  return active ? kStatusInProgress : kStatusAllDone;
}

}  // namespace experiments
