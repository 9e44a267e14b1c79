#include "experiments/disk.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/core.h>

#include "experiments/error.h"
#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "selfplay/trainer.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

// Measured on the logs of the paper and control grids (docs/performance.md,
// "Compressed logs", scripts/measure-grids.sh): the mean bytes of a line of
// each kind (MazeBase: target 106, self-play 130, update 246), and the
// compressed size over the plain size at the log's zstd level (6): 0.084 for
// a 700K-episode MazeBase log, 0.092 for the 6x6 self-play control, 0.22
// for a batch-1 MountainCar log (its update lines' float digits). The ratio
// taken lies between, so that neither end is off by 2x.
constexpr double kTargetLine = 100, kSelfplayLine = 130, kUpdateLine = 240;
constexpr double kLogRatio = 0.13;
// A compressed checkpoint over the raw bytes of its parameters and their two
// Adam moments (0.38 for a MazeBase memory run, 0.36 without self-play: the
// first layer's random weights do not compress, its unused moments do),
// plus the metadata (the random streams' states, as text).
constexpr double kCheckpointRatio = 0.45;
constexpr double kCheckpointMetadata = 20e3;
constexpr double kSmallFiles = 20e3;  // config.toml, timing.jsonl, summary.json

struct Episodes {
  double target = 0, selfplay = 0, alice_updates = 0, bob_updates = 0;
};

Episodes episodes_of(const selfplay::Config& c) {
  Episodes e;
  e.target = static_cast<double>(c.target_episodes);
  if (c.selfplay_enabled()) {
    if (c.schedule == selfplay::Schedule::Mixed) {
      e.selfplay = e.target * (1 - c.mixed_target_prob) / c.mixed_target_prob;
    } else {
      e.selfplay = e.target / std::max(1, c.target_ratio);
    }
  }
  const double batch = std::max(1, c.batch_size);
  e.bob_updates = std::ceil((e.target + e.selfplay) / batch);
  e.alice_updates = c.selfplay_enabled() ? std::ceil(e.selfplay / batch) : 0;
  if (c.selfplay_enabled() && c.schedule == selfplay::Schedule::Mixed) e.alice_updates = e.bob_updates;
  return e;
}

double checkpoint_bytes(const selfplay::Config& c) {
  selfplay::Trainer probe(c);
  double floats = 0;
  for (const auto& [name, p] : probe.bob().named_parameters()) floats += static_cast<double>(p.value().size());
  if (c.selfplay_enabled()) {
    for (const auto& [name, p] : probe.alice().named_parameters()) floats += static_cast<double>(p.value().size());
    for (const auto& [name, p] : probe.memory().named_parameters()) floats += static_cast<double>(p.value().size());
  }
  return floats * 4 * 3 * kCheckpointRatio + kCheckpointMetadata;
}

}  // namespace

std::int64_t estimate_run_bytes(const selfplay::Config& c) {
  const Episodes e = episodes_of(c);
  const double lines = e.target * kTargetLine + e.selfplay / c.log_selfplay_every * kSelfplayLine +
                       (e.alice_updates + e.bob_updates) / c.log_update_every * kUpdateLine;
  const double ratio = c.log_format == selfplay::LogFormat::Zstd ? kLogRatio : 1.0;
  // Alice's pairs: a line of two observations each (sparse: their ones).
  const double pairs = c.selfplay_enabled() ? std::min<double>(c.reservoir_size, e.selfplay) * 600 * ratio : 0;
  const double ckpt = checkpoint_bytes(c) * std::min<double>(c.checkpoint_keep, std::max(1.0, e.bob_updates));
  return static_cast<std::int64_t>(lines * ratio + pairs + ckpt + kSmallFiles);
}

double max_run_env_steps(const selfplay::Config& c) {
  const Episodes e = episodes_of(c);
  const double steps = e.target * c.target_max_steps + e.selfplay * c.t_max;
  return c.env_step_budget > 0 ? std::min(steps, static_cast<double>(c.env_step_budget)) : steps;
}

std::int64_t folder_bytes(const fs::path& dir) {
  std::int64_t n = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code fe;
    if (it->is_regular_file(fe)) n += static_cast<std::int64_t>(it->file_size(fe));
  }
  return n;
}

DiskEstimate estimate_disk(const Plan& plan, const std::vector<std::size_t>& todo) {
  DiskEstimate d;
  // A finished run of a label says what its other runs will write.
  std::map<std::string, std::pair<std::int64_t, std::int64_t>> measured;  // label -> (bytes, target episodes)
  for (std::size_t i = 0; i < plan.experiment.runs.size(); ++i) {
    const ExperimentRun& r = plan.experiment.runs[i];
    if (measured.count(r.setting) || !run_finished(plan.run_dir(i))) continue;
    measured[r.setting] = {folder_bytes(plan.run_dir(i)), std::max<std::int64_t>(1, r.config.target_episodes)};
  }
  for (std::size_t i : todo) {
    const ExperimentRun& r = plan.experiment.runs[i];
    std::int64_t bytes = 0;
    if (const auto it = measured.find(r.setting); it != measured.end()) {
      bytes = it->second.first * std::max<std::int64_t>(1, r.config.target_episodes) / it->second.second;
      ++d.measured;
    } else {
      bytes = estimate_run_bytes(r.config);
      ++d.configured;
    }
    d.need += std::max<std::int64_t>(0, bytes - folder_bytes(plan.run_dir(i)));
  }
  struct statvfs st {};
  if (::statvfs(plan.dir.c_str(), &st) == 0) {
    d.available = static_cast<std::int64_t>(st.f_bavail) * static_cast<std::int64_t>(st.f_frsize);
  }
  return d;
}

std::string human_bytes(std::int64_t b) {
  const double v = static_cast<double>(b);
  if (v >= 1e9) return fmt::format("{:.1f} GB", v / 1e9);
  if (v >= 1e6) return fmt::format("{:.1f} MB", v / 1e6);
  if (v >= 1e3) return fmt::format("{:.1f} KB", v / 1e3);
  return fmt::format("{} bytes", b);
}

// Note [disk check]: an experiment that would fill its disk is refused
// before it starts (a full disk mid-run loses nothing, exit 4, but a grid
// stopped at its tenth run helps nobody); --ignore-disk overrides.
void check_disk(const DiskEstimate& e, const fs::path& dir) {
  if (e.available <= 0 || e.need <= e.available) return;
  throw InputError(fmt::format(
      "experiment: its runs would write about {} ({} of them estimated from a finished run of their label, {} from "
      "their configuration), but {} has {} free; free some space, thin the logs (log.selfplay_every, "
      "log.update_every), keep fewer checkpoints (checkpoint.keep), or pass --ignore-disk",
      human_bytes(e.need), e.measured, e.configured, dir.string(), human_bytes(e.available)));
}

}  // namespace experiments
