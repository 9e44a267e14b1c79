#include "bin/backend.h"

#include <filesystem>

#include "bin/commands.h"
#include "bin/run_dir.h"

namespace msp_cli {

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
  }
  return "?";
}

std::unique_ptr<Backend> make_backend(const std::string& name) {
  if (name == "local") return make_local_backend();
  if (name == "slurm") return make_slurm_backend();
  throw Exit{kBadInput, "experiment: unknown --backend '" + name + "' (allowed: local, slurm)"};
}

std::unique_ptr<Backend> backend_of(const fs::path& dir) {
  return fs::exists(dir / "slurm.sbatch") ? make_slurm_backend() : make_local_backend();
}

RunState folder_state(const Plan& plan, std::size_t i) {
  const fs::path dir = plan.run_dir(i);
  RunState s;
  s.total_episodes = plan.experiment.runs[i].config.target_episodes;
  s.episodes = logged_target_episodes(dir);
  s.last_line = last_line(dir / "log.jsonl");
  if (run_finished(dir)) {
    s.kind = RunStateKind::Done;
  } else if (run_locked(dir)) {
    s.kind = RunStateKind::Running;
  } else if (fs::exists(dir / "log.jsonl")) {
    s.kind = RunStateKind::Failed;
    s.detail = "stopped";
  } else {
    s.kind = RunStateKind::Unstarted;
  }
  return s;
}

int status_exit_code(const std::vector<RunState>& states) {
  bool active = false;
  for (const auto& s : states) {
    if (s.kind == RunStateKind::Failed || s.kind == RunStateKind::Unstarted) return kStatusNeedsResubmission;
    if (s.kind == RunStateKind::Running || s.kind == RunStateKind::Queued) active = true;
  }
  return active ? kStatusInProgress : kStatusAllDone;
}

}  // namespace msp_cli
