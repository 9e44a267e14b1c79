#include "nn/functional.h"

#include <cmath>
#include <limits>
#include <string>

#include "autograd/ops.h"

namespace nn::functional {

using autograd::BackwardContext;
using autograd::BasicTensor;
using autograd::Matrix;
using autograd::shape_str;

namespace {

template <typename T>
std::string shape_of(const BasicTensor<T>& t) {
  return shape_str(t.rows(), t.cols());
}

template <typename T>
void check_defined(const char* fn, const char* arg, const BasicTensor<T>& t) {
  if (!t.defined()) throw Error(std::string(fn) + ": " + arg + " is an undefined tensor");
}

// The checks shared by the dense and the sparse linear.
template <typename T>
void check_linear(const char* fn, Eigen::Index x_rows, Eigen::Index x_cols, const BasicTensor<T>& weight,
                  const BasicTensor<T>& bias) {
  check_defined(fn, "weight", weight);
  if (x_cols != weight.cols()) {
    throw Error(std::string(fn) + ": x is " + shape_str(x_rows, x_cols) + " but weight is " + shape_of(weight) +
                "; x.cols must equal weight.cols (in_features)");
  }
  if (bias.defined() && (bias.rows() != 1 || bias.cols() != weight.rows())) {
    throw Error(std::string(fn) + ": bias is " + shape_of(bias) + " but weight is " + shape_of(weight) +
                "; bias must be [1 x out_features]");
  }
}

template <typename T>
void check_same_shape(const char* fn, const BasicTensor<T>& input, const BasicTensor<T>& target) {
  check_defined(fn, "input", input);
  check_defined(fn, "target", target);
  if (input.rows() != target.rows() || input.cols() != target.cols()) {
    throw Error(std::string(fn) + ": input is " + shape_of(input) + " but target is " + shape_of(target) +
                "; they must have the same shape");
  }
}

}  // namespace

template <typename T>
BasicTensor<T> linear(const BasicTensor<T>& x, const BasicTensor<T>& weight, const BasicTensor<T>& bias) {
  check_defined("linear", "x", x);
  check_linear("linear", x.rows(), x.cols(), weight, bias);
  Matrix<T> y = x.value() * weight.value().transpose();
  const bool has_bias = bias.defined();
  if (has_bias) y.rowwise() += bias.value().row(0);
  // Inputs: 0 = x, 1 = weight, 2 = bias (when present).
  auto backward = [has_bias](const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (ctx.wants(0)) ctx.accumulate(0, Matrix<T>(g * ctx.in(1)));
    if (ctx.wants(1)) ctx.accumulate(1, Matrix<T>(g.transpose() * ctx.in(0)));
    if (has_bias && ctx.wants(2)) ctx.accumulate(2, Matrix<T>(g.colwise().sum()));
  };
  if (has_bias) return BasicTensor<T>::make_result("linear", std::move(y), {&x, &weight, &bias}, backward);
  return BasicTensor<T>::make_result("linear", std::move(y), {&x, &weight}, backward);
}

template <typename T>
BasicTensor<T> linear(const autograd::SparseMatrix<T>& x, const BasicTensor<T>& weight, const BasicTensor<T>& bias) {
  check_linear("linear (sparse x)", x.rows(), x.cols(), weight, bias);
  return autograd::sparse_linear(x, weight, bias);
}

template <typename T>
BasicTensor<T> softmax(const BasicTensor<T>& x) {
  check_defined("softmax", "x", x);
  return autograd::softmax(x);
}

template <typename T>
BasicTensor<T> log_softmax(const BasicTensor<T>& x) {
  check_defined("log_softmax", "x", x);
  return autograd::log_softmax(x);
}

template <typename T>
BasicTensor<T> reduce(const BasicTensor<T>& losses, Reduction reduction) {
  switch (reduction) {
    case Reduction::None:
      return losses;
    case Reduction::Mean:
      return autograd::mean(losses);
    case Reduction::Sum:
      return autograd::sum(losses);
  }
  throw Error("reduce: unknown reduction " + std::to_string(static_cast<int>(reduction)));
}

template <typename T>
BasicTensor<T> mse_loss(const BasicTensor<T>& input, const BasicTensor<T>& target, Reduction reduction) {
  check_same_shape("mse_loss", input, target);
  return reduce(autograd::square(autograd::sub(input, target)), reduction);
}

template <typename T>
BasicTensor<T> smooth_l1_loss(const BasicTensor<T>& input, const BasicTensor<T>& target, Reduction reduction,
                              double beta) {
  check_same_shape("smooth_l1_loss", input, target);
  if (!(beta >= 0.0) || !std::isfinite(beta)) {
    throw Error("smooth_l1_loss: beta must be finite and >= 0, got " + std::to_string(beta));
  }
  const T b = static_cast<T>(beta);
  const Matrix<T> d = input.value() - target.value();
  Matrix<T> l(d.rows(), d.cols());
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const T z = std::abs(d.data()[i]);
    // PyTorch's kernel: z < beta ? 0.5 z^2 / beta : z - 0.5 beta.
    l.data()[i] = z < b ? T(0.5) * z * z / b : z - T(0.5) * b;
  }
  auto backward = [b](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T> dd = ctx.in(0) - ctx.in(1);
    Matrix<T> s(dd.rows(), dd.cols());
    for (Eigen::Index i = 0; i < dd.size(); ++i) {
      const T x = dd.data()[i];
      if (b == T(0)) {
        s.data()[i] = x > T(0) ? T(1) : (x < T(0) ? T(-1) : T(0));
      } else {
        // PyTorch's backward: x < -beta ? -1 : (x > beta ? 1 : x / beta).
        s.data()[i] = x < -b ? T(-1) : (x > b ? T(1) : x / b);
      }
    }
    const Matrix<T> gs = g.cwiseProduct(s);
    if (ctx.wants(0)) ctx.accumulate(0, gs);
    if (ctx.wants(1)) ctx.accumulate(1, Matrix<T>(-gs));
  };
  BasicTensor<T> elementwise = BasicTensor<T>::make_result("smooth_l1", std::move(l), {&input, &target}, backward);
  return reduce(elementwise, reduction);
}

