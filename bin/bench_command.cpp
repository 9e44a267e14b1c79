// `msp bench`: steps per second of the real library code paths.
//
// Definitions (docs/performance.md, "The command"; bench/anchors runs the same
// workloads in PyTorch and LibTorch):
// a *step* is one environment step; `steps_per_s` = steps of whole cycles /
// measured wall seconds; warm-up cycles are excluded. A *cycle* here is
//
//   train, acrobot-target / maze-target   one Trainer::run_batch: batch_size
//                                         target episodes + Bob's update;
//   train, maze-memory                    one schedule period: 1 self-play
//                                         batch + target_ratio target batches
//                                         (ratio + 1 run_batch calls), so every
//                                         measurement holds the schedule's mix;
//   infer (trainer workloads)             the same episodes without updates:
//                                         Trainer has no rollout-only mode, so
//                                         this loop drives the Trainer's own
//                                         agents (and memory) through the public
//                                         Agent::act / encode / EpisodicMemory::write
//                                         API on environments from envs::make;
//   env-acrobot / env-mazebase            4096 steps of the concrete class
//                                         (step_fast + observe_fast), random
//                                         actions from a precomputed table,
//                                         reset when an episode ends (caps
//                                         1000 / 50, the paper's target caps);
//                                         --mode has no effect there.
//
// --threads N runs N independent workers (worker i: seed + i, its own Trainer
// or environment; worker 0 on the main thread, the others on std::threads),
// all starting the clock together after their warm-up, and reports the summed
// rate over the common wall time. Worker 0 is exactly the single-thread run.
//
// Besides the anchors' fields the JSON line carries `cpu_s` (the workers'
// thread CPU time while measured) and `steps_per_cpu_s`: on a loaded machine
// wall-clock rates fall with the CPU share a worker gets, the CPU-time rate
// much less. `max_rss_mb` is the process's peak resident set (getrusage).
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <barrier>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <functional>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>

#include "bin/commands.h"
#include "envs/acrobot.h"
#include "envs/env.h"
#include "envs/mazebase_lightkey.h"
#include "envs/random.h"
#include "envs/registry.h"
#include "experiments/config_file.h"
#include "selfplay/agent.h"
#include "selfplay/config.h"
#include "selfplay/memory.h"
#include "selfplay/records.h"
#include "selfplay/trainer.h"

namespace msp_cli {

namespace {

using Clock = std::chrono::steady_clock;

const std::vector<std::string> kWorkloads = {"acrobot-target", "maze-target", "maze-memory", "env-acrobot",
                                             "env-mazebase"};

struct BenchArgs {
  std::string workload;
  std::string mode = "train";
  double seconds = 10.0;
  double warmup = 1.0;
  int threads = 1;
  std::uint64_t seed = 1;
  bool json = false;
  std::vector<std::string> sets;  ///< --set key=value on a trainer workload's config
};

/// The configuration of a trainer workload (the paper's presets otherwise).
selfplay::Config workload_config(const std::string& workload, std::uint64_t seed,
                                 const std::vector<std::string>& sets) {
  selfplay::Config c;  // defaults: the paper preset (MazeBase, memory, F=50, batch 256, t_max 80, ratio 4)
  c.seed = seed;
  c.target_episodes = std::int64_t{1} << 60;  // never finishes; the bench stops it
  if (workload == "acrobot-target") {
    c.env = "acrobot";
    c.setting = selfplay::Setting::NoSelfPlay;
    c.features = 10;
    c.batch_size = 1;
    c.target_max_steps = 1000;
  } else if (workload == "maze-target") {
    c.env = "mazebase-lightkey";
    c.setting = selfplay::Setting::NoSelfPlay;
    c.features = 50;
    c.batch_size = 256;
    c.target_max_steps = 50;
  } else {  // maze-memory
    c.env = "mazebase-lightkey";
    c.setting = selfplay::Setting::Memory;
    c.memory = selfplay::MemoryKind::Lstm;
    c.schedule = selfplay::Schedule::Alternate;
    c.features = 50;
    c.t_max = 80;
    c.batch_size = 256;
    c.target_ratio = 4;
    c.target_max_steps = 50;
  }
  for (const auto& s : sets) experiments::apply_override(s, c);
  try {
    c.validate();
  } catch (const selfplay::ConfigError& e) {
    throw experiments::ConfigFileError(e.what());
  }
  return c;
}

/// One worker: `cycle()` runs one whole cycle and returns its environment steps.
class Worker {
 public:
  virtual ~Worker() = default;
  virtual std::int64_t cycle() = 0;
};

// --- trainer workloads, train mode -------------------------------------------

class TrainWorker final : public Worker {
 public:
  explicit TrainWorker(const selfplay::Config& c) : trainer_(c) {
    batches_per_cycle_ = c.selfplay_enabled() && c.schedule == selfplay::Schedule::Alternate ? c.target_ratio + 1 : 1;
  }
  std::int64_t cycle() override {
    const std::int64_t before = trainer_.progress().env_steps;
    for (int i = 0; i < batches_per_cycle_; ++i) trainer_.run_batch(observer_);
    return trainer_.progress().env_steps - before;
  }

