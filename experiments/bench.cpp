// experiments/bench.h: the benchmark workloads and their measurement.
#include "experiments/bench.h"

#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <barrier>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "envs/acrobot.h"
#include "envs/env.h"
#include "envs/mazebase_lightkey.h"
#include "envs/random.h"
#include "envs/registry.h"
#include "experiments/config_file.h"
#include "experiments/error.h"
#include "selfplay/agent.h"
#include "selfplay/memory.h"
#include "selfplay/records.h"
#include "selfplay/trainer.h"

namespace experiments {

const std::vector<std::string>& bench_workloads() {
  static const std::vector<std::string> names = {"acrobot-target",      "maze-target",         "maze-memory",
                                                 "maze-memory-learned", "mountaincar-control", "env-acrobot",
                                                 "env-mazebase"};
  return names;
}

selfplay::Config bench_workload_config(const std::string& workload, std::uint64_t seed,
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
  } else if (workload == "mountaincar-control") {
    // The positive control's passing label (configs/control-mountaincar.toml, selfplay-repeat-tight),
    // resolved as a config file is, so that MountainCar's environment defaults apply.
    std::vector<Assignment> a;
    for (const auto& [k, v] :
         std::vector<std::pair<std::string, std::string>>{{"env", "mountaincar"},
                                                          {"target_max_steps", "500"},
                                                          {"target.env_options", "reward=sparse"},
                                                          {"setting", "selfplay"},
                                                          {"selfplay.mode", "repeat"},
                                                          {"schedule.kind", "mixed"},
                                                          {"loss.entropy_beta", "0.003"},
                                                          {"loss.gamma", "1.0"},
                                                          {"loss.critic", "mse"},
                                                          {"alice.optim.kind", "rmsprop"},
                                                          {"alice.optim.lr", "0.003"},
                                                          {"alice.optim.alpha", "0.97"},
                                                          {"alice.optim.rms_eps", "1e-6"},
                                                          {"bob.optim.kind", "rmsprop"},
                                                          {"bob.optim.lr", "0.003"},
                                                          {"bob.optim.alpha", "0.97"},
                                                          {"bob.optim.rms_eps", "1e-6"},
                                                          {"schedule.mixed_target_prob", "0.1"},
                                                          {"selfplay.success_at_start", "false"},
                                                          {"selfplay.success_test", "normalized"},
                                                          {"selfplay.reward_scale", "0.01"},
                                                          {"selfplay.t_max", "500"},
                                                          {"selfplay.success_threshold", "0.02"}}) {
      a.push_back({k, v, "bench"});
    }
    c = resolve(a, "bench mountaincar-control");
    c.seed = seed;
    c.target_episodes = std::int64_t{1} << 60;
  } else if (workload == "maze-memory" || workload == "maze-memory-learned") {
    c.env = "mazebase-lightkey";
    c.setting = selfplay::Setting::Memory;
    c.memory = selfplay::MemoryKind::Lstm;
    c.schedule = selfplay::Schedule::Alternate;
    c.features = 50;
    c.t_max = 80;
    c.batch_size = 256;
    c.target_ratio = 4;
    c.target_max_steps = 50;
    // The learned memory: the same run with the LSTM trained through its window (issue 31).
    if (workload == "maze-memory-learned") apply_override("memory.grad=window", c);
  } else {
    throw ConfigFileError("bench: " + workload +
                          " is not a trainer workload (acrobot-target, maze-target, maze-memory, maze-memory-learned, "
                          "mountaincar-control)");
  }
  for (const auto& s : sets) apply_override(s, c);
  try {
    c.validate();
  } catch (const selfplay::ConfigError& e) {
    throw ConfigFileError(e.what());
  }
  return c;
}