template <typename T>
BasicTensor<T> entropy_from_log_probs(const BasicTensor<T>& log_probs) {
  check_defined("entropy", "log_probs", log_probs);
  // Note [entropy of masked logits]: a category with log p = -inf has p = 0
  // and contributes 0 (PyTorch clamps log p to the lowest finite value for the
  // same effect). p is computed with std::exp, which is exactly 0 at -inf;
  // Eigen 3.4's vectorised exp returns ~5.6e-309 for arguments below ~-709,
  // which times a clamped log p would not vanish.
  const Matrix<T>& lp = log_probs.value();
  Matrix<T> h(lp.rows(), 1);
  for (Eigen::Index i = 0; i < lp.rows(); ++i) {
    T acc = 0;
    for (Eigen::Index j = 0; j < lp.cols(); ++j) {
      const T l = lp(i, j);
      if (l == -std::numeric_limits<T>::infinity()) continue;
      acc += std::exp(l) * l;
    }
    h(i, 0) = -acc;
  }
  return BasicTensor<T>::make_result(
      "entropy", std::move(h), {&log_probs}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
        // dH_i / dlog p_ij = -p_ij (log p_ij + 1); 0 for a masked category.
        const Matrix<T>& l = ctx.in(0);
        Matrix<T> d(l.rows(), l.cols());
        for (Eigen::Index i = 0; i < l.rows(); ++i) {
          for (Eigen::Index j = 0; j < l.cols(); ++j) {
            const T x = l(i, j);
            d(i, j) = x == -std::numeric_limits<T>::infinity() ? T(0) : -g(i, 0) * std::exp(x) * (x + T(1));
          }
        }
        ctx.accumulate(0, d);
      });
}

template <typename T>
BasicTensor<T> entropy(const BasicTensor<T>& logits) {
  check_defined("entropy", "logits", logits);
  return entropy_from_log_probs(autograd::log_softmax(logits));
}

#define MSP_NN_FUNCTIONAL_INSTANTIATE(T)                                                                          \
  template BasicTensor<T> linear(const BasicTensor<T>&, const BasicTensor<T>&, const BasicTensor<T>&);            \
  template BasicTensor<T> linear(const autograd::SparseMatrix<T>&, const BasicTensor<T>&, const BasicTensor<T>&); \
  template BasicTensor<T> softmax(const BasicTensor<T>&);                                                         \
  template BasicTensor<T> log_softmax(const BasicTensor<T>&);                                                     \
  template BasicTensor<T> reduce(const BasicTensor<T>&, Reduction);                                               \
  template BasicTensor<T> mse_loss(const BasicTensor<T>&, const BasicTensor<T>&, Reduction);                      \
  template BasicTensor<T> smooth_l1_loss(const BasicTensor<T>&, const BasicTensor<T>&, Reduction, double);        \
  template BasicTensor<T> entropy_from_log_probs(const BasicTensor<T>&);                                          \
  template BasicTensor<T> entropy(const BasicTensor<T>&);

MSP_NN_FUNCTIONAL_INSTANTIATE(float)
MSP_NN_FUNCTIONAL_INSTANTIATE(double)
#undef MSP_NN_FUNCTIONAL_INSTANTIATE

}  // namespace nn::functional
