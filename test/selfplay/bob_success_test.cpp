// Bob's success test switches (issue: positive controls): when the test runs
// (selfplay.success_at_start) and in which units (selfplay.success_test =
// normalized).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "envs/registry.h"
#include "selfplay/trainer.h"
#include "selfplay_test_util.h"

namespace {

using selfplay::Config;
using selfplay_test::Recorder;

// An environment no action can change: Alice's end state is always her
// start state, so every self-play task is solved where Bob starts.
class StillEnv final : public envs::Env {
 public:
  struct State {
    int steps = 0;
  };
  StillEnv() {
    info_.name = "test-still";
    info_.obs_kind = envs::ObsKind::Dense;
    info_.obs_dim = 2;
    info_.num_actions = 2;
    info_.action_names = {"stay", "stay too"};
    info_.obs_low = -1;
    info_.obs_high = 1;
  }
  const envs::EnvInfo& info() const override { return info_; }
  void reset(envs::Rng&) override { s_ = State{}; }
  envs::StepResult step(int a) override {
    if (a < 0 || a > 1) throw envs::InvalidAction("test-still: bad action " + std::to_string(a));
    ++s_.steps;
    return {};
  }
  bool done() const override { return false; }
  void observe(envs::Observation& out) const override {
    out.values()[0] = 0.25;
    out.values()[1] = -0.5;
  }
  envs::Snapshot snapshot() const override { return envs::Snapshot::of(s_, 78); }
  void restore(const envs::Snapshot& s) override { s_ = s.as<State>(78); }
  std::string render() const override { return "still after " + std::to_string(s_.steps); }

