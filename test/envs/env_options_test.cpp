// The options that make the positive-control target tasks (issue: positive
// controls): MountainCar's sparse reward and Light Key's far goal. The
// default behaviour of both environments is unchanged (their golden traces
// replay in classic_control_test.cpp and mazebase_traces_test.cpp); here the
// new rewards and placements are checked by value.
#include <gtest/gtest.h>

#include <deque>
#include <limits>
#include <map>
#include <random>
#include <tuple>

#include "envs/mazebase_lightkey.h"
#include "envs/mountaincar.h"
#include "envs/registry.h"

namespace {

TEST(MountainCarSparse, DefaultRewardIsGymsMinusOne) {
  envs::MountainCar env;
  EXPECT_EQ(env.reward(), envs::MountainCar::Reward::Gym);
  envs::MountainCar gym(envs::EnvOptions{{"reward", "gym"}});
  EXPECT_EQ(gym.reward(), envs::MountainCar::Reward::Gym);
  env.set_state({0.49, 0.02});
  const auto r = env.step(2);  // reaches the flag: gym still pays -1
  EXPECT_TRUE(r.terminal);
  EXPECT_EQ(r.reward, -1.0);
}

TEST(MountainCarSparse, OneAtTheFlagZeroElsewhereSameDynamics) {
  envs::MountainCar gym;
  envs::MountainCar sparse(envs::EnvOptions{{"reward", "sparse"}});
  EXPECT_EQ(sparse.reward(), envs::MountainCar::Reward::Sparse);
  // The same start and the same actions give the same states, bit for bit;
  // only the reward differs.
  envs::Rng ra(7), rb(7);
  gym.reset(ra);
  sparse.reset(rb);
  std::mt19937 pick(3);
  int steps = 0;
  for (; steps < 5000 && !gym.done(); ++steps) {
    const int a = static_cast<int>(pick() % 3);
    const auto g = gym.step(a);
    const auto s = sparse.step(a);
    ASSERT_EQ(gym.state().position, sparse.state().position);
    ASSERT_EQ(gym.state().velocity, sparse.state().velocity);
    ASSERT_EQ(g.terminal, s.terminal);
    ASSERT_EQ(g.truncated, s.truncated);
    EXPECT_EQ(g.reward, -1.0);
    EXPECT_EQ(s.reward, 0.0);  // a random policy never reaches the flag in 200 steps
  }
  EXPECT_EQ(steps, 200);  // gym's cap, unchanged
  EXPECT_TRUE(sparse.done());
  // Reaching the flag pays exactly 1.
  sparse.set_state({0.49, 0.02});
  const auto r = sparse.step(2);
  EXPECT_TRUE(r.terminal);
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_EQ(sparse.state().position, 0.49 + (0.02 + (0.001 + std::cos(3 * 0.49) * -0.0025)));
  // A step that does not reach it pays 0.
  sparse.set_state({0.3, 0.0});
  EXPECT_EQ(sparse.step(0).reward, 0.0);
}

TEST(MountainCarSparse, BadRewardOptionIsRejectedByName) {
  try {
    envs::make("mountaincar", {{"reward", "dense"}});
    FAIL() << "accepted reward=dense";
  } catch (const envs::InvalidOption& e) {
    EXPECT_NE(std::string(e.what()).find("reward"), std::string::npos) << e.what();
  }
  EXPECT_THROW(envs::make("mountaincar", {{"rewards", "sparse"}}), envs::InvalidOption);
  EXPECT_NE(envs::options_help("mountaincar").find("reward=gym|sparse"), std::string::npos);
}

// The coordinate of (x, y) across the wall, as MazeBase's side mask reads it.
int across(const envs::MazeGeneration& g, int x, int y) { return g.wall_dim == 0 ? y : x; }

TEST(LightKeyFarGoal, GoalAlwaysAcrossTheWallFromAgentAndSwitch) {
  using envs::MazeBaseLightKey;
  using envs::MazeBaseOptions;
  const MazeBaseOptions far_options = MazeBaseOptions().goal_side(MazeBaseOptions::GoalSide::Far);
  MazeBaseLightKey any, far(far_options);
  int goal_on_agent_side_by_default = 0, same_wall_and_goal = 0;
  constexpr int kSeeds = 400;
  for (int seed = 0; seed < kSeeds; ++seed) {
    envs::Rng ra(static_cast<std::uint64_t>(seed)), rb(static_cast<std::uint64_t>(seed));
    any.reset(ra);
    far.reset(rb);
    const envs::MazeGeneration& g = far.last_generation();
    const int line = g.wall_line;
    const int goal_c = across(g, far.goal_x(), far.goal_y());
    const int agent_c = across(g, far.agent_x(), far.agent_y());
    const int switch_c = across(g, far.switch_x(), far.switch_y());
    ASSERT_NE(goal_c, line) << seed;
    // The goal on one side, the agent and the switch strictly on the other.
    EXPECT_LT((goal_c - line) * (agent_c - line), 0) << "seed " << seed;
    EXPECT_LT((goal_c - line) * (switch_c - line), 0) << "seed " << seed;
    EXPECT_EQ(g.side * (agent_c - line) > 0, true) << seed;
    EXPECT_FALSE(far.is_over()) << seed;    // never starts on the goal
    EXPECT_FALSE(far.door_open()) << seed;  // the door starts closed, as in Python MazeBase
    const envs::MazeGeneration& ga = any.last_generation();
    if (ga.side * (across(ga, any.goal_x(), any.goal_y()) - ga.wall_line) > 0) ++goal_on_agent_side_by_default;
    // The first attempt draws the same wall, door and goal either way.
    if (g.attempts == 1 && ga.attempts == 1 && g.wall_dim == ga.wall_dim && g.wall_line == ga.wall_line &&
        g.wall_opening == ga.wall_opening && far.goal_x() == any.goal_x() && far.goal_y() == any.goal_y()) {
      ++same_wall_and_goal;
    }
  }
  // The default places the goal on the agent's side about 58% of the time
  // (docs/environments.md); the far option never.
  EXPECT_GT(goal_on_agent_side_by_default, kSeeds / 3);
  EXPECT_GT(same_wall_and_goal, kSeeds / 2);
}

// The fewest steps to the goal from the start of `env`, moving and toggling
// the switch only (no pushes), or -1 when the goal cannot be reached in
// `cap` steps: a breadth-first search over (agent cell, switch state)
// through the environment's own step (snapshot and restore).
int fewest_steps_to_goal(envs::MazeBaseLightKey& env, int cap) {
  const std::vector<std::string>& names = envs::MazeBaseLightKey::actions();
  std::vector<int> moves;
  for (int a = 0; a < static_cast<int>(names.size()); ++a) {
    if (names[a] == "up" || names[a] == "down" || names[a] == "left" || names[a] == "right" ||
        names[a] == "toggle_switch") {
      moves.push_back(a);
    }
  }
  using Key = std::tuple<int, int, int>;
  std::map<Key, int> seen;
  std::deque<std::pair<envs::Snapshot, int>> frontier;
  frontier.emplace_back(env.snapshot(), 0);
  seen[{env.agent_x(), env.agent_y(), env.switch_state()}] = 0;
  while (!frontier.empty()) {
    auto [snap, depth] = frontier.front();
    frontier.pop_front();
    if (depth == cap) continue;
    for (const int a : moves) {
      env.restore(snap);
      env.step(a);
      if (env.is_over()) return depth + 1;
      const Key k{env.agent_x(), env.agent_y(), env.switch_state()};
      if (seen.emplace(k, depth + 1).second) frontier.emplace_back(env.snapshot(), depth + 1);
    }
  }
  return -1;
}

// The far-goal target tasks can be solved within the controls' caps: the 6x6
// maps without blocks or water (the -small labels, 40 steps) and the default
// 10x10 maps (50 steps; blocks could wall the goal in, but in 300 of 300 maps
// here none did: 10.9 and 18.2 steps at best on average, 19 and 38 at most).
// A policy could reach a mean return near 1 - 0.1 x those, far above the
// -4 and -5 of a policy that never finds the goal.
TEST(LightKeyFarGoal, TheTargetTasksAreSolvableWithinTheControlsCaps) {
  using envs::MazeBaseOptions;
  struct Case {
    MazeBaseOptions options;
    int cap;
    double min_solvable;
  };
  const Case cases[] = {
      {MazeBaseOptions().goal_side(MazeBaseOptions::GoalSide::Far).width(6).height(6).block_pct(0).water_pct(0), 40,
       1.0},
      {MazeBaseOptions().goal_side(MazeBaseOptions::GoalSide::Far), 50, 0.98},
  };
  for (const Case& c : cases) {
    envs::MazeBaseLightKey env(c.options);
    constexpr int kMaps = 300;
    int solvable = 0, steps = 0, longest = 0;
    for (int seed = 0; seed < kMaps; ++seed) {
      envs::Rng rng(static_cast<std::uint64_t>(seed) + 1000);
      env.reset(rng);
      ASSERT_FALSE(env.door_open()) << seed;
      const int n = fewest_steps_to_goal(env, c.cap);
      if (n < 0) continue;
      ++solvable;
      steps += n;
      longest = std::max(longest, n);
      EXPECT_GE(n, 3) << "seed " << seed << ": the switch, the door and the goal take at least 3 steps";
    }
    EXPECT_GE(solvable, c.min_solvable * kMaps) << c.options.width() << "x" << c.options.height();
    std::printf("far goal %dx%d: %d of %d maps solvable within %d steps, mean fewest steps %.2f, longest %d\n",
                c.options.width(), c.options.height(), solvable, kMaps, c.cap,
                static_cast<double>(steps) / std::max(1, solvable), longest);
  }
}

TEST(LightKeyFarGoal, OptionParsesAndDefaultIsAny) {
  using envs::MazeBaseOptions;
  EXPECT_EQ(MazeBaseOptions::from({}).goal_side(), MazeBaseOptions::GoalSide::Any);
  EXPECT_EQ(MazeBaseOptions::from({{"goal_side", "any"}}).goal_side(), MazeBaseOptions::GoalSide::Any);
  EXPECT_EQ(MazeBaseOptions::from({{"goal_side", "far"}}).goal_side(), MazeBaseOptions::GoalSide::Far);
  EXPECT_THROW(MazeBaseOptions::from({{"goal_side", "near"}}), envs::InvalidOption);
  EXPECT_NE(envs::options_help("mazebase-lightkey").find("goal_side=any|far"), std::string::npos);
  // `any` is the default, bit for bit: the same seed, the same observation.
  auto a = envs::make("mazebase-lightkey");
  auto b = envs::make("mazebase-lightkey", {{"goal_side", "any"}});
  for (int seed = 0; seed < 50; ++seed) {
    envs::Rng ra(static_cast<std::uint64_t>(seed)), rb(static_cast<std::uint64_t>(seed));
    a->reset(ra);
    b->reset(rb);
    auto oa = a->make_observation(), ob = b->make_observation();
    a->observe(oa);
    b->observe(ob);
    ASSERT_TRUE(envs::equal(oa, ob)) << seed;
  }
}

TEST(PositionDims, ClassicControlDeclareTheirConfigurationEntries) {
  EXPECT_EQ(envs::make("acrobot")->info().position_dims, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(envs::make("cartpole")->info().position_dims, (std::vector<int>{0, 2}));
  EXPECT_EQ(envs::make("mountaincar")->info().position_dims, (std::vector<int>{0}));
  EXPECT_TRUE(envs::make("mazebase-lightkey")->info().position_dims.empty());
}

// gym 0.10.5's observation_space.low / .high, entry by entry.
TEST(PerDimBounds, ClassicControlDeclareGymsObservationSpace) {
  const double pi = 3.14159265358979323846;
  const envs::EnvInfo mc = envs::make("mountaincar")->info();
  EXPECT_EQ(mc.obs_low_per_dim, (std::vector<double>{-1.2, -0.07}));
  EXPECT_EQ(mc.obs_high_per_dim, (std::vector<double>{0.6, 0.07}));
  const envs::EnvInfo ac = envs::make("acrobot")->info();
  EXPECT_EQ(ac.obs_low_per_dim, (std::vector<double>{-1, -1, -1, -1, -4 * pi, -9 * pi}));
  EXPECT_EQ(ac.obs_high_per_dim, (std::vector<double>{1, 1, 1, 1, 4 * pi, 9 * pi}));
  // CartPole: nothing bounds an entry once the caller steps past the end.
  const envs::EnvInfo cp = envs::make("cartpole")->info();
  EXPECT_EQ(cp.obs_low_per_dim, std::vector<double>(4, std::numeric_limits<double>::lowest()));
  EXPECT_EQ(cp.obs_high_per_dim, std::vector<double>(4, std::numeric_limits<double>::max()));
  // Sparse: none (the 0/1 bounds are the scalar ones).
  const envs::EnvInfo mb = envs::make("mazebase-lightkey")->info();
  EXPECT_TRUE(mb.obs_low_per_dim.empty());
  EXPECT_TRUE(mb.obs_high_per_dim.empty());
}

}  // namespace
