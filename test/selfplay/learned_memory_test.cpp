// The learned memory (memory.grad = window, Note [the learned memory] in
// selfplay/memory.cpp) and the rollout-equals-tape checks: the tape-free
// rollout (Agent::logits / act, kernels::lstm_step, the sampling weights,
// EpisodicMemory::write / window_summary) computes what the update's tape
// (forward_batch, nn::LSTMCell, batch_summaries / window_summaries) does.

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "autograd/sparse.h"
#include "envs/registry.h"
#include "nn/init.h"
#include "nn/linear.h"
#include "nn/lstm.h"
#include "nn/optim/adam.h"
#include "selfplay/agent.h"
#include "selfplay/kernels.h"
#include "selfplay/loss.h"
#include "selfplay/memory.h"
#include "selfplay/trainer.h"
#include "selfplay_test_util.h"

namespace {

using selfplay::Activation;
using selfplay::Agent;
using selfplay::AgentSpec;
using selfplay::EpisodicMemory;
using selfplay::MemoryKind;
using TensorD = autograd::BasicTensor<double>;
using MatF = autograd::Matrix<float>;
using MatD = autograd::Matrix<double>;

MatF random_mat(std::mt19937_64& rng, int r, int c, float scale = 1.0f) {
  MatF m(r, c);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j) m(i, j) = scale * static_cast<float>(2.0 * nn::init::uniform01(rng) - 1.0);
  }
  return m;
}

double max_abs_diff(const MatF& a, const MatF& b) { return (a - b).cwiseAbs().maxCoeff(); }

// ---------------------------------------------------------------------------
// Rollout equals tape

struct Role {
  const char* name;
  bool goal;        // the step has a goal g
  bool goal_input;  // the network reads one (false: [s] alone)
  bool alice;       // STOP and the memory's encodings
  bool memory;      // heads see [h ; m]
};

// Every network a setting builds: no-selfplay Bob on [s ; 0] or [s], Bob in
// self-play (goal) and target (no goal) episodes, Alice without and with memory.
const Role kRoles[] = {{"nosp_zero_goal", false, true, false, false},
                       {"nosp_state_only", false, false, false, false},
                       {"bob_selfplay", true, true, false, false},
                       {"alice_selfplay", true, true, true, false},
                       {"alice_memory", true, true, true, true}};

struct Net {
  const char* env;
  Activation activation;
  bool duplicate;
};

const Net kNets[] = {{"acrobot", Activation::Relu, false},
                     {"acrobot", Activation::Tanh, false},
                     {"mazebase-lightkey", Activation::Relu, false},
                     {"mazebase-lightkey", Activation::ReluTanh, true}};

