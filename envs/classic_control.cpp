#include "envs/classic_control.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace envs::classic_detail {

int parse_max_steps(const std::string& env, const EnvOptions& options, int default_max_steps,
                    const std::vector<std::string>& also_known) {
  std::vector<std::string> known = also_known;
  known.insert(known.begin(), "max_steps");
  options.check_known(env, known);
  try {
    return static_cast<int>(options.get_int("max_steps", default_max_steps, 0, 1000000000));
  } catch (const InvalidOption& e) {
    throw InvalidOption(env + ": " + e.what() + " (0 means no step cap)");
  }
}

void throw_invalid_action(const EnvInfo& info, int action) {
  std::string names;
  for (std::size_t i = 0; i < info.action_names.size(); ++i) {
    names += (i == 0 ? "" : ", ") + std::to_string(i) + " = " + info.action_names[i];
  }
  throw InvalidAction(info.name + ": invalid action " + std::to_string(action) + "; valid actions are 0.." +
                      std::to_string(info.num_actions - 1) + " (" + names + ")");
}

void check_dense_buffer(const EnvInfo& info, const Observation& out) {
  if (out.kind() != ObsKind::Dense || out.dim() != info.obs_dim) {
    throw Error(info.name + ": observe: the buffer is " + (out.kind() == ObsKind::Dense ? "dense" : "sparse") +
                " of size " + std::to_string(out.dim()) + " but must be dense of size " + std::to_string(info.obs_dim) +
                " (use make_observation())");
  }
}

void check_finite(const std::string& env, const char* field, double value) {
  if (!std::isfinite(value)) {
    throw Error(env + ": set_state: " + field + " is " + format("%g", value) + "; state values must be finite");
  }
}

void Canvas::put(int col, int row, char c) {
  if (row < 0 || col < 0 || row >= static_cast<int>(rows_.size()) || col >= width_) return;
  rows_[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)] = c;
}

void Canvas::put_if_blank(int col, int row, char c) {
  if (row < 0 || col < 0 || row >= static_cast<int>(rows_.size()) || col >= width_) return;
  char& cell = rows_[static_cast<std::size_t>(row)][static_cast<std::size_t>(col)];
  if (cell == ' ') cell = c;
}

std::string Canvas::str() const {
  std::string out;
  for (const std::string& row : rows_) {
    const std::size_t end = row.find_last_not_of(' ');
    out += (end == std::string::npos ? std::string() : row.substr(0, end + 1));
    out += '\n';
  }
  return out;
}

std::string format(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, fmt, copy);
  va_end(copy);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, fmt, args);
  va_end(args);
  return out;
}

}  // namespace envs::classic_detail
