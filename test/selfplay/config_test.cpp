// selfplay::Config: validation, and the key/value table that files and the
// command line use.
#include <gtest/gtest.h>

#include "selfplay/config.h"

namespace {

TEST(Config, DefaultsAreValid) { EXPECT_NO_THROW(selfplay::Config{}.validate()); }

TEST(Config, KeyValuesRoundTrip) {
  selfplay::Config a;
  a.seed = 42;
  a.gamma = 0.95;
  a.memory = selfplay::MemoryKind::LastK;
  a.bob_optim.lr = 3e-4;
  a.env_options = "width=8;height=8";
  selfplay::Config b;
  for (const auto& [k, v] : a.to_key_values()) b.set(k, v);
  EXPECT_EQ(a.to_key_values(), b.to_key_values());
  EXPECT_EQ(b.seed, 42u);
  EXPECT_DOUBLE_EQ(b.bob_optim.lr, 3e-4);
  EXPECT_EQ(b.memory, selfplay::MemoryKind::LastK);
  EXPECT_EQ(selfplay::Config::keys().size(), a.to_key_values().size());
}

TEST(Config, SetRejectsBadInputNamingTheKey) {
  selfplay::Config c;
  try {
    c.set("loss.gammma", "0.9");
    FAIL() << "unknown key accepted";
  } catch (const selfplay::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("loss.gammma"), std::string::npos);
  }
  EXPECT_THROW(c.set("batch_size", "12x"), selfplay::ConfigError);
  EXPECT_THROW(c.set("batch_size", "1.5"), selfplay::ConfigError);
  EXPECT_THROW(c.set("loss.gamma", "nan"), selfplay::ConfigError);
  try {
    c.set("memory.kind", "gru");
    FAIL();
  } catch (const selfplay::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("memory.kind"), std::string::npos);
    EXPECT_NE(m.find("last-k"), std::string::npos) << "allowed values should be listed: " << m;
  }
}