TEST(RolloutEqualsTape, LogitsProbabilitiesAndEncodingsOfEveryNetwork) {
  for (const Net& net : kNets) {
    for (const Role& role : kRoles) {
      SCOPED_TRACE(std::string(net.env) + " " + selfplay::to_string(net.activation) +
                   (net.duplicate ? " duplicate " : " ") + role.name);
      auto env = envs::make(net.env);
      const envs::EnvInfo& info = env->info();
      AgentSpec spec;
      spec.obs_kind = info.obs_kind;
      spec.obs_dim = info.obs_dim;
      spec.num_actions = info.num_actions + (role.alice ? 1 : 0);
      spec.features = 12;
      spec.activation = net.activation;
      spec.duplicate_obs = net.duplicate;
      spec.with_memory = role.memory;
      spec.goal_input = role.goal_input;
      std::mt19937_64 init(7);
      Agent<float> agent(spec, init);
      // Larger biases than the default, so relus are both on and off.
      agent.features.bias().value() = random_mat(init, 1, spec.features);
      agent.refresh();

      envs::Rng env_rng(3);
      std::mt19937_64 act_rng(5);
      env->reset(env_rng);
      envs::Observation s = env->make_observation(), g = env->make_observation();
      env->observe(g);
      selfplay::StepBuffer steps(info.obs_kind, info.obs_dim), tuples(info.obs_kind, info.obs_dim);
      std::vector<MatF> rollout_logits, rollout_probs, rollout_enc;
      MatF memory_rows(0, spec.features);
      const int n = 24;
      memory_rows.resize(n, spec.features);
      for (int t = 0; t < n; ++t) {
        env->step(static_cast<int>(act_rng() % static_cast<std::uint64_t>(info.num_actions)));
        if (env->done()) env->reset(env_rng);
        env->observe(s);
        const MatF m = random_mat(act_rng, 1, spec.features);
        memory_rows.row(t) = m;
        const float* l = agent.logits(s, role.goal ? &g : nullptr, role.memory ? m.data() : nullptr);
        rollout_logits.push_back(Eigen::Map<const MatF>(l, 1, spec.num_actions));
        double w[selfplay::kernels::kMaxActions];
        const double total = selfplay::kernels::softmax_weights(l, spec.num_actions, w);
        MatF p(1, spec.num_actions);
        for (int a = 0; a < spec.num_actions; ++a) p(0, a) = static_cast<float>(w[a] / total);
        rollout_probs.push_back(p);
        steps.add_step(s, role.goal ? &g : nullptr, 0);
        if (role.alice) {
          MatF e(1, spec.features);
          agent.encode(g, s, e.data());
          rollout_enc.push_back(e);
          tuples.add_step(g, &s, 0);
        }
      }
      const auto out =
          agent.forward_batch(steps, role.memory ? autograd::Tensor::constant(memory_rows) : autograd::Tensor());
      const MatF probs = autograd::softmax(out.logits).value();
      for (int t = 0; t < n; ++t) {
        EXPECT_LT(max_abs_diff(out.logits.value().row(t), rollout_logits[static_cast<std::size_t>(t)]), 1e-5)
            << "step " << t;
        EXPECT_LT(max_abs_diff(probs.row(t), rollout_probs[static_cast<std::size_t>(t)]), 1e-6) << "step " << t;
      }
      if (role.alice) {
        const MatF enc = agent.encodings_batch(tuples).value();
        for (int t = 0; t < n; ++t) {
          EXPECT_LT(max_abs_diff(enc.row(t), rollout_enc[static_cast<std::size_t>(t)]), 1e-5) << "encoding " << t;
        }
      }
    }
  }
}

TEST(RolloutEqualsTape, LstmStepEqualsLSTMCell) {
  std::mt19937_64 rng(11);
  for (int H : {1, 7, 50}) {
    nn::BasicLSTMCell<float> cell(H, H, rng);
    MatF x = random_mat(rng, 1, H, 2.0f), h = random_mat(rng, 1, H), c = random_mat(rng, 1, H, 3.0f);
    const auto s =
        cell.forward(autograd::Tensor::constant(x),
                     nn::BasicLSTMState<float>{autograd::Tensor::constant(h), autograd::Tensor::constant(c)});
    std::vector<float> gates(static_cast<std::size_t>(4 * H));
    const MatF w_ih_t = cell.parameter("weight_ih").value().transpose();
    const MatF w_hh_t = cell.parameter("weight_hh").value().transpose();
    selfplay::kernels::lstm_step(w_ih_t, w_hh_t, cell.parameter("bias_ih").value(), cell.parameter("bias_hh").value(),
                                 x.data(), h.data(), c.data(), gates.data());
    EXPECT_LT(max_abs_diff(s.h.value(), h), 1e-6) << "H = " << H;
    EXPECT_LT(max_abs_diff(s.c.value(), c), 1e-6) << "H = " << H;
  }
}

// detach / bptt: the summaries the rollout reads (write after write) are the
// rows batch_summaries recomputes on the tape, from a non-empty start.
TEST(RolloutEqualsTape, MemoryWritesEqualBatchSummaries) {
  for (auto kind : {MemoryKind::Last, MemoryKind::LastK, MemoryKind::Lstm}) {
    std::mt19937_64 rng(13);
    const int F = 9, E = 14;
    EpisodicMemory<float> memory(kind, F, 4, rng);
    for (int i = 0; i < 6; ++i) memory.write(random_mat(rng, 1, F).data());
    const auto start = memory.state();
    const MatF enc = random_mat(rng, E, F);
    MatF rollout(E, F);
    for (int e = 0; e < E; ++e) {
      rollout.row(e) = Eigen::Map<const MatF>(memory.summary(), 1, F);
      const MatF row = enc.row(e);
      memory.write(row.data());
    }
    const MatF tape = memory.batch_summaries(start, autograd::Tensor::constant(enc)).value();
    EXPECT_LT(max_abs_diff(tape, rollout), 1e-6) << selfplay::to_string(kind);
  }
}

