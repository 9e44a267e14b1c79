#include "selfplay/agent.h"

#include <string>

#include "autograd/ops.h"
#include "nn/init.h"
#include "selfplay/kernels.h"

namespace selfplay {

namespace {

const AgentSpec& checked(const AgentSpec& s) {
  if (s.obs_dim < 1) throw Error("Agent: obs_dim must be positive, got " + std::to_string(s.obs_dim));
  if (s.num_actions < 1 || s.num_actions > kernels::kMaxActions) {
    throw Error("Agent: num_actions must be in [1, " + std::to_string(kernels::kMaxActions) + "], got " +
                std::to_string(s.num_actions));
  }
  if (s.features < 1) throw Error("Agent: features must be positive, got " + std::to_string(s.features));
  if (!s.goal_input && s.with_memory) throw Error("Agent: a network without a goal input has no memory");
  if (s.duplicate_obs && s.obs_kind != envs::ObsKind::SparseBinary) {
    throw Error("Agent: duplicate_obs needs sparse (MazeBase grid) observations");
  }
  return s;
}

}  // namespace

template <typename T>
Agent<T>::Agent(const AgentSpec& spec, std::mt19937_64& rng)
    : features(nn::LinearOptions(
                   Eigen::Index{checked(spec).duplicate_obs ? 2 : 1} * (spec.goal_input ? 2 : 1) * spec.obs_dim,
                   spec.features),
               rng),
      actor(nn::LinearOptions(spec.with_memory ? 2 * spec.features : spec.features, spec.num_actions), rng),
      critic(nn::LinearOptions(spec.with_memory ? 2 * spec.features : spec.features, 1), rng),
      spec_(spec) {
  this->register_module("features", features);
  this->register_module("actor", actor);
  this->register_module("critic", critic);
  // docs/selfplay.md, Networks: Xavier-uniform weights; biases keep PyTorch's Linear default.
  nn::init::xavier_uniform_(features.weight(), rng);
  nn::init::xavier_uniform_(actor.weight(), rng);
  nn::init::xavier_uniform_(critic.weight(), rng);
  z_.assign(static_cast<std::size_t>(spec.with_memory ? 2 * spec.features : spec.features), T(0));
  logits_.assign(static_cast<std::size_t>(spec.num_actions), T(0));
  refresh();
}

// Note [rollout parameter pointers]
// Agent::logits runs once per environment step. Asking the modules for
// features.weight() and the others by name costs a BasicModule::parameter
// lookup with string comparisons each, about 420 instructions per Acrobot
// step for four of them (docs/performance.md). The values are matrices owned
// by the parameters' shared tensors, which stay where they are when the
// optimizer writes them in place, when a checkpoint is loaded into them, and
// when the agent is moved; so refresh() takes their addresses once and the
// rollout reads through them. Only replacing a parameter's tensor handle
// needs a refresh() for these, as a value change already does for the
// transposed copies w1_t_ and wa_t_.
template <typename T>
void Agent<T>::refresh() {
  w1_ = &features.weight().value();
  b1_ = &features.bias().value();
  wa_ = &actor.weight().value();
  ba_ = &actor.bias().value();
  wa_t_ = wa_->transpose();
  if (spec_.obs_kind != envs::ObsKind::SparseBinary) return;
  if (!spec_.duplicate_obs) {
    w1_t_ = features.weight().value().transpose();
    return;
  }
  const Eigen::Index D = spec_.obs_dim;
  const Mat& w = features.weight().value();  // [F x 4D]: s, s, g, g (or [F x 2D]: s, s)
  if (!spec_.goal_input) {
    w1_t_ = (w.middleCols(0, D) + w.middleCols(D, D)).transpose();
    return;
  }
  w1_t_.resize(2 * D, w.rows());
  w1_t_.topRows(D) = (w.middleCols(0, D) + w.middleCols(D, D)).transpose();
  w1_t_.bottomRows(D) = (w.middleCols(2 * D, D) + w.middleCols(3 * D, D)).transpose();
}

template <typename T>
int Agent<T>::act(const envs::Observation& s, const envs::Observation* g, const T* memory, std::mt19937_64& rng) {
  return kernels::sample_softmax(logits(s, g, memory), spec_.num_actions, rng);
}

template <typename T>
const T* Agent<T>::logits(const envs::Observation& s, const envs::Observation* g, const T* memory) {
  if (!spec_.goal_input && g != nullptr) throw Error("Agent::act: this network has no goal input");
  const Mat& b1 = *b1_;
  const Eigen::Index F = spec_.features;
  if (spec_.obs_kind == envs::ObsKind::SparseBinary) {
    std::span<const std::int32_t> none;
    kernels::sparse_features(w1_t_, b1.data(), s.indices(), g != nullptr ? g->indices() : none, spec_.obs_dim,
                             spec_.activation, z_.data());
  } else {
    kernels::dense_features(*w1_, b1.data(), s.values().data(), spec_.obs_dim,
                            g != nullptr ? g->values().data() : nullptr, spec_.obs_dim, spec_.activation, z_.data());
  }
  if (spec_.with_memory) {
    for (Eigen::Index f = 0; f < F; ++f) z_[static_cast<std::size_t>(F + f)] = memory[f];
  }
  kernels::linear_transposed(wa_t_, ba_->data(), z_.data(), logits_.data());
  return logits_.data();
}

template <typename T>
void Agent<T>::encode(const envs::Observation& a, const envs::Observation& b, T* out) const {
  const Mat& b1 = *b1_;
  const Activation act = kernels::encoding_activation(spec_.activation);
  if (spec_.obs_kind == envs::ObsKind::SparseBinary) {
    kernels::sparse_features(w1_t_, b1.data(), a.indices(), b.indices(), spec_.obs_dim, act, out);
  } else {
    kernels::dense_features(*w1_, b1.data(), a.values().data(), spec_.obs_dim, b.values().data(), spec_.obs_dim, act,
                            out);
  }
}

namespace {

template <typename T>
autograd::BasicTensor<T> activate(const autograd::BasicTensor<T>& x, Activation act) {
  switch (act) {
    case Activation::Relu:
      return autograd::relu(x);
    case Activation::Tanh:
      return autograd::tanh(x);
    case Activation::ReluTanh:
      return autograd::relu(autograd::tanh(x));
  }
  return x;
}

}  // namespace

template <typename T>
typename Agent<T>::Tensor Agent<T>::first_layer(const StepBuffer& steps) const {
  if (steps.obs_dim() != spec_.obs_dim || steps.sparse() != (spec_.obs_kind == envs::ObsKind::SparseBinary)) {
    throw Error("Agent::features_batch: the buffer's observations (" + std::to_string(steps.obs_dim()) +
                (steps.sparse() ? " sparse" : " dense") + ") do not match the network (" +
                std::to_string(spec_.obs_dim) + ")");
  }
  if (!spec_.goal_input) {
    if (steps.sparse()) return features.forward(sparse_inputs<T>(steps, spec_.duplicate_obs, /*goal=*/false));
    return features.forward(Tensor::constant(dense_inputs<T>(steps).leftCols(spec_.obs_dim).eval()));
  }
  if (steps.sparse()) return features.forward(sparse_inputs<T>(steps, spec_.duplicate_obs));
  return features.forward(Tensor::constant(dense_inputs<T>(steps)));
}

template <typename T>
typename Agent<T>::Tensor Agent<T>::features_batch(const StepBuffer& steps) const {
  return activate(first_layer(steps), spec_.activation);
}

template <typename T>
typename Agent<T>::Tensor Agent<T>::encodings_batch(const StepBuffer& steps) const {
  return activate(first_layer(steps), kernels::encoding_activation(spec_.activation));
}

template <typename T>
typename Agent<T>::Output Agent<T>::forward_batch(const StepBuffer& steps, const Tensor& memory_rows) const {
  Tensor z = features_batch(steps);
  if (spec_.with_memory) {
    if (!memory_rows.defined() || memory_rows.rows() != z.rows() || memory_rows.cols() != spec_.features) {
      throw Error("Agent::forward_batch: the memory rows must be [" + std::to_string(z.rows()) + " x " +
                  std::to_string(spec_.features) + "]");
    }
    z = autograd::concat_cols(std::vector<Tensor>{z, memory_rows});
  }
  return Output{actor.forward(z), critic.forward(z)};
}

template <typename T>
autograd::SparseMatrix<T> sparse_inputs(const StepBuffer& steps, bool duplicate, bool goal) {
  const auto& rp = steps.row_ptr();
  const auto& idx = steps.indices();
  const int width = goal ? steps.input_dim() : steps.obs_dim();
  if (!goal) {
    for (std::int32_t j : idx) {
      if (j >= steps.obs_dim()) throw Error("sparse_inputs: a step has a goal but the network reads [s] alone");
    }
  }
  if (!duplicate) {
    autograd::SparseMatrix<T> x(steps.steps(), width);
    x.resizeNonZeros(static_cast<Eigen::Index>(idx.size()));
    for (std::size_t i = 0; i < rp.size(); ++i) x.outerIndexPtr()[i] = static_cast<int>(rp[i]);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      x.innerIndexPtr()[k] = idx[k];
      x.valuePtr()[k] = T(1);
    }
    return x;
  }
  // A row's stored indices are s's (< D, sorted) then g's + D (sorted); the
  // duplicated row [s ; s ; g ; g] keeps its columns sorted: s, s + D, then
  // g + 2D, g + 3D.
  const std::int32_t D = steps.obs_dim();
  autograd::SparseMatrix<T> x(steps.steps(), 2 * width);
  x.resizeNonZeros(static_cast<Eigen::Index>(2 * idx.size()));
  int* inner = x.innerIndexPtr();
  std::size_t k = 0;
  x.outerIndexPtr()[0] = 0;
  for (std::size_t i = 0; i + 1 < rp.size(); ++i) {
    const auto b = static_cast<std::size_t>(rp[i]), e = static_cast<std::size_t>(rp[i + 1]);
    std::size_t mid = b;
    while (mid < e && idx[mid] < D) ++mid;
    for (std::size_t j = b; j < mid; ++j) inner[k++] = idx[j];
    for (std::size_t j = b; j < mid; ++j) inner[k++] = idx[j] + D;
    for (std::size_t j = mid; j < e; ++j) inner[k++] = idx[j] + D;
    for (std::size_t j = mid; j < e; ++j) inner[k++] = idx[j] + 2 * D;
    x.outerIndexPtr()[i + 1] = static_cast<int>(k);
  }
  for (std::size_t j = 0; j < k; ++j) x.valuePtr()[j] = T(1);
  return x;
}

template <typename T>
autograd::Matrix<T> dense_inputs(const StepBuffer& steps) {
  const Eigen::Index n = steps.steps(), w = steps.input_dim();
  autograd::Matrix<T> x(n, w);
  const std::vector<double>& d = steps.dense();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < w; ++j) x(i, j) = static_cast<T>(d[static_cast<std::size_t>(i * w + j)]);
  }
  return x;
}

template class Agent<float>;
template class Agent<double>;
template autograd::SparseMatrix<float> sparse_inputs(const StepBuffer&, bool, bool);
template autograd::SparseMatrix<double> sparse_inputs(const StepBuffer&, bool, bool);
template autograd::Matrix<float> dense_inputs(const StepBuffer&);
template autograd::Matrix<double> dense_inputs(const StepBuffer&);

}  // namespace selfplay
