#pragma once
/// What the three classic-control environments (Acrobot, CartPole,
/// MountainCar) share: `envs::ClassicControlEnv`, the base that holds their
/// state and implements the interface around their own step, and the helpers
/// below it (option parsing, error messages, text drawing), which are not
/// part of the public environment interface.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <type_traits>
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

namespace envs {

/// One value of a classic-control environment's physical state: an entry of
/// gym's `env.state`, by name and member.
template <class State>
struct ClassicStateField {
  const char* name;
  double State::*member;
  /// An angle the dynamics wrap into [-pi, pi] (trace replay compares it
  /// modulo 2 pi).
  bool wrapped = false;
};

/// Note [classic-control plumbing]: the three classic environments differ in
/// their dynamics, start, rendering and options, and in nothing else. What
/// they had each written out (holding the state, the step count and the last
/// step's flags, `state()` / `set_state` with its finiteness checks, `done()`,
/// `observe` through the buffer check, snapshot / restore under a tag, the
/// state as gym's `env.state` values for trace replay and Python) lives here
/// once. `Derived` provides kNumActions, kObsDim, kSnapshotTag and the inline
/// `step_fast(action)` / `observe_fast(double*)` (the hot path, CRTP so that
/// code templated on the concrete type still inlines the whole step, and the
/// virtual `step` / `observe` call the same code); `State` is trivially
/// copyable with the physical values, `std::int64_t steps`, `bool terminal`
/// and `bool truncated`, and a `static constexpr fields()` listing the
/// physical values in gym's order.
template <class Derived, class StateT>
class ClassicControlEnv : public Env {
 public:
  /// The whole environment state; `State{values...}` is a fresh episode start.
  using State = StateT;
  static_assert(std::is_trivially_copyable_v<State>);
  /// The number of physical values (gym's `env.state`).
  static constexpr int kStateDim = static_cast<int>(State::fields().size());

  /// gym's `env.state` of `s`, in `State::fields()` order.
  static std::array<double, kStateDim> values_of(const State& s) {
    std::array<double, kStateDim> v{};
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = s.*(State::fields()[i].member);
    return v;
  }
  /// The fresh episode start with these physical values (step 0, no flags).
  static State state_of(std::span<const double, kStateDim> v) {
    State s{};
    for (std::size_t i = 0; i < v.size(); ++i) s.*(State::fields()[i].member) = v[i];
    return s;
  }

  const State& state() const { return state_; }
  /// Sets an explicit state (trace replay, tests, self-play restarts); throws
  /// Error naming the field on a non-finite value, or on a negative step count.
  void set_state(const State& s) {
    for (const ClassicStateField<State>& f : State::fields())
      classic_detail::check_finite(info_.name, f.name, s.*f.member);
    if (s.steps < 0) throw Error(info_.name + ": set_state: steps is negative");
    state_ = s;
  }
  /// The step cap (0 = none).
  int max_steps() const { return max_steps_; }

  const EnvInfo& info() const override { return info_; }
  StepResult step(int action) override { return static_cast<Derived*>(this)->step_fast(action); }
  bool done() const override { return state_.terminal || state_.truncated; }
  void observe(Observation& out) const override {
    classic_detail::check_dense_buffer(info_, out);
    static_cast<const Derived*>(this)->observe_fast(out.values().data());
  }
  Snapshot snapshot() const override { return Snapshot::of(state_, Derived::kSnapshotTag); }
  void restore(const Snapshot& snap) override { state_ = snap.as<State>(Derived::kSnapshotTag); }

 protected:
  /// Fills the info's name, dense kind, sizes and step cap; `Derived` adds the
  /// action names and bounds.
  ClassicControlEnv(const char* name, int max_steps) : max_steps_(max_steps) {
    info_.name = name;
    info_.obs_kind = ObsKind::Dense;
    info_.obs_dim = Derived::kObsDim;
    info_.num_actions = Derived::kNumActions;
    info_.max_steps = max_steps_;
  }
  [[noreturn]] void throw_invalid_action(int action) const { classic_detail::throw_invalid_action(info_, action); }

  EnvInfo info_;
  int max_steps_;
  State state_;
};

}  // namespace envs
