// Google Benchmark: the pieces of selfplay::Trainer that the profile of
// docs/performance.md ("Where the trainer's time goes") names and that
// selfplay_bench does not measure, at the sizes of `msp bench`'s workloads,
// so that a regression shows where it happens. No timing is asserted.
//
//   build/test/bench/trainer_bench --benchmark_min_time=0.5
//
// * the batch-1 update of Acrobot (F = 10) on one episode of T steps, as
//   Trainer::update_bob runs it: tape forward, loss, zero_grad, backward,
//   Adam, refresh; T = 10, 100 and 1000 (the cap) separate the fixed cost of
//   an update from its cost per step;
// * maze-target's update: the same on 256 episodes x 50 steps of MazeBase,
//   and its first layer alone (autograd::sparse_linear, forward, and forward
//   with the weight's gradient);
// * the rollout kernels inside Agent::logits at MazeBase size: the sparse
//   first layer (kernels::sparse_features, 40 ones), the actor
//   (kernels::linear_transposed, 11 x 50), the four named parameter lookups each act
//   made before cut 5; Acrobot's first layer (kernels::dense_features, 6
//   inputs, F = 10) and its whole Agent::logits; and kernels::lstm_step(50,
//   50), the rollout's memory step;
// * the learned memory (memory.grad = window, W = 10): the window summary a
//   self-play episode starts with (W LSTM steps), the re-encoding of the
//   window after an update (W Agent::encode), and the update's window
//   summaries of a batch on the tape (256 episodes, forward and backward);
// * the per-episode and per-update log records (to_json_line);
// * a checkpoint of the acrobot-target trainer (Trainer::save_checkpoint).
// All in float, the training type.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <filesystem>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <unistd.h>

#include "autograd/autograd.h"
#include "envs/acrobot.h"
#include "envs/env.h"
#include "envs/mazebase_lightkey.h"
#include "envs/random.h"
#include "nn/optim/adam.h"
#include "selfplay/agent.h"
#include "selfplay/buffer.h"
#include "selfplay/config.h"
#include "selfplay/kernels.h"
#include "selfplay/loss.h"
#include "selfplay/memory.h"
#include "selfplay/records.h"
#include "selfplay/trainer.h"

