// The explicit environment registry.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

#include "envs/mountaincar.h"
#include "envs/registry.h"

namespace {

TEST(Registry, HasTheBuiltinsSortedWithDescriptions) {
  const std::vector<std::string> names = envs::names();
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  for (const char* n : {"acrobot", "cartpole", "mountaincar"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    EXPECT_FALSE(envs::description(n).empty()) << n;
  }
}

TEST(Registry, MakeBuildsTheNamedEnvironmentWithOptions) {
  auto acrobot = envs::make("acrobot");
  EXPECT_EQ(acrobot->info().name, "acrobot");
  EXPECT_EQ(acrobot->num_actions(), 3);
  EXPECT_EQ(acrobot->info().obs_dim, 6);
  EXPECT_EQ(acrobot->info().max_steps, 500);
  auto cartpole = envs::make("cartpole", envs::EnvOptions{{"max_steps", "1000"}});
  EXPECT_EQ(cartpole->info().name, "cartpole");
  EXPECT_EQ(cartpole->num_actions(), 2);
  EXPECT_EQ(cartpole->info().max_steps, 1000);
  auto mountaincar = envs::make("mountaincar");
  EXPECT_EQ(mountaincar->action_names(), (std::vector<std::string>{"push left", "no push", "push right"}));
}

TEST(Registry, UnknownNamesListTheKnownOnes) {
  try {
    envs::make("acrobat");
    FAIL() << "no exception";
  } catch (const envs::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("acrobat"), std::string::npos) << msg;
    EXPECT_NE(msg.find("acrobot"), std::string::npos) << msg;
    EXPECT_NE(msg.find("mountaincar"), std::string::npos) << msg;
  }
  EXPECT_THROW(envs::description("acrobat"), envs::Error);
}

TEST(Registry, BadOptionsAreInvalidOption) {
  EXPECT_THROW(envs::make("acrobot", envs::EnvOptions{{"max_step", "5"}}), envs::InvalidOption);
  EXPECT_THROW(envs::make("cartpole", envs::EnvOptions{{"max_steps", "-5"}}), envs::InvalidOption);
}

TEST(Registry, RegisterEnvAddsANameAndRejectsDuplicates) {
  // A fresh name per run, so --gtest_repeat works on the process-wide registry.
  static int round = 0;
  const std::string name = "registry-test-mountaincar-" + std::to_string(round++);
  envs::register_env(name, "MountainCar under another name",
                     [](const envs::EnvOptions& o) { return std::make_unique<envs::MountainCar>(o); });
  const auto names = envs::names();
  EXPECT_NE(std::find(names.begin(), names.end(), name), names.end());
  EXPECT_EQ(envs::description(name), "MountainCar under another name");
  EXPECT_EQ(envs::make(name)->num_actions(), 3);
  EXPECT_THROW(envs::register_env(name, "again",
                                  [](const envs::EnvOptions& o) { return std::make_unique<envs::MountainCar>(o); }),
               envs::Error);
  // A built-in name can never be taken over.
  EXPECT_THROW(envs::register_env("acrobot", "impostor",
                                  [](const envs::EnvOptions& o) { return std::make_unique<envs::MountainCar>(o); }),
               envs::Error);
  EXPECT_THROW(
      envs::register_env("", "empty", [](const envs::EnvOptions& o) { return std::make_unique<envs::MountainCar>(o); }),
      envs::Error);
  EXPECT_THROW(envs::register_env("registry-test-null", "no factory", envs::EnvFactory()), envs::Error);
}

TEST(Registry, BuiltinRegistrationIsIdempotentAndThreadSafe) {
  envs::register_builtin_envs();
  envs::register_builtin_envs();
  std::vector<std::thread> threads;
  std::vector<std::size_t> counts(4, 0);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    threads.emplace_back([i, &counts] {
      for (int k = 0; k < 50; ++k) {
        envs::register_builtin_envs();
        counts[i] = envs::names().size();
        envs::make("cartpole");
      }
    });
  }
  for (auto& t : threads) t.join();
  for (std::size_t c : counts) EXPECT_EQ(c, envs::names().size());
  const auto names = envs::names();
  EXPECT_EQ(std::count(names.begin(), names.end(), "acrobot"), 1);
}

}  // namespace