 private:
  selfplay::Trainer trainer_;
  selfplay::Observer observer_;  // records are dropped
  int batches_per_cycle_ = 1;
};

// --- trainer workloads, infer mode -------------------------------------------

/// The Trainer's episodes without buffers or updates (see the file comment).
class InferWorker final : public Worker {
 public:
  explicit InferWorker(const selfplay::Config& c)
      : config_(c), trainer_(c), env_rng_(c.seed), rng_(c.seed ^ 0x9e3779b97f4a7c15ULL) {
    env_ = envs::make(c.env, envs::EnvOptions{{"max_steps", "0"}});
    obs_ = env_->make_observation();
    s0_ = env_->make_observation();
    sT_ = env_->make_observation();
    encoding_.assign(static_cast<std::size_t>(c.features), 0.0f);
  }
  std::int64_t cycle() override {
    std::int64_t steps = 0;
    const int B = config_.batch_size;
    if (config_.selfplay_enabled()) {
      for (int i = 0; i < B; ++i) steps += selfplay_episode();
      for (int i = 0; i < config_.target_ratio * B; ++i) steps += target_episode();
    } else {
      for (int i = 0; i < B; ++i) steps += target_episode();
    }
    return steps;
  }

 private:
  std::int64_t target_episode() {
    selfplay::Agent<float>& bob = trainer_.bob();
    env_->reset(env_rng_);
    env_->observe(obs_);
    int steps = 0;
    while (steps < config_.target_max_steps && !env_->done()) {
      const int a = bob.act(obs_, nullptr, nullptr, rng_);
      const envs::StepResult r = env_->step(a);
      ++steps;
      env_->observe(obs_);
      if (r.done()) break;
    }
    return steps;
  }

  // Repeat mode on a sparse environment (maze-memory), as Trainer::selfplay_episode.
  std::int64_t selfplay_episode() {
    selfplay::Agent<float>& alice = trainer_.alice();
    selfplay::Agent<float>& bob = trainer_.bob();
    selfplay::EpisodicMemory<float>& memory = trainer_.memory();
    const int t_max = config_.t_max;
    const int stop = alice.spec().num_actions - 1;
    env_->reset(env_rng_);
    env_->observe(s0_);
    const envs::Snapshot start = env_->snapshot();
    const float* summary = memory.enabled() ? memory.summary() : nullptr;
    std::int64_t steps = 0;
    int tA = 0;
    env_->observe(obs_);
    while (tA < t_max) {
      const int a = alice.act(obs_, &s0_, summary, rng_);
      ++tA;
      if (a == stop) break;
      env_->step(a);
      ++steps;
      env_->observe(obs_);
    }
    sT_ = obs_;
    env_->restore(start);
    env_->observe(obs_);
    int tB = 0;
    while (!envs::equal(obs_, sT_) && tA + tB < t_max) {
      const int a = bob.act(obs_, &sT_, nullptr, rng_);
      ++tB;
      env_->step(a);
      ++steps;
      env_->observe(obs_);
    }
    if (memory.enabled()) {
      alice.encode(s0_, sT_, encoding_.data());
      memory.write(encoding_.data());
    }
    return steps;
  }

