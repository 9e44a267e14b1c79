#pragma once
/// selfplay::Agent: the actor-critic network of docs/selfplay.md, Networks.
///
///   x = [s ; g]            two observations side by side (2D wide)
///   h = act(W1 x + b1)     "features", width F (sparse input for MazeBase)
///   z = [h ; m]            with Alice's memory summary m (width F), else h
///   logits = Wa z + ba     "actor"; Alice has one extra action, STOP, last
///   V = Wc z + bc          "critic"
///
/// Two evaluation paths compute this same function: `act()` for the rollout
/// (raw kernels on the parameter values, no graph, no allocation; see
/// kernels.h Note [rollout without a tape]) and `forward_batch()` for the
/// update (the whole batch at once on the tape).

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <random>
#include <vector>

#include "autograd/sparse.h"
#include "autograd/tensor.h"
#include "envs/env.h"
#include "nn/linear.h"
#include "nn/module.h"
#include "selfplay/buffer.h"
#include "selfplay/config.h"

namespace selfplay {

/// The shape of an agent's network.
struct AgentSpec {
  envs::ObsKind obs_kind = envs::ObsKind::Dense;
  int obs_dim = 0;           ///< D; the input is 2D wide
  int num_actions = 0;       ///< including STOP for Alice
  int features = 50;         ///< F
  bool with_memory = false;  ///< heads see [h ; m] (2F) instead of h (F)
  Activation activation = Activation::Relu;
  /// B9: each observation enters twice, x = [s ; s ; g ; g] (4D wide);
  /// sparse observations only.
  bool duplicate_obs = false;
  /// false: the network reads [s] alone (D wide, or [s ; s] with
  /// duplicate_obs) and never a goal; the no-self-play baseline of the
  /// reference code (Config::zero_goal_half). Bob's target episodes only.
  bool goal_input = true;
};

template <typename T>
class Agent : public nn::BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Mat = autograd::Matrix<T>;

  /// Builds and initialises the network from `rng`: every weight
  /// Xavier-uniform, every bias U(+-1/sqrt(fan_in)) (docs/selfplay.md, Networks), in the order
  /// features, actor, critic. Error on an invalid spec.
  Agent(const AgentSpec& spec, std::mt19937_64& rng);

  const AgentSpec& spec() const { return spec_; }

  /// Must be called after the parameters change (optimizer step, load) or a
  /// parameter's tensor is replaced: the rollout kernels read transposed
  /// copies of the first-layer and actor weights, and the parameters' values
  /// through pointers taken here (Note [rollout parameter pointers] in agent.cpp).
  void refresh();

  /// Samples an action for input [s ; g] (g null: zeros) with memory summary
  /// `memory` (F values; required iff the spec has memory). No allocation.
  int act(const envs::Observation& s, const envs::Observation* g, const T* memory, std::mt19937_64& rng);
  /// The logits act() samples from (num_actions values, owned by the agent,
  /// valid until the next call of act or logits). No allocation.
  const T* logits(const envs::Observation& s, const envs::Observation* g, const T* memory);
  /// The memory encoding e = act(W1 [a ; b] + b1) (docs/selfplay.md, Alice's memory), into F values
  /// (tanh for a relu-tanh network: kernels::encoding_activation).
  void encode(const envs::Observation& a, const envs::Observation& b, T* out) const;

  /// Logits [N x A] and values [N x 1] of every step in `steps`, on the tape.
  /// `memory_rows` [N x F] (constant or on the tape) is required iff the spec
  /// has memory.
  struct Output {
    Tensor logits;
    Tensor values;
  };
  Output forward_batch(const StepBuffer& steps, const Tensor& memory_rows) const;
  /// Features h = act(W1 x + b1) [N x F] of a batch of inputs on the tape.
  Tensor features_batch(const StepBuffer& steps) const;
  /// The memory encodings of a batch of [s0 ; sT] inputs on the tape: as
  /// features_batch, with the encoding activation (see encode).
  Tensor encodings_batch(const StepBuffer& steps) const;

  nn::BasicLinear<T> features;
  nn::BasicLinear<T> actor;
  nn::BasicLinear<T> critic;

 private:
  Tensor first_layer(const StepBuffer& steps) const;

  AgentSpec spec_;
  // The values of features.weight, features.bias, actor.weight and
  // actor.bias, set by refresh() (Note [rollout parameter pointers]).
  const Mat* w1_ = nullptr;
  const Mat* b1_ = nullptr;
  const Mat* wa_ = nullptr;
  const Mat* ba_ = nullptr;
  // features.weight transposed [2D x F], for sparse rollouts; with
  // duplicate_obs the two copies of each column are summed (row j = columns
  // j + (j >= D ? D : 0) and that + D), so the rollout reads one row per one.
  Mat w1_t_;
  // actor.weight transposed [F or 2F x A], for the rollout's actor
  // (kernels::linear_transposed).
  Mat wa_t_;
  // Rollout scratch (sized once).
  std::vector<T> z_, logits_;
};

extern template class Agent<float>;
extern template class Agent<double>;

/// Builds the constant sparse input matrix [N x 2D] of a sparse StepBuffer;
/// with `duplicate` [N x 4D], each row [s ; s ; g ; g]. Without `goal` the
/// rows are [s] ([N x D]; [s ; s] with `duplicate`) and Error if a step has
/// a goal.
template <typename T>
autograd::SparseMatrix<T> sparse_inputs(const StepBuffer& steps, bool duplicate = false, bool goal = true);
/// Builds the dense input matrix [N x 2D] of a dense StepBuffer.
template <typename T>
autograd::Matrix<T> dense_inputs(const StepBuffer& steps);

}  // namespace selfplay
