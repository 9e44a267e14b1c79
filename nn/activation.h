#pragma once
/// Parameterless activation modules (torch.nn.ReLU, torch.nn.Tanh,
/// torch.nn.Sigmoid, torch.nn.Softplus, torch.nn.GELU, torch.nn.LeakyReLU,
/// torch.nn.ELU), so that activations can be stacked in an nn::Sequential.
/// Each forward is the autograd op of the same name (docs/autograd.md).

#include <memory>
#include <string>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// max(x, 0) elementwise (autograd::relu; gradient 0 at 0, as PyTorch).
template <typename T>
class BasicReLU : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
};

/// tanh(x) elementwise (autograd::tanh).
template <typename T>
class BasicTanh : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
};

/// 1 / (1 + exp(-x)) elementwise (autograd::sigmoid).
template <typename T>
class BasicSigmoid : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
};

/// log(1 + exp(beta x)) / beta, linear above threshold (torch.nn.Softplus,
/// autograd::softplus). nn::Error for beta <= 0.
template <typename T>
class BasicSoftplus : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  explicit BasicSoftplus(double beta = 1.0, double threshold = 20.0);
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
  double beta() const { return beta_; }
  double threshold() const { return threshold_; }

 private:
  double beta_;
  double threshold_;
};

/// x Phi(x), or its tanh approximation (torch.nn.GELU(approximate),
/// autograd::gelu). nn::Error unless approximate is "none" or "tanh".
template <typename T>
class BasicGELU : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  explicit BasicGELU(std::string approximate = "none");
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
  const std::string& approximate() const { return approximate_; }

 private:
  std::string approximate_;
};

/// x for x > 0, else negative_slope x (torch.nn.LeakyReLU, autograd::leaky_relu).
template <typename T>
class BasicLeakyReLU : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  explicit BasicLeakyReLU(double negative_slope = 0.01) : negative_slope_(negative_slope) {}
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
  double negative_slope() const { return negative_slope_; }

 private:
  double negative_slope_;
};

/// x for x > 0, else alpha (exp(x) - 1) (torch.nn.ELU, autograd::elu).
template <typename T>
class BasicELU : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  explicit BasicELU(double alpha = 1.0) : alpha_(alpha) {}
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
  double alpha() const { return alpha_; }

 private:
  double alpha_;
};

using ReLU = BasicReLU<float>;
using ReLUD = BasicReLU<double>;
using Tanh = BasicTanh<float>;
using TanhD = BasicTanh<double>;
using Sigmoid = BasicSigmoid<float>;
using SigmoidD = BasicSigmoid<double>;
using Softplus = BasicSoftplus<float>;
using SoftplusD = BasicSoftplus<double>;
using GELU = BasicGELU<float>;
using GELUD = BasicGELU<double>;
using LeakyReLU = BasicLeakyReLU<float>;
using LeakyReLUD = BasicLeakyReLU<double>;
using ELU = BasicELU<float>;
using ELUD = BasicELU<double>;

extern template class BasicReLU<float>;
extern template class BasicReLU<double>;
extern template class BasicTanh<float>;
extern template class BasicTanh<double>;
extern template class BasicSigmoid<float>;
extern template class BasicSigmoid<double>;
extern template class BasicSoftplus<float>;
extern template class BasicSoftplus<double>;
extern template class BasicGELU<float>;
extern template class BasicGELU<double>;
extern template class BasicLeakyReLU<float>;
extern template class BasicLeakyReLU<double>;
extern template class BasicELU<float>;
extern template class BasicELU<double>;

}  // namespace nn
