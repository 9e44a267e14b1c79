#include "nn/normalization.h"

#include <memory>
#include <random>
#include <string>

#include "nn/functional.h"

namespace nn {

LayerNormOptions::LayerNormOptions(Eigen::Index normalized_shape) : features_(normalized_shape) {
  if (normalized_shape <= 0) {
    throw Error("LayerNorm: normalized_shape must be positive, got " + std::to_string(normalized_shape));
  }
}

template <typename T>
BasicLayerNorm<T>::BasicLayerNorm(const LayerNormOptions& options) : options_(options) {
  if (!(options.eps() >= 0.0)) throw Error("LayerNorm: eps must be >= 0, got " + std::to_string(options.eps()));
  if (options_.elementwise_affine()) {
    const Eigen::Index f = options_.normalized_shape();
    this->register_parameter("weight", Tensor::leaf(autograd::Matrix<T>::Ones(1, f)));
    this->register_parameter("bias", Tensor::leaf(autograd::Matrix<T>::Zero(1, f)));
  }
}

template <typename T>
void BasicLayerNorm<T>::reset_parameters() {
  if (!options_.elementwise_affine()) return;
  this->parameter("weight").value().setOnes();
  this->parameter("bias").value().setZero();
}

template <typename T>
typename BasicLayerNorm<T>::Tensor BasicLayerNorm<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("LayerNorm::forward: x is an undefined tensor");
  if (x.cols() != options_.normalized_shape()) {
    throw Error("LayerNorm::forward: x is " + autograd::shape_str(x.rows(), x.cols()) + " but normalized_shape is " +
                std::to_string(options_.normalized_shape()) + "; x.cols must equal it");
  }
  if (!options_.elementwise_affine()) return functional::layer_norm(x, Tensor(), Tensor(), options_.eps());
  return functional::layer_norm(x, this->parameter("weight"), this->parameter("bias"), options_.eps());
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicLayerNorm<T>::to_float() const {
  return detail::finish_twin(*this, std::make_unique<BasicLayerNorm<float>>(options_));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicLayerNorm<T>::to_double() const {
  return detail::finish_twin(*this, std::make_unique<BasicLayerNorm<double>>(options_));
}

template class BasicLayerNorm<float>;
template class BasicLayerNorm<double>;

}  // namespace nn
