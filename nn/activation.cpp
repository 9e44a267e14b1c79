#include "nn/activation.h"

#include <memory>
#include <random>
#include <string>
#include <utility>

#include "autograd/ops.h"

namespace nn {

template <typename T>
typename BasicReLU<T>::Tensor BasicReLU<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("ReLU::forward: x is an undefined tensor");
  return autograd::relu(x);
}

template <typename T>
typename BasicTanh<T>::Tensor BasicTanh<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("Tanh::forward: x is an undefined tensor");
  return autograd::tanh(x);
}

template <typename T>
typename BasicSigmoid<T>::Tensor BasicSigmoid<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("Sigmoid::forward: x is an undefined tensor");
  return autograd::sigmoid(x);
}

template <typename T>
BasicSoftplus<T>::BasicSoftplus(double beta, double threshold) : beta_(beta), threshold_(threshold) {
  if (!(beta > 0.0)) throw Error("Softplus: beta must be > 0, got " + std::to_string(beta));
}

template <typename T>
typename BasicSoftplus<T>::Tensor BasicSoftplus<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("Softplus::forward: x is an undefined tensor");
  return autograd::softplus(x, static_cast<T>(beta_), static_cast<T>(threshold_));
}

template <typename T>
BasicGELU<T>::BasicGELU(std::string approximate) : approximate_(std::move(approximate)) {
  if (approximate_ != "none" && approximate_ != "tanh") {
    throw Error("GELU: approximate must be \"none\" or \"tanh\", got \"" + approximate_ + "\"");
  }
}

template <typename T>
typename BasicGELU<T>::Tensor BasicGELU<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("GELU::forward: x is an undefined tensor");
  return autograd::gelu(x, approximate_.c_str());
}

template <typename T>
typename BasicLeakyReLU<T>::Tensor BasicLeakyReLU<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("LeakyReLU::forward: x is an undefined tensor");
  return autograd::leaky_relu(x, static_cast<T>(negative_slope_));
}

template <typename T>
typename BasicELU<T>::Tensor BasicELU<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("ELU::forward: x is an undefined tensor");
  return autograd::elu(x, static_cast<T>(alpha_));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicReLU<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicReLU<float>>());
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicReLU<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicReLU<double>>());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicTanh<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicTanh<float>>());
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicTanh<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicTanh<double>>());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicSigmoid<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicSigmoid<float>>());
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicSigmoid<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicSigmoid<double>>());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicSoftplus<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicSoftplus<float>>(beta_, threshold_));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicSoftplus<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicSoftplus<double>>(beta_, threshold_));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicGELU<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicGELU<float>>(approximate_));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicGELU<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicGELU<double>>(approximate_));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicLeakyReLU<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicLeakyReLU<float>>(negative_slope_));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicLeakyReLU<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicLeakyReLU<double>>(negative_slope_));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicELU<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicELU<float>>(alpha_));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicELU<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicELU<double>>(alpha_));
}

template class BasicReLU<float>;
template class BasicReLU<double>;
template class BasicTanh<float>;
template class BasicTanh<double>;
template class BasicSigmoid<float>;
template class BasicSigmoid<double>;
template class BasicSoftplus<float>;
template class BasicSoftplus<double>;
template class BasicGELU<float>;
template class BasicGELU<double>;
template class BasicLeakyReLU<float>;
template class BasicLeakyReLU<double>;
template class BasicELU<float>;
template class BasicELU<double>;

}  // namespace nn