 private:
  envs::EnvInfo info_;
  State s_;
};

Config still_config() {
  static std::once_flag once;
  std::call_once(once, [] {
    envs::register_env("test-still", "nothing moves (tests only)", [](const envs::EnvOptions& o) {
      o.check_known("test-still", {"max_steps"});
      return std::make_unique<StillEnv>();
    });
  });
  Config c;
  c.env = "test-still";
  c.setting = selfplay::Setting::SelfPlay;
  c.features = 8;
  c.batch_size = 4;
  c.target_ratio = 1;
  c.target_max_steps = 5;
  c.target_episodes = 8;
  c.t_max = 10;
  return c;
}

TEST(SuccessAtStart, TrueByDefaultSolvesAnUnchangedTaskBeforeBobActs) {
  const Config c = still_config();
  EXPECT_TRUE(c.success_at_start);
  EXPECT_EQ(selfplay::resolve_config({}).success_at_start, true);
  Recorder r;
  selfplay::Trainer(c).run(r);
  ASSERT_EQ(r.selfplay.size(), 8u);
  for (const auto& e : r.selfplay) {
    EXPECT_TRUE(e.success);
    EXPECT_EQ(e.tB, 0);
    EXPECT_EQ(e.rA, 0.0);
    EXPECT_EQ(e.rB, 0.0);
  }
}

TEST(SuccessAtStart, FalseTestsOnlyAfterABobStep) {
  for (auto mode : {selfplay::SelfPlayMode::Repeat, selfplay::SelfPlayMode::Reverse}) {
    Config c = still_config();
    c.mode = mode;
    c.success_at_start = false;
    Recorder r;
    selfplay::Trainer(c).run(r);
    ASSERT_EQ(r.selfplay.size(), 8u);
    int bob_played = 0;
    for (const auto& e : r.selfplay) {
      EXPECT_EQ(e.rA, 0.0);
      if (e.tA == c.t_max) {  // Alice never stopped: no step left for Bob
        EXPECT_FALSE(e.success);
        EXPECT_EQ(e.tB, 0);
        continue;
      }
      // Start == target, yet the first test comes after Bob's first action.
      ++bob_played;
      EXPECT_TRUE(e.success);
      EXPECT_EQ(e.tB, 1);
      EXPECT_EQ(e.rB, -c.reward_scale);
    }
    EXPECT_GT(bob_played, 0) << selfplay::to_string(mode);
  }
}

TEST(SuccessAtStart, FalseWithNoStepLeftIsAFailureAtTbZero) {
  Config c = still_config();
  c.t_max = 1;  // Alice's one action uses the whole budget
  for (const bool at_start : {true, false}) {
    for (const bool dummy : {false, true}) {
      c.success_at_start = at_start;
      c.dummy_terminal_step = dummy;
      Recorder r;
      selfplay::Trainer(c).run(r);
      ASSERT_EQ(r.selfplay.size(), 8u);
      for (const auto& e : r.selfplay) {
        EXPECT_EQ(e.tA, 1);
        EXPECT_EQ(e.tB, 0);
        EXPECT_EQ(e.success, at_start) << "dummy " << dummy;
        EXPECT_EQ(e.rA, 0.0);
        EXPECT_EQ(e.rB, 0.0);
        EXPECT_FALSE(std::signbit(e.rB));
      }
    }
  }
}

TEST(SuccessAtStart, ParsesAndMountainCarNeverSucceedsAtTbZero) {
  EXPECT_FALSE(selfplay::resolve_config({{"selfplay.success_at_start", "false"}}).success_at_start);
  EXPECT_THROW(selfplay::resolve_config({{"selfplay.success_at_start", "sometimes"}}), selfplay::ConfigError);
  // MountainCar repeat, the threshold 0.2 on raw (position, velocity): by
  // default most tasks are solved where Bob starts; with the switch none.
  Config c = selfplay::resolve_config({{"env", "mountaincar"}});
  c.setting = selfplay::Setting::SelfPlay;
  c.mode = selfplay::SelfPlayMode::Repeat;
  c.target_episodes = 2;
  c.target_ratio = 1;
  c.batch_size = 30;
  c.target_max_steps = 20;
  int at_zero = 0;
  for (const bool at_start : {true, false}) {
    c.success_at_start = at_start;
    Recorder r;
    selfplay::Trainer(c).run(r);
    ASSERT_EQ(r.selfplay.size(), 30u);
    for (const auto& e : r.selfplay) {
      if (e.success && e.tB == 0) ++at_zero;
      if (!at_start && e.success) {
        EXPECT_GE(e.tB, 1);
      }
    }
    if (at_start) {
      EXPECT_GT(at_zero, 15);
      at_zero = 0;
    } else {
      EXPECT_EQ(at_zero, 0);
    }
  }
}

TEST(NormalizedSuccessTest, DividesEachEntryByItsRange) {
  using selfplay_test::dense_obs;
  // MountainCar's ranges: position 0.6 - (-1.2) = 1.8, velocity 0.07 - (-0.07) = 0.14.
  const std::vector<double> range{1.8, 0.14};
  const auto a = dense_obs({-0.5, 0.01});
  const auto b = dense_obs({-0.41, -0.02});
  // sqrt((0.09 / 1.8)^2 + (0.03 / 0.14)^2) = sqrt(0.05^2 + (3/14)^2), by hand.
  EXPECT_NEAR(selfplay::normalized_distance(a, b, range), 0.2200417400107051, 1e-12);
  EXPECT_EQ(selfplay::normalized_distance(a, a, range), 0.0);
  // The raw distance hardly sees the velocity; the normalized one mostly does.
  EXPECT_NEAR(envs::distance(a, b), std::sqrt(0.09 * 0.09 + 0.03 * 0.03), 1e-12);
  EXPECT_THROW(selfplay::normalized_distance(a, b, {1.8}), selfplay::Error);
}

TEST(NormalizedSuccessTest, UsesTheEnvironmentsBoundsAndRefusesWhereItHasNone) {
  EXPECT_EQ(selfplay::resolve_config({{"selfplay.success_test", "normalized"}}).success_test,
            selfplay::SuccessTest::Normalized);
  for (const std::string env : {"mountaincar", "acrobot"}) {
    Config c = selfplay::resolve_config({{"env", env}});
    c.setting = selfplay::Setting::SelfPlay;
    c.success_test = selfplay::SuccessTest::Normalized;
    c.success_threshold = 0.087;
    c.success_at_start = false;
    c.target_episodes = 2;
    c.target_ratio = 1;
    c.t_max = 60;
    c.target_max_steps = 20;
    Recorder r;
    selfplay::Trainer(c).run(r);
    ASSERT_FALSE(r.selfplay.empty()) << env;
    for (const auto& e : r.selfplay) {
      EXPECT_LE(e.tA + e.tB, c.t_max);
      if (e.success) {
        EXPECT_GE(e.tB, 1);
      } else {
        EXPECT_EQ(e.tA + e.tB, c.t_max);
      }
    }
  }
  auto refused = [](const std::string& env, const std::string& phrase) {
    Config c = selfplay::resolve_config({{"env", env}});
    c.setting = selfplay::Setting::SelfPlay;
    c.success_test = selfplay::SuccessTest::Normalized;
    try {
      selfplay::Trainer t(c);
      ADD_FAILURE() << env << ": not refused";
    } catch (const selfplay::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    }
  };
  refused("cartpole", "cartpole's entry 0 is unbounded");
  refused("mazebase-lightkey", "sparse 0/1");
  (void)still_config();                    // registers test-still
  refused("test-still", "declares none");  // dense, scalar bounds only
}

}  // namespace
