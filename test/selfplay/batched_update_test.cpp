// The batched re-evaluation at update time equals building the loss step by
// step on the tape (docs/selfplay.md, Batches and schedule), to 1e-10 in double: dense (Acrobot) and sparse
// (MazeBase) inputs, without memory, with detached memory, and with bptt
// memory (last-k and LSTM).
#include <gtest/gtest.h>

#include <random>

#include "autograd/autograd.h"
#include "envs/registry.h"
#include "nn/functional.h"
#include "selfplay/agent.h"
#include "selfplay/loss.h"
#include "selfplay/memory.h"

namespace {

using autograd::TensorD;
using Mat = autograd::Matrix<double>;
using selfplay::Agent;
using selfplay::EpisodicMemory;
using selfplay::MemoryKind;
using selfplay::StepBuffer;

struct Batch {
  StepBuffer steps;
  StepBuffer encode;           // [s0 ; sT] per episode
  std::vector<Mat> summaries;  // detached summary per episode (rollout values)
};

// Plays `episodes` short episodes with the agent's own policy, writing the
// memory after each (as the trainer does) and giving each step a reward.
Batch rollout(const std::string& env_name, Agent<double>& agent, EpisodicMemory<double>* memory, int episodes,
              int max_steps, std::uint64_t seed) {
  envs::EnvOptions opts;
  opts.set("max_steps", "0");
  auto env = envs::make(env_name, opts);
  envs::Rng env_rng(seed);
  std::mt19937_64 rng(seed + 1);
  Batch b{
      StepBuffer(env->info().obs_kind, env->info().obs_dim), StepBuffer(env->info().obs_kind, env->info().obs_dim), {}};
  envs::Observation obs = env->make_observation(), s0 = env->make_observation();
  std::vector<double> enc(static_cast<std::size_t>(agent.spec().features));
  for (int e = 0; e < episodes; ++e) {
    env->reset(env_rng);
    env->observe(s0);
    obs = s0;
    const double* summary = memory != nullptr ? memory->summary() : nullptr;
    if (memory != nullptr) {
      b.summaries.push_back(Eigen::Map<const Mat>(summary, 1, memory->features()));
    }
    for (int t = 0; t < max_steps; ++t) {
      const int a = agent.act(obs, &s0, summary, rng);
      b.steps.add_step(obs, &s0, a);
      b.steps.add_reward(0.25 * ((t + e) % 3) - 0.3);
      env->step(a % env->num_actions());
      env->observe(obs);
    }
    b.steps.end_episode();
    b.encode.add_step(s0, &obs, 0);
    if (memory != nullptr) {
      agent.encode(s0, obs, enc.data());
      memory->write(enc.data());
    }
  }
  return b;
}

// With `duplicate`, the row [s ; g] becomes [s ; s ; g ; g] (B9).
TensorD input_row(const StepBuffer& s, int i, bool duplicate = false) {
  if (s.sparse()) {
    const int D = s.obs_dim();
    Mat x = Mat::Zero(1, duplicate ? 2 * s.input_dim() : s.input_dim());
    for (auto k = s.row_ptr()[static_cast<std::size_t>(i)]; k < s.row_ptr()[static_cast<std::size_t>(i) + 1]; ++k) {
      const int j = s.indices()[static_cast<std::size_t>(k)];
      if (!duplicate) {
        x(0, j) = 1.0;
      } else if (j < D) {
        x(0, j) = x(0, j + D) = 1.0;
      } else {
        x(0, j + D) = x(0, j + 2 * D) = 1.0;
      }
    }
    return TensorD::constant(x);  // dense row: a different code path than the batch
  }
  Mat x(1, s.input_dim());
  for (int j = 0; j < s.input_dim(); ++j) x(0, j) = s.dense()[static_cast<std::size_t>(i * s.input_dim() + j)];
  return TensorD::constant(x);
}

// docs/selfplay.md, Returns and losses one step at a time: every step's loss term built separately.
TensorD stepwise_loss(Agent<double>& agent, const Batch& b, EpisodicMemory<double>* memory, bool bptt,
                      const EpisodicMemory<double>::State& start, const selfplay::LossOptions& o, double gamma) {
  const auto returns = selfplay::discounted_returns(b.steps.rewards(), b.steps.episode_start(), gamma);
  const auto& starts = b.steps.episode_start();
  TensorD total = TensorD::scalar(0.0);
  // The memory, recomputed episode by episode on the tape (bptt).
  std::vector<TensorD> encodings;
  nn::BasicLSTMState<double> lstm_state{TensorD::constant(start.h), TensorD::constant(start.c)};
  for (int e = 0; e < b.steps.episodes(); ++e) {
    TensorD m;
    if (memory != nullptr && !bptt) m = TensorD::constant(b.summaries[static_cast<std::size_t>(e)]);
    if (memory != nullptr && bptt) {
      if (memory->kind() == MemoryKind::Lstm) {
        if (e > 0) lstm_state = memory->lstm().forward(encodings.back(), lstm_state);
        m = lstm_state.h;
      } else {
        // last-k: the k most recent of (start entries, oldest first) ++ encodings so far.
        std::vector<TensorD> items;
        for (int i = 0; i < start.count; ++i) {
          const int k = static_cast<int>(start.entries.rows());
          items.push_back(TensorD::constant(start.entries.row((start.head - start.count + i + k) % k)));
        }
        for (const auto& x : encodings) items.push_back(x);
        const int k = static_cast<int>(start.entries.rows());
        const int n = std::min<int>(k, static_cast<int>(items.size()));
        m = TensorD::constant(Mat::Zero(1, memory->features()));
        for (int i = static_cast<int>(items.size()) - n; i < static_cast<int>(items.size()); ++i) {
          m = m + items[static_cast<std::size_t>(i)] * (1.0 / n);
        }
      }
    }
    for (int t = starts[static_cast<std::size_t>(e)]; t < starts[static_cast<std::size_t>(e) + 1]; ++t) {
      TensorD h = agent.features.forward(input_row(b.steps, t, agent.spec().duplicate_obs));
      switch (agent.spec().activation) {
        case selfplay::Activation::Relu:
          h = autograd::relu(h);
          break;
        case selfplay::Activation::Tanh:
          h = autograd::tanh(h);
          break;
        case selfplay::Activation::ReluTanh:
          h = autograd::relu(autograd::tanh(h));
          break;
      }
      if (m.defined()) h = autograd::concat_cols(std::vector<TensorD>{h, m});
      const TensorD logits = agent.actor.forward(h);
      const TensorD v = agent.critic.forward(h);
      const double g = returns[static_cast<std::size_t>(t)];
      const double adv = g - v.item();
      const TensorD logp =
          autograd::pick(autograd::log_softmax(logits), {b.steps.actions()[static_cast<std::size_t>(t)]});
      TensorD term =
          -(logp * adv) +
          nn::functional::smooth_l1_loss(v, TensorD::scalar(g), nn::functional::Reduction::Sum) * o.critic_lambda;
      if (o.entropy_beta != 0) term = term - autograd::sum(nn::functional::entropy(logits)) * o.entropy_beta;
      total = total + term;
    }
    if (memory != nullptr && bptt) {
      TensorD enc = agent.features.forward(input_row(b.encode, e, agent.spec().duplicate_obs));
      // relu-tanh networks encode with tanh only (B5).
      enc = agent.spec().activation == selfplay::Activation::Relu ? autograd::relu(enc) : autograd::tanh(enc);
      encodings.push_back(enc);
    }
  }
  return total * (1.0 / o.batch_size);
}

TensorD batched_loss(Agent<double>& agent, const Batch& b, EpisodicMemory<double>* memory, bool bptt,
                     const EpisodicMemory<double>::State& start, const selfplay::LossOptions& o, double gamma) {
  TensorD rows;
  if (memory != nullptr) {
    const auto& starts = b.steps.episode_start();
    TensorD per_episode;
    if (bptt) {
      per_episode = memory->batch_summaries(start, agent.encodings_batch(b.encode));
    } else {
      Mat m(b.steps.episodes(), memory->features());
      for (int e = 0; e < b.steps.episodes(); ++e) m.row(e) = b.summaries[static_cast<std::size_t>(e)];
      per_episode = TensorD::constant(m);
    }
    autograd::SparseMatrix<double> sel(b.steps.steps(), b.steps.episodes());
    for (int e = 0; e < b.steps.episodes(); ++e) {
      for (int t = starts[static_cast<std::size_t>(e)]; t < starts[static_cast<std::size_t>(e) + 1]; ++t) {
        sel.insert(t, e) = 1.0;
      }
    }
    sel.makeCompressed();
    rows = autograd::sparse_matmul(sel, per_episode);
  }
  const auto out = agent.forward_batch(b.steps, rows);
  const auto returns = selfplay::discounted_returns(b.steps.rewards(), b.steps.episode_start(), gamma);
  return selfplay::actor_critic_loss(out.logits, out.values, b.steps.actions(), returns, o).total;
}

struct Case {
  std::string env;
  MemoryKind memory;
  bool bptt;
  selfplay::Activation act;
  bool duplicate = false;  ///< B9: [s ; s ; g ; g] inputs
};

class BatchedUpdate : public ::testing::TestWithParam<Case> {};

TEST_P(BatchedUpdate, EqualsStepByStep) {
  const Case c = GetParam();
  auto probe = envs::make(c.env);
  selfplay::AgentSpec spec;
  spec.obs_kind = probe->info().obs_kind;
  spec.obs_dim = probe->info().obs_dim;
  spec.num_actions = probe->info().num_actions + 1;
  spec.features = 6;
  spec.with_memory = c.memory != MemoryKind::None;
  spec.activation = c.act;
  spec.duplicate_obs = c.duplicate;
  std::mt19937_64 init(11);
  Agent<double> agent(spec, init);
  std::unique_ptr<EpisodicMemory<double>> memory;
  if (spec.with_memory) memory = std::make_unique<EpisodicMemory<double>>(c.memory, 6, 3, init);
  // Warm the memory so the batch starts from a non-trivial state.
  if (memory) rollout(c.env, agent, memory.get(), 2, 3, 5);
  const auto start = memory ? memory->state() : EpisodicMemory<double>::State{};
  const Batch b = rollout(c.env, agent, memory.get(), 4, 5, 9);

  selfplay::LossOptions o;
  o.critic_lambda = 0.4;
  o.entropy_beta = 0.02;
  o.batch_size = 4;
  std::vector<std::pair<std::string, TensorD>> params = agent.named_parameters();
  if (memory && c.bptt) {
    for (auto& [n, p] : memory->named_parameters()) params.emplace_back("memory." + n, p);
  }
  auto grads = [&](const TensorD& loss) {
    for (auto& [n, p] : params) p.zero_grad();
    loss.backward();
    std::vector<Mat> out;
    for (auto& [n, p] : params) out.push_back(p.has_grad() ? p.grad() : Mat::Zero(p.rows(), p.cols()));
    return out;
  };
  const TensorD batched = batched_loss(agent, b, memory.get(), c.bptt, start, o, 0.9);
  const double batched_value = batched.item();
  const auto gb = grads(batched);
  const TensorD stepwise = stepwise_loss(agent, b, memory.get(), c.bptt, start, o, 0.9);
  const auto gs = grads(stepwise);
  EXPECT_NEAR(batched_value, stepwise.item(), 1e-10);
  double worst = 0;
  for (std::size_t i = 0; i < params.size(); ++i) {
    ASSERT_EQ(gb[i].rows(), gs[i].rows());
    const double d = (gb[i] - gs[i]).cwiseAbs().maxCoeff();
    worst = std::max(worst, d);
    EXPECT_LT(d, 1e-10) << params[i].first;
  }
  // The gradients are not trivially zero.
  double norm = 0;
  for (const auto& g : gb) norm += g.squaredNorm();
  EXPECT_GT(norm, 1e-8);
  if (memory && c.bptt && c.memory == MemoryKind::Lstm) {
    EXPECT_GT(gb.back().squaredNorm() + gb[gb.size() - 2].squaredNorm(), 0.0) << "no gradient reached the LSTM";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, BatchedUpdate,
    ::testing::Values(Case{"acrobot", MemoryKind::None, false, selfplay::Activation::Relu},
                      Case{"acrobot", MemoryKind::LastK, false, selfplay::Activation::Tanh},
                      Case{"acrobot", MemoryKind::Lstm, true, selfplay::Activation::Tanh},
                      Case{"acrobot", MemoryKind::LastK, true, selfplay::Activation::Tanh},
                      Case{"mazebase-lightkey", MemoryKind::None, false, selfplay::Activation::Relu},
                      Case{"mazebase-lightkey", MemoryKind::Lstm, false, selfplay::Activation::Relu},
                      Case{"mazebase-lightkey", MemoryKind::Last, true, selfplay::Activation::Tanh},
                      Case{"mazebase-lightkey", MemoryKind::Lstm, true, selfplay::Activation::Tanh},
                      Case{"acrobot", MemoryKind::LastK, true, selfplay::Activation::ReluTanh},
                      Case{"mazebase-lightkey", MemoryKind::None, false, selfplay::Activation::ReluTanh, true},
                      Case{"mazebase-lightkey", MemoryKind::LastK, false, selfplay::Activation::ReluTanh, true},
                      Case{"mazebase-lightkey", MemoryKind::LastK, true, selfplay::Activation::ReluTanh, true}),
    [](const auto& info) {
      std::string n = info.param.env == "acrobot" ? "Acrobot" : "MazeBase";
      n += std::string("_") + selfplay::to_string(info.param.memory) + (info.param.bptt ? "_bptt" : "_detach");
      if (info.param.act == selfplay::Activation::ReluTanh) n += "_relu_tanh";
      if (info.param.duplicate) n += "_duplicated";
      for (auto& ch : n) {
        if (ch == '-') ch = '_';
      }
      return n;
    });

}  // namespace
