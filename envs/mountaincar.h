#pragma once
/// MountainCar-v0 exactly as gym 0.10.5 computes it (docs/environments.md, MountainCar-v0).
///
/// An under-powered car sits in a valley and must rock back and forth to reach
/// the flag at position 0.5 on the right hill.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cmath>
#include <cstdint>
#include <string>

#include "envs/classic_control.h"
#include "envs/env.h"

namespace envs {

namespace mountaincar_detail {

/// Upstream's constants (MountainCarEnv attributes).
inline constexpr double kMinPosition = -1.2;
inline constexpr double kMaxPosition = 0.6;
inline constexpr double kMaxSpeed = 0.07;
inline constexpr double kGoalPosition = 0.5;

/// np.clip(x, lo, hi) for a scalar: min(max(x, lo), hi).
inline double clip(double x, double lo, double hi) {
  const double m = (x < lo) ? lo : x;
  return (hi < m) ? hi : m;
}

/// One upstream step of (position, velocity) with integer action 0, 1 or 2.
inline void integrate(double& position, double& velocity, int action) {
  // Note [mountaincar sum order]: the two terms are added to each other first,
  // then to the velocity, as upstream's `velocity += a + b` does.
  velocity = velocity + ((static_cast<double>(action - 1) * 0.001) + (std::cos(3 * position) * (-0.0025)));
  velocity = clip(velocity, -kMaxSpeed, kMaxSpeed);
  position = position + velocity;
  position = clip(position, kMinPosition, kMaxPosition);
  if (position == kMinPosition && velocity < 0) velocity = 0;
}

}  // namespace mountaincar_detail

/// MountainCar's whole state (`MountainCar::State`); `State{position,
/// velocity}` is a fresh episode start.
struct MountainCarState {
  double position = 0.0;
  double velocity = 0.0;
  std::int64_t steps = 0;  ///< steps since the episode started
  bool terminal = false;   ///< the last step's terminal flag
  bool truncated = false;  ///< the last step reached the step cap

  /// gym's `env.state`: (position, velocity).
  static constexpr std::array<ClassicStateField<MountainCarState>, 2> fields() {
    return {{{"position", &MountainCarState::position}, {"velocity", &MountainCarState::velocity}}};
  }
};

/// MountainCar-v0 (gym 0.10.5).
///
/// Actions: 0 = push left, 1 = no push, 2 = push right. Observation (dense, 2):
/// (position, velocity). Reward -1 on every step, the terminal one included;
/// terminal when position >= 0.5. Options: `max_steps` (default 200 as
/// MountainCar-v0's TimeLimit; 0 = no cap); the cap sets `truncated`.
/// `reward` = `gym` (default, the above) or `sparse`: 1 on the step that
/// reaches the flag, 0 on every other step (the sparse-reward MountainCar
/// of asymmetric self-play, Sukhbaatar et al. 2017); the dynamics, the
/// start, termination and the cap stay gym's, bit for bit.
class MountainCar final : public ClassicControlEnv<MountainCar, MountainCarState> {
 public:
  /// The reward rule (option `reward`).
  enum class Reward { Gym, Sparse };
  static constexpr int kNumActions = 3;
  static constexpr int kObsDim = 2;
  static constexpr int kDefaultMaxSteps = 200;
  static constexpr std::uint32_t kSnapshotTag = 0x4D434152;  // "MCAR"

  /// Throws InvalidOption on an unknown option or a bad `max_steps`.
  explicit MountainCar(const EnvOptions& options = {});

  /// The hot-loop step: non-virtual and inline. Same contract as `step`.
  StepResult step_fast(int action) {
    if (static_cast<unsigned>(action) >= static_cast<unsigned>(kNumActions)) [[unlikely]] {
      throw_invalid_action(action);
    }
    State next = state_;
    mountaincar_detail::integrate(next.position, next.velocity, action);
    next.steps += 1;
    next.terminal = next.position >= mountaincar_detail::kGoalPosition;
    next.truncated = max_steps_ > 0 && next.steps >= max_steps_;
    state_ = next;
    const double reward = reward_ == Reward::Gym ? -1.0 : (next.terminal ? 1.0 : 0.0);
    return StepResult{reward, next.terminal, next.truncated};
  }
  /// Writes the kObsDim observation values to `out`.
  void observe_fast(double* out) const {
    out[0] = state_.position;
    out[1] = state_.velocity;
  }

  // state(), set_state(State) (positions and velocities outside the limits
  // are legal starts: the first step clips), max_steps(), info(), step, done,
  // observe, snapshot and restore: ClassicControlEnv (Note [classic-control
  // plumbing]).

  Reward reward() const { return reward_; }

  /// Draws the position from U(-0.6, -0.4); the velocity starts at 0.
  void reset(Rng& rng) override;
  /// An ASCII drawing of the hills, the car and the flag, then the state.
  std::string render() const override;

 private:
  Reward reward_ = Reward::Gym;
};

}  // namespace envs
