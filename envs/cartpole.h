#pragma once
/// CartPole-v1 exactly as gym 0.10.5 computes it (docs/environments.md, CartPole-v1).
///
/// A pole is hinged on a cart that moves on a frictionless track; the agent
/// pushes the cart left or right with a force of 10 and must keep the pole
/// within 12 degrees of upright and the cart within 2.4 of the centre.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cmath>
#include <cstdint>
#include <string>

#include "envs/classic_control.h"
#include "envs/env.h"

namespace envs {

namespace cartpole_detail {

/// Upstream's constants (CartPoleEnv attributes), computed in double as
/// upstream writes them: total_mass = 1.1, polemass_length = 0.05,
/// theta_threshold = 12 degrees in radians.
inline constexpr double kPi = 3.141592653589793;
inline constexpr double kGravity = 9.8;
inline constexpr double kMassCart = 1.0;
inline constexpr double kMassPole = 0.1;
inline constexpr double kTotalMass = kMassPole + kMassCart;
inline constexpr double kLength = 0.5;  // half the pole's length
inline constexpr double kPoleMassLength = kMassPole * kLength;
inline constexpr double kForceMag = 10.0;
inline constexpr double kTau = 0.02;
inline constexpr double kThetaThreshold = ((12 * 2) * kPi) / 360;
inline constexpr double kXThreshold = 2.4;
inline constexpr double kFourThirds = 4.0 / 3.0;

/// One gym 0.10.x step of s = (x, x_dot, theta, theta_dot) with `force`
/// (explicit Euler; every right-hand side uses the old values).
inline void integrate(double* s, double force) {
  const double x = s[0];
  const double x_dot = s[1];
  const double theta = s[2];
  const double theta_dot = s[3];
  const double costheta = std::cos(theta);
  const double sintheta = std::sin(theta);
  // Note [cartpole ordering]: gym 0.10.x writes theta_dot * theta_dot and
  // costheta * costheta; gym 0.17+ uses `** 2` (libm pow), which rounds
  // differently and drifts by up to 0.81 over a balancing episode.
  const double temp = (force + (((kPoleMassLength * theta_dot) * theta_dot) * sintheta)) / kTotalMass;
  const double thetaacc = ((kGravity * sintheta) - (costheta * temp)) /
                          (kLength * (kFourThirds - (((kMassPole * costheta) * costheta) / kTotalMass)));
  const double xacc = temp - (((kPoleMassLength * thetaacc) * costheta) / kTotalMass);
  s[0] = x + (kTau * x_dot);
  s[1] = x_dot + (kTau * xacc);
  s[2] = theta + (kTau * theta_dot);
  s[3] = theta_dot + (kTau * thetaacc);
}

/// The pole fell or the cart left the track (strict comparisons).
inline bool terminal(double x, double theta) {
  return x < -kXThreshold || x > kXThreshold || theta < -kThetaThreshold || theta > kThetaThreshold;
}

}  // namespace cartpole_detail

/// CartPole's whole state (`CartPole::State`);
/// `State{x, x_dot, theta, theta_dot}` is a fresh episode start.
struct CartPoleState {
  double x = 0.0;
  double x_dot = 0.0;
  double theta = 0.0;  ///< rad from upright, positive leans right
  double theta_dot = 0.0;
  std::int64_t steps = 0;  ///< steps since the episode started
  /// Upstream's steps_beyond_done: -1 for None (no terminal step yet).
  std::int64_t steps_beyond_done = -1;
  bool terminal = false;   ///< the last step's terminal flag
  bool truncated = false;  ///< the last step reached the step cap

  /// gym's `env.state`: (x, x_dot, theta, theta_dot); CartPole never wraps theta.
  static constexpr std::array<ClassicStateField<CartPoleState>, 4> fields() {
    return {{{"x", &CartPoleState::x},
             {"x_dot", &CartPoleState::x_dot},
             {"theta", &CartPoleState::theta},
             {"theta_dot", &CartPoleState::theta_dot}}};
  }
};

/// CartPole-v1 (gym 0.10.5).
///
/// Actions: 0 = push left (force -10), 1 = push right (+10). Observation
/// (dense, 4): (x, x_dot, theta, theta_dot). Reward 1 per step including the
/// terminal step; steps after a terminal step give 0, as upstream's
/// `steps_beyond_done` does. Options: `max_steps` (default 500 as
/// CartPole-v1's TimeLimit; 0 = no cap); the cap sets `truncated` and keeps
/// the reward.
class CartPole final : public ClassicControlEnv<CartPole, CartPoleState> {
 public:
  static constexpr int kNumActions = 2;
  static constexpr int kObsDim = 4;
  static constexpr int kDefaultMaxSteps = 500;
  static constexpr std::uint32_t kSnapshotTag = 0x43505445;  // "CPTE"

  /// Throws InvalidOption on an unknown option or a bad `max_steps`.
  explicit CartPole(const EnvOptions& options = {});

  /// The hot-loop step: non-virtual and inline. Same contract as `step`.
  StepResult step_fast(int action) {
    if (static_cast<unsigned>(action) >= static_cast<unsigned>(kNumActions)) [[unlikely]] {
      throw_invalid_action(action);
    }
    double s[4] = {state_.x, state_.x_dot, state_.theta, state_.theta_dot};
    cartpole_detail::integrate(s, action == 1 ? cartpole_detail::kForceMag : -cartpole_detail::kForceMag);
    State next{s[0], s[1], s[2], s[3], state_.steps + 1, state_.steps_beyond_done, false, false};
    next.terminal = cartpole_detail::terminal(next.x, next.theta);
    double reward = 1.0;
    if (next.terminal) {
      if (next.steps_beyond_done < 0) {
        next.steps_beyond_done = 0;  // the pole just fell: still rewarded
      } else {
        ++next.steps_beyond_done;  // upstream warns: stepping a finished episode
        reward = 0.0;
      }
    }
    next.truncated = max_steps_ > 0 && next.steps >= max_steps_;
    state_ = next;
    return StepResult{reward, next.terminal, next.truncated};
  }
  /// Writes the kObsDim observation values to `out`.
  void observe_fast(double* out) const {
    out[0] = state_.x;
    out[1] = state_.x_dot;
    out[2] = state_.theta;
    out[3] = state_.theta_dot;
  }

  // state(), set_state(State), max_steps(), info(), step, done, observe,
  // snapshot and restore: ClassicControlEnv (Note [classic-control plumbing]).

  /// Draws (x, x_dot, theta, theta_dot) from U(-0.05, 0.05) each, in order.
  void reset(Rng& rng) override;
  /// An ASCII drawing of the track, the cart and the pole, then the state.
  std::string render() const override;
};

}  // namespace envs
