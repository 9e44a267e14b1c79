#include "nn/activation.h"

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

template class BasicReLU<float>;
template class BasicReLU<double>;
template class BasicTanh<float>;
template class BasicTanh<double>;

}  // namespace nn