  selfplay::Config config_;
  selfplay::Trainer trainer_;  // only for its agents and memory, built exactly as a run builds them
  std::unique_ptr<envs::Env> env_;
  envs::Rng env_rng_;
  std::mt19937_64 rng_;
  envs::Observation obs_, s0_, sT_;
  std::vector<float> encoding_;
};

// --- environment-only workloads --------------------------------------------------

constexpr int kEnvCycle = 4096;

template <int kNumActions>
std::vector<int> random_actions(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, kNumActions - 1);
  std::vector<int> a(kEnvCycle);
  for (int& x : a) x = pick(rng);
  return a;
}

class AcrobotWorker final : public Worker {
 public:
  explicit AcrobotWorker(std::uint64_t seed)
      : env_(envs::EnvOptions{{"max_steps", "1000"}}),
        rng_(seed),
        actions_(random_actions<envs::Acrobot::kNumActions>(seed)) {
    env_.reset(rng_);
  }
  std::int64_t cycle() override {
    for (int i = 0; i < kEnvCycle; ++i) {
      const envs::StepResult r = env_.step_fast(actions_[static_cast<std::size_t>(i)]);
      env_.observe_fast(obs_.data());
      checksum_ += obs_[0];
      if (r.done()) env_.reset(rng_);
    }
    return kEnvCycle;
  }
  double checksum() const { return checksum_; }

 private:
  envs::Acrobot env_;
  envs::Rng rng_;
  std::vector<int> actions_;
  std::array<double, envs::Acrobot::kObsDim> obs_{};
  double checksum_ = 0.0;  // keeps the observation live
};

class MazeWorker final : public Worker {
 public:
  explicit MazeWorker(std::uint64_t seed)
      : env_(envs::MazeBaseOptions().max_steps(50)),
        rng_(seed),
        actions_(random_actions<envs::MazeBaseLightKey::kNumActions>(seed)) {
    env_.reset(rng_);
    obs_.assign(static_cast<std::size_t>(env_.info().max_obs_nnz), 0);
  }
  std::int64_t cycle() override {
    for (int i = 0; i < kEnvCycle; ++i) {
      const envs::StepResult r = env_.step_fast(actions_[static_cast<std::size_t>(i)]);
      const int n = env_.observe_fast(obs_.data());
      checksum_ += n + obs_[0];
      if (r.done()) env_.reset(rng_);
    }
    return kEnvCycle;
  }

 private:
  envs::MazeBaseLightKey env_;
  envs::Rng rng_;
  std::vector<int> actions_;
  std::vector<std::int32_t> obs_;
  std::int64_t checksum_ = 0;
};

std::unique_ptr<Worker> make_worker(const BenchArgs& a, std::uint64_t seed) {
  if (a.workload.rfind("env-", 0) == 0 && !a.sets.empty()) {
    throw experiments::ConfigFileError("bench: --set applies to the trainer workloads, not " + a.workload);
  }
  if (a.workload == "env-acrobot") return std::make_unique<AcrobotWorker>(seed);
  if (a.workload == "env-mazebase") return std::make_unique<MazeWorker>(seed);
  const selfplay::Config c = workload_config(a.workload, seed, a.sets);
  if (a.mode == "infer") {
    if (c.memory_grad == selfplay::MemoryGrad::Window) {
      throw experiments::ConfigFileError(
          "bench: --mode infer plays the rollout through EpisodicMemory::write, which "
          "memory.grad = window does not use; measure it with --mode train");
    }
    return std::make_unique<InferWorker>(c);
  }
  return std::make_unique<TrainWorker>(c);
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct WorkerResult {
  std::int64_t steps = 0;
  std::int64_t cycles = 0;
  double elapsed_s = 0.0;
  double cpu_s = 0.0;  ///< this worker thread's CPU time while measured
  Clock::time_point end;
};

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void run_bench(const BenchArgs& a) {
  const int n = a.threads;
  std::vector<WorkerResult> results(static_cast<std::size_t>(n));
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
  Clock::time_point start;
  // Every worker built and warmed up -> the clock starts (the completion runs
  // once, before any worker is released).
  auto start_clock = [&start]() noexcept { start = Clock::now(); };
  std::barrier ready(n, start_clock);

  auto body = [&](int i) {
    WorkerResult& r = results[static_cast<std::size_t>(i)];
    std::unique_ptr<Worker> w;
    try {
      w = make_worker(a, a.seed + static_cast<std::uint64_t>(i));
      // Warm-up: whole cycles, at least one, for at least --warmup seconds.
      const Clock::time_point w0 = Clock::now();
      do {
        w->cycle();
      } while (seconds_since(w0) < a.warmup);
    } catch (...) {
      errors[static_cast<std::size_t>(i)] = std::current_exception();
      w.reset();
    }
    ready.arrive_and_wait();
    if (!w) return;
    try {
      const double cpu0 = thread_cpu_seconds();
      do {
        r.steps += w->cycle();
        ++r.cycles;
      } while (seconds_since(start) < a.seconds);
      r.end = Clock::now();
      r.elapsed_s = std::chrono::duration<double>(r.end - start).count();
      r.cpu_s = thread_cpu_seconds() - cpu0;
    } catch (...) {
      errors[static_cast<std::size_t>(i)] = std::current_exception();
    }
  };

  // Worker 0 runs on the main thread, as `msp train` runs its Trainer: glibc
  // serves the main thread from the main arena (brk) and other threads from
  // mmap'ed arenas, whose trimming (madvise) costs differently.
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(n - 1));
  for (int i = 1; i < n; ++i) pool.emplace_back(body, i);
  body(0);
  for (auto& t : pool) t.join();
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }

