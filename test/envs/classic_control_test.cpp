// Acrobot, CartPole and MountainCar against gym 0.10.5: the golden traces
// (test/data/reference/classic_control_traces.json) step by step, full
// rollouts through the library replay, and the quirks docs/environments.md
// lists under "Acrobot-v1", "CartPole-v1" and "MountainCar-v0".
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mountaincar.h"
#include "envs/traces.h"
#include "support/reference_data.h"

namespace {

using nlohmann::json;

const json& traces() {
  static const json doc = json::parse(msp_test::read_file(msp_test::reference_dir() / "classic_control_traces.json"));
  return doc;
}

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// ---------------------------------------------------------------------------
// One step from every recorded state, asserted bit for bit (docs/environments.md,
// "Classic control: floating-point rules", expects bit-identical; 1e-12 is its safe bound). Exact equality here is
// what -ffp-contract=off and pow-through-a-pointer buy: with FMA contraction or
// x*x the differences are 1e-16 .. 6e-14, so these tests fail.

template <class E, class MakeState, class StateValues>
void expect_one_step_bit_exact(const char* key, MakeState make_state, StateValues state_values) {
  const json& episodes = traces().at(key).at("episodes");
  ASSERT_FALSE(episodes.empty());
  E env(envs::EnvOptions{{"max_steps", "0"}});
  long long steps = 0;
  int inexact = 0;
  for (const json& ep : episodes) {
    const std::string id = std::string(key) + " episode " + std::to_string(ep.at("id").get<int>());
    const int n = ep.at("n_steps").get<int>();
    for (int t = 0; t < n; ++t) {
      const json& prev = t == 0 ? ep.at("initial_state") : ep.at("states").at(t - 1);
      env.set_state(make_state(prev.get<std::vector<double>>()));
      const envs::StepResult r = env.step_fast(ep.at("actions").at(t).get<int>());
      double obs[E::kObsDim];
      env.observe_fast(obs);
      const std::vector<double> got_state = state_values(env.state());
      const auto want_state = ep.at("states").at(t).get<std::vector<double>>();
      const auto want_obs = ep.at("obs").at(t).get<std::vector<double>>();
      ASSERT_EQ(got_state.size(), want_state.size());
      for (std::size_t i = 0; i < want_state.size(); ++i) {
        if (bits(got_state[i]) != bits(want_state[i])) {
          ++inexact;
          ADD_FAILURE() << id << " step " << t << " state[" << i << "] = " << got_state[i] << " expected "
                        << want_state[i];
        }
      }
      for (int i = 0; i < E::kObsDim; ++i) {
        if (bits(obs[i]) != bits(want_obs[static_cast<std::size_t>(i)])) {
          ++inexact;
          ADD_FAILURE() << id << " step " << t << " obs[" << i << "]";
        }
      }
      EXPECT_EQ(r.reward, ep.at("rewards").at(t).get<double>()) << id << " step " << t;
      EXPECT_EQ(r.terminal, ep.at("terminals").at(t).get<bool>()) << id << " step " << t;
      EXPECT_FALSE(r.truncated);
      if (inexact > 10) return;  // enough to diagnose
      ++steps;
    }
  }
  std::cout << "[ one-step ] " << key << ": " << steps << " steps, bit-identical\n";
}

TEST(ClassicControlTraces, AcrobotOneStepBitExact) {
  expect_one_step_bit_exact<envs::Acrobot>(
      "acrobot",
      [](const std::vector<double>& v) {
        return envs::Acrobot::State{v.at(0), v.at(1), v.at(2), v.at(3)};
      },
      [](const envs::Acrobot::State& s) {
        return std::vector<double>{s.theta1, s.theta2, s.dtheta1, s.dtheta2};
      });
}

TEST(ClassicControlTraces, CartPoleOneStepBitExact) {
  expect_one_step_bit_exact<envs::CartPole>(
      "cartpole",
      [](const std::vector<double>& v) {
        return envs::CartPole::State{v.at(0), v.at(1), v.at(2), v.at(3)};
      },
      [](const envs::CartPole::State& s) {
        return std::vector<double>{s.x, s.x_dot, s.theta, s.theta_dot};
      });
}

TEST(ClassicControlTraces, MountainCarOneStepBitExact) {
  expect_one_step_bit_exact<envs::MountainCar>(
      "mountaincar",
      [](const std::vector<double>& v) {
        return envs::MountainCar::State{v.at(0), v.at(1)};
      },
      [](const envs::MountainCar::State& s) {
        return std::vector<double>{s.position, s.velocity};
      });
}

// ---------------------------------------------------------------------------
// Full rollouts through the library replay (one-step 1e-12 and rollout 1e-9
// checks), one environment at a time. On this platform (glibc 2.36, FMA CPU)
// the replay is bit-identical, so the worst deviation is asserted to be 0.

void expect_rollout_matches(const char* key, int episodes, long long steps) {
  json doc = json::object();
  doc[key] = traces().at(key);
  const envs::ReplayReport report = envs::replay_classic_control(doc);
  ASSERT_EQ(report.envs.size(), 1u);
  const envs::ReplayEnvResult& r = report.envs[0];
  EXPECT_EQ(r.env, key);
  EXPECT_EQ(r.episodes, episodes);
  EXPECT_EQ(r.steps, steps);
  EXPECT_EQ(r.mismatches, 0);
  for (const std::string& m : report.mismatches) ADD_FAILURE() << m;
  EXPECT_TRUE(report.ok());
  EXPECT_EQ(r.worst_deviation, 0.0) << "not bit-identical";
  std::cout << "[ rollout  ] " << key << ": " << r.episodes << " episodes, " << r.steps << " steps, worst deviation "
            << r.worst_deviation << "\n";
}

TEST(ClassicControlTraces, AcrobotFullRollout) { expect_rollout_matches("acrobot", 30, 8526); }
TEST(ClassicControlTraces, CartPoleFullRollout) { expect_rollout_matches("cartpole", 10, 1123); }
TEST(ClassicControlTraces, MountainCarFullRollout) { expect_rollout_matches("mountaincar", 10, 3765); }

// ---------------------------------------------------------------------------
// Floating-point rules of docs/environments.md, Classic control: floating-point rules.

TEST(FloatingPoint, SquaresGoThroughLibmPowNotXTimesX) {
  // Find an input where glibc's pow(x, 2) and x*x differ (about 1 in 1,300),
  // then check that Acrobot's square is pow's answer. An optimiser that turned
  // the square into x*x would fail this.
  double (*volatile real_pow)(double, double) = ::pow;
  double x = 0.0;
  bool found = false;
  for (int i = 1; i < 2000000 && !found; ++i) {
    const double c = 1.0 + i * 1e-6;
    if (real_pow(c, 2.0) != c * c) {
      x = c;
      found = true;
    }
  }
  ASSERT_TRUE(found) << "no input where pow(x, 2) != x*x; is this glibc 2.36?";
  EXPECT_EQ(bits(envs::acrobot_detail::square(x)), bits(real_pow(x, 2.0)));
  EXPECT_NE(bits(envs::acrobot_detail::square(x)), bits(x * x));
}

TEST(FloatingPoint, NoContractionOfMultiplyAdd) {
  // (1 + 2^-30)(1 - 2^-30) - 1 is -2^-60 when fused and 0 when the product is
  // rounded first. This only bites when -march enables FMA; it documents the
  // rule and fails if the build drops -ffp-contract=off on such a target.
  volatile double a = 1.0 + std::ldexp(1.0, -30);
  volatile double b = 1.0 - std::ldexp(1.0, -30);
  volatile double c = -1.0;
  const double fused = std::fma(a, b, c);
  const double separate = a * b + c;
  EXPECT_EQ(fused, -std::ldexp(1.0, -60));
  EXPECT_EQ(separate, 0.0);
}

// ---------------------------------------------------------------------------
// Acrobot quirks.

TEST(Acrobot, WrapIsUpstreamsLoopWithStrictComparisons) {
  using envs::acrobot_detail::kPi;
  using envs::acrobot_detail::wrap;
  EXPECT_EQ(wrap(kPi), kPi);  // exactly +-pi stays
  EXPECT_EQ(wrap(-kPi), -kPi);
  EXPECT_EQ(wrap(0.5), 0.5);
  double x = 20.0;  // several iterations, each one rounded subtraction
  const double diff = kPi - (-kPi);
  while (x > kPi) x = x - diff;
  EXPECT_EQ(wrap(20.0), x);
  EXPECT_LT(wrap(-20.0), kPi);
  EXPECT_GE(wrap(-20.0), -kPi);
  EXPECT_THROW(wrap(1e7), envs::Error);
  EXPECT_THROW(wrap(NAN), envs::Error);
}

TEST(Acrobot, ResetDrawsFourUniformsInOrder) {
  envs::Acrobot env;
  envs::Rng rng(7);  // CPython: random.seed(7); [random.uniform(-0.1, 0.1) for _ in range(4)]
  env.reset(rng);
  EXPECT_EQ(env.state().theta1, -0.03523344703336753);
  EXPECT_EQ(env.state().theta2, -0.06983016521509962);
  EXPECT_EQ(env.state().dtheta1, 0.03018689460797075);
  EXPECT_EQ(env.state().dtheta2, -0.08551274266649145);
  EXPECT_EQ(env.state().steps, 0);
  EXPECT_FALSE(env.done());
}

TEST(Acrobot, VelocitiesAreClampedAfterTheStepOnly) {
  envs::Acrobot env;
  env.set_state({0.0, 0.0, 100.0, -100.0});  // a start outside the limits is legal
  EXPECT_EQ(env.state().dtheta1, 100.0);
  env.step_fast(1);
  // Such speeds drive the RK4 stages far beyond the limits (the signs may
  // flip); the result is clamped to exactly the limit.
  EXPECT_EQ(std::fabs(env.state().dtheta1), envs::acrobot_detail::kMaxVel1);
  EXPECT_EQ(std::fabs(env.state().dtheta2), envs::acrobot_detail::kMaxVel2);
}

TEST(Acrobot, TerminalStepRewardsZero) {
  envs::Acrobot env;
  env.set_state({envs::acrobot_detail::kPi, 0.0, 0.0, 0.0});  // both links straight up
  const envs::StepResult r = env.step_fast(1);
  EXPECT_TRUE(r.terminal);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_TRUE(env.done());
  env.set_state({0.0, 0.0, 0.0, 0.0});  // hanging at rest: not terminal
  const envs::StepResult r2 = env.step_fast(1);
  EXPECT_FALSE(r2.terminal);
  EXPECT_EQ(r2.reward, -1.0);
}

TEST(Acrobot, StepCapTruncatesWithoutChangingTheReward) {
  envs::Acrobot env(envs::EnvOptions{{"max_steps", "3"}});
  EXPECT_EQ(env.info().max_steps, 3);
  env.set_state({0.0, 0.0, 0.0, 0.0});
  EXPECT_FALSE(env.step_fast(0).truncated);
  EXPECT_FALSE(env.step_fast(0).truncated);
  EXPECT_FALSE(env.done());
  const envs::StepResult r = env.step_fast(0);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminal);
  EXPECT_EQ(r.reward, -1.0);
  EXPECT_TRUE(env.done());
  // Stepping on keeps integrating (self-play lets Alice act past the end).
  const double before = env.state().theta1;
  EXPECT_TRUE(env.step_fast(2).truncated);
  EXPECT_NE(env.state().theta1, before);
  EXPECT_EQ(env.state().steps, 4);
}

