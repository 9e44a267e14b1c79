// MazeBase LightKey: rules, options, featurization, display, snapshots and
// generation properties (the golden-trace comparison is in
// mazebase_traces_test.cpp).

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "envs/conformance.h"
#include "envs/mazebase_lightkey.h"
#include "envs/registry.h"
#include "envs_test_util.h"

namespace {

using envs::MazeBaseLightKey;
using envs::MazeBaseOptions;
using envs::MazeItemSpec;
using envs::MazeItemType;
using M = MazeBaseLightKey;
using envs_test::contains;
using envs_test::obs_of;

bool has(const std::vector<std::int32_t>& obs, int x, int y, int channel, int height = 5) {
  return std::binary_search(obs.begin(), obs.end(), (x * height + y) * 78 + channel);
}

// A 5x5 test map (y grows upward):
//   y=4  C . B . C
//   y=3  . . B . G
//   y=2  A W D . .
//   y=1  S . B . .
//   y=0  C . B . C
nlohmann::json small_map() {
  return nlohmann::json::parse(R"([
    {"type": "Block", "x": 2, "y": 0}, {"type": "Block", "x": 2, "y": 1},
    {"type": "Block", "x": 2, "y": 3}, {"type": "Block", "x": 2, "y": 4},
    {"type": "Door", "x": 2, "y": 2, "state": 1, "isopen": false},
    {"type": "Water", "x": 1, "y": 2},
    {"type": "Goal", "x": 4, "y": 3, "goal_id": 0},
    {"type": "Switch", "x": 0, "y": 1, "state": 0, "nstates": 2},
    {"type": "SwitchesAgent", "x": 0, "y": 2},
    {"type": "Corner", "x": 0, "y": 0}, {"type": "Corner", "x": 0, "y": 4},
    {"type": "Corner", "x": 4, "y": 0}, {"type": "Corner", "x": 4, "y": 4}
  ])");
}

MazeBaseLightKey small_env(MazeBaseOptions o = {}) {
  MazeBaseLightKey env(o.width(5).height(5));
  env.load_items(small_map());
  return env;
}

TEST(MazeBase, InfoAndVocabulary) {
  MazeBaseLightKey env;
  const envs::EnvInfo& info = env.info();
  EXPECT_EQ(info.name, "mazebase-lightkey");
  EXPECT_EQ(info.obs_kind, envs::ObsKind::SparseBinary);
  EXPECT_EQ(info.obs_dim, 7800);
  EXPECT_EQ(info.max_obs_nnz, 3 * 100 + 10);
  EXPECT_EQ(info.num_actions, 11);
  EXPECT_EQ(info.max_steps, 0);
  const std::vector<std::string> names = {"breadcrumb", "down",    "left",  "pass",          "push_down", "push_left",
                                          "push_right", "push_up", "right", "toggle_switch", "up"};
  EXPECT_EQ(info.action_names, names);
  const auto& v = MazeBaseLightKey::vocabulary();
  ASSERT_EQ(v.size(), 78u);
  EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));  // byte-wise, '' first
  EXPECT_EQ(v[M::kChAgent], "Agent");
  EXPECT_EQ(v[M::kChBlock], "Block");
  EXPECT_EQ(v[M::kChCorner], "Corner");
  EXPECT_EQ(v[M::kChDoor], "Door");
  EXPECT_EQ(v[M::kChGoal], "Goal");
  EXPECT_EQ(v[M::kChSingleTileMovable], "SingleTileMovable");
  EXPECT_EQ(v[M::kChSwitch], "Switch");
  EXPECT_EQ(v[M::kChToggling], "Toggling");
  EXPECT_EQ(v[M::kChWater], "Water");
  EXPECT_EQ(v[M::kChClosed], "closed");
  EXPECT_EQ(v[M::kChGoalId0], "goal_id0");
  EXPECT_EQ(v[M::kChOpen], "open");
  EXPECT_EQ(v[M::kChState0], "state0");
  EXPECT_EQ(v[77], "state9");
}

