#pragma once
/// Parameterless activation modules (torch.nn.ReLU, torch.nn.Tanh), so that
/// activations can be stacked in an nn::Sequential.

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// max(x, 0) elementwise (autograd::relu; gradient 0 at 0, as PyTorch).
template <typename T>
class BasicReLU : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
};

/// tanh(x) elementwise (autograd::tanh).
template <typename T>
class BasicTanh : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Any shape -> the same shape.
  Tensor forward(const Tensor& x) const;
};

using ReLU = BasicReLU<float>;
using ReLUD = BasicReLU<double>;
using Tanh = BasicTanh<float>;
using TanhD = BasicTanh<double>;

extern template class BasicReLU<float>;
extern template class BasicReLU<double>;
extern template class BasicTanh<float>;
extern template class BasicTanh<double>;

}  // namespace nn
