// The trainer's switches for the positive controls: the target task's own
// environment options, Bob's success test on positions only, and Alice's
// loss divisor in the mixed schedule.
#include <gtest/gtest.h>

#include <sstream>

#include "envs/registry.h"
#include "selfplay/trainer.h"
#include "selfplay_test_util.h"

namespace {

using selfplay::Config;

using selfplay_test::Recorder;

Config mountaincar(selfplay::Setting setting) {
  Config c = selfplay::resolve_config({{"env", "mountaincar"}});
  c.setting = setting;
  c.target_episodes = 4;
  c.target_ratio = 2;
  return c;
}

TEST(TargetEnvOptions, OnlyTheTargetTaskGetsThem) {
  // Sparse MountainCar as the target task: a random Bob never reaches the
  // flag in 200 steps, so every target episode scores 0 instead of -200.
  Config c = mountaincar(selfplay::Setting::SelfPlay);
  Recorder gym, sparse;
  selfplay::Trainer(c).run(gym);
  c.target_env_options = "reward=sparse";
  selfplay::Trainer(c).run(sparse);
  ASSERT_EQ(gym.target.size(), 4u);
  ASSERT_EQ(sparse.target.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(gym.target[i].reward, -200.0);
    EXPECT_EQ(gym.target[i].steps, 200);
    EXPECT_EQ(sparse.target[i].reward, 0.0);
    EXPECT_EQ(sparse.target[i].steps, 200);
  }
  // Self-play episodes are played on the default options: the first
  // self-play batch (before any update of Bob on target rewards) is the
  // same, byte for byte.
  ASSERT_FALSE(sparse.selfplay.empty());
  EXPECT_EQ(selfplay::to_json_line(gym.selfplay[0]), selfplay::to_json_line(sparse.selfplay[0]));
  // Key by key over env_options; the same key replaced.
  c.env_options = "max_steps=5";
  c.target_env_options = "reward=sparse;max_steps=0";
  EXPECT_NO_THROW(selfplay::Trainer{c});
  // Options that change what the agents see or do are refused.
  Config m = selfplay::resolve_config({{"env", "mazebase-lightkey"}});
  m.target_env_options = "width=8";
  EXPECT_THROW(selfplay::Trainer{m}, selfplay::ConfigError);
  m.target_env_options = "goal_side=far";
  EXPECT_NO_THROW(selfplay::Trainer{m});
  m.target_env_options = "goal_side=near";
  EXPECT_THROW(selfplay::Trainer{m}, envs::InvalidOption);
  m.target_env_options = "nonsense";
  EXPECT_THROW(selfplay::Trainer{m}, selfplay::ConfigError);
}

TEST(SuccessTest, PositionsLeaveVelocitiesOut) {
  auto obs = [](std::vector<double> v) {
    envs::Observation o(envs::ObsKind::Dense, static_cast<int>(v.size()), 0);
    std::copy(v.begin(), v.end(), o.values().begin());
    return o;
  };
  const auto a = obs({1.0, 0.0, 0.6, 0.8, 5.0, -3.0});
  const auto b = obs({1.0, 0.0, 0.6, 0.8, -4.0, 2.0});
  EXPECT_EQ(selfplay::position_distance(a, b, {0, 1, 2, 3}), 0.0);
  EXPECT_GT(envs::distance(a, b), 10.0);
  const auto c = obs({0.0, 1.0, 0.6, 0.8, 5.0, -3.0});
  EXPECT_DOUBLE_EQ(selfplay::position_distance(a, c, {0, 1, 2, 3}), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(selfplay::position_distance(a, c, {0}), 1.0);
}

TEST(SuccessTest, PositionsOnAcrobotTrainsAndIsRefusedWhereItMeansNothing) {
  Config c = selfplay::resolve_config({{"env", "acrobot"}});
  c.setting = selfplay::Setting::SelfPlay;
  c.target_episodes = 2;
  c.target_ratio = 1;
  c.t_max = 200;
  c.target_max_steps = 50;
  Recorder all, pos;
  selfplay::Trainer(c).run(all);
  c.success_test = selfplay::SuccessTest::Positions;
  selfplay::Trainer(c).run(pos);
  ASSERT_FALSE(pos.selfplay.empty());
  // Same seed, same Alice; Bob's test can only get easier without the
  // velocities: he succeeds no later than with every entry.
  EXPECT_EQ(all.selfplay[0].tA, pos.selfplay[0].tA);
  EXPECT_LE(pos.selfplay[0].tB, all.selfplay[0].tB);
  Config m = selfplay::resolve_config({{"env", "mazebase-lightkey"}});
  m.success_test = selfplay::SuccessTest::Positions;
  EXPECT_THROW(selfplay::Trainer{m}, selfplay::ConfigError);
  EXPECT_EQ(selfplay::resolve_config({{"selfplay.success_test", "positions"}}).success_test,
            selfplay::SuccessTest::Positions);
  EXPECT_THROW(selfplay::resolve_config({{"selfplay.success_test", "angles"}}), selfplay::ConfigError);
}

TEST(SuccessTest, MountainCarSelfPlayInBothModesWithinTheThreshold) {
  for (auto mode : {selfplay::SelfPlayMode::Repeat, selfplay::SelfPlayMode::Reverse}) {
    Config c = mountaincar(selfplay::Setting::SelfPlay);
    c.mode = mode;
    c.target_episodes = 20;
    c.target_ratio = 1;
    EXPECT_DOUBLE_EQ(c.success_threshold, 0.2);  // the original's, MountainCar's default
    Recorder r;
    selfplay::Trainer(c).run(r);
    ASSERT_EQ(r.selfplay.size(), 20u);
    int successes = 0;
    for (const auto& e : r.selfplay) {
      EXPECT_LE(e.tA + e.tB, c.t_max);
      if (e.success) {
        ++successes;
      } else {
        EXPECT_EQ(e.tA + e.tB, c.t_max);
      }
    }
    // Within 0.2 of (position, velocity) is easy for a short Alice task.
    EXPECT_GT(successes, 0) << selfplay::to_string(mode);
  }
}

TEST(MixedAliceDivisor, BatchByDefaultOrHerOwnEpisodes) {
  Config c = mountaincar(selfplay::Setting::SelfPlay);
  c.schedule = selfplay::Schedule::Mixed;
  c.mixed_target_prob = 0.5;
  c.batch_size = 8;
  c.t_max = 20;
  c.target_max_steps = 20;
  c.target_episodes = 12;
  EXPECT_EQ(c.mixed_alice_divisor, selfplay::AliceDivisor::Batch);
  Recorder batch, own;
  selfplay::Trainer(c).run(batch);
  c.mixed_alice_divisor = selfplay::AliceDivisor::SelfplayEpisodes;
  selfplay::Trainer(c).run(own);
  auto first = [](const Recorder& r, const char* agent) {
    for (const auto& u : r.updates) {
      if (u.agent == agent) return u;
    }
    ADD_FAILURE() << "no update of " << agent;
    return selfplay::UpdateRecord{};
  };
  const auto a = first(batch, "alice"), b = first(own, "alice");
  ASSERT_EQ(a.episodes, b.episodes);
  ASSERT_GT(a.episodes, 0);
  ASSERT_LT(a.episodes, c.batch_size);  // a mixed batch: not all of it is hers
  // The same episodes, the loss divided by 8 or by her own episode count.
  EXPECT_NEAR(a.actor_loss * c.batch_size, b.actor_loss * b.episodes, 1e-4 * std::abs(a.actor_loss * 8) + 1e-6);
  EXPECT_NEAR(a.critic_loss * c.batch_size, b.critic_loss * b.episodes, 1e-4 * std::abs(a.critic_loss * 8) + 1e-6);
  EXPECT_NE(a.loss, b.loss);
  // Bob's first update is the same: his divisor is the batch either way.
  EXPECT_EQ(first(batch, "bob").loss, first(own, "bob").loss);
  // The alternate schedule is unaffected.
  Config alt = mountaincar(selfplay::Setting::SelfPlay);
  Recorder x, y;
  selfplay::Trainer(alt).run(x);
  alt.mixed_alice_divisor = selfplay::AliceDivisor::SelfplayEpisodes;
  selfplay::Trainer(alt).run(y);
  EXPECT_EQ(x.log.str(), y.log.str());
}

}  // namespace
