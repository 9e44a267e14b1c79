#pragma once
/// nn::LayerNorm: torch.nn.LayerNorm over the last dimension of a [B x F]
/// batch, with PyTorch's parameter names, shapes and initialisation.

#include <memory>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// Options of a LayerNorm (LibTorch's LayerNormOptions for one normalized
/// dimension): the number of features F, eps (default 1e-5) and
/// elementwise_affine (default true).
class LayerNormOptions {
 public:
  /// nn::Error unless normalized_shape > 0.
  explicit LayerNormOptions(Eigen::Index normalized_shape);
  LayerNormOptions& eps(double v) {
    eps_ = v;
    return *this;
  }
  LayerNormOptions& elementwise_affine(bool on) {
    elementwise_affine_ = on;
    return *this;
  }
  Eigen::Index normalized_shape() const { return features_; }
  double eps() const { return eps_; }                              ///< default 1e-5
  bool elementwise_affine() const { return elementwise_affine_; }  ///< default true

 private:
  Eigen::Index features_;
  double eps_ = 1e-5;
  bool elementwise_affine_ = true;
};

/// Layer normalisation of each row (nn::functional::layer_norm, formula and
/// gradient in docs/autograd.md). With elementwise_affine the parameters are
/// "weight" [1 x F] (ones) and "bias" [1 x F] (zeros), as PyTorch's; without
/// it there are none.
template <typename T>
class BasicLayerNorm : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;

  explicit BasicLayerNorm(const LayerNormOptions& options);
  explicit BasicLayerNorm(Eigen::Index normalized_shape) : BasicLayerNorm(LayerNormOptions(normalized_shape)) {}

  /// x [B x F] -> [B x F]. nn::Error if x does not have F columns.
  Tensor forward(const Tensor& x) const;
  /// Resets weight to ones and bias to zeros.
  void reset_parameters();
  const LayerNormOptions& options() const { return options_; }

 private:
  LayerNormOptions options_;
};

using LayerNorm = BasicLayerNorm<float>;
using LayerNormD = BasicLayerNorm<double>;

extern template class BasicLayerNorm<float>;
extern template class BasicLayerNorm<double>;

}  // namespace nn
