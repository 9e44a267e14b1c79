#include "envs/acrobot.h"

#include "envs/classic_control.h"

namespace envs {

namespace acrobot_detail {
void throw_diverged(double angle) {
  throw Error("acrobot: step: an angle reached " + classic_detail::format("%g", angle) +
              " rad, beyond what the upstream wrap loop can reduce (|angle| <= 1e6); the start "
              "state given to set_state was too far outside the physical range");
}
}  // namespace acrobot_detail

Acrobot::Acrobot(const EnvOptions& options)
    : ClassicControlEnv("acrobot", classic_detail::parse_max_steps("acrobot", options, kDefaultMaxSteps)) {
  info_.action_names = {"torque -1", "torque 0", "torque +1"};
  // One bound for all six entries: cos/sin lie in [-1, 1], the velocities in
  // [-9 pi, 9 pi] after any step (only an explicit set_state can exceed it).
  info_.obs_low = -acrobot_detail::kMaxVel2;
  info_.obs_high = acrobot_detail::kMaxVel2;
  // gym's observation_space: [1, 1, 1, 1, 4 pi, 9 pi] and its negative.
  using acrobot_detail::kMaxVel1;
  using acrobot_detail::kMaxVel2;
  info_.obs_low_per_dim = {-1.0, -1.0, -1.0, -1.0, -kMaxVel1, -kMaxVel2};
  info_.obs_high_per_dim = {1.0, 1.0, 1.0, 1.0, kMaxVel1, kMaxVel2};
  info_.position_dims = {0, 1, 2, 3};  // cos/sin of both angles, not the velocities
}

void Acrobot::reset(Rng& rng) {
  State s;
  s.theta1 = rng.uniform(-0.1, 0.1);
  s.theta2 = rng.uniform(-0.1, 0.1);
  s.dtheta1 = rng.uniform(-0.1, 0.1);
  s.dtheta2 = rng.uniform(-0.1, 0.1);
  state_ = s;
}

std::string Acrobot::render() const {
  // The links drawn on a square-looking grid (characters are about twice as
  // tall as wide, so columns are half as wide as rows) spanning +-2.2 link
  // lengths. Upstream draws the same geometry: joint at (sin th1, -cos th1),
  // tip one more link along th1 + th2.
  constexpr int kRows = 15;
  constexpr int kCols = 2 * kRows + 1;
  constexpr double kExtent = 2.2;
  auto col_of = [](double x) { return static_cast<int>(std::lround((x + kExtent) / (2 * kExtent) * (kCols - 1))); };
  auto row_of = [](double y) { return static_cast<int>(std::lround((kExtent - y) / (2 * kExtent) * (kRows - 1))); };
  classic_detail::Canvas canvas(kCols, kRows);
  const double jx = std::sin(state_.theta1);
  const double jy = -std::cos(state_.theta1);
  const double tx = jx + std::sin(state_.theta1 + state_.theta2);
  const double ty = jy - std::cos(state_.theta1 + state_.theta2);
  constexpr int kSamples = 24;
  for (int i = 1; i < kSamples; ++i) {
    const double f = static_cast<double>(i) / kSamples;
    canvas.put(col_of(f * jx), row_of(f * jy), '#');
    canvas.put(col_of(jx + f * (tx - jx)), row_of(jy + f * (ty - jy)), '*');
  }
  canvas.put(col_of(0.0), row_of(0.0), 'O');
  canvas.put(col_of(jx), row_of(jy), 'o');
  canvas.put(col_of(tx), row_of(ty), '@');
  for (int c = 0; c < kCols; ++c) canvas.put_if_blank(c, row_of(1.0), '-');
  std::string out = canvas.str();
  out += classic_detail::format(
      "theta1 %+.4f  theta2 %+.4f  dtheta1 %+.4f  dtheta2 %+.4f\n"
      "tip height %+.3f (goal: above 1, the dashed line)  step %lld",
      state_.theta1, state_.theta2, state_.dtheta1, state_.dtheta2, ty, static_cast<long long>(state_.steps));
  if (max_steps_ > 0) out += classic_detail::format("/%d", max_steps_);
  if (state_.terminal) out += "  [goal reached]";
  if (state_.truncated) out += "  [step cap]";
  out += '\n';
  return out;
}

}  // namespace envs