  std::int64_t steps = 0, cycles = 0;
  double wall = 0.0, cpu = 0.0;
  std::vector<double> per_worker;
  for (const auto& r : results) {
    steps += r.steps;
    cycles += r.cycles;
    wall = std::max(wall, r.elapsed_s);
    cpu += r.cpu_s;
    per_worker.push_back(r.elapsed_s > 0 ? static_cast<double>(r.steps) / r.elapsed_s : 0.0);
  }
  const double rate = wall > 0 ? static_cast<double>(steps) / wall : 0.0;
  const double ms_per_step = steps > 0 ? wall * 1000.0 / static_cast<double>(steps) : 0.0;
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double max_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;  // Linux: KiB
  double load[1] = {0.0};
  if (getloadavg(load, 1) != 1) load[0] = -1.0;

  if (a.json) {
    std::string workers = "[";
    for (std::size_t i = 0; i < per_worker.size(); ++i) {
      workers += (i ? "," : "") + fmt::format("{:.1f}", per_worker[i]);
    }
    workers += "]";
    fmt::print(
        "{{\"workload\":\"{}\",\"mode\":\"{}\",\"steps_per_s\":{:.1f},\"ms_per_step\":{:.9g},\"steps\":{},"
        "\"cycles\":{},\"elapsed_s\":{:.4f},\"threads\":{},\"seed\":{},\"warmup_s\":{:g},"
        "\"worker_steps_per_s\":{},\"cpu_s\":{:.4f},\"steps_per_cpu_s\":{:.1f},\"max_rss_mb\":{:.1f},"
        "\"loadavg_1m\":{:.2f}}}\n",
        a.workload, a.mode, rate, ms_per_step, steps, cycles, wall, n, a.seed, a.warmup, workers, cpu,
        cpu > 0 ? static_cast<double>(steps) / cpu : 0.0, max_rss_mb, load[0]);
  } else {
    fmt::print(
        "{} {}: {:.0f} steps/s ({:.3f} us/step), {} steps in {} cycles, {:.2f} s, {} thread{}, "
        "max RSS {:.1f} MB\n",
        a.workload, a.mode, rate, ms_per_step * 1000.0, steps, cycles, wall, n, n == 1 ? "" : "s", max_rss_mb);
  }
  std::cout.flush();
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "Measure steps per second of a training or environment workload");
  cmd->add_option("--workload,-w", args->workload,
                  "acrobot-target | maze-target | maze-memory | env-acrobot | env-mazebase")
      ->required()
      ->check(CLI::IsMember(kWorkloads));
  cmd->add_option("--mode", args->mode, "train (rollouts + updates) or infer (rollouts only)")
      ->check(CLI::IsMember({"train", "infer"}))
      ->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "Minimum measured wall time (whole cycles)")
      ->check(finite_number())
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "Warm-up wall time, whole cycles, at least one (not measured)")
      ->check(finite_number())
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Independent workers in parallel (worker i uses seed + i)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed of worker 0")->check(non_negative_integer())->capture_default_str();
  cmd->add_flag("--json", args->json, "Print one JSON line");
  cmd->add_option("--set,-s", args->sets,
                  "Override one key of a trainer workload's config, e.g. --set memory.grad=window (repeatable)");
  cmd->callback([args] { run_bench(*args); });
}

}  // namespace msp_cli
