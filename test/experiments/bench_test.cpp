// experiments/bench.h: the workloads' configurations, the measurement's
// bookkeeping (whole cycles, one rate per worker, steps over the common wall
// time) and the two printed forms. No timing is asserted: the clock only
// decides how many cycles run, and every check holds for any count.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "experiments/bench.h"
#include "experiments/error.h"
#include "experiments/experiment.h"

namespace {

experiments::BenchOptions quick(const std::string& workload, int threads = 1) {
  experiments::BenchOptions o;
  o.workload = workload;
  o.seconds = 0;  // one measured cycle per worker
  o.warmup = 0;   // one warm-up cycle
  o.threads = threads;
  o.seed = 7;
  return o;
}

TEST(BenchWorkloads, ConfigsAreThePresetsWithTheWorkloadsSizes) {
  const selfplay::Config target = experiments::bench_workload_config("maze-target", 3, {});
  EXPECT_EQ(target.env, "mazebase-lightkey");
  EXPECT_EQ(target.setting, selfplay::Setting::NoSelfPlay);
  EXPECT_EQ(target.batch_size, 256);
  EXPECT_EQ(target.target_max_steps, 50);
  EXPECT_EQ(target.seed, 3u);
  const selfplay::Config acrobot = experiments::bench_workload_config("acrobot-target", 1, {});
  EXPECT_EQ(acrobot.env, "acrobot");
  EXPECT_EQ(acrobot.batch_size, 1);
  EXPECT_EQ(acrobot.features, 10);
  const selfplay::Config memory = experiments::bench_workload_config("maze-memory", 1, {"memory.window=3"});
  EXPECT_EQ(memory.setting, selfplay::Setting::Memory);
  EXPECT_EQ(memory.memory, selfplay::MemoryKind::Lstm);
  EXPECT_EQ(memory.target_ratio, 4);
  EXPECT_EQ(memory.memory_window, 3);
}

// The two workloads of issue 31: the learned memory is maze-memory trained
// through its window; mountaincar-control is the positive control's passing
// label exactly, but for the budgets a bench has no use for.
TEST(BenchWorkloads, TheLearnedMemoryAndTheMountainCarControl) {
  const selfplay::Config fixed = experiments::bench_workload_config("maze-memory", 1, {});
  const selfplay::Config learned = experiments::bench_workload_config("maze-memory-learned", 1, {});
  EXPECT_EQ(learned.memory_grad, selfplay::MemoryGrad::Window);
  EXPECT_NE(fixed.memory_grad, selfplay::MemoryGrad::Window);
  auto fixed_kv = fixed.identity_key_values(), learned_kv = learned.identity_key_values();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < fixed_kv.size(); ++i) differ += fixed_kv[i] != learned_kv[i] ? 1 : 0;
  EXPECT_EQ(differ, 1u);  // memory.grad alone

  const selfplay::Config bench = experiments::bench_workload_config("mountaincar-control", 5, {});
  const experiments::Experiment e =
      experiments::load_experiment(std::string(MSP_SOURCE_DIR) + "/configs/control-mountaincar.toml");
  const selfplay::Config* control = nullptr;
  for (const auto& r : e.runs) {
    if (r.setting == "selfplay-repeat-tight" && r.seed == 5) control = &r.config;
  }
  ASSERT_NE(control, nullptr);
  const auto want = control->identity_key_values(), got = bench.identity_key_values();
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (want[i].first == "target_episodes" || want[i].first == "checkpoint_every") continue;
    EXPECT_EQ(got[i], want[i]) << want[i].first;
  }
}

TEST(BenchWorkloads, BadWorkloadsAndOverridesAreConfigFileErrors) {
  EXPECT_THROW(experiments::bench_workload_config("env-acrobot", 1, {}), experiments::ConfigFileError);
  EXPECT_THROW(experiments::bench_workload_config("maze-target", 1, {"memory.grad=sideways"}),
               experiments::ConfigFileError);
  auto o = quick("env-mazebase");
  o.sets = {"seed=2"};
  EXPECT_THROW(experiments::run_bench(o), experiments::ConfigFileError);
  o = quick("maze-memory");
  o.mode = "infer";
  o.sets = {"memory.grad=window"};
  EXPECT_THROW(experiments::run_bench(o), experiments::ConfigFileError);
  EXPECT_THROW(experiments::run_bench(quick("maze-sideways")), experiments::ConfigFileError);
  EXPECT_THROW(experiments::run_bench(quick("env-mazebase", 0)), experiments::ConfigFileError);
  o = quick("env-mazebase");
  o.mode = "sideways";
  EXPECT_THROW(experiments::run_bench(o), experiments::ConfigFileError);
}