TEST(Acrobot, DefaultCapIs500AndZeroMeansNone) {
  EXPECT_EQ(envs::Acrobot().info().max_steps, 500);
  envs::Acrobot uncapped(envs::EnvOptions{{"max_steps", "0"}});
  uncapped.set_state({0.0, 0.0, 0.0, 0.0});
  for (int i = 0; i < 600; ++i) ASSERT_FALSE(uncapped.step_fast(i % 3).truncated);
}

TEST(Acrobot, BadOptionsAreRejected) {
  EXPECT_THROW(envs::Acrobot(envs::EnvOptions{{"max_steps", "-1"}}), envs::InvalidOption);
  EXPECT_THROW(envs::Acrobot(envs::EnvOptions{{"max_steps", "many"}}), envs::InvalidOption);
  try {
    envs::Acrobot(envs::EnvOptions{{"dt", "0.1"}});
    FAIL() << "no exception";
  } catch (const envs::InvalidOption& e) {
    EXPECT_NE(std::string(e.what()).find("acrobot"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("dt"), std::string::npos);
  }
}

TEST(Acrobot, InvalidActionNamesEnvActionAndRange) {
  envs::Acrobot env;
  env.set_state({0.1, 0.2, 0.3, 0.4});
  try {
    env.step(3);
    FAIL() << "no exception";
  } catch (const envs::InvalidAction& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("acrobot"), std::string::npos) << msg;
    EXPECT_NE(msg.find("3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("0..2"), std::string::npos) << msg;
  }
  EXPECT_THROW(env.step_fast(-1), envs::InvalidAction);
  EXPECT_EQ(env.state().theta1, 0.1);  // unchanged
  EXPECT_EQ(env.state().steps, 0);
}

TEST(Acrobot, SetStateRejectsNonFiniteValues) {
  envs::Acrobot env;
  EXPECT_THROW(env.set_state({NAN, 0.0, 0.0, 0.0}), envs::Error);
  EXPECT_THROW(env.set_state({0.0, 0.0, INFINITY, 0.0}), envs::Error);
}

TEST(Acrobot, AHugeStartStateThrowsInsteadOfHanging) {
  envs::Acrobot env;
  env.set_state({1e9, 0.0, 0.0, 0.0});
  EXPECT_THROW(env.step_fast(1), envs::Error);
  EXPECT_EQ(env.state().theta1, 1e9);  // the failed step changed nothing
}

TEST(Acrobot, ObserveMatchesObserveFastAndChecksTheBuffer) {
  envs::Acrobot env;
  env.set_state({0.3, -0.2, 1.0, -2.0});
  envs::Observation obs = env.make_observation();
  env.observe(obs);
  EXPECT_EQ(obs.values()[0], std::cos(0.3));
  EXPECT_EQ(obs.values()[3], std::sin(-0.2));
  EXPECT_EQ(obs.values()[5], -2.0);
  envs::Observation wrong(envs::ObsKind::Dense, 4, 0);
  EXPECT_THROW(env.observe(wrong), envs::Error);
}

TEST(Acrobot, SnapshotRestoresEverythingAndRejectsOtherEnvs) {
  envs::Acrobot env(envs::EnvOptions{{"max_steps", "5"}});
  envs::Rng rng(3);
  env.reset(rng);
  env.step_fast(2);
  const envs::Snapshot snap = env.snapshot();
  const envs::Acrobot::State saved = env.state();
  for (int i = 0; i < 4; ++i) env.step_fast(0);
  EXPECT_TRUE(env.done());
  env.restore(snap);
  EXPECT_EQ(env.state().theta1, saved.theta1);
  EXPECT_EQ(env.state().theta2, saved.theta2);
  EXPECT_EQ(env.state().dtheta1, saved.dtheta1);
  EXPECT_EQ(env.state().dtheta2, saved.dtheta2);
  EXPECT_EQ(env.state().steps, 1);
  EXPECT_FALSE(env.done());
  envs::CartPole cartpole;
  EXPECT_THROW(env.restore(cartpole.snapshot()), envs::Error);
}

TEST(Acrobot, RenderShowsTheLinksAndTheState) {
  envs::Acrobot env;
  env.set_state({0.0, 0.0, 0.0, 0.0});
  const std::string down = env.render();
  EXPECT_NE(down.find('O'), std::string::npos);
  EXPECT_NE(down.find('@'), std::string::npos);
  EXPECT_NE(down.find("step 0/500"), std::string::npos) << down;
  env.set_state({envs::acrobot_detail::kPi, 0.0, 0.0, 0.0});
  EXPECT_NE(env.render(), down);  // a different pose draws differently
}

// ---------------------------------------------------------------------------
// CartPole quirks.

TEST(CartPole, OneStepMatchesUpstreamArithmetic) {
  // Expected: gym 0.10.5's step code in Python 3.11 from (0.01, -0.02, 0.03, -0.04), action 1.
  envs::CartPole env;
  env.set_state({0.01, -0.02, 0.03, -0.04});
  const envs::StepResult r = env.step_fast(1);
  EXPECT_EQ(env.state().x, 0.009600000000000001);
  EXPECT_EQ(env.state().x_dot, 0.17467919574755525);
  EXPECT_EQ(env.state().theta, 0.0292);
  EXPECT_EQ(env.state().theta_dot, -0.32306871796000813);
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_FALSE(r.terminal);
}

TEST(CartPole, RewardsTheTerminalStepThenZeroAfterwards) {
  envs::CartPole env(envs::EnvOptions{{"max_steps", "0"}});
  env.set_state({2.39, 1.0, 0.0, 0.0});
  const envs::StepResult fell = env.step_fast(1);
  EXPECT_TRUE(fell.terminal);
  EXPECT_EQ(fell.reward, 1.0);  // upstream rewards the step the pole falls on
  const envs::StepResult after = env.step_fast(1);
  EXPECT_TRUE(after.terminal);
  EXPECT_EQ(after.reward, 0.0);  // steps_beyond_done
  EXPECT_EQ(env.state().steps_beyond_done, 1);
  envs::Rng rng(1);
  env.reset(rng);  // reset clears steps_beyond_done
  EXPECT_EQ(env.state().steps_beyond_done, -1);
  EXPECT_EQ(env.step_fast(0).reward, 1.0);
}

TEST(CartPole, ThresholdsAreStrict) {
  // theta exactly at the threshold after the step is not terminal.
  envs::CartPole env;
  env.set_state({0.0, 0.0, envs::cartpole_detail::kThetaThreshold, 0.0});
  EXPECT_FALSE(env.step_fast(0).terminal);
  EXPECT_EQ(envs::cartpole_detail::kThetaThreshold, 0.20943951023931953);
}

TEST(CartPole, ResetDrawsFromPlusMinus005AndCapDefaultsTo500) {
  envs::CartPole env;
  EXPECT_EQ(env.info().max_steps, 500);
  envs::Rng rng(11);
  for (int i = 0; i < 100; ++i) {
    env.reset(rng);
    for (double v : {env.state().x, env.state().x_dot, env.state().theta, env.state().theta_dot}) {
      ASSERT_GE(v, -0.05);
      ASSERT_LT(v, 0.05);
    }
  }
  EXPECT_THROW(env.step(2), envs::InvalidAction);
}

// ---------------------------------------------------------------------------
// MountainCar quirks.

TEST(MountainCar, OneStepMatchesUpstreamArithmetic) {
  envs::MountainCar env;
  env.set_state({-0.5, 0.01});
  const envs::StepResult r = env.step_fast(2);
  EXPECT_EQ(env.state().position, -0.48917684300416925);  // gym 0.10.5 in Python 3.11
  EXPECT_EQ(env.state().velocity, 0.010823156995830743);
  EXPECT_EQ(r.reward, -1.0);
  EXPECT_FALSE(r.terminal);
}

TEST(MountainCar, LeftWallStopsTheCar) {
  envs::MountainCar env;
  env.set_state({-1.19, -0.05});
  env.step_fast(0);
  EXPECT_EQ(env.state().position, -1.2);
  EXPECT_EQ(env.state().velocity, 0.0);
}

TEST(MountainCar, SpeedIsClippedAndTheGoalStepIsRewardedMinusOne) {
  envs::MountainCar env;
  env.set_state({0.45, 0.2});  // faster than max_speed: clipped before moving
  const envs::StepResult r = env.step_fast(2);
  EXPECT_EQ(env.state().velocity, 0.07);
  EXPECT_EQ(env.state().position, 0.45 + 0.07);
  EXPECT_TRUE(r.terminal);
  EXPECT_EQ(r.reward, -1.0);
}

TEST(MountainCar, ResetAndDefaults) {
  envs::MountainCar env;
  EXPECT_EQ(env.info().max_steps, 200);
  EXPECT_EQ(env.info().obs_dim, 2);
  envs::Rng rng(5);
  for (int i = 0; i < 100; ++i) {
    env.reset(rng);
    ASSERT_GE(env.state().position, -0.6);
    ASSERT_LT(env.state().position, -0.4);
    ASSERT_EQ(env.state().velocity, 0.0);
  }
  envs::MountainCar capped(envs::EnvOptions{{"max_steps", "2"}});
  capped.set_state({-0.5, 0.0});
  EXPECT_FALSE(capped.step_fast(1).truncated);
  EXPECT_TRUE(capped.step_fast(1).truncated);
}

}  // namespace