namespace {

namespace ag = autograd;
using Tensor = ag::BasicTensor<float>;
using MatF = ag::Matrix<float>;

// --- the update of an agent (Trainer::update_bob without its checks) ------------------

selfplay::AgentSpec trainer_bench_acrobot_spec() {
  selfplay::AgentSpec s;
  s.obs_kind = envs::ObsKind::Dense;
  s.obs_dim = envs::Acrobot::kObsDim;
  s.num_actions = envs::Acrobot::kNumActions;
  s.features = 10;
  // goal_input stays true: the paper preset's zero_goal_half gives Bob the
  // input [s ; 0] in target episodes, as in acrobot-target.
  return s;
}

selfplay::AgentSpec trainer_bench_maze_spec(bool alice) {
  envs::MazeBaseLightKey env;
  selfplay::AgentSpec s;
  s.obs_kind = env.info().obs_kind;
  s.obs_dim = env.info().obs_dim;
  s.num_actions = env.info().num_actions + (alice ? 1 : 0);
  s.features = 50;
  s.with_memory = alice;
  return s;
}

// `episodes` Acrobot episodes of `steps` steps each, random actions, reward -1
// per step (the cap's episodes: the goal is rarely reached at random).
selfplay::StepBuffer trainer_bench_acrobot_buffer(int episodes, int steps) {
  envs::Acrobot env;
  envs::Rng erng(3);
  std::mt19937_64 arng(3);
  std::uniform_int_distribution<int> pick(0, envs::Acrobot::kNumActions - 1);
  selfplay::StepBuffer buf(envs::ObsKind::Dense, envs::Acrobot::kObsDim);
  envs::Observation obs = env.make_observation();
  for (int e = 0; e < episodes; ++e) {
    env.reset(erng);
    for (int t = 0; t < steps; ++t) {
      env.observe(obs);
      const int a = pick(arng);
      buf.add_step(obs, nullptr, a);
      env.step(a);
      buf.add_reward(-1.0);
    }
    buf.end_episode();
  }
  return buf;
}

// `episodes` MazeBase target episodes of `steps` steps (no goal half), random
// actions, the environment's rewards; an episode that ends early restarts.
selfplay::StepBuffer trainer_bench_maze_buffer(int episodes, int steps) {
  envs::MazeBaseLightKey env;
  envs::Rng erng(3);
  std::mt19937_64 arng(3);
  std::uniform_int_distribution<int> pick(0, envs::MazeBaseLightKey::kNumActions - 1);
  selfplay::StepBuffer buf(env.info().obs_kind, env.info().obs_dim);
  envs::Observation obs = env.make_observation();
  for (int e = 0; e < episodes; ++e) {
    env.reset(erng);
    for (int t = 0; t < steps; ++t) {
      if (env.done()) env.reset(erng);
      env.observe(obs);
      const int a = pick(arng);
      buf.add_step(obs, nullptr, a);
      buf.add_reward(env.step(a).reward);
    }
    buf.end_episode();
  }
  return buf;
}

// One update of `agent` on `buf` with the paper preset's loss, divided by
// `divisor` (the batch size), as Trainer::apply_update runs it.
void trainer_bench_update(selfplay::Agent<float>& agent, nn::optim::BasicAdam<float>& adam,
                          const selfplay::Config& config, const selfplay::StepBuffer& buf, int divisor) {
  const auto out = agent.forward_batch(buf, Tensor());
  const selfplay::LossTerms<float> loss = selfplay::update_loss(config, buf, out.logits, out.values, divisor);
  adam.zero_grad();
  loss.total.backward();
  adam.step();
  agent.refresh();
  benchmark::DoNotOptimize(loss.total.value().data());
}

void BM_Update_AcrobotBatch1(benchmark::State& state) {
  const int steps = static_cast<int>(state.range(0));
  selfplay::Config config;  // the paper preset's loss (gamma 0.99, smooth L1, lambda 0.1)
  config.batch_size = 1;
  const selfplay::StepBuffer buf = trainer_bench_acrobot_buffer(1, steps);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(trainer_bench_acrobot_spec(), rng);
  nn::optim::BasicAdam<float> adam(bob.named_parameters(), nn::optim::AdamOptions().lr(1e-3));
  for (auto _ : state) trainer_bench_update(bob, adam, config, buf, 1);
  state.SetItemsProcessed(state.iterations() * steps);  // items = environment steps
}
BENCHMARK(BM_Update_AcrobotBatch1)->Arg(10)->Arg(100)->Arg(1000);

void BM_Update_MazeTarget(benchmark::State& state) {
  constexpr int kEpisodes = 256, kSteps = 50;
  selfplay::Config config;
  const selfplay::StepBuffer buf = trainer_bench_maze_buffer(kEpisodes, kSteps);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(trainer_bench_maze_spec(false), rng);
  nn::optim::BasicAdam<float> adam(bob.named_parameters(), nn::optim::AdamOptions().lr(1e-3));
  for (auto _ : state) trainer_bench_update(bob, adam, config, buf, kEpisodes);
  state.SetItemsProcessed(state.iterations() * kEpisodes * kSteps);
}
BENCHMARK(BM_Update_MazeTarget)->Unit(benchmark::kMillisecond);

// maze-target's first layer on the tape alone: autograd::sparse_linear over
// the update's 256 x 50 sparse inputs [12800 x 2D] into F = 50, forward only
// (cut 2) and forward with the weight's gradient (cut 3).
void trainer_bench_sparse_linear(benchmark::State& state, bool backward) {
  const selfplay::StepBuffer buf = trainer_bench_maze_buffer(256, 50);
  const auto x = selfplay::sparse_inputs<float>(buf);
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(trainer_bench_maze_spec(false), rng);
  const Tensor W = bob.features.weight(), b = bob.features.bias();
  for (auto _ : state) {
    const Tensor y = ag::sparse_linear(x, W, b);
    if (backward) {
      bob.zero_grad();
      ag::sum(y).backward();
    }
    benchmark::DoNotOptimize(y.value().data());
  }
  state.SetItemsProcessed(state.iterations() * 256 * 50);  // items = environment steps
}
void BM_SparseLinear_Forward_Maze(benchmark::State& state) { trainer_bench_sparse_linear(state, false); }
BENCHMARK(BM_SparseLinear_Forward_Maze)->Unit(benchmark::kMillisecond);
void BM_SparseLinear_ForwardBackward_Maze(benchmark::State& state) { trainer_bench_sparse_linear(state, true); }
BENCHMARK(BM_SparseLinear_ForwardBackward_Maze)->Unit(benchmark::kMillisecond);

// --- the rollout kernels inside Agent::logits ------------------------------------------

// 40 sorted distinct indices below `dim`, as a LightKey state has.
std::vector<std::int32_t> trainer_bench_ones(int dim) {
  std::mt19937_64 rng(5);
  std::vector<char> on(static_cast<std::size_t>(dim), 0);
  std::uniform_int_distribution<int> col(0, dim - 1);
  for (int k = 0; k < 40;) {
    const int j = col(rng);
    if (!on[static_cast<std::size_t>(j)]) {
      on[static_cast<std::size_t>(j)] = 1;
      ++k;
    }
  }
  std::vector<std::int32_t> out;
  for (int j = 0; j < dim; ++j) {
    if (on[static_cast<std::size_t>(j)]) out.push_back(j);
  }
  return out;
}

void BM_Kernel_SparseFeatures_Maze(benchmark::State& state) {
  const int D = trainer_bench_maze_spec(false).obs_dim;
  const MatF wt = MatF::Random(Eigen::Index{2} * D, 50);  // [2D x F], the rollout's transposed first layer
  const std::vector<float> b(50, 0.01f);
  const std::vector<std::int32_t> ones = trainer_bench_ones(D);
  std::vector<float> h(50);
  for (auto _ : state) {
    selfplay::kernels::sparse_features<float>(wt, b.data(), ones, {}, D, selfplay::Activation::Relu, h.data());
    benchmark::DoNotOptimize(h.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());  // items = rollout steps
}
BENCHMARK(BM_Kernel_SparseFeatures_Maze);

// The actor from its transposed weight [50 x 11], as Agent::logits runs it
// since cut 6 (kernels::linear_transposed).
void BM_Kernel_ActorLinear_Maze(benchmark::State& state) {
  const MatF wt = MatF::Random(50, envs::MazeBaseLightKey::kNumActions);
  const std::vector<float> b(envs::MazeBaseLightKey::kNumActions, 0.01f);
  const std::vector<float> z(50, 0.5f);
  std::vector<float> y(envs::MazeBaseLightKey::kNumActions);
  for (auto _ : state) {
    selfplay::kernels::linear_transposed<float>(wt, b.data(), z.data(), y.data());
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Kernel_ActorLinear_Maze);

// The four lookups by name (nn::BasicModule::parameter) Agent::logits made
// per step before cut 5 (features' weight and bias, actor's weight and bias):
// what reading them by name would cost again.
void BM_ParameterLookups_PerAct(benchmark::State& state) {
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(trainer_bench_acrobot_spec(), rng);
  const selfplay::Agent<float>& c = bob;
  for (auto _ : state) {
    benchmark::DoNotOptimize(&c.features.weight());
    benchmark::DoNotOptimize(&c.features.bias());
    benchmark::DoNotOptimize(&c.actor.weight());
    benchmark::DoNotOptimize(&c.actor.bias());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ParameterLookups_PerAct);

// Acrobot's first layer (6 inputs, F = 10, the goal half absent), the
// fixed-width path of kernels::dense_features (cut 5).
void BM_Kernel_DenseFeatures_Acrobot(benchmark::State& state) {
  const MatF w = MatF::Random(10, 2 * envs::Acrobot::kObsDim);
  const std::vector<float> b(10, 0.01f);
  const double x[envs::Acrobot::kObsDim] = {0.99, 0.1, 0.98, -0.2, 0.3, -1.1};
  std::vector<float> h(10);
  for (auto _ : state) {
    selfplay::kernels::dense_features<float>(w, b.data(), x, envs::Acrobot::kObsDim, nullptr, envs::Acrobot::kObsDim,
                                             selfplay::Activation::Relu, h.data());
    benchmark::DoNotOptimize(h.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Kernel_DenseFeatures_Acrobot);

// The whole Agent::logits of an acrobot-target step (first layer, actor;
// the parameters read through the pointers refresh() takes, no lookup by
// name since cut 5).
void BM_Agent_Logits_Acrobot(benchmark::State& state) {
  std::mt19937_64 rng(1);
  selfplay::Agent<float> bob(trainer_bench_acrobot_spec(), rng);
  envs::Acrobot env;
  envs::Rng erng(3);
  env.reset(erng);
  envs::Observation obs = env.make_observation();
  env.observe(obs);
  for (auto _ : state) {
    benchmark::DoNotOptimize(bob.logits(obs, nullptr, nullptr));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Agent_Logits_Acrobot);

void BM_Kernel_LstmStep_50(benchmark::State& state) {
  constexpr Eigen::Index H = 50;
  // The memory's transposed copies [H x 4H] (EpisodicMemory::refresh; cut 4).
  const MatF w_ih_t = MatF::Random(H, 4 * H), w_hh_t = MatF::Random(H, 4 * H);
  const MatF b_ih = MatF::Constant(1, 4 * H, 0.01f), b_hh = MatF::Constant(1, 4 * H, 0.01f);
  const auto n = static_cast<std::size_t>(H);
  std::vector<float> x(n, 0.1f), h(n, 0.0f), c(n, 0.0f), gates(4 * n);
  for (auto _ : state) {
    selfplay::kernels::lstm_step<float>(w_ih_t, w_hh_t, b_ih, b_hh, x.data(), h.data(), c.data(), gates.data());
    benchmark::DoNotOptimize(h.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Kernel_LstmStep_50);

// --- the learned memory (memory.grad = window, W = 10) ----------------------------------

constexpr int kWindow = 10;

// Distinct MazeBase states, for (s0, sT) tuples.
std::vector<envs::Observation> trainer_bench_maze_states(int n) {
  envs::MazeBaseLightKey env;
  envs::Rng erng(11);
  std::vector<envs::Observation> out;
  for (int i = 0; i < n; ++i) {
    env.reset(erng);
    out.push_back(env.make_observation());
    env.observe(out.back());
  }
  return out;
}

// The summary a self-play episode starts with: W LSTM steps from zeros over
// the window's encodings (Trainer::window_before_episode, every episode).
void BM_Window_Summary_Rollout(benchmark::State& state) {
  std::mt19937_64 rng(1);
  selfplay::EpisodicMemory<float> memory(selfplay::MemoryKind::Lstm, 50, 10, rng, kWindow);
  const MatF enc = MatF::Random(kWindow, 50);
  std::vector<float> out(50);
  for (auto _ : state) {
    memory.window_summary(enc.data(), kWindow, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());  // items = self-play episodes
}
BENCHMARK(BM_Window_Summary_Rollout);

// The window's W encodings with the current weights (Trainer::window_before_episode
// after each of Alice's updates).
void BM_Window_Reencode_Rollout(benchmark::State& state) {
  std::mt19937_64 rng(1);
  selfplay::Agent<float> alice(trainer_bench_maze_spec(true), rng);
  const auto states = trainer_bench_maze_states(2 * kWindow);
  std::vector<float> enc(static_cast<std::size_t>(kWindow) * 50);
  for (auto _ : state) {
    for (int w = 0; w < kWindow; ++w) {
      alice.encode(states[2 * static_cast<std::size_t>(w)], states[2 * static_cast<std::size_t>(w) + 1],
                   enc.data() + static_cast<std::size_t>(w) * 50);
    }
    benchmark::DoNotOptimize(enc.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());  // items = re-encodings of the window
}
BENCHMARK(BM_Window_Reencode_Rollout);

// Alice's update with the learned memory: the batch's W + 256 tuples encoded
// on the tape, the 256 window summaries, and the backward of their sum
// (Trainer::update_alice, before the agent's own forward).
void BM_Window_Summaries_Tape(benchmark::State& state) {
  constexpr int kEpisodes = 256;
  std::mt19937_64 rng(1);
  selfplay::Agent<float> alice(trainer_bench_maze_spec(true), rng);
  selfplay::EpisodicMemory<float> memory(selfplay::MemoryKind::Lstm, 50, 10, rng, kWindow);
  const auto states = trainer_bench_maze_states(64);
  selfplay::StepBuffer tuples(alice.spec().obs_kind, alice.spec().obs_dim);
  for (int i = 0; i < kWindow + kEpisodes - 1; ++i) {
    tuples.add_step(states[static_cast<std::size_t>(i % 64)], &states[static_cast<std::size_t>((i + 17) % 64)], 0);
  }
  for (auto _ : state) {
    const Tensor enc = alice.encodings_batch(tuples);
    const Tensor summaries = memory.window_summaries(enc, kWindow, kEpisodes);
    ag::sum(summaries).backward();
    benchmark::DoNotOptimize(summaries.value().data());
  }
  state.SetItemsProcessed(state.iterations() * kEpisodes);  // items = episodes
}
BENCHMARK(BM_Window_Summaries_Tape)->Unit(benchmark::kMillisecond);

// --- the log records --------------------------------------------------------------------

void BM_Record_TargetJsonLine(benchmark::State& state) {
  selfplay::TargetRecord r;
  r.reward = -1000.0;
  r.steps = 1000;
  for (auto _ : state) {
    ++r.episode;
    r.env_steps += 1000;
    std::string line = selfplay::to_json_line(r);
    benchmark::DoNotOptimize(line.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Record_TargetJsonLine);

void BM_Record_UpdateJsonLine(benchmark::State& state) {
  selfplay::UpdateRecord r;
  r.agent = "bob";
  r.episodes = 1;
  r.steps = 1000;
  r.loss = -123.456789012345;
  r.actor_loss = -130.00012345678;
  r.critic_loss = 65.432109876543;
  r.entropy = 1.0986039;
  r.grad_norm = 42.195312;
  for (auto _ : state) {
    ++r.update;
    ++r.target_episodes;
    std::string line = selfplay::to_json_line(r);
    benchmark::DoNotOptimize(line.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Record_UpdateJsonLine);

// --- checkpoints ------------------------------------------------------------------------

// The acrobot-target trainer (msp bench's config) after 5 episodes, saved
// into the system's temporary folder (a write, a rename; the disk is part of
// the figure).
void BM_Checkpoint_AcrobotTarget(benchmark::State& state) {
  selfplay::Config c;
  c.env = "acrobot";
  c.setting = selfplay::Setting::NoSelfPlay;
  c.features = 10;
  c.batch_size = 1;
  c.target_max_steps = 1000;
  c.target_episodes = 1000;
  c.validate();
  selfplay::Trainer trainer(c);
  selfplay::Observer observer;
  for (int i = 0; i < 5; ++i) trainer.run_batch(observer);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("msp_trainer_bench_" + std::to_string(::getpid()) + ".ckpt");
  for (auto _ : state) trainer.save_checkpoint(path);
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Checkpoint_AcrobotTarget)->Unit(benchmark::kMillisecond);

}  // namespace