TEST(Config, ValidateNamesTheField) {
  auto message = [](selfplay::Config c) {
    try {
      c.validate();
    } catch (const selfplay::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  selfplay::Config c;
  c.gamma = 1.5;
  EXPECT_EQ(message(c).rfind("loss.gamma", 0), 0u) << message(c);
  c = {};
  c.batch_size = 0;
  EXPECT_EQ(message(c).rfind("batch_size", 0), 0u);
  c = {};
  c.memory = selfplay::MemoryKind::None;
  EXPECT_EQ(message(c).rfind("memory.kind", 0), 0u);
  c.setting = selfplay::Setting::SelfPlay;
  EXPECT_EQ(message(c), "(accepted)");
  c = {};
  c.bob_optim.lr = -1;
  EXPECT_EQ(message(c).rfind("bob.optim.lr", 0), 0u);
}

}  // namespace

// ---------------------------------------------------------------------------
// Environment defaults (Note [environment defaults] in selfplay/config.cpp)

namespace env_defaults_test {

using selfplay::Config;
using selfplay::resolve_config;

struct Expected {
  const char* env;
  int cap, batch, features, t_max, ratio;
  double threshold;
};

TEST(EnvDefaults, EachEnvironmentGetsItsOwnValues) {
  const Expected table[] = {
      {"mazebase-lightkey", 50, 256, 50, 80, 4, 0.1},
      {"acrobot", 1000, 1, 10, 2000, 100, 0.1},
      {"cartpole", 500, 1, 10, 1000, 100, 0.1},
      {"mountaincar", 200, 1, 10, 400, 100, 0.2},
  };
  for (const Expected& e : table) {
    const Config c = resolve_config({{"env", e.env}});
    EXPECT_EQ(c.target_max_steps, e.cap) << e.env;
    EXPECT_EQ(c.batch_size, e.batch) << e.env;
    EXPECT_EQ(c.features, e.features) << e.env;
    EXPECT_EQ(c.t_max, e.t_max) << e.env;
    EXPECT_EQ(c.target_ratio, e.ratio) << e.env;
    EXPECT_DOUBLE_EQ(c.success_threshold, e.threshold) << e.env;
    EXPECT_NO_THROW(c.validate()) << e.env;
    for (const std::string& k : selfplay::env_default_keys()) {
      EXPECT_EQ(c.origins.at(k), std::string("env default (") + e.env + ")") << e.env << " " << k;
    }
    // The optimiser, the losses and the rest of the schedule are the preset's
    // whatever the environment.
    EXPECT_DOUBLE_EQ(c.gamma, 0.99) << e.env;
    EXPECT_EQ(c.origins.at("loss.gamma"), "preset paper") << e.env;
    EXPECT_DOUBLE_EQ(c.alice_optim.lr, 1e-3) << e.env;
    EXPECT_DOUBLE_EQ(c.mixed_target_prob, 0.2) << e.env;
    EXPECT_EQ(c.origins.count("alice.optim.lr"), 0u) << e.env;  // the built-in default
  }
  // MountainCar's and CartPole's caps are gym's own (their TimeLimit).
  EXPECT_EQ(resolve_config({{"env", "mountaincar"}}).target_max_steps, 200);
  EXPECT_EQ(resolve_config({{"env", "cartpole"}}).target_max_steps, 500);
  // No env: MazeBase's, the built-in values.
  EXPECT_EQ(resolve_config({}).to_key_values(), Config{}.to_key_values());
  // The table names every environment it has values for.
  EXPECT_EQ(selfplay::env_default_names(),
            (std::vector<std::string>{"acrobot", "cartpole", "mazebase-lightkey", "mountaincar"}));
}

TEST(EnvDefaults, OverrideOrderIsEnvPresetFileSet) {
  // env < preset: reference-code's own Acrobot width replaces the env's 10.
  Config c = resolve_config({{"env", "acrobot"}, {"preset", "reference-code"}});
  EXPECT_EQ(c.features, 128);
  EXPECT_EQ(c.origins.at("network.features"), "preset reference-code");
  EXPECT_EQ(c.batch_size, 1);  // the preset is not about batch sizes
  EXPECT_EQ(c.origins.at("batch_size"), "env default (acrobot)");
  // preset < file < --set, whatever the order the keys are written in.
  c = resolve_config({{"network.features", "20"},
                      {"batch_size", "4"},
                      {"preset", "reference-code"},
                      {"env", "acrobot"},
                      {"network.features", "30"}},
                     {"file a.toml", "file a.toml", "file a.toml", "file a.toml", "--set"});
  EXPECT_EQ(c.features, 30);
  EXPECT_EQ(c.origins.at("network.features"), "--set");
  EXPECT_EQ(c.batch_size, 4);
  EXPECT_EQ(c.origins.at("batch_size"), "file a.toml");
  EXPECT_EQ(c.origins.at("env"), "file a.toml");
  EXPECT_EQ(c.origins.at("preset"), "file a.toml");
  EXPECT_EQ(c.target_max_steps, 1000);
  EXPECT_EQ(c.origins.at("target_max_steps"), "env default (acrobot)");
  EXPECT_DOUBLE_EQ(c.gamma, 0.1);
  EXPECT_EQ(c.origins.at("loss.gamma"), "preset reference-code");
  // Without labels the explicit keys say so.
  EXPECT_EQ(resolve_config({{"seed", "3"}}).origins.at("seed"), "explicit");
  EXPECT_THROW(resolve_config({{"seed", "3"}}, {"a", "b"}), selfplay::ConfigError);
}

TEST(EnvDefaults, APresetSetsOnlyWhatItIsAbout) {
  // The paper preset keeps every environment's width (it used to reset it to
  // 50), and undoes reference-code's 128 back to the env's 10.
  for (const char* env : {"acrobot", "cartpole", "mountaincar"}) {
    EXPECT_EQ(resolve_config({{"env", env}, {"preset", "paper"}}).features, 10) << env;
    EXPECT_EQ(resolve_config({{"env", env}, {"preset", "reference-code"}}).batch_size, 1) << env;
  }
  Config c = resolve_config({{"env", "acrobot"}, {"preset", "reference-code"}});
  selfplay::apply_preset(c, selfplay::Preset::Paper);
  EXPECT_EQ(c.features, 10);
  EXPECT_EQ(c.to_key_values(), resolve_config({{"env", "acrobot"}}).to_key_values());
  // An explicit key keeps its value under a later env name.
  c = resolve_config({{"target_max_steps", "50"}, {"env", "mountaincar"}});
  EXPECT_EQ(c.target_max_steps, 50);
}

}  // namespace env_defaults_test
