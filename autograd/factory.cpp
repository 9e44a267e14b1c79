#include "autograd/factory.h"

#include <cmath>
#include <string>

namespace autograd {

template <typename T>
BasicTensor<T> zeros(Eigen::Index rows, Eigen::Index cols, bool requires_grad) {
  detail::check_size("zeros", rows, cols);
  return detail::factory_result<T>(Matrix<T>::Zero(rows, cols), requires_grad);
}

template <typename T>
BasicTensor<T> ones(Eigen::Index rows, Eigen::Index cols, bool requires_grad) {
  detail::check_size("ones", rows, cols);
  return detail::factory_result<T>(Matrix<T>::Ones(rows, cols), requires_grad);
}

template <typename T>
BasicTensor<T> full(Eigen::Index rows, Eigen::Index cols, std::type_identity_t<T> value, bool requires_grad) {
  detail::check_size("full", rows, cols);
  return detail::factory_result<T>(Matrix<T>::Constant(rows, cols, value), requires_grad);
}

template <typename T>
BasicTensor<T> zeros_like(const BasicTensor<T>& a, bool requires_grad) {
  return zeros<T>(a.rows(), a.cols(), requires_grad);
}

template <typename T>
BasicTensor<T> ones_like(const BasicTensor<T>& a, bool requires_grad) {
  return ones<T>(a.rows(), a.cols(), requires_grad);
}

template <typename T>
BasicTensor<T> arange(double start, double end, double step, bool requires_grad) {
  if (!std::isfinite(start) || !std::isfinite(end) || !std::isfinite(step)) {
    throw ValueError("arange: start, end and step must be finite");
  }
  if (step == 0.0) throw ValueError("arange: step must be nonzero");
  if ((step > 0.0 && end < start) || (step < 0.0 && end > start)) {
    throw ValueError("arange: upper bound and larger bound inconsistent with step sign (start " +
                     std::to_string(start) + ", end " + std::to_string(end) + ", step " + std::to_string(step) + ")");
  }
  // PyTorch's size: ceil((end - start) / step), computed in double.
  const auto n = static_cast<Eigen::Index>(std::ceil((end - start) / step));
  Matrix<T> v(1, n);
  // Note [arange rounding]: entry i is fma(i, step, start), one rounding, as
  // PyTorch's vectorised CPU kernel computes it (a fused multiply-add):
  // start + i * step with two roundings differs in the last bit, e.g. -1 + 3 *
  // 0.3 is -0.10000000000000009 against PyTorch's -0.10000000000000003.
  for (Eigen::Index i = 0; i < n; ++i) v(0, i) = static_cast<T>(std::fma(static_cast<double>(i), step, start));
  return detail::factory_result(std::move(v), requires_grad);
}

template <typename T>
BasicTensor<T> arange(double end) {
  return arange<T>(0.0, end, 1.0, false);
}

template <typename T>
BasicTensor<T> linspace(double start, double end, Eigen::Index steps, bool requires_grad) {
  if (steps < 0) throw ValueError("linspace: number of steps must be non-negative, got " + std::to_string(steps));
  Matrix<T> v(1, steps);
  if (steps == 1) v(0, 0) = static_cast<T>(start);
  if (steps > 1) {
    // PyTorch 1.13's CPU kernel (RangeFactoriesKernel.cpp), in T: the first
    // half counts up from start, the second down from end. Its vectorised
    // loop rounds some entries differently (a fused multiply-add, a chunk
    // based at its first index); we keep the scalar formula, so an entry
    // may differ from PyTorch's in the last bit (2 ulp in the golden test).
    const T s = static_cast<T>(start);
    const T e = static_cast<T>(end);
    const T step = (e - s) / static_cast<T>(steps - 1);
    const Eigen::Index halfway = steps / 2;
    for (Eigen::Index i = 0; i < steps; ++i) {
      v(0, i) = i < halfway ? s + step * static_cast<T>(i) : e - step * static_cast<T>(steps - i - 1);
    }
  }
  return detail::factory_result(std::move(v), requires_grad);
}

#define MSP_AUTOGRAD_FACTORY_INSTANTIATE(T)                             \
  template BasicTensor<T> zeros<T>(Eigen::Index, Eigen::Index, bool);   \
  template BasicTensor<T> ones<T>(Eigen::Index, Eigen::Index, bool);    \
  template BasicTensor<T> full<T>(Eigen::Index, Eigen::Index, T, bool); \
  template BasicTensor<T> zeros_like(const BasicTensor<T>&, bool);      \
  template BasicTensor<T> ones_like(const BasicTensor<T>&, bool);       \
  template BasicTensor<T> arange<T>(double, double, double, bool);      \
  template BasicTensor<T> arange<T>(double);                            \
  template BasicTensor<T> linspace<T>(double, double, Eigen::Index, bool);

MSP_AUTOGRAD_FACTORY_INSTANTIATE(float)
MSP_AUTOGRAD_FACTORY_INSTANTIATE(double)
#undef MSP_AUTOGRAD_FACTORY_INSTANTIATE

}  // namespace autograd
