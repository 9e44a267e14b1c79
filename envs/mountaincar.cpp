#include "envs/mountaincar.h"

#include "envs/classic_control.h"

namespace envs {

MountainCar::MountainCar(const EnvOptions& options)
    : ClassicControlEnv("mountaincar",
                        classic_detail::parse_max_steps("mountaincar", options, kDefaultMaxSteps, {"reward"})) {
  if (options.has("reward")) {
    const std::string& r = options.values().at("reward");
    if (r == "sparse") {
      reward_ = Reward::Sparse;
    } else if (r != "gym") {
      throw InvalidOption("mountaincar: option reward: '" + r + "' is not gym or sparse");
    }
  }
  info_.action_names = {"push left", "no push", "push right"};
  // After any step the position lies in [-1.2, 0.6] and the velocity in
  // [-0.07, 0.07]; one bound covers both.
  info_.obs_low = mountaincar_detail::kMinPosition;
  info_.obs_high = mountaincar_detail::kMaxPosition;
  // gym's observation_space: position [-1.2, 0.6], velocity [-0.07, 0.07].
  info_.obs_low_per_dim = {mountaincar_detail::kMinPosition, -mountaincar_detail::kMaxSpeed};
  info_.obs_high_per_dim = {mountaincar_detail::kMaxPosition, mountaincar_detail::kMaxSpeed};
  info_.position_dims = {0};  // the position, not the velocity
}

void MountainCar::reset(Rng& rng) {
  State s;
  s.position = rng.uniform(-0.6, -0.4);
  s.velocity = 0.0;
  state_ = s;
}

std::string MountainCar::render() const {
  // Upstream's hill: height = sin(3 p) * 0.45 + 0.55, over p in [-1.2, 0.6]
  // (heights 0.1 .. 1.0).
  using namespace mountaincar_detail;
  constexpr int kCols = 61;
  constexpr int kRows = 10;
  auto height = [](double p) { return std::sin(3 * p) * 0.45 + 0.55; };
  auto col_of = [](double p) {
    return static_cast<int>(std::lround((p - kMinPosition) / (kMaxPosition - kMinPosition) * (kCols - 1)));
  };
  auto row_of = [](double h) { return static_cast<int>(std::lround((1.0 - h) / 0.9 * (kRows - 1))) + 1; };
  classic_detail::Canvas canvas(kCols, kRows + 1);
  for (int c = 0; c < kCols; ++c) {
    const double p = kMinPosition + (kMaxPosition - kMinPosition) * c / (kCols - 1);
    canvas.put(c, row_of(height(p)), '.');
  }
  const int flag_col = col_of(kGoalPosition);
  canvas.put(flag_col, row_of(height(kGoalPosition)) - 1, 'F');
  const double p = clip(state_.position, kMinPosition, kMaxPosition);
  canvas.put(col_of(p), row_of(height(p)), 'C');
  std::string out = canvas.str();
  out += classic_detail::format("position %+.4f (goal >= 0.5)  velocity %+.5f  step %lld", state_.position,
                                state_.velocity, static_cast<long long>(state_.steps));
  if (max_steps_ > 0) out += classic_detail::format("/%d", max_steps_);
  if (state_.terminal) out += "  [goal reached]";
  if (state_.truncated) out += "  [step cap]";
  out += '\n';
  return out;
}

}  // namespace envs
