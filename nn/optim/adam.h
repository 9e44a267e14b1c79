#pragma once
/// nn::optim::Adam: torch.optim.Adam of PyTorch 1.13 (the single-tensor
/// path), with L2 weight decay added to the gradient and optional AMSGrad.

#include <string>
#include <utility>
#include <vector>

#include "nn/optim/grouped.h"

namespace nn::optim {

/// Adam's hyper-parameters with PyTorch's defaults; one options type for
/// float and double optimizers. Setters chain:
/// `AdamOptions().lr(1e-3).weight_decay(0)`.
class AdamOptions {
 public:
  AdamOptions() = default;
  AdamOptions& lr(double v) {
    lr_ = v;
    return *this;
  }
  AdamOptions& betas(double beta1, double beta2) {
    beta1_ = beta1;
    beta2_ = beta2;
    return *this;
  }
  AdamOptions& eps(double v) {
    eps_ = v;
    return *this;
  }
  AdamOptions& weight_decay(double v) {
    weight_decay_ = v;
    return *this;
  }
  AdamOptions& amsgrad(bool v) {
    amsgrad_ = v;
    return *this;
  }
  double lr() const { return lr_; }                      ///< default 1e-3
  double beta1() const { return beta1_; }                ///< default 0.9
  double beta2() const { return beta2_; }                ///< default 0.999
  double eps() const { return eps_; }                    ///< default 1e-8
  double weight_decay() const { return weight_decay_; }  ///< default 0
  bool amsgrad() const { return amsgrad_; }              ///< default false
  /// PyTorch's checks: lr, eps, weight_decay >= 0 and 0 <= beta < 1;
  /// nn::Error naming the option otherwise.
  void validate() const;

 private:
  double lr_ = 1e-3;
  double beta1_ = 0.9;
  double beta2_ = 0.999;
  double eps_ = 1e-8;
  double weight_decay_ = 0.0;
  bool amsgrad_ = false;
};

/// Adam. Per step t of a parameter p with gradient g (PyTorch 1.13):
///   g  = g + weight_decay p
///   m  = beta1 m + (1 - beta1) g             ("exp_avg")
///   v  = beta2 v + (1 - beta2) g^2           ("exp_avg_sq")
///   vm = max(vm, v) if amsgrad               ("max_exp_avg_sq")
///   p  = p - lr / (1 - beta1^t) * m / (sqrt(v or vm) / sqrt(1 - beta2^t) + eps)
/// State slots: exp_avg, exp_avg_sq, and max_exp_avg_sq with amsgrad.
template <typename T>
class BasicAdam : public GroupedOptimizer<T, AdamOptions> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Group = ParamGroup<T, AdamOptions>;

  /// nn::Error for invalid options or parameters (see Optimizer).
  explicit BasicAdam(std::vector<std::pair<std::string, Tensor>> named_params, const AdamOptions& options = {});
  explicit BasicAdam(const std::vector<Tensor>& params, const AdamOptions& options = {});
  /// Parameter groups, each with its own options or `defaults`.
  explicit BasicAdam(const std::vector<Group>& groups, const AdamOptions& defaults = {});

 protected:
  std::vector<std::string> slot_names(const AdamOptions& options) const override;
  void update(const AdamOptions& options, autograd::Matrix<T>& p, const autograd::Matrix<T>& grad,
              detail::ParamState<T>& state) const override;
};

using Adam = BasicAdam<float>;
using AdamD = BasicAdam<double>;

extern template class GroupedOptimizer<float, AdamOptions>;
extern template class GroupedOptimizer<double, AdamOptions>;
extern template class BasicAdam<float>;
extern template class BasicAdam<double>;

}  // namespace nn::optim
