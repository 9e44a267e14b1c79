#pragma once
/// Acrobot-v1 exactly as gym 0.10.5 computes it (docs/environments.md, Acrobot-v1).
///
/// Two links hang from a pivot; the agent applies a torque of -1, 0 or +1 at
/// the joint between them and must swing the tip above the height of one link
/// above the pivot. The step is the upstream RK4 integration with every
/// operation in the upstream order, so trajectories match gym bit for bit.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cmath>
#include <cstdint>
#include <string>

#include "envs/classic_control.h"
#include "envs/env.h"

namespace envs {

namespace acrobot_detail {

// Note [pow through a pointer]: upstream squares with `x ** 2`, which is libm's
// pow. On glibc 2.36 pow(x, 2.0) differs from the correctly rounded x*x in about
// 1 of 1,300 inputs, and GCC rewrites std::pow(x, 2.0) as x*x from -O1 up. Going
// through a volatile function pointer makes the call opaque to the optimiser
// (also under LTO), so glibc's pow really runs. The cost is one load and one
// indirect call, which is what a PLT call to pow costs anyway.
inline double (*volatile libm_pow)(double, double) = ::pow;

/// `x ** 2` as upstream computes it: glibc's pow(x, 2.0), never x*x.
inline double square(double x) { return libm_pow(x, 2.0); }

/// Upstream's constants (AcrobotEnv class attributes): pi as Python's math.pi,
/// time step, link lengths, masses, centres of mass, moments of inertia.
inline constexpr double kPi = 3.141592653589793;
inline constexpr double kDt = 0.2;
inline constexpr double kLinkLength1 = 1.0;
inline constexpr double kLinkMass1 = 1.0;
inline constexpr double kLinkMass2 = 1.0;
inline constexpr double kLinkCom1 = 0.5;
inline constexpr double kLinkCom2 = 0.5;
inline constexpr double kLinkMoi = 1.0;
inline constexpr double kGravity = 9.8;
/// Velocity limits MAX_VEL_1 = 4 pi and MAX_VEL_2 = 9 pi.
inline constexpr double kMaxVel1 = 4 * kPi;
inline constexpr double kMaxVel2 = 9 * kPi;
/// AVAIL_TORQUE: the torque of each action.
inline constexpr double kTorque[3] = {-1.0, 0.0, +1.0};

// Constant sub-products, grouped exactly as upstream's left-to-right Python
// evaluates them (constexpr arithmetic is IEEE double, so these are the same
// bits as the run-time products).
inline constexpr double kLc1Sq = 0.25;  // pow(lc1, 2): squares of 0.5 are exact
inline constexpr double kLc2Sq = 0.25;
inline constexpr double kL1Sq = 1.0;
inline constexpr double kTwoL1Lc2 = (2 * kLinkLength1) * kLinkCom2;                 // 1.0
inline constexpr double kL1Lc2 = kLinkLength1 * kLinkCom2;                          // 0.5
inline constexpr double kPhi2Factor = (kLinkMass2 * kLinkCom2) * kGravity;          // 4.9
inline constexpr double kT1Factor = ((-kLinkMass2) * kLinkLength1) * kLinkCom2;     // -0.5
inline constexpr double kT2Factor = ((2 * kLinkMass2) * kLinkLength1) * kLinkCom2;  // 1.0
inline constexpr double kT3Factor =
    ((kLinkMass1 * kLinkCom1) + (kLinkMass2 * kLinkLength1)) * kGravity;     // 14.700000000000001
inline constexpr double kNFactor = (kLinkMass2 * kLinkLength1) * kLinkCom2;  // 0.5
inline constexpr double kDenomBase = (kLinkMass2 * kLc2Sq) + kLinkMoi;       // 1.25
inline constexpr double kHalfPi = kPi / 2.0;
inline constexpr double kH = kDt - 0;
inline constexpr double kH2 = kH / 2.0;
inline constexpr double kH6 = kH / 6.0;
inline constexpr double kWrapDiff = kPi - (-kPi);
/// Angles beyond this cannot come from a finite start and would make the
/// upstream wrap loop run for very long (or forever once x - 2 pi == x).
inline constexpr double kMaxWrapInput = 1e6;

/// Upstream `_dsdt` ("book" dynamics): writes (dtheta1, dtheta2, ddtheta1,
/// ddtheta2) for y = (theta1, theta2, dtheta1, dtheta2) and torque `a`.
inline void derivs(const double* y, double a, double* out) {
  const double theta1 = y[0];
  const double theta2 = y[1];
  const double dtheta1 = y[2];
  const double dtheta2 = y[3];
  const double c2 = std::cos(theta2);
  const double s2 = std::sin(theta2);
  const double d1 =
      (((kLinkMass1 * kLc1Sq) + (kLinkMass2 * ((kL1Sq + kLc2Sq) + (kTwoL1Lc2 * c2)))) + kLinkMoi) + kLinkMoi;
  const double d2 = (kLinkMass2 * (kLc2Sq + (kL1Lc2 * c2))) + kLinkMoi;
  // Note [cos(x - pi/2)]: upstream writes cos(theta - pi/2), not sin(theta);
  // the two differ in the last bit for some inputs, so the cos stays.
  const double phi2 = kPhi2Factor * std::cos((theta1 + theta2) - kHalfPi);
  const double t1 = (kT1Factor * square(dtheta2)) * s2;
  const double t2 = ((kT2Factor * dtheta2) * dtheta1) * s2;
  const double t3 = kT3Factor * std::cos(theta1 - kHalfPi);
  const double phi1 = ((t1 - t2) + t3) + phi2;
  const double num = ((a + ((d2 / d1) * phi1)) - ((kNFactor * square(dtheta1)) * s2)) - phi2;
  const double den = kDenomBase - (square(d2) / d1);
  const double ddtheta2 = num / den;
  const double ddtheta1 = (-((d2 * ddtheta2) + phi1)) / d1;
  out[0] = dtheta1;
  out[1] = dtheta2;
  out[2] = ddtheta1;
  out[3] = ddtheta2;
}

/// Throws envs::Error: an angle left the range the wrap loop can handle.
[[noreturn]] void throw_diverged(double angle);

/// Upstream `wrap(x, -pi, pi)`: repeated subtraction, strict comparisons.
inline double wrap(double x) {
  if (!(std::fabs(x) <= kMaxWrapInput)) [[unlikely]]
    throw_diverged(x);
  while (x > kPi) x = x - kWrapDiff;
  while (x < -kPi) x = x + kWrapDiff;
  return x;
}

/// Upstream `bound(x, m, M)` = min(max(x, m), M), with Python's min/max
/// semantics (which std::min/std::max share, NaN included).
inline double bound(double x, double lo, double hi) {
  const double m = (x < lo) ? lo : x;
  return (hi < m) ? hi : m;
}

/// One upstream step of the physical state s[4] with torque `a`: RK4 over
/// [0, dt], wrap the angles, clamp the velocities.
inline void integrate(double* s, double a) {
  double k1[4], k2[4], k3[4], k4[4], y[4];
  derivs(s, a, k1);
  for (int i = 0; i < 4; ++i) y[i] = s[i] + (kH2 * k1[i]);
  derivs(y, a, k2);
  for (int i = 0; i < 4; ++i) y[i] = s[i] + (kH2 * k2[i]);
  derivs(y, a, k3);
  for (int i = 0; i < 4; ++i) y[i] = s[i] + (kH * k3[i]);
  derivs(y, a, k4);
  double n[4];
  for (int i = 0; i < 4; ++i) {
    n[i] = s[i] + (kH6 * (((k1[i] + (2 * k2[i])) + (2 * k3[i])) + k4[i]));
  }
  // wrap() may throw, so s is written only once both angles are wrapped.
  const double theta1 = wrap(n[0]);
  const double theta2 = wrap(n[1]);
  s[0] = theta1;
  s[1] = theta2;
  s[2] = bound(n[2], -kMaxVel1, kMaxVel1);
  s[3] = bound(n[3], -kMaxVel2, kMaxVel2);
}

/// Upstream `_terminal`: the tip is more than one link length above the pivot.
inline bool terminal(double theta1, double theta2) { return ((-std::cos(theta1)) - std::cos(theta2 + theta1)) > 1.0; }

}  // namespace acrobot_detail

/// Acrobot's whole state (`Acrobot::State`): upstream's 4-D physical state
/// plus the episode bookkeeping. Trivially copyable;
/// `State{th1, th2, dth1, dth2}` is a fresh episode start.
struct AcrobotState {
  double theta1 = 0.0;     ///< first link, from straight down (rad)
  double theta2 = 0.0;     ///< second link, relative to the first (rad)
  double dtheta1 = 0.0;    ///< rad/s
  double dtheta2 = 0.0;    ///< rad/s
  std::int64_t steps = 0;  ///< steps since the episode started
  bool terminal = false;   ///< the last step's terminal flag
  bool truncated = false;  ///< the last step reached the step cap