TEST(MazeBase, OptionsFromEnvOptions) {
  const auto o = MazeBaseOptions::from(
      envs::EnvOptions{{"width", "8"}, {"height", "8"}, {"max_steps", "50"}, {"fix_door_features", "true"}});
  EXPECT_EQ(o.width(), 8);
  EXPECT_EQ(o.height(), 8);
  EXPECT_EQ(o.max_steps(), 50);
  EXPECT_TRUE(o.fix_door_features());
  MazeBaseLightKey env(o);
  EXPECT_EQ(env.info().obs_dim, 8 * 8 * 78);
  EXPECT_EQ(env.info().max_steps, 50);

  auto message = [](const envs::EnvOptions& opts) {
    try {
      MazeBaseOptions::from(opts);
    } catch (const envs::InvalidOption& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_TRUE(contains(message({{"size", "8"}}), "unknown option 'size'"));
  EXPECT_TRUE(contains(message({{"size", "8"}}), "mazebase-lightkey"));
  EXPECT_TRUE(contains(message({{"width", "2"}}), "width"));
  EXPECT_TRUE(contains(message({{"height", "21"}}), "height"));
  EXPECT_TRUE(contains(message({{"max_steps", "-1"}}), "max_steps"));
  EXPECT_TRUE(contains(message({{"fix_door_features", "yes"}}), "fix_door_features"));
  EXPECT_TRUE(contains(message({{"block_pct", "1.5"}}), "block_pct"));
  EXPECT_THROW(MazeBaseLightKey(MazeBaseOptions().width(2)), envs::InvalidOption);
  EXPECT_THROW(MazeBaseLightKey(MazeBaseOptions().water_pct(-0.1)), envs::InvalidOption);
}

TEST(MazeBase, RegistryBuildsIt) {
  const auto names = envs::names();
  ASSERT_NE(std::find(names.begin(), names.end(), "mazebase-lightkey"), names.end());
  auto env = envs::make("mazebase-lightkey", {{"width", "8"}, {"height", "8"}});
  EXPECT_EQ(env->info().obs_dim, 8 * 8 * 78);
  ASSERT_NE(dynamic_cast<MazeBaseLightKey*>(env.get()), nullptr);
  EXPECT_THROW(envs::make("mazebase-lightkey", {{"colour", "red"}}), envs::InvalidOption);
}

TEST(MazeBase, NoMapYetIsAnError) {
  MazeBaseLightKey env;
  EXPECT_THROW(env.step(M::kPass), envs::Error);
  envs::Observation o = env.make_observation();
  EXPECT_THROW(env.observe(o), envs::Error);
}

TEST(MazeBase, InvalidActionNamesEnvActionAndRange) {
  MazeBaseLightKey env = small_env();
  for (int a : {-1, 11, 12}) {
    try {
      env.step(a);
      ADD_FAILURE() << "no InvalidAction for " << a;
    } catch (const envs::InvalidAction& e) {
      EXPECT_TRUE(contains(e.what(), "mazebase-lightkey")) << e.what();
      EXPECT_TRUE(contains(e.what(), std::to_string(a))) << e.what();
      EXPECT_TRUE(contains(e.what(), "[0, 11)")) << e.what();
    }
  }
  EXPECT_EQ(env.steps_taken(), 0);
  EXPECT_EQ(env.reward_so_far(), 0.0);
}

TEST(MazeBase, WalkThroughTheDoorToTheGoal) {
  MazeBaseLightKey env = small_env();
  EXPECT_FALSE(env.door_open());
  EXPECT_FALSE(env.done());
  // Out of bounds: the agent stays, the act costs 0.1.
  envs::StepResult r = env.step(M::kLeft);
  EXPECT_EQ(env.agent_x(), 0);
  EXPECT_EQ(r.reward, -0.1);
  // Onto water: -0.1 + -0.2, which is -0.30000000000000004, not -0.3.
  r = env.step(M::kRight);
  EXPECT_EQ(env.agent_x(), 1);
  EXPECT_EQ(r.reward, -0.1 + -0.2);
  EXPECT_NE(r.reward, -0.3);
  // Into the closed door: blocked, still on water.
  r = env.step(M::kRight);
  EXPECT_EQ(env.agent_x(), 1);
  EXPECT_EQ(r.reward, -0.1 + -0.2);
  // Toggling away from the switch does nothing.
  env.step(M::kToggleSwitch);
  EXPECT_EQ(env.switch_state(), 0);
  env.step(M::kLeft);
  env.step(M::kDown);
  ASSERT_EQ(env.agent_y(), 1);
  // Toggle on the switch: the door opens within the same act.
  env.step(M::kToggleSwitch);
  EXPECT_EQ(env.switch_state(), 1);
  EXPECT_TRUE(env.door_open());
  // Unsupported actions are no-ops that still cost a step.
  for (int a : {M::kBreadcrumb, M::kPass, M::kPushDown, M::kPushLeft, M::kPushRight, M::kPushUp}) {
    r = env.step(a);
    EXPECT_EQ(r.reward, -0.1);
    EXPECT_EQ(env.agent_x(), 0);
    EXPECT_EQ(env.agent_y(), 1);
  }
  env.step(M::kUp);
  env.step(M::kRight);
  env.step(M::kRight);  // into the open doorway
  EXPECT_EQ(env.agent_x(), 2);
  EXPECT_EQ(env.agent_y(), 2);
  env.step(M::kUp);  // a Block above the doorway
  EXPECT_EQ(env.agent_y(), 2);
  env.step(M::kRight);
  env.step(M::kUp);
  const double before = env.reward_so_far();
  r = env.step(M::kRight);
  EXPECT_TRUE(env.is_over());
  EXPECT_TRUE(r.terminal);
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(env.done());
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_EQ(env.reward_so_far(), before + 1.0);
  const long long steps = env.steps_taken();
  // After the goal every act is ignored; the result repeats reward() = 1.
  const auto obs = obs_of(env);
  for (int a = 0; a < M::kNumActions; ++a) {
    r = env.step(a);
    EXPECT_EQ(r.reward, 1.0);
    EXPECT_TRUE(r.terminal);
    EXPECT_EQ(env.reward(), 1.0);
    EXPECT_EQ(env.reward_so_far(), before + 1.0);
    EXPECT_EQ(env.agent_x(), 4);
    EXPECT_EQ(env.switch_state(), 1);
    EXPECT_EQ(obs_of(env), obs);
  }
  EXPECT_EQ(env.steps_taken(), steps);
}

TEST(MazeBase, TogglingAgainClosesTheDoor) {
  MazeBaseLightKey env = small_env();
  env.step(M::kDown);
  env.step(M::kToggleSwitch);
  EXPECT_TRUE(env.door_open());
  env.step(M::kToggleSwitch);
  EXPECT_EQ(env.switch_state(), 0);
  EXPECT_FALSE(env.door_open());
  env.step(M::kUp);
  env.step(M::kRight);
  env.step(M::kRight);
  EXPECT_EQ(env.agent_x(), 1) << "a closed door blocks";
}

TEST(MazeBase, ObservationChannelsAndDoorQuirk) {
  MazeBaseLightKey env = small_env();
  auto obs = obs_of(env);
  EXPECT_TRUE(std::is_sorted(obs.begin(), obs.end()));
  // agent (0,2): Agent, SingleTileMovable, Toggling
  EXPECT_TRUE(has(obs, 0, 2, M::kChAgent));
  EXPECT_TRUE(has(obs, 0, 2, M::kChSingleTileMovable));
  EXPECT_TRUE(has(obs, 0, 2, M::kChToggling));
  // switch (0,1) in state 0
  EXPECT_TRUE(has(obs, 0, 1, M::kChSwitch));
  EXPECT_TRUE(has(obs, 0, 1, M::kChState0));
  // goal (4,3)
  EXPECT_TRUE(has(obs, 4, 3, M::kChGoal));
  EXPECT_TRUE(has(obs, 4, 3, M::kChGoalId0));
  // closed door (2,2): MazeBase's quirk reports it "open", never "closed"
  EXPECT_TRUE(has(obs, 2, 2, M::kChDoor));
  EXPECT_TRUE(has(obs, 2, 2, M::kChOpen));
  EXPECT_FALSE(has(obs, 2, 2, M::kChClosed));
  EXPECT_TRUE(has(obs, 2, 2, M::kChState0 + 1));
  EXPECT_TRUE(has(obs, 1, 2, M::kChWater));
  EXPECT_TRUE(has(obs, 2, 0, M::kChBlock));
  EXPECT_TRUE(has(obs, 4, 4, M::kChCorner));
  // 4 blocks + 3 door + 1 water + 2 goal + 2 switch + 3 agent + 4 corners
  EXPECT_EQ(obs.size(), 19u);
  env.step(M::kDown);
  env.step(M::kToggleSwitch);
  const auto open = obs_of(env);
  EXPECT_TRUE(has(open, 0, 1, M::kChState0 + 1));
  EXPECT_FALSE(has(open, 0, 1, M::kChState0));
  EXPECT_TRUE(has(open, 0, 1, M::kChAgent));
  EXPECT_TRUE(has(open, 2, 2, M::kChOpen));

  // fix_door_features: the door reports its real state.
  MazeBaseLightKey fixed = small_env(MazeBaseOptions().fix_door_features(true));
  obs = obs_of(fixed);
  EXPECT_TRUE(has(obs, 2, 2, M::kChClosed));
  EXPECT_FALSE(has(obs, 2, 2, M::kChOpen));
  EXPECT_EQ(obs.size(), 19u);
  fixed.step(M::kDown);
  fixed.step(M::kToggleSwitch);
  obs = obs_of(fixed);
  EXPECT_TRUE(has(obs, 2, 2, M::kChOpen));
  EXPECT_FALSE(has(obs, 2, 2, M::kChClosed));
}

TEST(MazeBase, ObservationBufferChecks) {
  MazeBaseLightKey env = small_env();
  envs::Observation wrong(envs::ObsKind::SparseBinary, 7800, 310);
  EXPECT_THROW(env.observe(wrong), envs::Error);
  envs::Observation dense(envs::ObsKind::Dense, 5 * 5 * 78, 0);
  EXPECT_THROW(env.observe(dense), envs::Error);
  std::vector<std::int32_t> small(4);
  EXPECT_THROW(env.observe_indices(small), envs::Error);
  std::vector<std::int32_t> buf(static_cast<std::size_t>(env.info().max_obs_nnz));
  EXPECT_EQ(env.observe_indices(buf), 19);
}

// A switch on the door cell: its state channel coincides with the door's.
TEST(MazeBase, CoincidingChannelsCollapse) {
  nlohmann::json items = small_map();
  for (auto& it : items) {
    if (it["type"] == "Switch") {
      it["x"] = 2;
      it["y"] = 2;
      it["state"] = 1;
    }
    if (it["type"] == "Door") it["isopen"] = true;
  }
  MazeBaseLightKey env(MazeBaseOptions().width(5).height(5));
  env.load_items(items);
  EXPECT_TRUE(env.door_open());
  const auto obs = obs_of(env);
  EXPECT_TRUE(std::adjacent_find(obs.begin(), obs.end()) == obs.end()) << "duplicate index";
  EXPECT_TRUE(has(obs, 2, 2, M::kChState0 + 1));
  EXPECT_EQ(obs.size(), 18u);  // state1 counted once
}

TEST(MazeBase, StartingOnTheGoalIsOverAtLoad) {
  nlohmann::json items = small_map();
  for (auto& it : items) {
    if (it["type"] == "SwitchesAgent") {
      it["x"] = 4;
      it["y"] = 3;
    }
  }
  MazeBaseLightKey env(MazeBaseOptions().width(5).height(5));
  env.load_items(items, /*last_reward=*/-0.1);
  EXPECT_TRUE(env.is_over());
  EXPECT_TRUE(env.done());
  EXPECT_EQ(env.reward(), 1.0);
  EXPECT_EQ(env.reward_so_far(), 1.0);
  const envs::StepResult r = env.step(M::kUp);
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_EQ(env.reward_so_far(), 1.0);
}

TEST(MazeBase, DisplayTokens) {
  MazeBaseLightKey env = small_env();
  const std::string d = env.display();
  EXPECT_EQ(std::count(d.begin(), d.end(), '\n'), 7);
  const std::string edge = "\x1b[47m" + std::string(21, ' ') + "\x1b[0m\n";
  EXPECT_EQ(d.substr(0, edge.size()), edge);
  EXPECT_EQ(d.substr(d.size() - edge.size()), edge);
  const std::string border = "\x1b[47m   \x1b[0m";
  // Row y = 2: agent, water, closed door, empty, empty.
  const std::string row2 = border + " A \x1b[0m" + "\x1b[44m   \x1b[0m" + "\u25881\u2588\x1b[0m" + "   \x1b[0m" +
                           "   \x1b[0m" + border + "\n";
  EXPECT_TRUE(contains(d, row2)) << d;
  // Row y = 3: goal in red.
  EXPECT_TRUE(contains(d, "\x1b[31m*0*\x1b[0m"));
  // Row y = 1: switch in cyan, then a Block.
  EXPECT_TRUE(contains(d, border + "\x1b[36m  0\x1b[0m   \x1b[0m\x1b[47m   \x1b[0m"));
  env.step(M::kDown);
  env.step(M::kToggleSwitch);
  const std::string open = env.render();
  EXPECT_EQ(open, env.display());
  EXPECT_TRUE(contains(open, "\x1b[36m A1\x1b[0m")) << "agent on switch 1";
  EXPECT_FALSE(contains(open, "\u2588")) << "an open door is not drawn";
}

TEST(MazeBase, DisplaySwitchOnWaterAndAgentOnGoal) {
  nlohmann::json items = small_map();
  items.push_back({{"type", "Water"}, {"x", 0}, {"y", 1}});  // under the switch, added after it
  MazeBaseLightKey env(MazeBaseOptions().width(5).height(5));
  env.load_items(items);
  EXPECT_TRUE(contains(env.display(), "\x1b[44m\x1b[36m  0\x1b[0m")) << "water is drawn first (PRIO -100)";
  nlohmann::json on_goal = small_map();
  for (auto& it : on_goal) {
    if (it["type"] == "SwitchesAgent") {
      it["x"] = 4;
      it["y"] = 3;
    }
  }
  env.load_items(on_goal);
  EXPECT_TRUE(contains(env.display(), "\x1b[31m*A*\x1b[0m"));
}

TEST(MazeBase, SnapshotRestoreRoundTrip) {
  MazeBaseLightKey env = small_env();
  env.step(M::kDown);
  const envs::Snapshot snap = env.snapshot();
  const auto obs = obs_of(env);
  const std::string disp = env.display();
  const double so_far = env.reward_so_far();
  env.step(M::kToggleSwitch);
  env.step(M::kUp);
  env.step(M::kRight);
  EXPECT_NE(obs_of(env), obs);
  env.restore(snap);
  EXPECT_EQ(obs_of(env), obs);
  EXPECT_EQ(env.display(), disp);
  EXPECT_EQ(env.reward_so_far(), so_far);
  EXPECT_EQ(env.switch_state(), 0);
  EXPECT_FALSE(env.door_open());
  EXPECT_EQ(env.steps_taken(), 1);

  // Into an instance showing another map: the static features are rebuilt.
  MazeBaseLightKey other(MazeBaseOptions().width(5).height(5));
  envs::Rng rng(3);
  other.reset(rng);
  other.restore(snap);
  EXPECT_EQ(obs_of(other), obs);
  EXPECT_EQ(other.display(), disp);
  EXPECT_EQ(other.items(), env.items());
  // Both continue identically.
  for (int a : {M::kToggleSwitch, M::kUp, M::kRight, M::kRight, M::kRight, M::kUp, M::kRight}) {
    const envs::StepResult ra = env.step(a);
    const envs::StepResult rb = other.step(a);
    EXPECT_EQ(ra.reward, rb.reward);
    EXPECT_EQ(ra.terminal, rb.terminal);
    EXPECT_EQ(obs_of(env), obs_of(other));
  }
  EXPECT_TRUE(other.is_over());
}

TEST(MazeBase, RestoreChecksTypeAndSize) {
  MazeBaseLightKey env = small_env();
  MazeBaseLightKey big;
  EXPECT_THROW(big.restore(env.snapshot()), envs::Error);
  EXPECT_THROW(env.restore(envs::Snapshot()), envs::Error);
  struct Other {
    int x;
  };
  EXPECT_THROW(env.restore(envs::Snapshot::of(Other{1}, 7)), envs::Error);
}

// Restoring does not regenerate: a reset after restore continues the caller's
// RNG stream exactly as if the restore had not happened.
TEST(MazeBase, RestoreLeavesTheRngStreamAlone) {
  MazeBaseLightKey a, b;
  envs::Rng ra(5), rb(5);
  a.reset(ra);
  b.reset(rb);
  const envs::Snapshot snap = a.snapshot();
  a.step(M::kUp);
  a.restore(snap);
  a.reset(ra);
  b.reset(rb);
  EXPECT_EQ(a.items(), b.items());
}

TEST(MazeBase, StepCapTruncates) {
  MazeBaseLightKey env = small_env(MazeBaseOptions().max_steps(3));
  EXPECT_FALSE(env.step(M::kPass).truncated);
  EXPECT_FALSE(env.step(M::kPass).truncated);
  const envs::StepResult r = env.step(M::kDown);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminal);
  EXPECT_TRUE(env.done());
  const auto obs = obs_of(env);
  const envs::StepResult after = env.step(M::kToggleSwitch);
  EXPECT_TRUE(after.truncated);
  EXPECT_EQ(env.switch_state(), 0) << "acts past the cap are ignored";
  EXPECT_EQ(obs_of(env), obs);
  EXPECT_EQ(env.steps_taken(), 3);
  envs::Rng rng(1);
  env.load_items(small_map());
  EXPECT_FALSE(env.done()) << "a new episode resets the step count";
}

TEST(MazeBase, StaleRewardAfterReset) {
  envs::Rng rng(0);  // seed 0's map does not start on the goal (trace episode 0)
  MazeBaseLightKey ten;
  ten.load_items(nlohmann::json::parse(R"([
    {"type": "Door", "x": 5, "y": 5, "state": 1},
    {"type": "Goal", "x": 0, "y": 0}, {"type": "Switch", "x": 1, "y": 1, "state": 0},
    {"type": "SwitchesAgent", "x": 1, "y": 0}])"));
  ten.step(M::kLeft);
  ASSERT_EQ(ten.reward(), 1.0);
  ten.reset(rng);
  ASSERT_FALSE(ten.is_over());
  EXPECT_EQ(ten.reward(), 1.0) << "MazeBase does not clear the last reward on reset (spec 8.3)";
  EXPECT_EQ(ten.reward_so_far(), 0.0);
}

TEST(MazeBase, GenerationFailsAfter100Attempts) {
  // Every empty cell becomes a Block, so no goal cell exists.
  MazeBaseLightKey env(MazeBaseOptions().block_pct(1.0).water_pct(0.0));
  envs::Rng rng(1);
  try {
    env.reset(rng);
    ADD_FAILURE() << "no error";
  } catch (const envs::Error& e) {
    EXPECT_TRUE(contains(e.what(), "after 100 attempts")) << e.what();
  }
  // The environment keeps its previous (empty) state.
  EXPECT_THROW(env.step(M::kPass), envs::Error);

  MazeBaseLightKey loaded = small_env(MazeBaseOptions().block_pct(1.0).water_pct(0.0));
  const auto obs = obs_of(loaded);
  EXPECT_THROW(loaded.reset(rng), envs::Error);
  EXPECT_EQ(obs_of(loaded), obs);
}

// Shortest solution by BFS over (position, switch state), stepping copies
// of the environment through snapshots. Returns the action list, or empty if
// the goal is unreachable.
std::vector<int> solve(MazeBaseLightKey& env) {
  const envs::Snapshot start = env.snapshot();
  const int H = env.height();
  auto key = [&] { return (env.agent_x() * H + env.agent_y()) * 16 + env.switch_state(); };
  std::map<int, std::pair<int, int>> parent;  // key -> (parent key, action)
  std::map<int, envs::Snapshot> snaps;
  std::queue<int> q;
  const int k0 = key();
  parent[k0] = {-1, -1};
  snaps[k0] = start;
  q.push(k0);
  int goal_key = env.is_over() ? k0 : -1;
  while (!q.empty() && goal_key < 0) {
    const int k = q.front();
    q.pop();
    for (int a : {M::kDown, M::kLeft, M::kRight, M::kUp, M::kToggleSwitch}) {
      env.restore(snaps[k]);
      env.step(a);
      const int nk = key();
      if (parent.count(nk) != 0) continue;
      parent[nk] = {k, a};
      snaps[nk] = env.snapshot();
      if (env.is_over()) {
        goal_key = nk;
        break;
      }
      q.push(nk);
    }
  }
  env.restore(start);
  std::vector<int> plan;
  for (int k = goal_key; k >= 0 && parent[k].first >= 0; k = parent[k].first) plan.push_back(parent[k].second);
  std::reverse(plan.begin(), plan.end());
  return plan;
}

// Properties every generated map must have (docs/environments.md, "MazeBase:
// generation, step by step"), over many seeds and two sizes.
TEST(MazeBase, GeneratedMapsKeepTheGenerationInvariants) {
  for (int side_len : {10, 8}) {
    SCOPED_TRACE("size " + std::to_string(side_len));
    MazeBaseLightKey env(MazeBaseOptions().width(side_len).height(side_len));
    const int W = side_len, H = side_len;
    int first_attempt = 0, needs_switch = 0, on_goal = 0, sprinkled_blocks = 0, water = 0;
    int max_attempts = 0;
    const int seeds = side_len == 10 ? 1500 : 300;
    for (int seed = 0; seed < seeds; ++seed) {
      SCOPED_TRACE("seed " + std::to_string(seed));
      envs::Rng rng(static_cast<std::uint64_t>(seed));
      env.reset(rng);
      const auto& g = env.last_generation();
      ASSERT_GE(g.attempts, 1);
      ASSERT_LE(g.attempts, 100);
      first_attempt += g.attempts == 1;
      max_attempts = std::max(max_attempts, g.attempts);
      const auto items = env.items();
      std::map<MazeItemType, int> count;
      std::set<std::pair<int, int>> blocks;
      for (const auto& it : items) {
        ++count[it.type];
        if (it.type == MazeItemType::Block) blocks.insert({it.x, it.y});
      }
      ASSERT_EQ(count[MazeItemType::Door], 1);
      ASSERT_EQ(count[MazeItemType::Switch], 1);
      ASSERT_EQ(count[MazeItemType::Goal], 1);
      ASSERT_EQ(count[MazeItemType::Agent], 1);
      ASSERT_EQ(count[MazeItemType::Corner], 4);
      // Wall: the full line except the door cell.
      const int wall_len = g.wall_dim == 0 ? W : H;
      for (int i = 0; i < wall_len; ++i) {
        const int x = g.wall_dim == 0 ? i : g.wall_line;
        const int y = g.wall_dim == 0 ? g.wall_line : i;
        if (i == g.wall_opening) {
          ASSERT_EQ(env.door_x(), x);
          ASSERT_EQ(env.door_y(), y);
        } else {
          ASSERT_EQ(blocks.count({x, y}), 1u);
        }
      }
      sprinkled_blocks += count[MazeItemType::Block] - (wall_len - 1);
      water += count[MazeItemType::Water];
      // Switch and agent strictly on the agent's side; switch not on the goal.
      auto off = [&](int x, int y) { return g.side * ((g.wall_dim == 0 ? y : x) - g.wall_line); };
      ASSERT_GT(off(env.agent_x(), env.agent_y()), 0);
      ASSERT_GT(off(env.switch_x(), env.switch_y()), 0);
      ASSERT_FALSE(env.switch_x() == env.goal_x() && env.switch_y() == env.goal_y());
      ASSERT_FALSE(env.door_open());
      ASSERT_EQ(env.switch_state(), 0);
      if (off(env.goal_x(), env.goal_y()) < 0) ++needs_switch;
      on_goal += env.is_over();
      // Observation: sorted, within bounds.
      const auto obs = obs_of(env);
      ASSERT_LE(static_cast<int>(obs.size()), env.info().max_obs_nnz);
      ASSERT_TRUE(std::adjacent_find(obs.begin(), obs.end(), std::greater_equal<>()) == obs.end());
      ASSERT_GE(obs.front(), 0);
      ASSERT_LT(obs.back(), env.info().obs_dim);
      // Solvable, and the solution is rewarded +1 at the end.
      if (seed < 200) {
        const std::vector<int> plan = solve(env);
        ASSERT_TRUE(env.is_over() || !plan.empty()) << "unsolvable map";
        envs::StepResult r;
        for (int a : plan) r = env.step(a);
        ASSERT_TRUE(env.is_over());
        if (!plan.empty()) {
          ASSERT_EQ(r.reward, 1.0);
        }
      }
    }
    if (side_len == 10) {
      // Measured on CPython 3.11 over 20,000 seeds (docs/environments.md, "MazeBase:
      // generation, step by step"): 85% first-attempt success, 42% need the switch, 1.5% start on the goal, 8.4 blocks
      // and 8.6 water.
      EXPECT_NEAR(first_attempt / double(seeds), 0.85, 0.04);
      EXPECT_NEAR(needs_switch / double(seeds), 0.424, 0.05);
      EXPECT_NEAR(on_goal / double(seeds), 0.015, 0.012);
      EXPECT_NEAR(sprinkled_blocks / double(seeds), 8.4, 0.5);
      EXPECT_NEAR(water / double(seeds), 8.6, 0.5);
      EXPECT_LE(max_attempts, 12);
    }
  }
}

TEST(MazeBase, SmallestMapGenerates) {
  MazeBaseLightKey env(MazeBaseOptions().width(3).height(3));
  envs::Rng rng(4);
  for (int i = 0; i < 50; ++i) {
    env.reset(rng);
    EXPECT_GE(env.items().size(), 8u);
  }
}

// MazeBase can place the agent on the goal (1.5% of maps; docs/environments.md,
// "MazeBase: generation, step by step", step 12);
// such an episode is over at reset, which the generic check accepts as long
// as not every episode is. The conformance seed's stream contains one such
// map (episode 2), checked here so the case stays covered.
void expect_conformant(const envs::ConformanceReport& report) {
  EXPECT_TRUE(report.ok()) << report.summary();
  EXPECT_GT(report.steps, 100);
}

TEST(MazeBase, ConformanceSeedIncludesAMapSolvedAtReset) {
  MazeBaseLightKey env;
  envs::Rng rng(envs::ConformanceOptions().seed());
  int solved = 0;
  for (int e = 0; e < 12; ++e) {
    env.reset(rng);
    solved += env.is_over();
  }
  EXPECT_GE(solved, 1);
}

TEST(MazeBase, PassesTheGenericConformanceCheck) {
  const auto make = [] { return std::make_unique<MazeBaseLightKey>(); };
  const auto opts = envs::ConformanceOptions().episodes(12);
  expect_conformant(envs::check_conformance_of("mazebase-lightkey", make, opts));
  const auto capped = [] { return std::make_unique<MazeBaseLightKey>(MazeBaseOptions().max_steps(40)); };
  expect_conformant(envs::check_conformance_of("mazebase-lightkey", capped, opts));
  const auto small = [] { return std::make_unique<MazeBaseLightKey>(MazeBaseOptions().width(8).height(8)); };
  expect_conformant(
      envs::check_conformance_of("mazebase-lightkey", small, envs::ConformanceOptions().episodes(12).seed(7)));
}

}  // namespace
