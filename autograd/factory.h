#pragma once
/// Tensor factories with LibTorch's names (torch::zeros, torch::arange, ...).
///
/// Shapes are 2-D: `zeros<double>(2, 3)`. T defaults to float (Tensor), as
/// LibTorch's default dtype; `requires_grad = true` makes a leaf that
/// backward accumulates into (torch::TensorOptions().requires_grad(true)),
/// otherwise the result is a constant. A 1-D result (arange, linspace) is a
/// row [1 x n], msp's convention for 1-D values. The random factories draw
/// from the generator they are given, never from a global one.

#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

#include "autograd/error.h"
#include "autograd/random.h"
#include "autograd/tensor.h"

namespace autograd {

/// [rows x cols] of 0 (torch::zeros). ValueError for a negative size.
template <typename T = float>
BasicTensor<T> zeros(Eigen::Index rows, Eigen::Index cols, bool requires_grad = false);
/// [rows x cols] of 1 (torch::ones).
template <typename T = float>
BasicTensor<T> ones(Eigen::Index rows, Eigen::Index cols, bool requires_grad = false);
/// [rows x cols] of `value` (torch::full).
template <typename T = float>
BasicTensor<T> full(Eigen::Index rows, Eigen::Index cols, std::type_identity_t<T> value, bool requires_grad = false);
/// Zeros of a's shape (torch::zeros_like).
template <typename T>
BasicTensor<T> zeros_like(const BasicTensor<T>& a, bool requires_grad = false);
/// Ones of a's shape (torch::ones_like).
template <typename T>
BasicTensor<T> ones_like(const BasicTensor<T>& a, bool requires_grad = false);
/// The row [start, start + step, ...] up to but excluding `end`
/// (torch::arange(start, end, step)): n = ceil((end - start) / step) entries,
/// entry i = start + i step computed in double with one rounding (a fused
/// multiply-add, as PyTorch's kernel) and rounded to T.
/// ValueError for step 0, a step of the wrong sign, or a bound that is not finite.
template <typename T = float>
BasicTensor<T> arange(double start, double end, double step = 1.0, bool requires_grad = false);
/// arange(0, end, 1) (torch::arange(end)).
template <typename T = float>
BasicTensor<T> arange(double end);
/// The row of `steps` evenly spaced values from start to end inclusive
/// (torch::linspace), with PyTorch 1.13's kernel in T: step = (end - start) /
/// (steps - 1); entry i = start + i step for i < steps / 2, else
/// end - (steps - 1 - i) step (so both ends are exact); PyTorch's vectorised
/// loop may round an entry differently in the last bit. steps 1 gives [start];
/// ValueError for steps < 0.
template <typename T = float>
BasicTensor<T> linspace(double start, double end, Eigen::Index steps, bool requires_grad = false);

/// [rows x cols] of U[0, 1) draws from `rng` in row-major order, each one
/// uniform01(rng) rounded to T (torch::rand with an explicit generator).
template <typename T = float, class URBG>
BasicTensor<T> rand(Eigen::Index rows, Eigen::Index cols, URBG& rng, bool requires_grad = false);
/// [rows x cols] of standard normal draws from `rng` in row-major order
/// (torch::randn with an explicit generator): entries 2k and 2k + 1 are the
/// pair normal_pair(rng) of autograd/random.h (Box-Muller); an odd count
/// drops the last pair's second value.
template <typename T = float, class URBG>
BasicTensor<T> randn(Eigen::Index rows, Eigen::Index cols, URBG& rng, bool requires_grad = false);

namespace detail {

inline void check_size(const char* op, Eigen::Index rows, Eigen::Index cols) {
  if (rows < 0 || cols < 0) {
    throw ValueError(std::string(op) + ": a size is negative, " + shape_str(rows, cols));
  }
}

// `class T`, not `typename T`: not a public op (test/autograd/docs_test.cpp).
template <class T>
BasicTensor<T> factory_result(Matrix<T> value, bool requires_grad) {
  return requires_grad ? BasicTensor<T>::leaf(std::move(value), true) : BasicTensor<T>::constant(std::move(value));
}

}  // namespace detail

template <typename T, class URBG>
BasicTensor<T> rand(Eigen::Index rows, Eigen::Index cols, URBG& rng, bool requires_grad) {
  detail::check_size("rand", rows, cols);
  Matrix<T> v(rows, cols);
  for (Eigen::Index i = 0; i < v.size(); ++i) v.data()[i] = static_cast<T>(uniform01(rng));
  return detail::factory_result(std::move(v), requires_grad);
}

template <typename T, class URBG>
BasicTensor<T> randn(Eigen::Index rows, Eigen::Index cols, URBG& rng, bool requires_grad) {
  detail::check_size("randn", rows, cols);
  Matrix<T> v(rows, cols);
  for (Eigen::Index i = 0; i < v.size(); i += 2) {
    const auto [z0, z1] = normal_pair(rng);
    v.data()[i] = static_cast<T>(z0);
    if (i + 1 < v.size()) v.data()[i + 1] = static_cast<T>(z1);
  }
  return detail::factory_result(std::move(v), requires_grad);
}

}  // namespace autograd
