#pragma once
/// Helpers shared by the three classic-control environments (Acrobot,
/// CartPole, MountainCar): option parsing, error messages, text drawing.
/// Not part of the public environment interface.

#include <string>
#include <vector>

#include "envs/env.h"

namespace envs::classic_detail {

/// Checks that `options` holds only `max_steps` and the keys in `also_known`
/// and returns `max_steps` (0 = no cap, else 1 .. 10^9); throws
/// InvalidOption naming `env` otherwise.
int parse_max_steps(const std::string& env, const EnvOptions& options, int default_max_steps,
                    const std::vector<std::string>& also_known = {});

/// Throws InvalidAction: "<env>: invalid action <a>; valid actions are
/// 0..n-1 (0 = name, ...)".
[[noreturn]] void throw_invalid_action(const EnvInfo& info, int action);

/// Throws Error unless `out` is a dense buffer of info.obs_dim values.
void check_dense_buffer(const EnvInfo& info, const Observation& out);

/// Throws Error naming `env`, `field` and the value unless `value` is finite.
void check_finite(const std::string& env, const char* field, double value);

/// A character canvas for the text renderings; (0, 0) is the top-left cell.
class Canvas {
 public:
  Canvas(int width, int height)
      : width_(width), rows_(static_cast<std::size_t>(height), std::string(static_cast<std::size_t>(width), ' ')) {}
  /// Sets a cell; cells outside the canvas are ignored.
  void put(int col, int row, char c);
  /// Sets a cell only if it is blank.
  void put_if_blank(int col, int row, char c);
  /// The rows joined by newlines, trailing blanks trimmed.
  std::string str() const;

 private:
  int width_;
  std::vector<std::string> rows_;
};

/// printf-style formatting into a std::string.
std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace envs::classic_detail
