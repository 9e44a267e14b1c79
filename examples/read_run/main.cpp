// An outside program over msp's libraries, no command line: runs a small
// experiment (two settings, two seeds of a 600-episode MazeBase run each)
// with the experiments library, writes its report with the reports library,
// then reads every run folder back: the log through the one log reader (the
// compressed log.jsonl.zst of the default format), the configuration each
// run recorded, and the figure data the report wrote. Checks what it reads
// against the configuration and exits non-zero on any mismatch.
//
//   read_run [FOLDER]   (default: a new folder under the system's temporary
//                        folder, removed at the end)
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <string>

#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "experiments/runner.h"
#include "reports/report.h"

namespace fs = std::filesystem;

namespace {

int fail(const std::string& what) {
  std::fprintf(stderr, "read_run: FAILED: %s\n", what.c_str());
  return 1;
}

constexpr const char* kExperiment = R"(env = "mazebase-lightkey"
target_episodes = 600
batch_size = 16
checkpoint_every = 10
[network]
features = 8
[experiment]
name = "read-run"
settings = ["no-selfplay", "selfplay"]
seeds = [1, 2]
[report]
window = 100
checkpoints = [300, 600]
)";

}  // namespace

int main(int argc, char** argv) {
  const bool temporary = argc < 2;
  const fs::path root =
      temporary ? fs::temp_directory_path() / ("msp-read-run-" + std::to_string(::getpid())) : fs::path(argv[1]);
  fs::create_directories(root);
  { std::ofstream(root / "read-run.toml") << kExperiment; }

  // 1. Run the grid on this machine's cores (what `msp experiment` does).
  experiments::ExperimentRequest request;
  request.file = root / "read-run.toml";
  request.out = root / "read-run";
  request.start.jobs = 2;
  request.start.quiet = true;
  if (experiments::run_experiment(request) != experiments::kStatusAllDone) return fail("the experiment did not finish");
  const experiments::ExperimentStatus status = experiments::experiment_status(request.out);
  if (status.code != experiments::kStatusAllDone || status.states.size() != 4) return fail("status is not 4 runs done");

  // 2. The report (what `msp report --no-figures` does): report.md and the figures' data.
  reports::ReportOptions options;
  options.dir = request.out;
  options.figures = false;
  options.resamples = 1000;
  const reports::ReportSummary summary = reports::write_report(options);
  if (summary.runs != 4 || !fs::exists(summary.report)) return fail("the report does not cover 4 runs");
  const fs::path curve = request.out / "figures" / "reward_episodes.dat";
  if (!fs::exists(curve) || fs::file_size(curve) == 0) return fail("no reward curve data in " + curve.string());

  // 3. Every run folder read back.
  for (const experiments::ExperimentRun& run : status.experiment.runs) {
    const fs::path dir = request.out / run.dir;
    const selfplay::Config recorded = experiments::read_run_config(dir);
    const experiments::RunLog log = experiments::read_run_log(experiments::run_log_path(dir), false);
    if (experiments::run_log_path(dir).filename() != "log.jsonl.zst") return fail(run.name + ": not a compressed log");
    if (static_cast<std::int64_t>(log.reward.size()) != recorded.target_episodes) {
      return fail(run.name + ": " + std::to_string(log.reward.size()) + " target episodes logged, the run has " +
                  std::to_string(recorded.target_episodes));
    }
    if (recorded.selfplay_enabled() != (log.selfplay_episodes > 0)) return fail(run.name + ": self-play lines");
    const double last = std::accumulate(log.reward.end() - 100, log.reward.end(), 0.0) / 100.0;
    std::printf("read_run: %-20s %4zu target episodes, %5lld self-play episodes, %7lld env steps, last 100: %.3f\n",
                run.name.c_str(), log.reward.size(), static_cast<long long>(log.selfplay_episodes),
                static_cast<long long>(log.last_env_steps), last);
  }
  std::printf("read_run: report %s (%d runs)\n", summary.report.filename().c_str(), summary.runs);
  if (temporary) fs::remove_all(root);
  std::printf("read_run: ok\n");
  return 0;
}
