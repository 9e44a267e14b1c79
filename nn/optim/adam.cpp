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
    : Optimizer<T>(std::move(named_params)), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
BasicAdam<T>::BasicAdam(const std::vector<Tensor>& params, const AdamOptions& options)
    : Optimizer<T>(params), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
std::vector<std::string> BasicAdam<T>::slot_names() const {
  std::vector<std::string> names{"exp_avg", "exp_avg_sq"};
  if (options_.amsgrad()) names.emplace_back("max_exp_avg_sq");
  return names;
}

template <typename T>
void BasicAdam<T>::set_lr(double lr) {
  detail::require(lr >= 0.0, "Adam::set_lr", "invalid learning rate " + std::to_string(lr) + " (must be >= 0)");
  options_.lr(lr);
}

template <typename T>
void BasicAdam<T>::step() {
  const T beta1 = static_cast<T>(options_.beta1());
  const T beta2 = static_cast<T>(options_.beta2());
  const T eps = static_cast<T>(options_.eps());
  const T wd = static_cast<T>(options_.weight_decay());
  const std::size_t num_slots = options_.amsgrad() ? 3 : 2;
  for (std::size_t i = 0; i < this->params_.size(); ++i) {
    auto& [name, param] = this->params_[i];
    const Matrix<T>* grad = detail::usable_grad("Adam::step", name, param);
    if (grad == nullptr) continue;
    Matrix<T>& p = param.value();
    detail::ParamState<T>& s = state_[i];
    detail::prepare_slots("Adam::step", name, p, num_slots, s);
    s.step += 1;

    Matrix<T> g = *grad;
    if (options_.weight_decay() != 0.0) g = g + wd * p;  // grad.add(param, alpha=weight_decay)
    Matrix<T>& exp_avg = s.slots[0];
    Matrix<T>& exp_avg_sq = s.slots[1];
    exp_avg = exp_avg * beta1 + g * (T(1) - beta1);
    exp_avg_sq.array() = exp_avg_sq.array() * beta2 + (T(1) - beta2) * g.array() * g.array();

    // Scalars in double, as PyTorch computes them in Python.
    const double t = static_cast<double>(s.step);
    const double bias_correction1 = 1.0 - std::pow(options_.beta1(), t);
    const double bias_correction2 = 1.0 - std::pow(options_.beta2(), t);
    const T step_size = static_cast<T>(options_.lr() / bias_correction1);
    const T bias_correction2_sqrt = static_cast<T>(std::sqrt(bias_correction2));

    const Matrix<T>* second = &exp_avg_sq;
    if (options_.amsgrad()) {
      Matrix<T>& max_exp_avg_sq = s.slots[2];
      max_exp_avg_sq = max_exp_avg_sq.cwiseMax(exp_avg_sq);
      second = &max_exp_avg_sq;
    }
    const auto denom = second->array().sqrt() / bias_correction2_sqrt + eps;
    p.array() += -step_size * (exp_avg.array() / denom);
  }
}

template <typename T>
NamedMatrices<T> BasicAdam<T>::state() const {
  return detail::export_state(this->params_, state_, slot_names());
}

template <typename T>
void BasicAdam<T>::load_state(const NamedMatrices<T>& state) {
  detail::import_state("Adam::load_state", this->params_, slot_names(), state, state_);
}

template class BasicAdam<float>;
template class BasicAdam<double>;

}  // namespace nn::optim