  /// gym's `env.state`: (theta1, theta2, dtheta1, dtheta2), the angles wrapped.
  static constexpr std::array<ClassicStateField<AcrobotState>, 4> fields() {
    return {{{"theta1", &AcrobotState::theta1, true},
             {"theta2", &AcrobotState::theta2, true},
             {"dtheta1", &AcrobotState::dtheta1},
             {"dtheta2", &AcrobotState::dtheta2}}};
  }
};

/// Acrobot-v1 (gym 0.10.5, "book" dynamics, no torque noise).
///
/// Actions: 0 = torque -1, 1 = torque 0, 2 = torque +1. Observation (dense, 6):
/// [cos th1, sin th1, cos th2, sin th2, dth1, dth2]. Reward -1 per step, 0 on the
/// terminal step. Options: `max_steps` (default 500 as Acrobot-v1's TimeLimit;
/// 0 = no cap; the paper uses 1000 and 2000). The cap sets `truncated` and does
/// not change the reward. Stepping after the episode is over keeps integrating,
/// as upstream does.
class Acrobot final : public ClassicControlEnv<Acrobot, AcrobotState> {
 public:
  static constexpr int kNumActions = 3;
  static constexpr int kObsDim = 6;
  static constexpr int kDefaultMaxSteps = 500;
  static constexpr std::uint32_t kSnapshotTag = 0x41435242;  // "ACRB"

