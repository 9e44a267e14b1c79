#pragma once
/// Progress display for long runs: on a terminal, one line redrawn in place
/// (at most 5 times a second); otherwise plain lines every `plain_every_s`.
/// Writes to stderr, so stdout stays clean for results.

#include <chrono>
#include <mutex>
#include <string>

#include "experiments/run_folder.h"

namespace experiments {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet = false, double plain_every_s = 10.0);
  /// Reports one run's progress (thread-safe); a NaN recent_reward is not shown.
  void update(const RunProgress& p);
  /// Reports an overall line (experiments), printed with the run lines.
  void set_overall(const std::string& text);
  /// Ends the in-place line (prints a newline on a terminal).
  void finish();
  bool tty() const { return tty_; }

 private:
  void print(const std::string& line, bool force);
  bool quiet_;
  bool tty_;
  double plain_every_s_;
  std::string overall_;
  std::chrono::steady_clock::time_point last_;
  bool printed_ = false;
  std::mutex mu_;
};

/// "1h02m", "3m07s", "12s".
std::string format_duration(double seconds);

}  // namespace experiments
