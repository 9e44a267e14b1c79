#include "nn/optim/adam.h"

#include <cmath>

namespace nn::optim {

using autograd::Matrix;

void AdamOptions::validate() const {
  detail::require(lr_ >= 0.0, "Adam", "invalid learning rate " + std::to_string(lr_) + " (must be >= 0)");
  detail::require(eps_ >= 0.0, "Adam", "invalid epsilon " + std::to_string(eps_) + " (must be >= 0)");
  detail::require(beta1_ >= 0.0 && beta1_ < 1.0, "Adam",
                  "invalid beta1 " + std::to_string(beta1_) + " (must be in [0, 1))");
  detail::require(beta2_ >= 0.0 && beta2_ < 1.0, "Adam",
                  "invalid beta2 " + std::to_string(beta2_) + " (must be in [0, 1))");
  detail::require(weight_decay_ >= 0.0, "Adam",
                  "invalid weight_decay " + std::to_string(weight_decay_) + " (must be >= 0)");
}

template <typename T>
BasicAdam<T>::BasicAdam(std::vector<std::pair<std::string, Tensor>> named_params, const AdamOptions& options)
    : GroupedOptimizer<T, AdamOptions>("Adam", std::move(named_params), options) {}

template <typename T>
BasicAdam<T>::BasicAdam(const std::vector<Tensor>& params, const AdamOptions& options)
    : GroupedOptimizer<T, AdamOptions>("Adam", params, options) {}

template <typename T>
BasicAdam<T>::BasicAdam(const std::vector<Group>& groups, const AdamOptions& defaults)
    : GroupedOptimizer<T, AdamOptions>("Adam", groups, defaults) {}

template <typename T>
std::vector<std::string> BasicAdam<T>::slot_names(const AdamOptions& options) const {
  std::vector<std::string> names{"exp_avg", "exp_avg_sq"};
  if (options.amsgrad()) names.emplace_back("max_exp_avg_sq");
  return names;
}

template <typename T>
void BasicAdam<T>::update(const AdamOptions& options, Matrix<T>& p, const Matrix<T>& grad,
                          detail::ParamState<T>& s) const {
  const T beta1 = static_cast<T>(options.beta1());
  const T beta2 = static_cast<T>(options.beta2());
  const T eps = static_cast<T>(options.eps());
  const T wd = static_cast<T>(options.weight_decay());
  Matrix<T> g = grad;
  if (options.weight_decay() != 0.0) g = g + wd * p;  // grad.add(param, alpha=weight_decay)
  Matrix<T>& exp_avg = s.slots[0];
  Matrix<T>& exp_avg_sq = s.slots[1];
  exp_avg = exp_avg * beta1 + g * (T(1) - beta1);
  exp_avg_sq.array() = exp_avg_sq.array() * beta2 + (T(1) - beta2) * g.array() * g.array();

  // Scalars in double, as PyTorch computes them in Python.
  const double t = static_cast<double>(s.step);
  const double bias_correction1 = 1.0 - std::pow(options.beta1(), t);
  const double bias_correction2 = 1.0 - std::pow(options.beta2(), t);
  const T step_size = static_cast<T>(options.lr() / bias_correction1);
  const T bias_correction2_sqrt = static_cast<T>(std::sqrt(bias_correction2));

  const Matrix<T>* second = &exp_avg_sq;
  if (options.amsgrad()) {
    Matrix<T>& max_exp_avg_sq = s.slots[2];
    max_exp_avg_sq = max_exp_avg_sq.cwiseMax(exp_avg_sq);
    second = &max_exp_avg_sq;
  }
  const auto denom = second->array().sqrt() / bias_correction2_sqrt + eps;
  p.array() += -step_size * (exp_avg.array() / denom);
}

template class BasicAdam<float>;
template class BasicAdam<double>;

}  // namespace nn::optim
