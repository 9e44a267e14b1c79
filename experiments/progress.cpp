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
  const double eta = rate > 0 ? static_cast<double>(p.total_episodes - p.target_episodes) / rate : NAN;
  // A NaN reward (a sum over runs, e.g. a Slurm array) is left out.
  const std::string reward =
      std::isnan(p.recent_reward) ? std::string() : fmt::format("  reward(last 1000) {:.3f}", p.recent_reward);
  std::string line =
      fmt::format("{}{}/{} target episodes  {:.0f} ep/s{}  ETA {}", p.label.empty() ? "" : "[" + p.label + "] ",
                  p.target_episodes, p.total_episodes, rate, reward, format_duration(eta));
  if (!overall_.empty()) line = overall_ + "  " + line;
  print(line, p.target_episodes >= p.total_episodes && !tty_);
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
