#include "envs/cartpole.h"

#include <limits>

#include "envs/classic_control.h"

namespace envs {

CartPole::CartPole(const EnvOptions& options)
    : ClassicControlEnv("cartpole", classic_detail::parse_max_steps("cartpole", options, kDefaultMaxSteps)) {
  info_.action_names = {"push left", "push right"};
  // Upstream's observation space bounds the velocities by float max only.
  info_.obs_low = std::numeric_limits<double>::lowest();
  info_.obs_high = std::numeric_limits<double>::max();
  // Per entry: none bounded. gym's observation_space gives x +-4.8 and theta
  // +-0.42 rad (twice the termination thresholds), but nothing stops the
  // cart there: a caller that steps on after the terminal step (self-play
  // does) sees any x and theta, so declaring upstream's bounds would be
  // false. The velocities are bounded by float max only, upstream too.
  info_.obs_low_per_dim.assign(kObsDim, std::numeric_limits<double>::lowest());
  info_.obs_high_per_dim.assign(kObsDim, std::numeric_limits<double>::max());
  info_.position_dims = {0, 2};  // x and theta, not their velocities
}

void CartPole::reset(Rng& rng) {
  State s;
  s.x = rng.uniform(-0.05, 0.05);
  s.x_dot = rng.uniform(-0.05, 0.05);
  s.theta = rng.uniform(-0.05, 0.05);
  s.theta_dot = rng.uniform(-0.05, 0.05);
  state_ = s;
}

std::string CartPole::render() const {
  // Track from -2.4 to 2.4 at 10 columns per unit; the pole (length 1) rises
  // over kPoleRows rows, each about two columns tall.
  constexpr int kHalfCols = 24;
  constexpr int kCols = 2 * kHalfCols + 1;
  constexpr int kPoleRows = 5;
  constexpr double kColsPerUnit = kHalfCols / cartpole_detail::kXThreshold;
  auto col_of = [](double x) { return static_cast<int>(std::lround(x * kColsPerUnit)) + kHalfCols; };
  classic_detail::Canvas canvas(kCols + 2, kPoleRows + 3);
  const double lean = std::sin(state_.theta);
  const char pole = state_.theta > 0.05 ? '/' : (state_.theta < -0.05 ? '\\' : '|');
  for (int k = 1; k <= kPoleRows; ++k) {
    const double f = static_cast<double>(k) / kPoleRows;
    canvas.put(col_of(state_.x + f * lean) + 1, kPoleRows - k, pole);
  }
  const int cart = col_of(state_.x) + 1;
  canvas.put(cart - 2, kPoleRows, '[');
  canvas.put(cart - 1, kPoleRows, '=');
  canvas.put(cart, kPoleRows, 'o');
  canvas.put(cart + 1, kPoleRows, '=');
  canvas.put(cart + 2, kPoleRows, ']');
  for (int c = 1; c <= kCols; ++c) canvas.put(c, kPoleRows + 1, '_');
  canvas.put(0, kPoleRows + 1, '|');
  canvas.put(kCols + 1, kPoleRows + 1, '|');
  canvas.put(col_of(0.0) + 1, kPoleRows + 2, '^');
  std::string out = canvas.str();
  out += classic_detail::format(
      "x %+.4f (limit +-2.4)  x_dot %+.4f  theta %+.4f (limit +-%.4f)  theta_dot %+.4f\nstep %lld", state_.x,
      state_.x_dot, state_.theta, cartpole_detail::kThetaThreshold, state_.theta_dot,
      static_cast<long long>(state_.steps));
  if (max_steps_ > 0) out += classic_detail::format("/%d", max_steps_);
  if (state_.terminal) out += "  [fallen]";
  if (state_.truncated) out += "  [step cap]";
  out += '\n';
  return out;
}

}  // namespace envs
