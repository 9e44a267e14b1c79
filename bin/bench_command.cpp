// `msp bench`: steps per second of the real library code paths. The
// workloads, their cycles and the measurement are experiments/bench.h's
// (docs/performance.md, "The command"); this file parses the options and
// prints the result.
#include <iostream>
#include <memory>
#include <string>

#include "bin/commands.h"
#include "experiments/bench.h"

namespace msp_cli {

namespace {

struct BenchArgs {
  experiments::BenchOptions options;
  bool json = false;
};

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  experiments::BenchOptions& o = args->options;
  auto* cmd = app.add_subcommand("bench", "Measure steps per second of a training or environment workload");
  cmd->add_option(
         "--workload,-w", o.workload,
         "acrobot-target | maze-target | maze-memory | maze-memory-learned | mountaincar-control | env-acrobot | "
         "env-mazebase")
      ->required()
      ->check(CLI::IsMember(experiments::bench_workloads()));
  cmd->add_option("--mode", o.mode, "train (rollouts + updates) or infer (rollouts only)")
      ->check(CLI::IsMember({"train", "infer"}))
      ->capture_default_str();
  cmd->add_option("--seconds", o.seconds, "Minimum measured wall time (whole cycles)")
      ->check(finite_number())
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--warmup", o.warmup, "Warm-up wall time, whole cycles, at least one (not measured)")
      ->check(finite_number())
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "Independent workers in parallel (worker i uses seed + i)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed of worker 0")->check(non_negative_integer())->capture_default_str();
  cmd->add_flag("--json", args->json, "Print one JSON line");
  cmd->add_option("--set,-s", o.sets,
                  "Override one key of a trainer workload's config, e.g. --set memory.grad=window (repeatable)");
  cmd->callback([args] {
    const experiments::BenchResult r = experiments::run_bench(args->options);
    std::cout << (args->json ? experiments::bench_json(r) : experiments::bench_text(r));
    std::cout.flush();
  });
}

}  // namespace msp_cli
