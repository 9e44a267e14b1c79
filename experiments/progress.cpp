#include "experiments/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include <fmt/core.h>

namespace experiments {

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = static_cast<long>(std::lround(s));
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, (t % 3600) / 60);
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

ProgressPrinter::ProgressPrinter(bool quiet, double plain_every_s)
    : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1), plain_every_s_(plain_every_s) {}

void ProgressPrinter::print(const std::string& line, bool force) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (!force && printed_ && since < (tty_ ? 0.2 : plain_every_s_)) return;
  last_ = now;
  printed_ = true;
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void ProgressPrinter::update(const RunProgress& p) {
  std::lock_guard<std::mutex> lock(mu_);
  const double rate = p.elapsed_s > 0 ? static_cast<double>(p.episodes_this_session) / p.elapsed_s : 0.0;
  double eta = rate > 0 ? static_cast<double>(p.total_episodes - p.target_episodes) / rate : NAN;
  // A NaN reward (a sum over runs, e.g. a Slurm array) is left out.
  const std::string reward =
      std::isnan(p.recent_reward) ? std::string() : fmt::format("  reward(last 1000) {:.3f}", p.recent_reward);
  // A run with a step budget ends at whichever budget comes first: its steps
  // and the ETA of the nearer end are shown.
  std::string steps;
  bool done = p.target_episodes >= p.total_episodes;
  if (p.env_step_budget > 0) {
    steps = fmt::format(", {}/{} env steps", p.env_steps, p.env_step_budget);
    const double step_rate = p.elapsed_s > 0 ? static_cast<double>(p.env_steps_this_session) / p.elapsed_s : 0.0;
    if (step_rate > 0) {
      const double by_steps = static_cast<double>(p.env_step_budget - p.env_steps) / step_rate;
      eta = std::isnan(eta) ? by_steps : std::min(eta, by_steps);
    }
    done = done || p.env_steps >= p.env_step_budget;
  }
  std::string line =
      fmt::format("{}{}/{} target episodes{}  {:.0f} ep/s{}  ETA {}", p.label.empty() ? "" : "[" + p.label + "] ",
                  p.target_episodes, p.total_episodes, steps, rate, reward, format_duration(std::max(eta, 0.0)));
  if (!overall_.empty()) line = overall_ + "  " + line;
  print(line, done && !tty_);
}

void ProgressPrinter::set_overall(const std::string& text) {
  std::lock_guard<std::mutex> lock(mu_);
  overall_ = text;
}

void ProgressPrinter::finish() {
  std::lock_guard<std::mutex> lock(mu_);
  if (!quiet_ && tty_ && printed_) std::fprintf(stderr, "\n");
}

}  // namespace experiments
