// MazeBase LightKey against the golden traces of Python MazeBase
// (test/data/reference/mazebase_lightkey_traces.json, described in its README.md).

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "envs/mazebase_lightkey.h"
#include "envs/traces.h"
#include "envs_test_util.h"
#include "support/reference_data.h"

namespace {

using envs::MazeBaseLightKey;
using envs::MazeBaseOptions;
using envs::MazeItemSpec;
using envs::MazeItemType;
using envs_test::contains;
using envs_test::obs_of;

const nlohmann::json& doc() {
  static const nlohmann::json d =
      nlohmann::json::parse(msp_test::read_file(msp_test::reference_dir() / "mazebase_lightkey_traces.json"));
  return d;
}

int action_index(const std::string& name) {
  const auto& names = MazeBaseLightKey::actions();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "unknown action " << name;
  return -1;
}

std::vector<std::int32_t> ints(const nlohmann::json& a) { return a.get<std::vector<std::int32_t>>(); }

TEST(MazeBaseTraces, FileHasTheDocumentedShape) {
  const auto& d = doc();
  EXPECT_EQ(d.at("C").get<int>(), MazeBaseLightKey::kNumChannels);
  EXPECT_EQ(d.at("actions").get<std::vector<std::string>>(), MazeBaseLightKey::actions());
  EXPECT_EQ(d.at("vocabulary").get<std::vector<std::string>>(), MazeBaseLightKey::vocabulary());
  EXPECT_EQ(d.at("episodes").size(), 29u);
}

// The library's replay: every episode from items and from the seed.
TEST(MazeBaseTraces, ReplayMatchesEveryEpisodeAndStep) {
  const envs::ReplayReport report = envs::replay_mazebase(doc());
  EXPECT_EQ(report.layout, "mazebase-lightkey");
  ASSERT_EQ(report.envs.size(), 1u);
  EXPECT_EQ(report.envs[0].env, "mazebase-lightkey");
  EXPECT_EQ(report.envs[0].episodes, 29);
  EXPECT_EQ(report.envs[0].steps, 743);
  EXPECT_EQ(report.envs[0].mismatches, 0);
  EXPECT_EQ(report.envs[0].worst_deviation, 0.0);
  for (const auto& m : report.mismatches) ADD_FAILURE() << m;
  EXPECT_TRUE(report.ok());
}

// The same comparison written out field by field, independently of
// replay_mazebase, on both the loaded and the regenerated map.
TEST(MazeBaseTraces, FieldByFieldFromItemsAndFromSeed) {
  int episodes = 0;
  long long steps = 0;
  for (const auto& ep : doc().at("episodes")) {
    const auto seed = ep.at("seed").get<std::uint64_t>();
    SCOPED_TRACE("seed " + std::to_string(seed) + " (" + ep.at("kind").get<std::string>() + ")");
    const auto opts = MazeBaseOptions().width(ep.at("width").get<int>()).height(ep.at("height").get<int>());
    const auto& init = ep.at("initial");
    const std::vector<MazeItemSpec> items = envs::parse_mazebase_items(ep.at("items"));

    MazeBaseLightKey loaded(opts);
    loaded.load_items(items, init.at("reward_reported").get<double>());
    MazeBaseLightKey generated(opts);
    envs::Rng rng(seed);
    generated.reset(rng);

    // Same map from the seed: the same items in the same order.
    EXPECT_EQ(generated.generation_attempts(), ep.at("generation_attempts").get<int>());
    EXPECT_EQ(loaded.generation_attempts(), 0);
    const std::vector<MazeItemSpec> got = generated.items();
    ASSERT_EQ(got.size(), items.size());
    for (std::size_t i = 0; i < items.size(); ++i) EXPECT_EQ(got[i], items[i]) << "item " << i;
    EXPECT_EQ(loaded.items(), items);
    EXPECT_EQ(generated.last_generation().wall_dim, ep.at("wall").at("dim").get<int>());
    EXPECT_EQ(generated.last_generation().wall_line, ep.at("wall").at("line").get<int>());
    EXPECT_EQ(generated.last_generation().wall_opening, ep.at("wall").at("opening").get<int>());
    EXPECT_EQ(generated.last_generation().side, ep.at("side").get<int>());

    for (MazeBaseLightKey* env : {&loaded, &generated}) {
      SCOPED_TRACE(env == &loaded ? "from items" : "from seed");
      EXPECT_EQ(env->display(), ep.at("display_initial").get<std::string>());
      EXPECT_EQ(env->render(), env->display());
      EXPECT_EQ(env->agent_x(), init.at("agent")[0].get<int>());
      EXPECT_EQ(env->agent_y(), init.at("agent")[1].get<int>());
      EXPECT_EQ(env->switch_state(), init.at("switch_state").get<int>());
      EXPECT_EQ(env->door_open(), init.at("door_isopen").get<bool>());
      EXPECT_EQ(env->is_over(), init.at("is_over").get<bool>());
      EXPECT_EQ(env->done(), init.at("is_over").get<bool>());
      EXPECT_EQ(env->reward_so_far(), init.at("reward_so_far").get<double>());
      EXPECT_EQ(obs_of(*env), ints(init.at("obs_nonzero")));
    }
    EXPECT_EQ(loaded.reward(), init.at("reward_reported").get<double>());

    for (const auto& st : ep.at("steps")) {
      const int t = st.at("t").get<int>();
      const int a = action_index(st.at("action").get<std::string>());
      for (MazeBaseLightKey* env : {&loaded, &generated}) {
        SCOPED_TRACE(std::string(env == &loaded ? "from items" : "from seed") + ", step " + std::to_string(t));
        EXPECT_EQ(env->is_over(), st.at("ignored_because_over").get<bool>());
        const envs::StepResult r = env->step(a);
        EXPECT_EQ(r.reward, st.at("reward").get<double>());  // bit-exact, -0.30000000000000004 included
        EXPECT_EQ(env->reward(), st.at("reward").get<double>());
        EXPECT_EQ(env->reward_so_far(), st.at("reward_so_far").get<double>());
        EXPECT_EQ(r.terminal, st.at("is_over").get<bool>());
        EXPECT_FALSE(r.truncated);
        EXPECT_EQ(env->is_over(), st.at("is_over").get<bool>());
        EXPECT_EQ(env->agent_x(), st.at("agent")[0].get<int>());
        EXPECT_EQ(env->agent_y(), st.at("agent")[1].get<int>());
        EXPECT_EQ(env->switch_state(), st.at("switch_state").get<int>());
        EXPECT_EQ(env->door_open(), st.at("door_isopen").get<bool>());
        EXPECT_EQ(obs_of(*env), ints(st.at("obs_nonzero")));
      }
      ++steps;
    }
    ++episodes;
  }
  EXPECT_EQ(episodes, 29);
  EXPECT_EQ(steps, 743);
}

// The trace episodes cover the kinds test/data/reference/README.md describes.
TEST(MazeBaseTraces, EpisodesCoverStaleRewardStartOnGoalAndDoorProbes) {
  bool stale = false, on_goal = false, probe = false, toggled_open = false;
  for (const auto& ep : doc().at("episodes")) {
    const auto& init = ep.at("initial");
    if (!init.at("is_over").get<bool>() && init.at("reward_reported").get<double>() == 1.0) stale = true;
    if (init.at("is_over").get<bool>()) on_goal = true;
    if (ep.at("kind") == "door_probe") probe = true;
    for (const auto& st : ep.at("steps")) toggled_open = toggled_open || st.at("door_isopen").get<bool>();
  }
  EXPECT_TRUE(stale);
  EXPECT_TRUE(on_goal);
  EXPECT_TRUE(probe);
  EXPECT_TRUE(toggled_open);
}

// The reference wrapper's 15600-wide state is the grid duplicated per cell.
TEST(MazeBaseTraces, DuplicatedLayoutMatchesTraceObservations) {
  const auto& ep = doc().at("episodes")[0];
  MazeBaseLightKey env;
  env.load_items(ep.at("items"));
  std::vector<std::int32_t> dup(static_cast<std::size_t>(2 * env.info().max_obs_nnz));
  auto check = [&](const std::vector<std::int32_t>& grid) {
    const int n = env.observe_duplicated(dup);
    ASSERT_EQ(n, 2 * static_cast<int>(grid.size()));
    std::vector<std::int32_t> want;
    for (std::int32_t i : grid) {
      want.push_back((i / 78) * 156 + i % 78);
      want.push_back((i / 78) * 156 + 78 + i % 78);
    }
    std::sort(want.begin(), want.end());
    EXPECT_EQ(std::vector<std::int32_t>(dup.begin(), dup.begin() + n), want);
    for (std::int32_t v : want) EXPECT_LT(v, doc().at("reference_state_length").get<int>());
  };
  check(ints(ep.at("initial").at("obs_nonzero")));
  for (const auto& st : ep.at("steps")) {
    env.step(action_index(st.at("action").get<std::string>()));
    check(ints(st.at("obs_nonzero")));
  }
  std::vector<std::int32_t> small(10);
  EXPECT_THROW(env.observe_duplicated(small), envs::Error);
}

// --- Negative tests: a corrupted trace must be caught ---------------------

nlohmann::json one_episode(std::size_t e) {
  nlohmann::json d = doc();
  nlohmann::json ep = d["episodes"][e];
  d["episodes"] = nlohmann::json::array({ep});
  return d;
}

TEST(MazeBaseTraces, ChangedRewardIsAMismatchNamingEpisodeAndStep) {
  nlohmann::json d = one_episode(0);
  d["episodes"][0]["steps"][4]["reward"] = -0.2;
  const auto report = envs::replay_mazebase(d);
  ASSERT_FALSE(report.ok());
  EXPECT_EQ(report.envs[0].mismatches, 2);  // from items and from seed
  EXPECT_TRUE(contains(report.mismatches[0], "episode 0 (seed 0, random)")) << report.mismatches[0];
  EXPECT_TRUE(contains(report.mismatches[0], "step 5")) << report.mismatches[0];
  EXPECT_TRUE(contains(report.mismatches[0], "reward")) << report.mismatches[0];
  EXPECT_GT(report.envs[0].worst_deviation, 0.0);
}

TEST(MazeBaseTraces, ChangedItemIsAMismatch) {
  nlohmann::json d = one_episode(1);
  auto& items = d["episodes"][0]["items"];
  // Turn the first sprinkled Water into a Block: the seed no longer makes this map.
  bool changed = false;
  for (auto& it : items) {
    if (it["type"] == "Water") {
      it["type"] = "Block";
      it["origin"] = "sprinkle";
      changed = true;
      break;
    }
  }
  ASSERT_TRUE(changed);
  const auto report = envs::replay_mazebase(d);
  ASSERT_FALSE(report.ok());
  bool names_item = false;
  for (const auto& m : report.mismatches) names_item = names_item || contains(m, "items[");
  EXPECT_TRUE(names_item);
}

TEST(MazeBaseTraces, MovedItemIsAMismatch) {
  nlohmann::json d = one_episode(2);
  auto& items = d["episodes"][0]["items"];
  for (auto& it : items) {
    if (it["type"] == "Goal") {
      it["x"] = it["x"].get<int>() == 0 ? 1 : it["x"].get<int>() - 1;
      break;
    }
  }
  const auto report = envs::replay_mazebase(d);
  EXPECT_FALSE(report.ok());
}

TEST(MazeBaseTraces, ChangedObservationDisplayOrAttemptsAreMismatches) {
  {
    nlohmann::json d = one_episode(3);
    d["episodes"][0]["steps"][2]["obs_nonzero"][0] = 13;
    const auto report = envs::replay_mazebase(d);
    ASSERT_FALSE(report.ok());
    EXPECT_TRUE(contains(report.mismatches[0], "step 3")) << report.mismatches[0];
    EXPECT_TRUE(contains(report.mismatches[0], "observation")) << report.mismatches[0];
  }
  {
    nlohmann::json d = one_episode(3);
    std::string s = d["episodes"][0]["display_initial"].get<std::string>();
    s[s.size() / 2] = '#';
    d["episodes"][0]["display_initial"] = s;
    EXPECT_FALSE(envs::replay_mazebase(d).ok());
  }
  {
    nlohmann::json d = one_episode(3);
    d["episodes"][0]["generation_attempts"] = d["episodes"][0]["generation_attempts"].get<int>() + 1;
    const auto report = envs::replay_mazebase(d);
    ASSERT_FALSE(report.ok());
    EXPECT_TRUE(contains(report.mismatches[0], "generation_attempts")) << report.mismatches[0];
  }
  {
    nlohmann::json d = one_episode(3);
    d["episodes"][0]["seed"] = d["episodes"][0]["seed"].get<int>() + 500;
    EXPECT_FALSE(envs::replay_mazebase(d).ok());
  }
  {
    nlohmann::json d = one_episode(3);
    d["episodes"][0]["steps"][1]["is_over"] = true;
    EXPECT_FALSE(envs::replay_mazebase(d).ok());
  }
}

TEST(MazeBaseTraces, MalformedTraceIsAParseError) {
  {
    nlohmann::json d = one_episode(0);
    d["episodes"][0].erase("steps");
    EXPECT_THROW(envs::replay_mazebase(d), envs::ParseError);
  }
  {
    nlohmann::json d = one_episode(0);
    d["episodes"][0]["steps"][0]["action"] = "jump";
    try {
      envs::replay_mazebase(d);
      ADD_FAILURE() << "no ParseError";
    } catch (const envs::ParseError& e) {
      EXPECT_TRUE(contains(e.what(), "steps[0].action")) << e.what();
      EXPECT_TRUE(contains(e.what(), "jump")) << e.what();
    }
  }
  {
    nlohmann::json d = one_episode(0);
    d["episodes"][0]["items"][3]["type"] = "Lava";
    try {
      envs::replay_mazebase(d);
      ADD_FAILURE() << "no ParseError";
    } catch (const envs::ParseError& e) {
      EXPECT_TRUE(contains(e.what(), "episodes[0]")) << e.what();
      EXPECT_TRUE(contains(e.what(), "items[3].type")) << e.what();
    }
  }
  EXPECT_THROW(envs::replay_mazebase(nlohmann::json::object()), envs::ParseError);
}

// --- Malformed item lists -------------------------------------------------

nlohmann::json episode_items(std::size_t e) { return doc().at("episodes")[e].at("items"); }

std::size_t index_of(const nlohmann::json& items, const std::string& type) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i]["type"] == type) return i;
  }
  ADD_FAILURE() << "no " << type;
  return 0;
}

