#include "nn/sequential.h"

namespace nn {

template <typename T>
typename BasicSequential<T>::Tensor BasicSequential<T>::forward(const Tensor& x) const {
  Tensor y = x;
  for (const Entry& e : entries_) y = e.forward(y);
  return y;
}

template <typename T>
BasicModule<T>& BasicSequential<T>::operator[](std::size_t index) const {
  if (index >= entries_.size()) {
    throw Error("Sequential: index " + std::to_string(index) + " is out of range for " +
                std::to_string(entries_.size()) + " modules");
  }
  return *entries_[index].module;
}

template class BasicSequential<float>;
template class BasicSequential<double>;

}  // namespace nn
