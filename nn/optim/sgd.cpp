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
    : Optimizer<T>(std::move(named_params)), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
BasicSGD<T>::BasicSGD(const std::vector<Tensor>& params, const SGDOptions& options)
    : Optimizer<T>(params), options_(options) {
  options_.validate();
  state_.resize(this->params_.size());
}

template <typename T>
std::vector<std::string> BasicSGD<T>::slot_names() const {
  if (options_.momentum() != 0.0) return {"momentum_buffer"};
  return {};
}

template <typename T>
void BasicSGD<T>::set_lr(double lr) {
  detail::require(lr >= 0.0, "SGD::set_lr", "invalid learning rate " + std::to_string(lr) + " (must be >= 0)");
  options_.lr(lr);
}

template <typename T>
void BasicSGD<T>::step() {
  const T lr = static_cast<T>(options_.lr());
  const T momentum = static_cast<T>(options_.momentum());
  const T dampening = static_cast<T>(options_.dampening());
  const T wd = static_cast<T>(options_.weight_decay());
  const bool use_momentum = options_.momentum() != 0.0;
  for (std::size_t i = 0; i < this->params_.size(); ++i) {
    auto& [name, param] = this->params_[i];
    const Matrix<T>* grad = detail::usable_grad("SGD::step", name, param);
    if (grad == nullptr) continue;
    Matrix<T>& p = param.value();
    detail::ParamState<T>& s = state_[i];
    const bool first = s.step == 0;
    detail::prepare_slots("SGD::step", name, p, use_momentum ? 1 : 0, s);
    s.step += 1;

    Matrix<T> d = *grad;
    if (options_.weight_decay() != 0.0) d = d + wd * p;
    if (use_momentum) {
      Matrix<T>& buf = s.slots[0];
      if (first) {
        buf = d;  // torch.clone(d_p).detach()
      } else {
        buf = buf * momentum + d * (T(1) - dampening);
      }
      if (options_.nesterov()) {
        d = d + momentum * buf;
      } else {
        d = buf;
      }
    }
    p += -lr * d;
  }
}

template <typename T>
NamedMatrices<T> BasicSGD<T>::state() const {
  return detail::export_state(this->params_, state_, slot_names());
}

template <typename T>
void BasicSGD<T>::load_state(const NamedMatrices<T>& state) {
  detail::import_state("SGD::load_state", this->params_, slot_names(), state, state_);
}

template class BasicSGD<float>;
template class BasicSGD<double>;

}  // namespace nn::optim
