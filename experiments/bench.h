#pragma once
/// The benchmark workloads `msp bench` measures: steps per second of the
/// real library code paths (docs/performance.md, "The command"; bench/anchors
/// runs the same workloads in PyTorch and LibTorch).
///
///   experiments::BenchOptions o;
///   o.workload = "maze-target";
///   o.seconds = 2;
///   const experiments::BenchResult r = experiments::run_bench(o);
///   std::cout << experiments::bench_json(r);
///
/// A *step* is one environment step; the rate is steps of whole cycles over
/// measured wall seconds, warm-up cycles excluded. A *cycle* is
///
///   train, acrobot-target / maze-target   one Trainer::run_batch: batch_size
///                                         target episodes + Bob's update;
///   train, maze-memory                    one schedule period: 1 self-play
///                                         batch + target_ratio target batches
///                                         (ratio + 1 run_batch calls), so every
///                                         measurement holds the schedule's mix;
///   infer (trainer workloads)             the same episodes without updates:
///                                         Trainer has no rollout-only mode, so
///                                         this loop drives the Trainer's own
///                                         agents (and memory) through the public
///                                         Agent::act / encode / EpisodicMemory::write
///                                         API on environments from envs::make;
///   env-acrobot / env-mazebase            4096 steps of the concrete class
///                                         (step_fast + observe_fast), random
///                                         actions from a precomputed table,
///                                         reset when an episode ends (caps
///                                         1000 / 50, the paper's target caps);
///                                         the mode has no effect there.
///
/// `threads` runs N independent workers (worker i: seed + i, its own Trainer
/// or environment; worker 0 on the calling thread, the others on
/// std::threads), all starting the clock together after their warm-up; the
/// result is the summed rate over the common wall time. Worker 0 is exactly
/// the single-thread run.

#include <cstdint>
#include <string>
#include <vector>

#include "selfplay/config.h"

namespace experiments {

/// The workload names, in the order `msp bench --help` lists them.
const std::vector<std::string>& bench_workloads();

/// What to measure (the options of `msp bench`).
struct BenchOptions {
  std::string workload;           ///< one of bench_workloads()
  std::string mode = "train";     ///< "train" (rollouts + updates) or "infer" (rollouts only)
  double seconds = 10.0;          ///< minimum measured wall time (whole cycles)
  double warmup = 1.0;            ///< warm-up wall time, whole cycles, at least one
  int threads = 1;                ///< independent workers in parallel
  std::uint64_t seed = 1;         ///< seed of worker 0
  std::vector<std::string> sets;  ///< `key=value` overrides of a trainer workload's config
};

/// One measurement. Besides the anchors' fields it carries the workers'
/// thread CPU time while measured (on a loaded machine wall-clock rates fall
/// with the CPU share a worker gets, the CPU-time rate much less) and the
/// process's peak resident set (getrusage).
struct BenchResult {
  BenchOptions options;
  std::int64_t steps = 0;                  ///< environment steps of the measured cycles, all workers
  std::int64_t cycles = 0;                 ///< measured cycles, all workers
  double wall_s = 0.0;                     ///< the longest worker's measured wall time
  double cpu_s = 0.0;                      ///< the workers' summed thread CPU time while measured
  std::vector<double> worker_steps_per_s;  ///< each worker's own rate
  double max_rss_mb = 0.0;                 ///< peak resident set of the process
  double loadavg_1m = -1.0;                ///< the 1-minute load average at the end, -1 if unknown

  double steps_per_s() const { return wall_s > 0 ? static_cast<double>(steps) / wall_s : 0.0; }
  double ms_per_step() const { return steps > 0 ? wall_s * 1000.0 / static_cast<double>(steps) : 0.0; }
  double steps_per_cpu_s() const { return cpu_s > 0 ? static_cast<double>(steps) / cpu_s : 0.0; }
};

/// The configuration of a trainer workload (acrobot-target, maze-target,
/// maze-memory): the paper's presets with the workload's sizes, `seed`, a
/// target episode budget that never ends, then `sets` applied in order.
/// ConfigFileError for an unknown workload, a bad override or a config
/// that does not validate.
selfplay::Config bench_workload_config(const std::string& workload, std::uint64_t seed,
                                       const std::vector<std::string>& sets);

/// Builds the workers, warms them up and measures. ConfigFileError for an
/// unknown workload or mode, `sets` on an environment workload, threads
/// below 1, or infer mode with memory.grad = window (which does not play
/// through EpisodicMemory::write); a worker's own exception is rethrown.
BenchResult run_bench(const BenchOptions& options);

/// The result as `msp bench --json` prints it: one JSON object and a newline.
std::string bench_json(const BenchResult& result);

/// The result as `msp bench` prints it: one line of text and a newline.
std::string bench_text(const BenchResult& result);

}  // namespace experiments