// window: window_summary over the predecessors of each episode equals row e
// of window_summaries, for every number of predecessors (fewer than W at the
// start of a run) and batch size.
TEST(RolloutEqualsTape, WindowSummaryEqualsWindowSummaries) {
  for (auto kind : {MemoryKind::Last, MemoryKind::LastK, MemoryKind::Lstm}) {
    for (int P : {0, 1, 3, 4}) {
      for (int E : {1, 2, 9}) {
        std::mt19937_64 rng(17);
        const int F = 6, W = 4;
        EpisodicMemory<float> memory(kind, F, W, rng, W);
        ASSERT_EQ(memory.window(), kind == MemoryKind::Last ? 1 : W);
        if (P > memory.window()) continue;
        const MatF enc = random_mat(rng, P + E, F, 2.0f);  // one more row than needed, as the trainer passes
        const MatF tape = memory.window_summaries(autograd::Tensor::constant(enc), P, E).value();
        for (int e = 0; e < E; ++e) {
          const int from = std::max(0, P + e - memory.window());
          const MatF rows = enc.middleRows(from, P + e - from);
          // Row-major contiguous rows for window_summary.
          std::vector<float> flat;
          for (int i = 0; i < rows.rows(); ++i) {
            for (int f = 0; f < F; ++f) flat.push_back(rows(i, f));
          }
          MatF out(1, F);
          memory.window_summary(flat.data(), static_cast<int>(rows.rows()), out.data());
          EXPECT_LT(max_abs_diff(tape.row(e), out), 1e-6)
              << selfplay::to_string(kind) << " P " << P << " E " << E << " e " << e;
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Gradcheck of the whole window path: stored (s0, sT) tuples -> Alice's
// encodings -> the window summaries -> [h ; m] -> Alice's loss.

TEST(LearnedMemory, GradcheckFromStoredTuplesToAlicesLoss) {
  for (auto kind : {MemoryKind::Lstm, MemoryKind::LastK}) {
    SCOPED_TRACE(selfplay::to_string(kind));
    std::mt19937_64 rng(19);
    const int D = 3, F = 4, W = 3, P = 2, E = 3;
    AgentSpec spec;
    spec.obs_kind = envs::ObsKind::Dense;
    spec.obs_dim = D;
    spec.num_actions = 3;
    spec.features = F;
    spec.activation = Activation::Tanh;  // smooth: no kink for the differences to straddle
    spec.with_memory = true;
    Agent<double> agent(spec, rng);
    EpisodicMemory<double> memory(kind, F, W, rng, W);
    auto obs = [&](std::mt19937_64& r) {
      envs::Observation o(envs::ObsKind::Dense, D, 0);
      for (double& v : o.values()) v = 2.0 * nn::init::uniform01(r) - 1.0;
      return o;
    };
    // P tuples before the batch, then E episodes of Alice (2-4 steps each).
    selfplay::StepBuffer tuples(envs::ObsKind::Dense, D), steps(envs::ObsKind::Dense, D);
    for (int i = 0; i < P + E; ++i) {
      const auto s0 = obs(rng), sT = obs(rng);
      tuples.add_step(s0, &sT, 0);
    }
    for (int e = 0; e < E; ++e) {
      const auto g = obs(rng);
      const int T = 2 + e % 3;
      for (int t = 0; t < T; ++t) {
        steps.add_step(obs(rng), &g, static_cast<int>(rng() % 3));
        if (t == T - 1) steps.add_reward(0.5 * (e + 1));
      }
      steps.end_episode();
    }
    selfplay::Config config;
    config.critic_loss = selfplay::CriticLoss::Mse;
    config.gamma = 0.9;
    std::vector<std::string> names;
    std::vector<TensorD> inputs;
    for (auto& [n, p] : agent.named_parameters()) {
      names.push_back(n);
      inputs.push_back(TensorD::leaf(p.value(), true));
    }
    for (auto& [n, p] : memory.named_parameters()) {
      names.push_back("memory." + n);
      inputs.push_back(TensorD::leaf(p.value(), true));
    }
    ASSERT_EQ(inputs.size(), kind == MemoryKind::Lstm ? 10u : 6u);
    const auto& starts = steps.episode_start();
    // The network's outputs for Alice's steps, the memory path on the tape.
    auto outputs = [&](const std::vector<TensorD>& in) {
      for (std::size_t i = 0; i < in.size(); ++i) {
        if (names[i].rfind("memory.", 0) == 0) {
          memory.parameter(names[i].substr(7)) = in[i];
        } else {
          agent.parameter(names[i]) = in[i];
        }
      }
      const TensorD enc = agent.encodings_batch(tuples);
      const TensorD per_episode = memory.window_summaries(enc, P, E);
      autograd::SparseMatrix<double> select(steps.steps(), E);
      for (int e = 0; e < E; ++e) {
        for (int t = starts[e]; t < starts[e + 1]; ++t) select.insert(t, e) = 1.0;
      }
      select.makeCompressed();
      return agent.forward_batch(steps, autograd::sparse_matmul(select, per_episode));
    };
    // (1) Every logit and value of every step, as a function of all of
    // Alice's and the memory's parameters (the full Jacobian).
    const auto r = autograd::gradcheck(
        [&](const std::vector<TensorD>& in) {
          const auto out = outputs(in);
          return autograd::concat_cols<double>({out.logits, out.values});
        },
        inputs);
    EXPECT_TRUE(r) << r.report;
    // (2) Alice's loss itself. The update treats the advantage's V as a
    // constant (loss.cpp), which finite differences cannot: so V enters as
    // the constant it is at these parameters, and the critic's part of the
    // loss is covered by (1) through the values.
    const MatD v0 = outputs(inputs).values.value();
    auto fn = [&](const std::vector<TensorD>& in) {
      const auto out = outputs(in);
      return selfplay::update_loss(config, steps, out.logits, TensorD::constant(v0)).total;
    };
    const auto r2 = autograd::gradcheck(fn, inputs);
    EXPECT_TRUE(r2) << r2.report;
    // The gradient reaches the encoder and (lstm) the memory's weights.
    const auto out = outputs(inputs);
    selfplay::update_loss(config, steps, out.logits, out.values).total.backward();
    EXPECT_GT(inputs[0].grad().norm(), 0.0);
    if (kind == MemoryKind::Lstm) {
      for (std::size_t i = 6; i < inputs.size(); ++i) EXPECT_GT(inputs[i].grad().norm(), 0.0) << names[i];
    }
  }
}

// ---------------------------------------------------------------------------
// Training: the LSTM's weights move under window (at batch 1 and 16), not
// under detach; bptt at batch 1 cannot move them either (one episode per
// batch: its summary comes from the constant carried-in state).

selfplay::Config small_run(const std::string& env, int batch, selfplay::MemoryGrad grad) {
  selfplay::Config c;
  c.env = env;
  c.setting = selfplay::Setting::Memory;
  c.memory = MemoryKind::Lstm;
  c.memory_grad = grad;
  c.memory_window = 4;
  c.features = 10;
  c.batch_size = batch;
  c.target_ratio = 1;
  c.reservoir_size = 0;
  if (env == "acrobot") {
    c.t_max = 20;
    c.target_max_steps = 30;
    c.target_episodes = 12;
  } else {
    c.target_episodes = 16 * 4;
  }
  return c;
}

std::vector<MatF> lstm_weights(selfplay::Trainer& t) {
  std::vector<MatF> w;
  for (const auto& [n, p] : t.memory().named_parameters()) w.push_back(p.value());
  return w;
}

TEST(LearnedMemory, LstmWeightsMoveUnderWindowAndNotUnderDetach) {
  for (const auto& [env, batch] : std::vector<std::pair<std::string, int>>{{"acrobot", 1}, {"mazebase-lightkey", 16}}) {
    for (auto grad : {selfplay::MemoryGrad::Detach, selfplay::MemoryGrad::Bptt, selfplay::MemoryGrad::Window}) {
      if (grad == selfplay::MemoryGrad::Bptt && batch != 1) continue;
      selfplay::Trainer t(small_run(env, batch, grad));
      const auto before = lstm_weights(t);
      selfplay::Observer quiet;
      t.run(quiet);
      const auto after = lstm_weights(t);
      ASSERT_EQ(before.size(), 4u);
      double moved = 0.0;
      for (std::size_t i = 0; i < before.size(); ++i) {
        ASSERT_TRUE(after[i].allFinite());
        moved += (after[i] - before[i]).cwiseAbs().sum();
      }
      if (grad == selfplay::MemoryGrad::Window) {
        EXPECT_GT(moved, 0.0) << env << ": the LSTM did not learn under window";
      } else {
        EXPECT_EQ(moved, 0.0) << env << " " << selfplay::to_string(grad);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Exact resume with a window in flight: stop after a batch with the window
// partly filled (batch 2 of W = 4) or full, resume in a fresh trainer, and
// the records and the final checkpoint's bytes equal the uninterrupted run's.

struct Log : selfplay::Observer {
  std::ostringstream out;
  void on_target(const selfplay::TargetRecord& r) override { out << selfplay::to_json_line(r) << '\n'; }
  void on_selfplay(const selfplay::SelfPlayRecord& r) override { out << selfplay::to_json_line(r) << '\n'; }
  void on_update(const selfplay::UpdateRecord& r) override { out << selfplay::to_json_line(r) << '\n'; }
};

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(LearnedMemory, ResumeWithAWindowInFlightIsExact) {
  const auto dir = std::filesystem::temp_directory_path() / ("msp_window_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (auto kind : {MemoryKind::Lstm, MemoryKind::LastK}) {
    for (int stop_after : {1, 5}) {
      selfplay::Config c = small_run("mazebase-lightkey", 2, selfplay::MemoryGrad::Window);
      c.memory = kind;
      c.memory_k = 3;
      c.target_episodes = 16;
      c.reservoir_size = 4;
      Log whole;
      selfplay::Trainer a(c);
      a.run(whole);
      a.save_checkpoint(dir / "whole.safetensors");

      Log first, second;
      {
        selfplay::Trainer t(c);
        t.run(first, [&](selfplay::Trainer& tr) {
          if (tr.progress().batches == stop_after) {
            tr.save_checkpoint(dir / "mid.safetensors");
            return false;
          }
          return true;
        });
      }
      selfplay::Trainer b(c);
      b.load_checkpoint(dir / "mid.safetensors");
      b.run(second);
      b.save_checkpoint(dir / "resumed.safetensors");
      EXPECT_EQ(first.out.str() + second.out.str(), whole.out.str())
          << selfplay::to_string(kind) << " stop after " << stop_after;
      EXPECT_EQ(bytes_of(dir / "resumed.safetensors"), bytes_of(dir / "whole.safetensors"))
          << selfplay::to_string(kind) << " stop after " << stop_after;
    }
  }
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------
// The memory can learn a function of the episode history that no single
// episode reveals: given a stream of episodes whose end state is one of 6
// one-hot states, predict at episode i whether the end state of episode i-1
// repeats one of the end states of episodes i-W .. i-2 (W = 4). The encoder
// (Alice's first layer on [s0 ; sT]), the LSTM and a linear readout on the
// window summary are trained together with Adam on cross-entropy; the
// learned memory reaches an accuracy far above the best constant guess and
// above what the encoder alone (a frozen LSTM) can reach.

struct RepeatTask {
  static constexpr int kStates = 6, kW = 4;
  std::vector<int> ends;  // end state of each episode
  explicit RepeatTask(int n, std::uint64_t seed) {
    std::mt19937_64 r(seed);
    for (int i = 0; i < n; ++i) ends.push_back(static_cast<int>(r() % kStates));
  }
  // Label of the episode after position `last` (its predecessor): whether
  // ends[last] is among ends[last - kW + 1 .. last - 1].
  int label(int last) const {
    for (int j = last - kW + 1; j < last; ++j) {
      if (ends[static_cast<std::size_t>(j)] == ends[static_cast<std::size_t>(last)]) return 1;
    }
    return 0;
  }
};

double train_repeat_task(bool train_lstm, double* base_rate) {
  using selfplay::StepBuffer;
  const int D = RepeatTask::kStates, F = 16, W = RepeatTask::kW;
  std::mt19937_64 rng(23);
  AgentSpec spec;
  spec.obs_kind = envs::ObsKind::Dense;
  spec.obs_dim = D;
  spec.num_actions = 2;
  spec.features = F;
  spec.activation = Activation::Tanh;
  Agent<float> encoder(spec, rng);
  EpisodicMemory<float> memory(MemoryKind::Lstm, F, 1, rng, W);
  nn::BasicLinear<float> readout(nn::LinearOptions(F, 2), rng);
  std::vector<autograd::Tensor> params{encoder.features.weight(), encoder.features.bias(), readout.weight(),
                                       readout.bias()};
  if (train_lstm) {
    for (auto& p : memory.parameters()) params.push_back(p);
  }
  nn::optim::Adam opt(params, nn::optim::AdamOptions().lr(1e-2));
  envs::Observation s0(envs::ObsKind::Dense, D, 0), sT(envs::ObsKind::Dense, D, 0);
  // A batch: B windows of W consecutive episodes; the label is about the last.
  auto batch = [&](const RepeatTask& task, int first, int B, StepBuffer& tuples, std::vector<int>& labels) {
    tuples = StepBuffer(envs::ObsKind::Dense, D);
    labels.clear();
    for (int b = 0; b < B; ++b) {
      const int last = first + b + W - 1;
      for (int j = last - W + 1; j <= last; ++j) {
        std::fill(s0.values().begin(), s0.values().end(), 0.0);
        std::fill(sT.values().begin(), sT.values().end(), 0.0);
        s0.values()[0] = 1.0;  // every episode starts in the same state
        sT.values()[static_cast<std::size_t>(task.ends[static_cast<std::size_t>(j)])] = 1.0;
        tuples.add_step(s0, &sT, 0);
      }
      labels.push_back(task.label(last));
    }
  };
  // Window summaries of B independent windows: B calls of window_summaries
  // with P = W (each window's own W rows, E = 1).
  auto logits_of = [&](const StepBuffer& tuples, int B) {
    const autograd::Tensor enc = encoder.encodings_batch(tuples);
    std::vector<autograd::Tensor> rows;
    for (int b = 0; b < B; ++b) {
      rows.push_back(memory.window_summaries(autograd::slice_rows(enc, b * W, W), W, 1));
    }
    return readout.forward(autograd::concat_rows(rows));
  };
  const RepeatTask train(4000, 1);
  StepBuffer tuples;
  std::vector<int> labels;
  const int B = 32;
  for (int step = 0; step < 600; ++step) {
    const int first = static_cast<int>(rng() % static_cast<std::uint64_t>(train.ends.size() - B - W));
    batch(train, first, B, tuples, labels);
    const autograd::Tensor lp = autograd::log_softmax(logits_of(tuples, B));
    const autograd::Tensor loss = -autograd::mean(autograd::pick(lp, labels));
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  const RepeatTask test(1000, 2);
  const int N = 900;
  batch(test, 0, N, tuples, labels);
  const MatF logits = logits_of(tuples, N).value();
  int correct = 0, ones = 0;
  for (int i = 0; i < N; ++i) {
    const int guess = logits(i, 1) > logits(i, 0) ? 1 : 0;
    correct += guess == labels[static_cast<std::size_t>(i)];
    ones += labels[static_cast<std::size_t>(i)];
  }
  *base_rate = std::max(ones, N - ones) / static_cast<double>(N);
  return correct / static_cast<double>(N);
}

TEST(LearnedMemory, LearnsWhetherTheLastEndStateRepeatsAnEarlierOne) {
  double base = 0.0;
  const double learned = train_repeat_task(/*train_lstm=*/true, &base);
  double base2 = 0.0;
  const double frozen = train_repeat_task(/*train_lstm=*/false, &base2);
  std::printf("repeat task: best constant %.3f, frozen LSTM %.3f, learned LSTM %.3f\n", base, frozen, learned);
  EXPECT_GT(learned, 0.9);
  EXPECT_GT(learned, base + 0.3);
  EXPECT_GT(learned, frozen);
}

// ---------------------------------------------------------------------------
// Config

TEST(LearnedMemory, ConfigKeysAndRejections) {
  selfplay::Config c;
  c.env = "acrobot";
  c.set("memory.grad", "window");
  c.set("memory.window", "6");
  EXPECT_EQ(c.memory_grad, selfplay::MemoryGrad::Window);
  EXPECT_EQ(c.memory_window, 6);
  c.validate();
  c.set("memory.window", "0");
  EXPECT_THROW(c.validate(), selfplay::ConfigError);
  c.set("memory.window", "6");
  c.set("memory.write_after_update", "true");
  EXPECT_THROW(c.validate(), selfplay::ConfigError);
}

// ---------------------------------------------------------------------------
// The reference code's two switches (docs/deviations.md).

using selfplay_test::dense_obs;

// memory.write_after_update: at batch 1 the memory holds the last episode
// encoded with the weights after its update; without it, with the weights
// before (which the update has since changed).
TEST(ReferenceSwitches, WriteAfterUpdateEncodesWithTheNewWeights) {
  for (bool after : {false, true}) {
    selfplay::Config c = small_run("acrobot", 1, selfplay::MemoryGrad::Detach);
    c.memory = MemoryKind::Last;
    c.memory_write_after_update = after;
    c.reservoir_size = 1000;  // keeps every (s0, sT), in order
    c.target_episodes = 6;
    selfplay::Trainer t(c);
    selfplay::Observer quiet;
    t.run(quiet);
    const auto& last = t.reservoir().pairs().back();
    ASSERT_EQ(last.episode, t.progress().selfplay_episodes);
    std::vector<float> e(static_cast<std::size_t>(c.features));
    t.alice().encode(dense_obs(last.start), dense_obs(last.end), e.data());
    double diff = 0.0;
    for (int f = 0; f < c.features; ++f) diff += std::abs(e[static_cast<std::size_t>(f)] - t.memory().summary()[f]);
    if (after) {
      EXPECT_EQ(diff, 0.0);
    } else {
      EXPECT_GT(diff, 0.0);
    }
  }
}

// network.zero_goal_half = false: the no-self-play network reads [s] (D
// inputs, 2D with duplicate_grid), and trains.
TEST(ReferenceSwitches, NoSelfPlayNetworkReadsTheStateAlone) {
  for (const std::string env : {"acrobot", "mazebase-lightkey"}) {
    for (bool zero_half : {true, false}) {
      selfplay::Config c = small_run(env, env == "acrobot" ? 1 : 16, selfplay::MemoryGrad::Detach);
      c.setting = selfplay::Setting::NoSelfPlay;
      c.zero_goal_half = zero_half;
      c.duplicate_grid = env != "acrobot";
      selfplay::Trainer t(c);
      const int D = envs::make(env)->info().obs_dim;
      EXPECT_EQ(t.bob().features.weight().cols(), (env == "acrobot" ? 1 : 2) * (zero_half ? 2 : 1) * D);
      const MatF before = t.bob().features.weight().value();
      selfplay::Observer quiet;
      t.run(quiet);
      EXPECT_TRUE(t.bob().features.weight().value().allFinite());
      EXPECT_GT((t.bob().features.weight().value() - before).cwiseAbs().sum(), 0.0);
    }
  }
}

TEST(ReferenceSwitches, TheReferenceCodePresetSetsBoth) {
  const auto ref = selfplay::resolve_config({{"env", "acrobot"}, {"preset", "reference-code"}});
  EXPECT_FALSE(ref.zero_goal_half);
  EXPECT_TRUE(ref.memory_write_after_update);
  const auto paper = selfplay::resolve_config({{"env", "acrobot"}, {"preset", "paper"}});
  EXPECT_TRUE(paper.zero_goal_half);
  EXPECT_FALSE(paper.memory_write_after_update);
}

}  // namespace
