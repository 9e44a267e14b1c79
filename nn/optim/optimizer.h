#pragma once
/// nn::optim::Optimizer: the base of Adam, RMSprop and SGD (PyTorch's
/// formulas and defaults). Parameters are held by name; optimizer state is
/// exported and restored as named tensors, so checkpoints never depend on the
/// order parameters were listed in.

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn::optim {

/// Named tensors: optimizer state, module weights, checkpoint sections.
template <typename T>
using NamedMatrices = std::vector<std::pair<std::string, autograd::Matrix<T>>>;

template <typename T>
class Optimizer {
 public:
  using Tensor = autograd::BasicTensor<T>;

  /// Parameters with their names (module.named_parameters()); state is keyed
  /// by these names.
  explicit Optimizer(std::vector<std::pair<std::string, Tensor>> named_params);
  /// Unnamed parameters (module.parameters()): named "0", "1", ... by
  /// position, as PyTorch's optimizer state_dict does.
  explicit Optimizer(const std::vector<Tensor>& params);
  virtual ~Optimizer() = default;

  /// Applies one update from the parameters' current gradients. Parameters
  /// without a gradient are skipped (as PyTorch skips grad None).
  virtual void step() = 0;
  /// Zeroes every parameter's gradient.
  void zero_grad();

  /// The state as named tensors: "<param>.<slot>" (e.g. "actor.weight.exp_avg")
  /// and per-parameter step counts as [1 x 1] "<param>.step".
  virtual NamedMatrices<T> state() const = 0;
  /// Restores `state()` output; nn::Error naming the entry on a missing
  /// name, an unexpected name or a shape mismatch.
  virtual void load_state(const NamedMatrices<T>& state) = 0;

  const std::vector<std::pair<std::string, Tensor>>& named_params() const { return params_; }
  /// The learning rate now in use (schedules may change it).
  virtual double lr() const = 0;
  virtual void set_lr(double lr) = 0;

 protected:
  std::vector<std::pair<std::string, Tensor>> params_;
};

/// Rescales gradients in place so that their global L2 norm is at most
/// `max_norm` (torch.nn.utils.clip_grad_norm_, norm type 2); returns the norm
/// before clipping. Parameters without a gradient are ignored.
template <typename T>
double clip_grad_norm_(const std::vector<autograd::BasicTensor<T>>& params, double max_norm);
/// clip_grad_norm_ of a brace list: `clip_grad_norm_({w, b}, 1.0)`.
template <typename T>
double clip_grad_norm_(std::initializer_list<autograd::BasicTensor<T>> params, double max_norm) {
  return clip_grad_norm_(std::vector<autograd::BasicTensor<T>>(params), max_norm);
}

}  // namespace nn::optim
