#include "nn/linear.h"

#include <memory>
#include <random>
#include <string>

#include "nn/functional.h"
#include "nn/init.h"

namespace nn {

LinearOptions::LinearOptions(Eigen::Index in_features, Eigen::Index out_features)
    : in_(in_features), out_(out_features) {
  if (in_features <= 0 || out_features <= 0) {
    throw Error("Linear: in_features (" + std::to_string(in_features) + ") and out_features (" +
                std::to_string(out_features) + ") must be positive");
  }
}

template <typename T>
BasicLinear<T>::BasicLinear(Eigen::Index in_features, Eigen::Index out_features)
    : BasicLinear(LinearOptions(in_features, out_features)) {}

template <typename T>
BasicLinear<T>::BasicLinear(Eigen::Index in_features, Eigen::Index out_features, std::mt19937_64& rng)
    : BasicLinear(LinearOptions(in_features, out_features), rng) {}

template <typename T>
BasicLinear<T>::BasicLinear(const LinearOptions& options) : options_(options) {
  this->register_parameter("weight", Tensor::zeros(options.out_features(), options.in_features()));
  if (options.bias()) this->register_parameter("bias", Tensor::zeros(1, options.out_features()));
  init::with_default_generator([this](std::mt19937_64& g) { reset_parameters(g); });
}

template <typename T>
BasicLinear<T>::BasicLinear(const LinearOptions& options, std::mt19937_64& rng) : options_(options) {
  this->register_parameter("weight", Tensor::zeros(options.out_features(), options.in_features()));
  if (options.bias()) this->register_parameter("bias", Tensor::zeros(1, options.out_features()));
  reset_parameters(rng);
}

template <typename T>
void BasicLinear<T>::reset_parameters(std::mt19937_64& rng) {
  init::linear_default_(weight(), has_bias() ? &bias() : nullptr, rng);
}

template <typename T>
typename BasicLinear<T>::Tensor& BasicLinear<T>::bias() {
  if (!has_bias()) throw Error("Linear::bias: this layer was built with bias(false)");
  return this->parameter("bias");
}

template <typename T>
const typename BasicLinear<T>::Tensor& BasicLinear<T>::bias() const {
  if (!has_bias()) throw Error("Linear::bias: this layer was built with bias(false)");
  return this->parameter("bias");
}

template <typename T>
typename BasicLinear<T>::Tensor BasicLinear<T>::bias_or_undefined() const {
  return has_bias() ? bias() : Tensor();
}

template <typename T>
typename BasicLinear<T>::Tensor BasicLinear<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("Linear::forward: x is an undefined tensor");
  if (x.cols() != options_.in_features()) {
    throw Error("Linear::forward: x is " + autograd::shape_str(x.rows(), x.cols()) + " but in_features is " +
                std::to_string(options_.in_features()));
  }
  return functional::linear(x, weight(), bias_or_undefined());
}

template <typename T>
typename BasicLinear<T>::Tensor BasicLinear<T>::forward(const Sparse& x) const {
  if (x.cols() != options_.in_features()) {
    throw Error("Linear::forward: sparse x is " + autograd::shape_str(x.rows(), x.cols()) + " but in_features is " +
                std::to_string(options_.in_features()));
  }
  return functional::linear(x, weight(), bias_or_undefined());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicLinear<T>::to_float() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLinear<float>>(options(), unused));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicLinear<T>::to_double() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLinear<double>>(options(), unused));
}

template class BasicLinear<float>;
template class BasicLinear<double>;

}  // namespace nn
