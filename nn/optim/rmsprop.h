#pragma once
/// nn::optim::RMSprop: torch.optim.RMSprop of PyTorch 1.13 (the single-tensor
/// path), with L2 weight decay, momentum and the centered variant.

#include <string>
#include <utility>
#include <vector>

#include "nn/optim/grouped.h"

namespace nn::optim {

/// RMSprop's hyper-parameters with PyTorch's defaults; one options type for
/// float and double optimizers. Setters chain: `RMSpropOptions().lr(3e-3).alpha(0.97)`.
class RMSpropOptions {
 public:
  RMSpropOptions() = default;
  RMSpropOptions& lr(double v) {
    lr_ = v;
    return *this;
  }
  RMSpropOptions& alpha(double v) {
    alpha_ = v;
    return *this;
  }
  RMSpropOptions& eps(double v) {
    eps_ = v;
    return *this;
  }
  RMSpropOptions& weight_decay(double v) {
    weight_decay_ = v;
    return *this;
  }
  RMSpropOptions& momentum(double v) {
    momentum_ = v;
    return *this;
  }
  RMSpropOptions& centered(bool v) {
    centered_ = v;
    return *this;
  }
  double lr() const { return lr_; }                      ///< default 1e-2
  double alpha() const { return alpha_; }                ///< default 0.99
  double eps() const { return eps_; }                    ///< default 1e-8
  double weight_decay() const { return weight_decay_; }  ///< default 0
  double momentum() const { return momentum_; }          ///< default 0
  bool centered() const { return centered_; }            ///< default false
  /// PyTorch's checks: lr, eps, momentum, weight_decay, alpha >= 0;
  /// nn::Error naming the option otherwise.
  void validate() const;

 private:
  double lr_ = 1e-2;
  double alpha_ = 0.99;
  double eps_ = 1e-8;
  double weight_decay_ = 0.0;
  double momentum_ = 0.0;
  bool centered_ = false;
};

/// RMSprop. Per step of a parameter p with gradient g (PyTorch 1.13):
///   g   = g + weight_decay p
///   sq  = alpha sq + (1 - alpha) g^2                 ("square_avg")
///   ga  = alpha ga + (1 - alpha) g if centered       ("grad_avg")
///   avg = sqrt(sq - ga^2) if centered else sqrt(sq), then avg += eps
///   momentum > 0: buf = momentum buf + g / avg; p -= lr buf   ("momentum_buffer")
///   otherwise:    p -= lr g / avg
/// State slots: square_avg, then momentum_buffer (momentum > 0), then
/// grad_avg (centered).
template <typename T>
class BasicRMSprop : public GroupedOptimizer<T, RMSpropOptions> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Group = ParamGroup<T, RMSpropOptions>;

  /// nn::Error for invalid options or parameters (see Optimizer).
  explicit BasicRMSprop(std::vector<std::pair<std::string, Tensor>> named_params, const RMSpropOptions& options = {});
  explicit BasicRMSprop(const std::vector<Tensor>& params, const RMSpropOptions& options = {});
  /// Parameter groups, each with its own options or `defaults`.
  explicit BasicRMSprop(const std::vector<Group>& groups, const RMSpropOptions& defaults = {});

 protected:
  std::vector<std::string> slot_names(const RMSpropOptions& options) const override;
  void update(const RMSpropOptions& options, autograd::Matrix<T>& p, const autograd::Matrix<T>& grad,
              detail::ParamState<T>& state) const override;
};

using RMSprop = BasicRMSprop<float>;
using RMSpropD = BasicRMSprop<double>;

extern template class GroupedOptimizer<float, RMSpropOptions>;
extern template class GroupedOptimizer<double, RMSpropOptions>;
extern template class BasicRMSprop<float>;
extern template class BasicRMSprop<double>;

}  // namespace nn::optim