// An environment workload's cycle is 4096 steps, so the steps are whole
// cycles of every worker, and there is one rate per worker.
TEST(BenchRun, CountsWholeCyclesOfEveryWorker) {
  const experiments::BenchResult r = experiments::run_bench(quick("env-mazebase", 2));
  EXPECT_GE(r.cycles, 2);
  EXPECT_EQ(r.steps, r.cycles * 4096);
  ASSERT_EQ(r.worker_steps_per_s.size(), 2u);
  for (const double w : r.worker_steps_per_s) EXPECT_GT(w, 0.0);
  EXPECT_GT(r.wall_s, 0.0);
  EXPECT_DOUBLE_EQ(r.steps_per_s(), static_cast<double>(r.steps) / r.wall_s);
  EXPECT_GT(r.max_rss_mb, 0.0);
  EXPECT_EQ(r.options.threads, 2);
}

// A trainer workload's cycle is one run_batch: batch_size target episodes of
// at most target_max_steps steps each.
TEST(BenchRun, ATrainerCycleIsOneBatch) {
  auto o = quick("acrobot-target");
  o.sets = {"batch_size=2", "target_max_steps=5"};
  const experiments::BenchResult r = experiments::run_bench(o);
  EXPECT_GE(r.cycles, 1);
  EXPECT_GT(r.steps, 0);
  EXPECT_LE(r.steps, r.cycles * 2 * 5);
}

experiments::BenchResult made_up_result() {
  experiments::BenchResult r;
  r.options = quick("env-acrobot", 2);
  r.options.warmup = 0.5;
  r.steps = 8192;
  r.cycles = 2;
  r.wall_s = 0.5;
  r.cpu_s = 0.25;
  r.worker_steps_per_s = {8192.0, 8192.25};
  r.max_rss_mb = 12.34;
  r.loadavg_1m = 1.5;
  return r;
}

TEST(BenchPrint, JsonCarriesTheAnchorFields) {
  const std::string line = experiments::bench_json(made_up_result());
  EXPECT_EQ(line,
            "{\"workload\":\"env-acrobot\",\"mode\":\"train\",\"steps_per_s\":16384.0,\"ms_per_step\":"
            "0.0610351562,\"steps\":8192,\"cycles\":2,\"elapsed_s\":0.5000,\"threads\":2,\"seed\":7,"
            "\"warmup_s\":0.5,\"worker_steps_per_s\":[8192.0,8192.2],\"cpu_s\":0.2500,\"steps_per_cpu_s\":32768.0,"
            "\"max_rss_mb\":12.3,\"loadavg_1m\":1.50,\"set\":{}}\n");
  const nlohmann::json j = nlohmann::json::parse(line);
  EXPECT_EQ(j.at("worker_steps_per_s").size(), 2u);
  // Overrides as the anchors record them; a value that is not a number or a boolean stays text.
  experiments::BenchResult r = made_up_result();
  r.options.sets = {"memory.grad=window", "batch_size=16", "log.format=zstd", "batch_size=8", "x=true"};
  EXPECT_EQ(nlohmann::json::parse(experiments::bench_json(r)).at("set"),
            nlohmann::json::parse(R"({"batch_size": 8, "log.format": "zstd", "memory.grad": "window", "x": true})"));
}

TEST(BenchPrint, TextIsOneLine) {
  EXPECT_EQ(experiments::bench_text(made_up_result()),
            "env-acrobot train: 16384 steps/s (61.035 us/step), 8192 steps in 2 cycles, 0.50 s, 2 threads, "
            "max RSS 12.3 MB\n");
}

}  // namespace
