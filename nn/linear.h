#pragma once
/// nn::Linear: y = x W^T + b, as torch.nn.Linear (same parameter names,
/// shapes and default initialisation).

#include <cstdint>
#include <memory>
#include <random>

#include "autograd/sparse.h"
#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// Options of a Linear layer (LibTorch's LinearOptions): sizes and whether it
/// has a bias (default true).
class LinearOptions {
 public:
  /// nn::Error unless both sizes are positive.
  LinearOptions(Eigen::Index in_features, Eigen::Index out_features);
  LinearOptions& bias(bool on) {
    bias_ = on;
    return *this;
  }
  bool bias() const { return bias_; }
  Eigen::Index in_features() const { return in_; }
  Eigen::Index out_features() const { return out_; }

 private:
  Eigen::Index in_;
  Eigen::Index out_;
  bool bias_ = true;
};

/// A fully connected layer with parameters "weight" [out x in] and (unless
/// disabled) "bias" [1 x out]. Initialised like PyTorch:
/// weight, then bias, each U(-1/sqrt(in), 1/sqrt(in)) (nn::init::linear_default_).
/// Constructors without a generator draw from the default generator
/// (nn/init.h, Note [default generator]).
template <typename T>
class BasicLinear : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  using Sparse = autograd::SparseMatrix<T>;

  BasicLinear(Eigen::Index in_features, Eigen::Index out_features);
  BasicLinear(Eigen::Index in_features, Eigen::Index out_features, std::mt19937_64& rng);
  explicit BasicLinear(const LinearOptions& options);
  BasicLinear(const LinearOptions& options, std::mt19937_64& rng);

  /// Re-draws the parameters with PyTorch's default initialisation.
  void reset_parameters(std::mt19937_64& rng);

  /// x [B x in] -> [B x out]. nn::Error if x does not have in_features columns.
  Tensor forward(const Tensor& x) const;
  /// A constant sparse batch x [B x in] -> [B x out], the same value as the
  /// dense forward; only the weight columns x touches get gradient.
  Tensor forward(const Sparse& x) const;

  /// The "weight" parameter [out x in].
  Tensor& weight() { return this->parameter("weight"); }
  const Tensor& weight() const { return this->parameter("weight"); }
  /// The "bias" parameter [1 x out]; nn::Error if the layer has none.
  Tensor& bias();
  const Tensor& bias() const;
  bool has_bias() const { return options_.bias(); }
  const LinearOptions& options() const { return options_; }

 private:
  // The bias handle, or an undefined tensor when there is none.
  Tensor bias_or_undefined() const;

  LinearOptions options_;
};

using Linear = BasicLinear<float>;
using LinearD = BasicLinear<double>;

extern template class BasicLinear<float>;
extern template class BasicLinear<double>;

}  // namespace nn
