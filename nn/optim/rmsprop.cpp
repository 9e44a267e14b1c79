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
    : Optimizer<T>(std::move(named_params)), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
BasicRMSprop<T>::BasicRMSprop(const std::vector<Tensor>& params, const RMSpropOptions& options)
    : Optimizer<T>(params), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
std::vector<std::string> BasicRMSprop<T>::slot_names() const {
  std::vector<std::string> names{"square_avg"};
  if (options_.momentum() > 0.0) names.emplace_back("momentum_buffer");
  if (options_.centered()) names.emplace_back("grad_avg");
  return names;
}

template <typename T>
void BasicRMSprop<T>::set_lr(double lr) {
  detail::require(lr >= 0.0, "RMSprop::set_lr", "invalid learning rate " + std::to_string(lr) + " (must be >= 0)");
  options_.lr(lr);
}

template <typename T>
void BasicRMSprop<T>::step() {
  const T lr = static_cast<T>(options_.lr());
  const T alpha = static_cast<T>(options_.alpha());
  const T eps = static_cast<T>(options_.eps());
  const T wd = static_cast<T>(options_.weight_decay());
  const T momentum = static_cast<T>(options_.momentum());
  const bool use_momentum = options_.momentum() > 0.0;
  const bool centered = options_.centered();
  const std::size_t num_slots = 1 + (use_momentum ? 1 : 0) + (centered ? 1 : 0);
  const std::size_t grad_avg_slot = use_momentum ? 2 : 1;
  for (std::size_t i = 0; i < this->params_.size(); ++i) {
    auto& [name, param] = this->params_[i];
    const Matrix<T>* grad = detail::usable_grad("RMSprop::step", name, param);
    if (grad == nullptr) continue;
    Matrix<T>& p = param.value();
    detail::ParamState<T>& s = state_[i];
    detail::prepare_slots("RMSprop::step", name, p, num_slots, s);
    s.step += 1;

    Matrix<T> g = *grad;
    if (options_.weight_decay() != 0.0) g = g + wd * p;
    Matrix<T>& square_avg = s.slots[0];
    square_avg.array() = square_avg.array() * alpha + (T(1) - alpha) * g.array() * g.array();
    Matrix<T> avg;
    if (centered) {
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
}

template <typename T>
NamedMatrices<T> BasicRMSprop<T>::state() const {
  return detail::export_state(this->params_, state_, slot_names());
}

template <typename T>
void BasicRMSprop<T>::load_state(const NamedMatrices<T>& state) {
  detail::import_state("RMSprop::load_state", this->params_, slot_names(), state, state_);
}

template class BasicRMSprop<float>;
template class BasicRMSprop<double>;

}  // namespace nn::optim