// Loads `items` into a 10x10 map and returns the ParseError message ("" if none).
std::string load_error(const nlohmann::json& items) {
  MazeBaseLightKey env;
  try {
    env.load_items(items);
  } catch (const envs::ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(MazeBaseItems, ParseErrorsNameTheItemAndField) {
  const nlohmann::json base = episode_items(0);
  ASSERT_EQ(load_error(base), "");
  struct Case {
    const char* name;
    std::function<void(nlohmann::json&)> corrupt;
    std::vector<std::string> expect;  // substrings of the message
  };
  const std::size_t agent = index_of(base, "SwitchesAgent");
  const std::size_t sw = index_of(base, "Switch");
  const std::size_t door = index_of(base, "Door");
  const std::size_t goal = index_of(base, "Goal");
  const std::vector<Case> cases = {
      {"unknown type", [](nlohmann::json& j) { j[2]["type"] = "Lava"; }, {"items[2].type", "unknown item type 'Lava'"}},
      {"type not a string", [](nlohmann::json& j) { j[2]["type"] = 7; }, {"items[2].type", "expected a string"}},
      {"missing type", [](nlohmann::json& j) { j[4].erase("type"); }, {"items[4].type: missing"}},
      {"missing x", [](nlohmann::json& j) { j[5].erase("x"); }, {"items[5].x: missing"}},
      {"missing y", [](nlohmann::json& j) { j[6].erase("y"); }, {"items[6].y: missing"}},
      {"float coordinate", [](nlohmann::json& j) { j[6]["y"] = 1.5; }, {"items[6].y", "expected an integer"}},
      {"x out of bounds", [](nlohmann::json& j) { j[7]["x"] = 10; }, {"items[7].x", "outside the 10x10 map"}},
      {"negative y", [](nlohmann::json& j) { j[8]["y"] = -1; }, {"items[8].y", "outside"}},
      {"item not an object", [](nlohmann::json& j) { j[1] = 3; }, {"items[1]", "expected an object"}},
      {"duplicate agent",
       [&](nlohmann::json& j) { j.push_back(j[agent]); },
       {"items[" + std::to_string(base.size()) + "].type", "second SwitchesAgent",
        "items[" + std::to_string(agent) + "]"}},
      {"duplicate goal", [&](nlohmann::json& j) { j.push_back(j[goal]); }, {"second Goal"}},
      {"missing agent", [&](nlohmann::json& j) { j.erase(agent); }, {"no SwitchesAgent"}},
      {"missing door", [&](nlohmann::json& j) { j.erase(door); }, {"no Door"}},
      {"switch state out of range",
       [&](nlohmann::json& j) { j[sw]["state"] = 2; },
       {"items[" + std::to_string(sw) + "].state", "outside [0, 1]"}},
      {"switch without state",
       [&](nlohmann::json& j) { j[sw].erase("state"); },
       {"items[" + std::to_string(sw) + "].state: missing"}},
      {"door isopen contradicts switch",
       [&](nlohmann::json& j) { j[door]["isopen"] = true; },
       {"items[" + std::to_string(door) + "].isopen", "contradicts the switch"}},
      {"door isopen not a bool",
       [&](nlohmann::json& j) { j[door]["isopen"] = "no"; },
       {"items[" + std::to_string(door) + "].isopen", "expected a boolean"}},
      {"goal id out of range",
       [&](nlohmann::json& j) { j[goal]["goal_id"] = 12; },
       {"items[" + std::to_string(goal) + "].goal_id", "outside [0, 9]"}},
      {"agent speed",
       [&](nlohmann::json& j) { j[agent]["speed"] = 2; },
       {"items[" + std::to_string(agent) + "].speed"}},
      {"agent on a block",
       [&](nlohmann::json& j) {
         j[agent]["x"] = 8;
         j[agent]["y"] = 0;
       },
       {"items[" + std::to_string(agent) + "]", "stands on a Block"}},
  };
  for (const Case& c : cases) {
    nlohmann::json j = base;
    c.corrupt(j);
    const std::string msg = load_error(j);
    EXPECT_FALSE(msg.empty()) << c.name << ": no ParseError";
    for (const std::string& part : c.expect) EXPECT_TRUE(contains(msg, part)) << c.name << ": " << msg;
  }
  EXPECT_TRUE(contains(load_error(nlohmann::json::object()), "expected an array"));
}

TEST(MazeBaseItems, FailedLoadLeavesTheStateUntouched) {
  MazeBaseLightKey env;
  env.load_items(episode_items(0));
  env.step(MazeBaseLightKey::kRight);
  const std::vector<std::int32_t> before = obs_of(env);
  const std::string display = env.display();
  nlohmann::json bad = episode_items(1);
  bad[0]["x"] = 99;
  EXPECT_THROW(env.load_items(bad), envs::ParseError);
  EXPECT_EQ(obs_of(env), before);
  EXPECT_EQ(env.display(), display);
}

TEST(MazeBaseItems, SmallerMapRejectsTraceItemsOutsideIt) {
  MazeBaseLightKey env(MazeBaseOptions().width(8).height(8));
  const std::string msg = [&] {
    try {
      env.load_items(episode_items(0));
    } catch (const envs::ParseError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_TRUE(contains(msg, "outside the 8x8 map")) << msg;
}

}  // namespace