namespace {

/// One worker: `cycle()` runs one whole cycle and returns its environment steps.
class BenchWorker {
 public:
  virtual ~BenchWorker() = default;
  virtual std::int64_t cycle() = 0;
};

// --- trainer workloads, train mode -------------------------------------------

class BenchTrainWorker final : public BenchWorker {
 public:
  explicit BenchTrainWorker(const selfplay::Config& c) : trainer_(c) {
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

/// The Trainer's episodes without buffers or updates (see bench.h).
class BenchInferWorker final : public BenchWorker {
 public:
  explicit BenchInferWorker(const selfplay::Config& c)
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

constexpr int kBenchEnvCycle = 4096;

template <int kNumActions>
std::vector<int> bench_random_actions(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> pick(0, kNumActions - 1);
  std::vector<int> a(kBenchEnvCycle);
  for (int& x : a) x = pick(rng);
  return a;
}

class BenchAcrobotWorker final : public BenchWorker {
 public:
  explicit BenchAcrobotWorker(std::uint64_t seed)
      : env_(envs::EnvOptions{{"max_steps", "1000"}}),
        rng_(seed),
        actions_(bench_random_actions<envs::Acrobot::kNumActions>(seed)) {
    env_.reset(rng_);
  }
  std::int64_t cycle() override {
    for (int i = 0; i < kBenchEnvCycle; ++i) {
      const envs::StepResult r = env_.step_fast(actions_[static_cast<std::size_t>(i)]);
      env_.observe_fast(obs_.data());
      checksum_ += obs_[0];
      if (r.done()) env_.reset(rng_);
    }
    return kBenchEnvCycle;
  }
  double checksum() const { return checksum_; }

 private:
  envs::Acrobot env_;
  envs::Rng rng_;
  std::vector<int> actions_;
  std::array<double, envs::Acrobot::kObsDim> obs_{};
  double checksum_ = 0.0;  // keeps the observation live
};

class BenchMazeWorker final : public BenchWorker {
 public:
  explicit BenchMazeWorker(std::uint64_t seed)
      : env_(envs::MazeBaseOptions().max_steps(50)),
        rng_(seed),
        actions_(bench_random_actions<envs::MazeBaseLightKey::kNumActions>(seed)) {
    env_.reset(rng_);
    obs_.assign(static_cast<std::size_t>(env_.info().max_obs_nnz), 0);
  }
  std::int64_t cycle() override {
    for (int i = 0; i < kBenchEnvCycle; ++i) {
      const envs::StepResult r = env_.step_fast(actions_[static_cast<std::size_t>(i)]);
      const int n = env_.observe_fast(obs_.data());
      checksum_ += n + obs_[0];
      if (r.done()) env_.reset(rng_);
    }
    return kBenchEnvCycle;
  }

 private:
  envs::MazeBaseLightKey env_;
  envs::Rng rng_;
  std::vector<int> actions_;
  std::vector<std::int32_t> obs_;
  std::int64_t checksum_ = 0;
};

void check_bench_options(const BenchOptions& a) {
  const auto& names = bench_workloads();
  if (std::find(names.begin(), names.end(), a.workload) == names.end()) {
    throw ConfigFileError("bench: unknown workload '" + a.workload +
                          "' (acrobot-target, maze-target, maze-memory, maze-memory-learned, mountaincar-control, "
                          "env-acrobot, env-mazebase)");
  }
  if (a.mode != "train" && a.mode != "infer") {
    throw ConfigFileError("bench: unknown mode '" + a.mode + "' (train or infer)");
  }
  if (a.threads < 1) throw ConfigFileError("bench: threads must be at least 1, not " + std::to_string(a.threads));
}

std::unique_ptr<BenchWorker> make_bench_worker(const BenchOptions& a, std::uint64_t seed) {
  if (a.workload.rfind("env-", 0) == 0 && !a.sets.empty()) {
    throw ConfigFileError("bench: --set applies to the trainer workloads, not " + a.workload);
  }
  if (a.workload == "env-acrobot") return std::make_unique<BenchAcrobotWorker>(seed);
  if (a.workload == "env-mazebase") return std::make_unique<BenchMazeWorker>(seed);
  const selfplay::Config c = bench_workload_config(a.workload, seed, a.sets);
  if (a.mode == "infer") {
    if (c.memory_grad == selfplay::MemoryGrad::Window) {
      throw ConfigFileError(
          "bench: --mode infer plays the rollout through EpisodicMemory::write, which "
          "memory.grad = window does not use; measure it with --mode train");
    }
    return std::make_unique<BenchInferWorker>(c);
  }
  return std::make_unique<BenchTrainWorker>(c);
}

using BenchClock = std::chrono::steady_clock;

double bench_seconds_since(BenchClock::time_point t0) {
  return std::chrono::duration<double>(BenchClock::now() - t0).count();
}

struct BenchWorkerResult {
  std::int64_t steps = 0;
  std::int64_t cycles = 0;
  double elapsed_s = 0.0;
  double cpu_s = 0.0;  ///< this worker thread's CPU time while measured
};

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The workers side by side: each is built and warmed up, all wait at
// `ready` (whose completion starts the clock), then each measures whole
// cycles until `seconds` have passed since the common start.
class BenchRun {
 public:
  explicit BenchRun(const BenchOptions& a)
      : a_(a),
        results_(static_cast<std::size_t>(a.threads)),
        errors_(static_cast<std::size_t>(a.threads)),
        ready_(a.threads, StartClock{&start_}) {}

  std::vector<BenchWorkerResult> run() {
    // Worker 0 runs on the calling thread, as `msp train` runs its Trainer:
    // glibc serves the main thread from the main arena (brk) and other
    // threads from mmap'ed arenas, whose trimming (madvise) costs differently.
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(a_.threads - 1));
    for (int i = 1; i < a_.threads; ++i) pool.emplace_back([this, i] { body(i); });
    body(0);
    for (auto& t : pool) t.join();
    for (const auto& e : errors_) {
      if (e) std::rethrow_exception(e);
    }
    return results_;
  }

 private:
  // Every worker built and warmed up -> the clock starts (the completion
  // runs once, before any worker is released).
  struct StartClock {
    BenchClock::time_point* start;
    void operator()() noexcept { *start = BenchClock::now(); }
  };

  void body(int i) {
    BenchWorkerResult& r = results_[static_cast<std::size_t>(i)];
    std::unique_ptr<BenchWorker> w;
    try {
      w = make_bench_worker(a_, a_.seed + static_cast<std::uint64_t>(i));
      // Warm-up: whole cycles, at least one, for at least `warmup` seconds.
      const BenchClock::time_point w0 = BenchClock::now();
      do {
        w->cycle();
      } while (bench_seconds_since(w0) < a_.warmup);
    } catch (...) {
      errors_[static_cast<std::size_t>(i)] = std::current_exception();
      w.reset();
    }
    ready_.arrive_and_wait();
    if (!w) return;
    try {
      const double cpu0 = thread_cpu_seconds();
      do {
        r.steps += w->cycle();
        ++r.cycles;
      } while (bench_seconds_since(start_) < a_.seconds);
      r.elapsed_s = std::chrono::duration<double>(BenchClock::now() - start_).count();
      r.cpu_s = thread_cpu_seconds() - cpu0;
    } catch (...) {
      errors_[static_cast<std::size_t>(i)] = std::current_exception();
    }
  }

  const BenchOptions& a_;
  std::vector<BenchWorkerResult> results_;
  std::vector<std::exception_ptr> errors_;
  BenchClock::time_point start_;
  std::barrier<StartClock> ready_;
};

}  // namespace

BenchResult run_bench(const BenchOptions& options) {
  check_bench_options(options);
  const std::vector<BenchWorkerResult> workers = BenchRun(options).run();
  BenchResult out;
  out.options = options;
  for (const auto& r : workers) {
    out.steps += r.steps;
    out.cycles += r.cycles;
    out.wall_s = std::max(out.wall_s, r.elapsed_s);
    out.cpu_s += r.cpu_s;
    out.worker_steps_per_s.push_back(r.elapsed_s > 0 ? static_cast<double>(r.steps) / r.elapsed_s : 0.0);
  }
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  out.max_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;  // Linux: KiB
  double load[1] = {0.0};
  out.loadavg_1m = getloadavg(load, 1) == 1 ? load[0] : -1.0;
  return out;
}

namespace {

/// The `--set` overrides as the anchors record them: {key: value}, keys sorted, the last of a key winning, a
/// value that reads as JSON (a number, true, false) as that, any other as a string.
std::string sets_json(const std::vector<std::string>& sets) {
  nlohmann::json out = nlohmann::json::object();
  for (const std::string& kv : sets) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos) continue;  // run_bench has refused it already
    const std::string value = kv.substr(eq + 1);
    nlohmann::json v = nlohmann::json::parse(value, nullptr, false);
    out[kv.substr(0, eq)] = v.is_discarded() || !(v.is_number() || v.is_boolean()) ? nlohmann::json(value) : v;
  }
  return out.dump();  // nlohmann's objects keep their keys sorted
}

}  // namespace