  /// Throws InvalidOption on an unknown option or a bad `max_steps`.
  explicit Acrobot(const EnvOptions& options = {});

  /// The hot-loop step: non-virtual and inline, for code templated on the
  /// concrete type. Same contract as `step`.
  StepResult step_fast(int action) {
    if (static_cast<unsigned>(action) >= static_cast<unsigned>(kNumActions)) [[unlikely]] {
      throw_invalid_action(action);
    }
    double s[4] = {state_.theta1, state_.theta2, state_.dtheta1, state_.dtheta2};
    acrobot_detail::integrate(s, acrobot_detail::kTorque[action]);
    State next{s[0], s[1], s[2], s[3], state_.steps + 1, false, false};
    next.terminal = acrobot_detail::terminal(next.theta1, next.theta2);
    next.truncated = max_steps_ > 0 && next.steps >= max_steps_;
    state_ = next;
    return StepResult{next.terminal ? 0.0 : -1.0, next.terminal, next.truncated};
  }
  /// Writes the kObsDim observation values to `out`.
  void observe_fast(double* out) const {
    out[0] = std::cos(state_.theta1);
    out[1] = std::sin(state_.theta1);
    out[2] = std::cos(state_.theta2);
    out[3] = std::sin(state_.theta2);
    out[4] = state_.dtheta1;
    out[5] = state_.dtheta2;
  }

  // state(), set_state(State) (start states outside the velocity limits are
  // legal, as upstream), max_steps(), info(), step, done, observe, snapshot
  // and restore: ClassicControlEnv (Note [classic-control plumbing]).

  /// Draws (th1, th2, dth1, dth2) from U(-0.1, 0.1) each, in that order.
  void reset(Rng& rng) override;
  /// An ASCII drawing of the two links and the goal line, then the state.
  std::string render() const override;
};

}  // namespace envs
