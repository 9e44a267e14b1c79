#include "nn/optim/rmsprop.h"

#include <cmath>

namespace nn::optim {

using autograd::Matrix;

void RMSpropOptions::validate() const {
  detail::require(lr_ >= 0.0, "RMSprop", "invalid learning rate " + std::to_string(lr_) + " (must be >= 0)");
  detail::require(eps_ >= 0.0, "RMSprop", "invalid epsilon " + std::to_string(eps_) + " (must be >= 0)");
  detail::require(momentum_ >= 0.0, "RMSprop", "invalid momentum " + std::to_string(momentum_) + " (must be >= 0)");
  detail::require(weight_decay_ >= 0.0, "RMSprop",
                  "invalid weight_decay " + std::to_string(weight_decay_) + " (must be >= 0)");
  detail::require(alpha_ >= 0.0, "RMSprop", "invalid alpha " + std::to_string(alpha_) + " (must be >= 0)");
}

template <typename T>
BasicRMSprop<T>::BasicRMSprop(std::vector<std::pair<std::string, Tensor>> named_params, const RMSpropOptions& options)
    : GroupedOptimizer<T, RMSpropOptions>("RMSprop", std::move(named_params), options) {}

template <typename T>
BasicRMSprop<T>::BasicRMSprop(const std::vector<Tensor>& params, const RMSpropOptions& options)
    : GroupedOptimizer<T, RMSpropOptions>("RMSprop", params, options) {}

template <typename T>
BasicRMSprop<T>::BasicRMSprop(const std::vector<Group>& groups, const RMSpropOptions& defaults)
    : GroupedOptimizer<T, RMSpropOptions>("RMSprop", groups, defaults) {}

template <typename T>
std::vector<std::string> BasicRMSprop<T>::slot_names(const RMSpropOptions& options) const {
  std::vector<std::string> names{"square_avg"};
  if (options.momentum() > 0.0) names.emplace_back("momentum_buffer");
  if (options.centered()) names.emplace_back("grad_avg");
  return names;
}

template <typename T>
void BasicRMSprop<T>::update(const RMSpropOptions& options, Matrix<T>& p, const Matrix<T>& grad,
                             detail::ParamState<T>& s) const {
  const T lr = static_cast<T>(options.lr());
  const T alpha = static_cast<T>(options.alpha());
  const T eps = static_cast<T>(options.eps());
  const T wd = static_cast<T>(options.weight_decay());
  const T momentum = static_cast<T>(options.momentum());
  const bool use_momentum = options.momentum() > 0.0;
  const std::size_t grad_avg_slot = use_momentum ? 2 : 1;

  Matrix<T> g = grad;
  if (options.weight_decay() != 0.0) g = g + wd * p;
  Matrix<T>& square_avg = s.slots[0];
  square_avg.array() = square_avg.array() * alpha + (T(1) - alpha) * g.array() * g.array();
  Matrix<T> avg;
  if (options.centered()) {
    Matrix<T>& grad_avg = s.slots[grad_avg_slot];
    grad_avg = grad_avg * alpha + g * (T(1) - alpha);
    avg = (square_avg.array() - grad_avg.array() * grad_avg.array()).sqrt().matrix();
  } else {
    avg = square_avg.array().sqrt().matrix();
  }
  avg.array() += eps;
  if (use_momentum) {
    Matrix<T>& buf = s.slots[1];
    buf.array() = buf.array() * momentum + g.array() / avg.array();
    p += -lr * buf;
  } else {
    p.array() += -lr * (g.array() / avg.array());
  }
}

template class BasicRMSprop<float>;
template class BasicRMSprop<double>;

}  // namespace nn::optim
