// Google Benchmark: one environment step plus its observation.
//
// Each environment is measured through its concrete class (step_fast +
// observe_fast, the path the templated self-play trainer takes) and through the
// virtual envs::Env interface (step + observe), for comparison. Episodes that
// end are restarted with reset(), which is rare enough not to matter.
//
//   build-cc/test/bench/envs_bench --benchmark_min_time=0.5
//
// Naming: BM_<Env>_StepObserve and BM_<Env>_StepObserve_Virtual.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mazebase_lightkey.h"
#include "envs/mountaincar.h"
#include "envs/random.h"

namespace {

// A fixed pseudo-random action sequence, so that every variant sees the same
// actions and no RNG call is inside the timed loop.
template <int kNumActions>
const std::array<int, 1024>& action_sequence() {
  static const std::array<int, 1024> actions = [] {
    std::array<int, 1024> a{};
    envs::Rng rng(12345);
    for (int& x : a) x = static_cast<int>(rng.randint(0, kNumActions - 1));
    return a;
  }();
  return actions;
}

template <class E>
void BM_Concrete(benchmark::State& state) {
  E env(envs::EnvOptions{{"max_steps", "0"}});
  envs::Rng rng(1);
  env.reset(rng);
  const auto& actions = action_sequence<E::kNumActions>();
  std::array<double, E::kObsDim> obs{};
  std::size_t i = 0;
  for (auto _ : state) {
    const envs::StepResult r = env.step_fast(actions[i++ & 1023]);
    env.observe_fast(obs.data());
    benchmark::DoNotOptimize(obs.data());
    benchmark::DoNotOptimize(r);
    if (r.terminal) env.reset(rng);
  }
  state.SetItemsProcessed(state.iterations());
}

template <class E>
void BM_Virtual(benchmark::State& state) {
  std::unique_ptr<envs::Env> env = std::make_unique<E>(envs::EnvOptions{{"max_steps", "0"}});
  envs::Rng rng(1);
  env->reset(rng);
  const auto& actions = action_sequence<E::kNumActions>();
  envs::Observation obs = env->make_observation();
  std::size_t i = 0;
  for (auto _ : state) {
    const envs::StepResult r = env->step(actions[i++ & 1023]);
    env->observe(obs);
    benchmark::DoNotOptimize(obs.values().data());
    benchmark::DoNotOptimize(r);
    if (r.terminal) env->reset(rng);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Acrobot_StepObserve(benchmark::State& s) { BM_Concrete<envs::Acrobot>(s); }
void BM_Acrobot_StepObserve_Virtual(benchmark::State& s) { BM_Virtual<envs::Acrobot>(s); }
void BM_CartPole_StepObserve(benchmark::State& s) { BM_Concrete<envs::CartPole>(s); }
void BM_CartPole_StepObserve_Virtual(benchmark::State& s) { BM_Virtual<envs::CartPole>(s); }
void BM_MountainCar_StepObserve(benchmark::State& s) { BM_Concrete<envs::MountainCar>(s); }
void BM_MountainCar_StepObserve_Virtual(benchmark::State& s) { BM_Virtual<envs::MountainCar>(s); }

// A snapshot + restore round trip (self-play's COPY mode does one per episode).
void BM_Acrobot_SnapshotRestore(benchmark::State& state) {
  envs::Acrobot env;
  envs::Rng rng(1);
  env.reset(rng);
  for (auto _ : state) {
    envs::Snapshot snap = env.snapshot();
    benchmark::DoNotOptimize(&snap);
    env.restore(snap);
  }
}

}  // namespace

BENCHMARK(BM_Acrobot_StepObserve);
BENCHMARK(BM_Acrobot_StepObserve_Virtual);
BENCHMARK(BM_CartPole_StepObserve);
BENCHMARK(BM_CartPole_StepObserve_Virtual);
BENCHMARK(BM_MountainCar_StepObserve);
BENCHMARK(BM_MountainCar_StepObserve_Virtual);
BENCHMARK(BM_Acrobot_SnapshotRestore);

// MazeBase LightKey benchmarks go here (BM_MazeBase_StepObserve,
// BM_MazeBase_StepObserve_Virtual), added by the MazeBase engineer.
//
// MazeBase: random actions over all 11 on generated 10x10 maps; an episode
// that reaches the goal is followed by a new reset() (generation included
// in the figure, amortised over the episode).
namespace {

void BM_MazeBase_StepObserve(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  envs::Rng rng(1);
  env.reset(rng);
  const auto& actions = action_sequence<envs::MazeBaseLightKey::kNumActions>();
  std::vector<std::int32_t> obs(static_cast<std::size_t>(env.info().max_obs_nnz));
  std::size_t i = 0;
  long long resets = 0, nnz = 0;
  for (auto _ : state) {
    const envs::StepResult r = env.step_fast(actions[i++ & 1023]);
    const int n = env.observe_fast(obs.data());
    benchmark::DoNotOptimize(obs.data());
    benchmark::DoNotOptimize(r);
    nnz += n;
    if (r.terminal) {
      env.reset(rng);
      ++resets;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["resets"] = static_cast<double>(resets);
  state.counters["mean_nnz"] =
      static_cast<double>(nnz) / static_cast<double>(std::max<std::int64_t>(1, state.iterations()));
}

void BM_MazeBase_StepObserve_Virtual(benchmark::State& state) {
  std::unique_ptr<envs::Env> env = std::make_unique<envs::MazeBaseLightKey>();
  envs::Rng rng(1);
  env->reset(rng);
  const auto& actions = action_sequence<envs::MazeBaseLightKey::kNumActions>();
  envs::Observation obs = env->make_observation();
  std::size_t i = 0;
  for (auto _ : state) {
    const envs::StepResult r = env->step(actions[i++ & 1023]);
    env->observe(obs);
    benchmark::DoNotOptimize(obs.indices().data());
    benchmark::DoNotOptimize(r);
    if (r.terminal) env->reset(rng);
  }
  state.SetItemsProcessed(state.iterations());
}

// One map generation (CPython-exact draws, usually a single attempt).
void BM_MazeBase_Reset(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  envs::Rng rng(1);
  for (auto _ : state) {
    env.reset(rng);
    benchmark::DoNotOptimize(env.agent_x());
  }
  state.SetItemsProcessed(state.iterations());
}

// Snapshot + restore of the same map (cached static features reused).
void BM_MazeBase_SnapshotRestore(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  envs::Rng rng(1);
  env.reset(rng);
  for (auto _ : state) {
    envs::Snapshot snap = env.snapshot();
    benchmark::DoNotOptimize(&snap);
    env.restore(snap);
  }
}

// Restore alternating between two maps: the static features are rebuilt.
void BM_MazeBase_RestoreOtherMap(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  envs::Rng rng(1);
  env.reset(rng);
  const envs::Snapshot a = env.snapshot();
  env.reset(rng);
  const envs::Snapshot b = env.snapshot();
  bool flip = false;
  for (auto _ : state) {
    env.restore(flip ? a : b);
    flip = !flip;
    benchmark::DoNotOptimize(env.agent_x());
  }
}

}  // namespace

BENCHMARK(BM_MazeBase_StepObserve);
BENCHMARK(BM_MazeBase_StepObserve_Virtual);
BENCHMARK(BM_MazeBase_Reset);
BENCHMARK(BM_MazeBase_SnapshotRestore);
BENCHMARK(BM_MazeBase_RestoreOtherMap);
