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
