#pragma once
/// nn::optim::Optimizer: the base of Adam, RMSprop and SGD (PyTorch's
/// formulas and defaults). Parameters are held by name; optimizer state is
/// exported and restored as named tensors, so checkpoints never depend on the
/// order parameters were listed in.

#include <cstddef>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn::optim {

/// Named tensors: optimizer state, module weights, checkpoint sections.
template <typename T>
using NamedMatrices = std::vector<std::pair<std::string, autograd::Matrix<T>>>;

/// What a learning-rate scheduler sees of an optimizer, for float and double
/// alike: its parameter groups' learning rates.
class OptimizerBase {
 public:
  virtual ~OptimizerBase() = default;
  /// The learning rate now in use (of group 0 when there are several).
  virtual double lr() const = 0;
  /// Sets the learning rate of every group.
  virtual void set_lr(double lr) = 0;
  /// The number of parameter groups (1 unless built from groups).
  virtual std::size_t num_param_groups() const { return 1; }
  /// Group `group`'s learning rate; nn::Error for a group that does not exist.
  virtual double lr(std::size_t group) const;
  /// Sets group `group`'s learning rate; nn::Error for a group that does not
  /// exist or a negative rate.
  virtual void set_lr(std::size_t group, double lr);
};

/// A parameter group (PyTorch's param_groups entry, LibTorch's
/// OptimizerParamGroup): parameters with their own options, or the
/// optimizer's defaults when `options` is empty. Parameters given without
/// names are named by their position among all groups' parameters ("0",
/// "1", ...), as PyTorch's optimizer state_dict numbers them.
template <typename T, typename Options>
struct ParamGroup {
  /// Named parameters (module.named_parameters()), the defaults' options.
  ParamGroup(std::vector<std::pair<std::string, autograd::BasicTensor<T>>> named) : params(std::move(named)) {}
  /// Named parameters with their own options.
  ParamGroup(std::vector<std::pair<std::string, autograd::BasicTensor<T>>> named, Options opts)
      : params(std::move(named)), options(std::move(opts)) {}
  /// Unnamed parameters, the defaults' options.
  ParamGroup(const std::vector<autograd::BasicTensor<T>>& unnamed) : tensors(unnamed) {}
  /// Unnamed parameters with their own options.
  ParamGroup(const std::vector<autograd::BasicTensor<T>>& unnamed, Options opts)
      : tensors(unnamed), options(std::move(opts)) {}

  std::vector<std::pair<std::string, autograd::BasicTensor<T>>> params;
  std::vector<autograd::BasicTensor<T>> tensors;  ///< the unnamed form
  std::optional<Options> options;
};

template <typename T>
class Optimizer : public OptimizerBase {
 public:
  using Tensor = autograd::BasicTensor<T>;

  /// Parameters with their names (module.named_parameters()); state is keyed
  /// by these names.
  explicit Optimizer(std::vector<std::pair<std::string, Tensor>> named_params);
  /// Unnamed parameters (module.parameters()): named "0", "1", ... by
  /// position, as PyTorch's optimizer state_dict does.
  explicit Optimizer(const std::vector<Tensor>& params);
  ~Optimizer() override = default;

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
  using OptimizerBase::lr;
  using OptimizerBase::set_lr;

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
