// Google Benchmark: the pieces of a self-play training step, at the sizes the
// trainer workloads of `msp bench` use (docs/performance.md).
//
//   build-pf/test/bench/selfplay_bench --benchmark_min_time=0.5
//
// * the sparse first layer at MazeBase size: a batch of 256 episodes x 50
//   steps = 12,800 rows, 15,600-wide input (MazeBase's [s ; g]), 80 ones per
//   row, F = 50, through nn::Linear::forward(sparse) (forward, and forward +
//   backward of sum(h));
// * the rollout Agent::act on MazeBase (sparse, Bob with a goal and Alice
//   with memory) and on Acrobot (dense, F = 10);
// * one LSTMCell(50, 50) step (Alice's memory write), without and with the tape;
// * one Adam step over every parameter of the MazeBase agent (Alice, F = 50).
// All in float, the training type.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "autograd/autograd.h"
#include "autograd/sparse.h"
#include "envs/acrobot.h"
#include "envs/env.h"
#include "envs/mazebase_lightkey.h"
#include "envs/random.h"
#include "nn/linear.h"
#include "nn/lstm.h"
#include "nn/optim/adam.h"
#include "selfplay/agent.h"

namespace {

namespace ag = autograd;
using Tensor = ag::BasicTensor<float>;
using MatF = ag::Matrix<float>;

// --- sparse first layer ---------------------------------------------------------

constexpr int kRows = 256 * 50;
constexpr int kWidth = 15600;
constexpr int kOnesPerRow = 80;
constexpr int kFeatures = 50;

ag::SparseMatrix<float> random_sparse_batch() {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> col(0, kWidth - 1);
  std::vector<Eigen::Triplet<float>> t;
  t.reserve(static_cast<std::size_t>(kRows) * kOnesPerRow);
  for (int r = 0; r < kRows; ++r) {
    for (int k = 0; k < kOnesPerRow; ++k) t.emplace_back(r, col(rng), 1.0f);
  }
  ag::SparseMatrix<float> x(kRows, kWidth);
  // Duplicates (rare) are kept as ones, as a 0/1 observation would be.
  x.setFromTriplets(t.begin(), t.end(), [](float, float) { return 1.0f; });
  x.makeCompressed();
  return x;
}

void BM_SparseLinearForward_Maze(benchmark::State& state) {
  std::mt19937_64 rng(1);
  nn::BasicLinear<float> layer(kWidth, kFeatures, rng);
  const ag::SparseMatrix<float> x = random_sparse_batch();
  ag::NoGradGuard guard;
  for (auto _ : state) {
    Tensor h = layer.forward(x);
    benchmark::DoNotOptimize(h.value().data());
  }
  state.SetItemsProcessed(state.iterations() * kRows);  // rows = steps
  state.counters["nnz"] = static_cast<double>(x.nonZeros());
}
BENCHMARK(BM_SparseLinearForward_Maze)->Unit(benchmark::kMillisecond);

void BM_SparseLinearForwardBackward_Maze(benchmark::State& state) {
  std::mt19937_64 rng(1);
  nn::BasicLinear<float> layer(kWidth, kFeatures, rng);
  const ag::SparseMatrix<float> x = random_sparse_batch();
  for (auto _ : state) {
    Tensor loss = ag::sum(layer.forward(x));
    loss.backward();
    benchmark::DoNotOptimize(layer.weight().grad().data());
  }
  state.SetItemsProcessed(state.iterations() * kRows);
}
BENCHMARK(BM_SparseLinearForwardBackward_Maze)->Unit(benchmark::kMillisecond);

// --- rollout act ----------------------------------------------------------------

// A few real MazeBase observations, visited in turn so the act sees varying inputs.
std::vector<envs::Observation> maze_observations(envs::MazeBaseLightKey& env, int n) {
  envs::Rng rng(3);
  std::mt19937_64 arng(3);
  std::uniform_int_distribution<int> pick(0, envs::MazeBaseLightKey::kNumActions - 1);
  env.reset(rng);
  std::vector<envs::Observation> out;
  for (int i = 0; i < n; ++i) {
    out.push_back(env.make_observation());
    env.observe(out.back());
    env.step(pick(arng));
    if (env.done()) env.reset(rng);
  }
  return out;
}

selfplay::AgentSpec maze_spec(const envs::Env& env, bool alice) {
  selfplay::AgentSpec s;
  s.obs_kind = env.info().obs_kind;
  s.obs_dim = env.info().obs_dim;
  s.num_actions = env.info().num_actions + (alice ? 1 : 0);
  s.features = 50;
  s.with_memory = alice;
  return s;
}

void BM_AgentAct_MazeBob(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  const auto obs = maze_observations(env, 64);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(maze_spec(env, false), rng);
  std::size_t i = 0;
  for (auto _ : state) {
    // Self-play Bob: state and goal halves both set.
    const int a = bob.act(obs[i & 63], &obs[(i + 7) & 63], nullptr, rng);
    benchmark::DoNotOptimize(a);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AgentAct_MazeBob);

void BM_AgentAct_MazeTarget(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  const auto obs = maze_observations(env, 64);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(maze_spec(env, false), rng);
  std::size_t i = 0;
  for (auto _ : state) {
    const int a = bob.act(obs[i++ & 63], nullptr, nullptr, rng);  // target task: goal half zero
    benchmark::DoNotOptimize(a);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AgentAct_MazeTarget);

void BM_AgentAct_MazeAliceMemory(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  const auto obs = maze_observations(env, 64);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> alice(maze_spec(env, true), rng);
  std::vector<float> memory(50, 0.1f);
  std::size_t i = 0;
  for (auto _ : state) {
    const int a = alice.act(obs[i & 63], &obs[0], memory.data(), rng);
    benchmark::DoNotOptimize(a);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AgentAct_MazeAliceMemory);

void BM_AgentAct_Acrobot(benchmark::State& state) {
  envs::Acrobot env;
  envs::Rng erng(3);
  env.reset(erng);
  std::vector<envs::Observation> obs;
  for (int i = 0; i < 64; ++i) {
    obs.push_back(env.make_observation());
    env.observe(obs.back());
    env.step(i % 3);
  }
  selfplay::AgentSpec s;
  s.obs_kind = envs::ObsKind::Dense;
  s.obs_dim = envs::Acrobot::kObsDim;
  s.num_actions = envs::Acrobot::kNumActions;
  s.features = 10;
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(s, rng);
  std::size_t i = 0;
  for (auto _ : state) {
    const int a = bob.act(obs[i++ & 63], nullptr, nullptr, rng);
    benchmark::DoNotOptimize(a);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AgentAct_Acrobot);

// --- LSTMCell step ---------------------------------------------------------------

void BM_LSTMCellStep_NoGrad(benchmark::State& state) {
  std::mt19937_64 rng(1);
  nn::BasicLSTMCell<float> cell(50, 50, rng);
  const Tensor x = Tensor::leaf(MatF::Constant(1, 50, 0.1f), false);
  auto st = cell.initial_state(1);
  ag::NoGradGuard guard;
  for (auto _ : state) {
    st = cell.forward(x, st);
    benchmark::DoNotOptimize(st.h.value().data());
  }
}
BENCHMARK(BM_LSTMCellStep_NoGrad);

void BM_LSTMCellStep_ForwardBackward(benchmark::State& state) {
  std::mt19937_64 rng(1);
  nn::BasicLSTMCell<float> cell(50, 50, rng);
  const Tensor x = Tensor::leaf(MatF::Constant(1, 50, 0.1f), false);
  const auto st0 = cell.initial_state(1);
  for (auto _ : state) {
    auto st = cell.forward(x, st0);
    ag::sum(st.h).backward();
    benchmark::DoNotOptimize(st.h.value().data());
  }
}
BENCHMARK(BM_LSTMCellStep_ForwardBackward);

// --- Adam over the MazeBase network --------------------------------------------------

void BM_AdamStep_MazeAlice(benchmark::State& state) {
  envs::MazeBaseLightKey env;
  std::mt19937_64 rng(1);
  selfplay::Agent<float> alice(maze_spec(env, true), rng);
  auto params = alice.named_parameters();
  std::int64_t count = 0;
  for (auto& [name, p] : params) {
    p.mutable_grad().setConstant(1e-3f);  // a dense gradient, as after an update's backward
    count += p.value().size();
  }
  nn::optim::BasicAdam<float> adam(params, nn::optim::AdamOptions().lr(1e-3));
  for (auto _ : state) {
    adam.step();
    benchmark::DoNotOptimize(params.front().second.value().data());
  }
  alice.refresh();
  state.SetItemsProcessed(state.iterations() * count);  // parameters updated
  state.counters["params"] = static_cast<double>(count);
}
BENCHMARK(BM_AdamStep_MazeAlice)->Unit(benchmark::kMillisecond);

}  // namespace
