// `msp bench`: every workload runs in smoke mode and prints one JSON line
// with the anchor fields; bad arguments exit 2. No timing is asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/cli_util.h"

namespace {

using msp_cli_test::run_msp;

nlohmann::json bench_json(const std::string& args) {
  const auto r = run_msp("bench --json --seconds 0.05 --warmup 0 " + args);
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "one line: " << r.out;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(r.out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << args << ": not JSON: " << e.what() << "\n" << r.out;
  }
  return j;
}

void expect_fields(const nlohmann::json& j, const std::string& workload, const std::string& mode, int threads) {
  ASSERT_TRUE(j.is_object()) << j.dump();
  EXPECT_EQ(j.at("workload"), workload);
  EXPECT_EQ(j.at("mode"), mode);
  EXPECT_EQ(j.at("threads"), threads);
  for (const char* k : {"steps_per_s", "ms_per_step", "elapsed_s", "max_rss_mb"}) {
    ASSERT_TRUE(j.contains(k)) << k;
    EXPECT_TRUE(j.at(k).is_number()) << k;
    EXPECT_GT(j.at(k).get<double>(), 0.0) << k;
  }
  ASSERT_TRUE(j.contains("steps"));
  EXPECT_TRUE(j.at("steps").is_number_integer());
  EXPECT_GT(j.at("steps").get<long long>(), 0);
  EXPECT_GE(j.at("cycles").get<long long>(), 1);
  ASSERT_EQ(j.at("worker_steps_per_s").size(), static_cast<std::size_t>(threads));
  // steps_per_s is steps / elapsed_s (rounded to 0.1 in the output).
  const double rate = static_cast<double>(j.at("steps").get<long long>()) / j.at("elapsed_s").get<double>();
  EXPECT_NEAR(j.at("steps_per_s").get<double>(), rate, 1e-3 * rate + 1.0);
}

TEST(BenchCli, EnvWorkloads) {
  for (const char* w : {"env-acrobot", "env-mazebase"}) {
    expect_fields(bench_json(std::string("--workload ") + w), w, "train", 1);
  }
}

TEST(BenchCli, AcrobotTargetTrainAndInfer) {
  for (const char* m : {"train", "infer"}) {
    const auto j = bench_json(std::string("--workload acrobot-target --mode ") + m);
    expect_fields(j, "acrobot-target", m, 1);
  }
}

TEST(BenchCli, MazeTargetTrainAndInfer) {
  for (const char* m : {"train", "infer"}) {
    expect_fields(bench_json(std::string("--workload maze-target --mode ") + m), "maze-target", m, 1);
  }
}

TEST(BenchCli, MazeMemoryTrainAndInfer) {
  for (const char* m : {"train", "infer"}) {
    expect_fields(bench_json(std::string("--workload maze-memory --mode ") + m), "maze-memory", m, 1);
  }
}

// --set changes a trainer workload's config: the learned memory runs; a bad
// key or value, --set on an environment workload, and the window memory in
// infer mode (which has no rollout-only path for it) exit 2.
TEST(BenchCli, SetOverridesTheWorkloadConfig) {
  expect_fields(bench_json("--workload maze-memory --set memory.grad=window --set memory.window=3"), "maze-memory",
                "train", 1);
  // The JSON line records the overrides as the anchors do: sorted, the last of a key winning, numbers as numbers.
  const auto set = bench_json(
      "--workload maze-memory --set memory.window=4 --set memory.grad=window --set "
      "memory.window=3")["set"];
  EXPECT_EQ(set, nlohmann::json::parse(R"({"memory.grad": "window", "memory.window": 3})")) << set.dump();
  EXPECT_EQ(bench_json("--workload env-acrobot")["set"], nlohmann::json::object());
  EXPECT_EQ(run_msp("bench --workload maze-memory --seconds 0.05 --set memory.grad=sideways").code, 2);
  EXPECT_EQ(run_msp("bench --workload maze-memory --seconds 0.05 --set no.such.key=1").code, 2);
  EXPECT_EQ(run_msp("bench --workload maze-memory --seconds 0.05 --set memory.window=0").code, 2);
  EXPECT_EQ(run_msp("bench --workload env-acrobot --seconds 0.05 --set memory.grad=window").code, 2);
  EXPECT_EQ(run_msp("bench --workload maze-memory --mode infer --seconds 0.05 --set memory.grad=window").code, 2);
}

TEST(BenchCli, TwoThreadsReportBothWorkers) {
  expect_fields(bench_json("--workload acrobot-target --threads 2"), "acrobot-target", "train", 2);
}

TEST(BenchCli, ReadableLineWithoutJson) {
  const auto r = run_msp("bench --workload env-acrobot --seconds 0.05 --warmup 0");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("env-acrobot train:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("steps/s"), std::string::npos) << r.out;
}

TEST(BenchCli, BadArgumentsExitTwo) {
  EXPECT_EQ(run_msp("bench --workload no-such-workload --seconds 0.05").code, 2);
  EXPECT_EQ(run_msp("bench --seconds 0.05").code, 2);  // --workload is required
  EXPECT_EQ(run_msp("bench --workload env-acrobot --mode fly").code, 2);
  EXPECT_EQ(run_msp("bench --workload env-acrobot --threads 0").code, 2);
  EXPECT_EQ(run_msp("bench --workload env-acrobot --seconds -1").code, 2);
}

}  // namespace
