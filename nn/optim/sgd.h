#pragma once
/// nn::optim::SGD: torch.optim.SGD of PyTorch 1.13 (the single-tensor path),
/// with L2 weight decay, momentum, dampening and Nesterov momentum.

#include <string>
#include <utility>
#include <vector>

#include "nn/optim/grouped.h"

namespace nn::optim {

/// SGD's hyper-parameters. The learning rate has no default (PyTorch and
/// LibTorch require it); the rest default to 0 / false. One options type for
/// float and double optimizers: `SGDOptions(0.1).momentum(0.9)`.
class SGDOptions {
 public:
  explicit SGDOptions(double lr) : lr_(lr) {}
  SGDOptions& lr(double v) {
    lr_ = v;
    return *this;
  }
  SGDOptions& momentum(double v) {
    momentum_ = v;
    return *this;
  }
  SGDOptions& dampening(double v) {
    dampening_ = v;
    return *this;
  }
  SGDOptions& weight_decay(double v) {
    weight_decay_ = v;
    return *this;
  }
  SGDOptions& nesterov(bool v) {
    nesterov_ = v;
    return *this;
  }
  double lr() const { return lr_; }
  double momentum() const { return momentum_; }          ///< default 0
  double dampening() const { return dampening_; }        ///< default 0
  double weight_decay() const { return weight_decay_; }  ///< default 0
  bool nesterov() const { return nesterov_; }            ///< default false
  /// PyTorch's checks: lr, momentum, weight_decay >= 0; Nesterov needs
  /// momentum > 0 and dampening 0. nn::Error naming the option otherwise.
  void validate() const;

 private:
  double lr_;
  double momentum_ = 0.0;
  double dampening_ = 0.0;
  double weight_decay_ = 0.0;
  bool nesterov_ = false;
};

/// SGD. Per step of a parameter p with gradient g (PyTorch 1.13):
///   d = g + weight_decay p
///   momentum != 0: buf = d on the first step, else momentum buf + (1 - dampening) d
///                  ("momentum_buffer"); d = d + momentum buf (nesterov) or buf
///   p = p - lr d
/// State: the momentum_buffer slot when momentum != 0. Unlike PyTorch's SGD,
/// a step count is kept too (it tells whether the buffer exists yet), so the
/// state has "<param>.step" like every optimizer here.
template <typename T>
class BasicSGD : public GroupedOptimizer<T, SGDOptions> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Group = ParamGroup<T, SGDOptions>;

  /// nn::Error for invalid options or parameters (see Optimizer).
  BasicSGD(std::vector<std::pair<std::string, Tensor>> named_params, const SGDOptions& options);
  BasicSGD(const std::vector<Tensor>& params, const SGDOptions& options);
  /// Parameter groups, each with its own options or `defaults`.
  BasicSGD(const std::vector<Group>& groups, const SGDOptions& defaults);

 protected:
  std::vector<std::string> slot_names(const SGDOptions& options) const override;
  void update(const SGDOptions& options, autograd::Matrix<T>& p, const autograd::Matrix<T>& grad,
              detail::ParamState<T>& state) const override;
};

using SGD = BasicSGD<float>;
using SGDD = BasicSGD<double>;

extern template class GroupedOptimizer<float, SGDOptions>;
extern template class GroupedOptimizer<double, SGDOptions>;
extern template class BasicSGD<float>;
extern template class BasicSGD<double>;

}  // namespace nn::optim
