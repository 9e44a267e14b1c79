#pragma once
/// nn::optim::AdamW: torch.optim.AdamW of PyTorch 1.13 (the single-tensor
/// path): Adam with decoupled weight decay, optional AMSGrad.

#include <string>
#include <utility>
#include <vector>

#include "nn/optim/grouped.h"

namespace nn::optim {

/// AdamW's hyper-parameters with PyTorch's defaults (weight_decay 1e-2, not
/// Adam's 0); one options type for float and double optimizers:
/// `AdamWOptions().lr(3e-3).weight_decay(0.05)`.
class AdamWOptions {
 public:
  AdamWOptions() = default;
  AdamWOptions& lr(double v) {
    lr_ = v;
    return *this;
  }
  AdamWOptions& betas(double beta1, double beta2) {
    beta1_ = beta1;
    beta2_ = beta2;
    return *this;
  }
  AdamWOptions& eps(double v) {
    eps_ = v;
    return *this;
  }
  AdamWOptions& weight_decay(double v) {
    weight_decay_ = v;
    return *this;
  }
  AdamWOptions& amsgrad(bool v) {
    amsgrad_ = v;
    return *this;
  }
  double lr() const { return lr_; }                      ///< default 1e-3
  double beta1() const { return beta1_; }                ///< default 0.9
  double beta2() const { return beta2_; }                ///< default 0.999
  double eps() const { return eps_; }                    ///< default 1e-8
  double weight_decay() const { return weight_decay_; }  ///< default 1e-2
  bool amsgrad() const { return amsgrad_; }              ///< default false
  /// PyTorch's checks: lr, eps, weight_decay >= 0 and 0 <= beta < 1;
  /// nn::Error naming the option otherwise.
  void validate() const;

 private:
  double lr_ = 1e-3;
  double beta1_ = 0.9;
  double beta2_ = 0.999;
  double eps_ = 1e-8;
  double weight_decay_ = 1e-2;
  bool amsgrad_ = false;
};

/// AdamW. Per step t of a parameter p with gradient g, in PyTorch 1.13's
/// order (torch/optim/adamw.py, _single_tensor_adamw):
///   p  = p (1 - lr weight_decay)              (decoupled: g is not changed)
///   m  = beta1 m + (1 - beta1) g              ("exp_avg")
///   v  = beta2 v + (1 - beta2) g^2            ("exp_avg_sq")
///   vm = max(vm, v) if amsgrad                ("max_exp_avg_sq")
///   p  = p + (-lr / (1 - beta1^t)) m / (sqrt(v or vm) / sqrt(1 - beta2^t) + eps)
/// The scalars (1 - lr weight_decay, the bias corrections, the step size)
/// are computed in double as PyTorch computes them in Python; the last line
/// is addcdiv's (value m) / denom. State slots: exp_avg, exp_avg_sq, and
/// max_exp_avg_sq with amsgrad.
template <typename T>
class BasicAdamW : public GroupedOptimizer<T, AdamWOptions> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Group = ParamGroup<T, AdamWOptions>;

  /// nn::Error for invalid options or parameters (see Optimizer).
  explicit BasicAdamW(std::vector<std::pair<std::string, Tensor>> named_params, const AdamWOptions& options = {});
  explicit BasicAdamW(const std::vector<Tensor>& params, const AdamWOptions& options = {});
  /// Parameter groups, each with its own options or `defaults`.
  explicit BasicAdamW(const std::vector<Group>& groups, const AdamWOptions& defaults = {});

 protected:
  std::vector<std::string> slot_names(const AdamWOptions& options) const override;
  void update(const AdamWOptions& options, autograd::Matrix<T>& p, const autograd::Matrix<T>& grad,
              detail::ParamState<T>& state) const override;
};

using AdamW = BasicAdamW<float>;
using AdamWD = BasicAdamW<double>;

extern template class GroupedOptimizer<float, AdamWOptions>;
extern template class GroupedOptimizer<double, AdamWOptions>;
extern template class BasicAdamW<float>;
extern template class BasicAdamW<double>;

}  // namespace nn::optim
