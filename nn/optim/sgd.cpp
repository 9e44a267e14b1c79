#include "nn/optim/sgd.h"

namespace nn::optim {

using autograd::Matrix;

void SGDOptions::validate() const {
  detail::require(lr_ >= 0.0, "SGD", "invalid learning rate " + std::to_string(lr_) + " (must be >= 0)");
  detail::require(momentum_ >= 0.0, "SGD", "invalid momentum " + std::to_string(momentum_) + " (must be >= 0)");
  detail::require(weight_decay_ >= 0.0, "SGD",
                  "invalid weight_decay " + std::to_string(weight_decay_) + " (must be >= 0)");
  detail::require(!nesterov_ || (momentum_ > 0.0 && dampening_ == 0.0), "SGD",
                  "Nesterov momentum requires a momentum > 0 and zero dampening");
}

template <typename T>
BasicSGD<T>::BasicSGD(std::vector<std::pair<std::string, Tensor>> named_params, const SGDOptions& options)
    : GroupedOptimizer<T, SGDOptions>("SGD", std::move(named_params), options) {}

template <typename T>
BasicSGD<T>::BasicSGD(const std::vector<Tensor>& params, const SGDOptions& options)
    : GroupedOptimizer<T, SGDOptions>("SGD", params, options) {}

template <typename T>
BasicSGD<T>::BasicSGD(const std::vector<Group>& groups, const SGDOptions& defaults)
    : GroupedOptimizer<T, SGDOptions>("SGD", groups, defaults) {}

template <typename T>
std::vector<std::string> BasicSGD<T>::slot_names(const SGDOptions& options) const {
  if (options.momentum() != 0.0) return {"momentum_buffer"};
  return {};
}

template <typename T>
void BasicSGD<T>::update(const SGDOptions& options, Matrix<T>& p, const Matrix<T>& grad,
                         detail::ParamState<T>& s) const {
  const T lr = static_cast<T>(options.lr());
  const T momentum = static_cast<T>(options.momentum());
  const T dampening = static_cast<T>(options.dampening());
  const T wd = static_cast<T>(options.weight_decay());
  Matrix<T> d = grad;
  if (options.weight_decay() != 0.0) d = d + wd * p;
  if (options.momentum() != 0.0) {
    Matrix<T>& buf = s.slots[0];
    if (s.step == 1) {
      buf = d;  // torch.clone(d_p).detach()
    } else {
      buf = buf * momentum + d * (T(1) - dampening);
    }
    if (options.nesterov()) {
      d = d + momentum * buf;
    } else {
      d = buf;
    }
  }
  p += -lr * d;
}

template class BasicSGD<float>;
template class BasicSGD<double>;

}  // namespace nn::optim