std::string bench_json(const BenchResult& r) {
  const BenchOptions& a = r.options;
  std::string workers = "[";
  for (std::size_t i = 0; i < r.worker_steps_per_s.size(); ++i) {
    workers += (i ? "," : "") + fmt::format("{:.1f}", r.worker_steps_per_s[i]);
  }
  workers += "]";
  return fmt::format(
      "{{\"workload\":\"{}\",\"mode\":\"{}\",\"steps_per_s\":{:.1f},\"ms_per_step\":{:.9g},\"steps\":{},"
      "\"cycles\":{},\"elapsed_s\":{:.4f},\"threads\":{},\"seed\":{},\"warmup_s\":{:g},"
      "\"worker_steps_per_s\":{},\"cpu_s\":{:.4f},\"steps_per_cpu_s\":{:.1f},\"max_rss_mb\":{:.1f},"
      "\"loadavg_1m\":{:.2f},\"set\":{}}}\n",
      a.workload, a.mode, r.steps_per_s(), r.ms_per_step(), r.steps, r.cycles, r.wall_s, a.threads, a.seed, a.warmup,
      workers, r.cpu_s, r.steps_per_cpu_s(), r.max_rss_mb, r.loadavg_1m, sets_json(a.sets));
}

std::string bench_text(const BenchResult& r) {
  const BenchOptions& a = r.options;
  return fmt::format(
      "{} {}: {:.0f} steps/s ({:.3f} us/step), {} steps in {} cycles, {:.2f} s, {} thread{}, "
      "max RSS {:.1f} MB\n",
      a.workload, a.mode, r.steps_per_s(), r.ms_per_step() * 1000.0, r.steps, r.cycles, r.wall_s, a.threads,
      a.threads == 1 ? "" : "s", r.max_rss_mb);
}

}  // namespace experiments
