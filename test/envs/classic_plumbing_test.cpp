// envs::ClassicControlEnv (envs/classic_control.h, Note [classic-control
// plumbing]): the state, its gym values and the interface shared by Acrobot,
// CartPole and MountainCar, checked on all three alike.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mountaincar.h"
#include "envs/random.h"

namespace {

template <class E>
class ClassicPlumbingTest : public ::testing::Test {};

using ClassicEnvTypes = ::testing::Types<envs::Acrobot, envs::CartPole, envs::MountainCar>;
TYPED_TEST_SUITE(ClassicPlumbingTest, ClassicEnvTypes);

// gym 0.10.5's env.state of each environment, by name and in order; only
// Acrobot wraps its angles.
template <class E>
std::vector<std::string> gym_state_names();
template <>
std::vector<std::string> gym_state_names<envs::Acrobot>() {
  return {"theta1", "theta2", "dtheta1", "dtheta2"};
}
template <>
std::vector<std::string> gym_state_names<envs::CartPole>() {
  return {"x", "x_dot", "theta", "theta_dot"};
}
template <>
std::vector<std::string> gym_state_names<envs::MountainCar>() {
  return {"position", "velocity"};
}

TYPED_TEST(ClassicPlumbingTest, FieldsAreGymsStateInOrder) {
  using E = TypeParam;
  std::vector<std::string> names;
  for (const auto& f : E::State::fields()) {
    names.emplace_back(f.name);
    const bool angle = std::is_same_v<E, envs::Acrobot> && names.size() <= 2;
    EXPECT_EQ(f.wrapped, angle) << f.name;
  }
  EXPECT_EQ(names, gym_state_names<E>());
  EXPECT_EQ(E::kStateDim, static_cast<int>(names.size()));
}

// state_of writes the field each value names; values_of reads them back; the
// rest is a fresh episode start, as State{values...} is.
TYPED_TEST(ClassicPlumbingTest, StateOfAndValuesOfRoundTrip) {
  using E = TypeParam;
  std::array<double, E::kStateDim> v{};
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.125 * static_cast<double>(i + 1);
  const typename E::State s = E::state_of(v);
  EXPECT_EQ(E::values_of(s), v);
  const auto fields = E::State::fields();
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(s.*(fields[i].member), v[i]) << fields[i].name;
  EXPECT_EQ(s.steps, 0);
  EXPECT_FALSE(s.terminal);
  EXPECT_FALSE(s.truncated);
  if constexpr (std::is_same_v<E, envs::CartPole>) {
    EXPECT_EQ(s.steps_beyond_done, -1);  // None: no terminal step yet
  }
  E env;
  env.set_state(s);
  EXPECT_EQ(E::values_of(env.state()), v);
}

TYPED_TEST(ClassicPlumbingTest, SetStateNamesTheNonFiniteFieldAndLeavesTheStateAlone) {
  using E = TypeParam;
  E env;
  const auto fields = E::State::fields();
  for (std::size_t i = 0; i < fields.size(); ++i) {
    std::array<double, E::kStateDim> v{};
    v[i] = NAN;
    try {
      env.set_state(E::state_of(v));
      ADD_FAILURE() << fields[i].name << ": NaN accepted";
    } catch (const envs::Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(env.info().name + ": set_state: " + fields[i].name + " is nan", 0), 0u)
          << e.what();
    }
    EXPECT_EQ(E::values_of(env.state()), (std::array<double, E::kStateDim>{}));
  }
  typename E::State negative{};
  negative.steps = -1;
  EXPECT_THROW(env.set_state(negative), envs::Error);
}

TYPED_TEST(ClassicPlumbingTest, InterfaceAroundTheOwnStep) {
  using E = TypeParam;
  E env(envs::EnvOptions{{"max_steps", "3"}});
  EXPECT_EQ(env.info().obs_kind, envs::ObsKind::Dense);
  EXPECT_EQ(env.info().obs_dim, E::kObsDim);
  EXPECT_EQ(env.info().num_actions, E::kNumActions);
  EXPECT_EQ(env.info().max_steps, 3);
  EXPECT_EQ(env.max_steps(), 3);
  envs::Rng rng(11);
  env.reset(rng);
  const envs::Snapshot snap = env.snapshot();
  const std::array<double, E::kStateDim> start = E::values_of(env.state());
  // The virtual step is step_fast; the virtual observe is observe_fast.
  E twin(envs::EnvOptions{{"max_steps", "3"}});
  twin.restore(snap);
  envs::Env& as_env = twin;
  for (int t = 0; t < 3; ++t) {
    const envs::StepResult a = env.step_fast(E::kNumActions - 1);
    const envs::StepResult b = as_env.step(E::kNumActions - 1);
    EXPECT_EQ(a.reward, b.reward);
    EXPECT_EQ(a.terminal, b.terminal);
    EXPECT_EQ(a.truncated, b.truncated);
    std::array<double, E::kObsDim> fast{};
    env.observe_fast(fast.data());
    envs::Observation obs = as_env.make_observation();
    as_env.observe(obs);
    for (int i = 0; i < E::kObsDim; ++i)
      EXPECT_EQ(obs.values()[static_cast<std::size_t>(i)], fast[static_cast<std::size_t>(i)]);
  }
  EXPECT_TRUE(env.done());  // the cap
  EXPECT_EQ(env.state().steps, 3);
  env.restore(snap);
  EXPECT_FALSE(env.done());
  EXPECT_EQ(env.state().steps, 0);
  EXPECT_EQ(E::values_of(env.state()), start);
  envs::Observation wrong(envs::ObsKind::Dense, E::kObsDim + 1, 0);
  EXPECT_THROW(env.observe(wrong), envs::Error);
  EXPECT_THROW(env.step(E::kNumActions), envs::InvalidAction);
}

// A snapshot restores only into the environment type that took it.
TYPED_TEST(ClassicPlumbingTest, SnapshotsOfTheOthersAreRefused) {
  using E = TypeParam;
  E env;
  const envs::Acrobot acrobot;
  const envs::CartPole cartpole;
  const envs::MountainCar mountaincar;
  for (const envs::Env* other : std::vector<const envs::Env*>{&acrobot, &cartpole, &mountaincar}) {
    if (other->info().name == env.info().name) {
      EXPECT_NO_THROW(env.restore(other->snapshot()));
    } else {
      EXPECT_THROW(env.restore(other->snapshot()), envs::Error) << other->info().name;
    }
  }
}

}  // namespace
