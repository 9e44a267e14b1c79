#pragma once
/// MountainCar-v0 exactly as gym 0.10.5 computes it (docs/environments.md, MountainCar-v0).
///
/// An under-powered car sits in a valley and must rock back and forth to reach
/// the flag at position 0.5 on the right hill.

#include <cmath>
#include <cstdint>
#include <string>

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

/// MountainCar-v0 (gym 0.10.5).
///
/// Actions: 0 = push left, 1 = no push, 2 = push right. Observation (dense, 2):
/// (position, velocity). Reward -1 on every step, the terminal one included;
/// terminal when position >= 0.5. Options: `max_steps` (default 200 as
/// MountainCar-v0's TimeLimit; 0 = no cap); the cap sets `truncated`.
class MountainCar final : public Env {
 public:
  static constexpr int kNumActions = 3;
  static constexpr int kObsDim = 2;
  static constexpr int kDefaultMaxSteps = 200;
  static constexpr std::uint32_t kSnapshotTag = 0x4D434152;  // "MCAR"

  /// The whole environment state; `State{position, velocity}` is a fresh
  /// episode start.
  struct State {
    double position = 0.0;
    double velocity = 0.0;
    std::int64_t steps = 0;  ///< steps since the episode started
    bool terminal = false;   ///< the last step's terminal flag
    bool truncated = false;  ///< the last step reached the step cap
  };
  static_assert(std::is_trivially_copyable_v<State>);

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
    return StepResult{-1.0, next.terminal, next.truncated};
  }
  /// Writes the kObsDim observation values to `out`.
  void observe_fast(double* out) const {
    out[0] = state_.position;
    out[1] = state_.velocity;
  }

  const State& state() const { return state_; }
  /// Sets an explicit state; throws Error on a non-finite value. Positions
  /// and velocities outside the limits are legal starts (the first step clips).
  void set_state(const State& s);
  int max_steps() const { return max_steps_; }

  const EnvInfo& info() const override { return info_; }
  /// Draws the position from U(-0.6, -0.4); the velocity starts at 0.
  void reset(Rng& rng) override;
  StepResult step(int action) override { return step_fast(action); }
  bool done() const override { return state_.terminal || state_.truncated; }
  void observe(Observation& out) const override;
  Snapshot snapshot() const override { return Snapshot::of(state_, kSnapshotTag); }
  void restore(const Snapshot& snap) override { state_ = snap.as<State>(kSnapshotTag); }
  /// An ASCII drawing of the hills, the car and the flag, then the state.
  std::string render() const override;

 private:
  [[noreturn]] void throw_invalid_action(int action) const;

  EnvInfo info_;
  int max_steps_ = kDefaultMaxSteps;
  State state_;
};

}  // namespace envs
