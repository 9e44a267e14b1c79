#include "nn/functional.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "autograd/broadcast.h"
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

// The class-index checks of cross_entropy and nll_loss: one target per row
// of input [N x K], each in [0, K) unless it is `ignore_index`, and K weights
// if any; returns the weights (1 for every class without them).
template <typename T>
std::vector<T> class_weights(const char* fn, const BasicTensor<T>& input, const std::vector<int>& target,
                             const std::vector<double>& weight, int ignore_index) {
  check_defined(fn, "input", input);
  if (static_cast<Eigen::Index>(target.size()) != input.rows()) {
    throw Error(std::string(fn) + ": " + std::to_string(target.size()) + " targets for input " + shape_of(input) +
                "; need one class index per row");
  }
  const Eigen::Index k = input.cols();
  for (std::size_t i = 0; i < target.size(); ++i) {
    if (target[i] != ignore_index && (target[i] < 0 || target[i] >= k)) {
      throw Error(std::string(fn) + ": target " + std::to_string(target[i]) + " of row " + std::to_string(i) +
                  " is outside [0, " + std::to_string(k) + ") and is not ignore_index (" +
                  std::to_string(ignore_index) + ")");
    }
  }
  if (!weight.empty() && static_cast<Eigen::Index>(weight.size()) != k) {
    throw Error(std::string(fn) + ": " + std::to_string(weight.size()) + " class weights for input " + shape_of(input) +
                "; need one per class (" + std::to_string(k) + ")");
  }
  std::vector<T> w(static_cast<std::size_t>(k), T(1));
  for (std::size_t c = 0; c < weight.size(); ++c) w[c] = static_cast<T>(weight[c]);
  return w;
}

// An optional constant (weight, pos_weight) expanded to `input`'s shape; an
// empty matrix when undefined. nn::Error unless it broadcasts to that shape.
template <typename T>
Matrix<T> expanded_constant(const char* fn, const char* arg, const BasicTensor<T>& input, const BasicTensor<T>& c) {
  if (!c.defined()) return {};
  const autograd::detail::Shape s{input.rows(), input.cols()};
  const bool rows_ok = c.rows() == s.rows || c.rows() == 1;
  const bool cols_ok = c.cols() == s.cols || c.cols() == 1;
  if (!rows_ok || !cols_ok) {
    throw Error(std::string(fn) + ": " + arg + " is " + shape_of(c) + " but input is " + shape_of(input) + "; " + arg +
                " must broadcast to input's shape");
  }
  return autograd::detail::expand(c.value(), s);
}

// Note [class losses are one op]: cross_entropy and nll_loss compute the loss
// of every row and its reduction in one node (the reduction's scale folded
// into the backward), so a classifier's loss costs one node and one [N x K]
// gradient, not log_softmax + pick + mul + mean.
//
// Note [ignore_index]: a row whose target is ignore_index (PyTorch's default
// -100) has loss 0, no gradient, and leaves the Mean's denominator (its
// target weight is not added), also for the label smoothing's part and with
// class weights: PyTorch 1.13's nll_loss and cross_entropy_loss_label_smoothing
// both divide by the weights of the targets that are kept. When every row is
// ignored, Mean is 0 / 0 = NaN, as in PyTorch.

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
BasicTensor<T> huber_loss(const BasicTensor<T>& input, const BasicTensor<T>& target, Reduction reduction,
                          double delta) {
  check_same_shape("huber_loss", input, target);
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw Error("huber_loss: delta must be finite and > 0, got " + std::to_string(delta));
  }
  const T dl = static_cast<T>(delta);
  const Matrix<T> d = input.value() - target.value();
  Matrix<T> l(d.rows(), d.cols());
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const T z = std::abs(d.data()[i]);
    // PyTorch's kernel: z < delta ? 0.5 z^2 : delta (z - 0.5 delta).
    l.data()[i] = z < dl ? T(0.5) * z * z : dl * (z - T(0.5) * dl);
  }
  auto backward = [dl](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T> dd = ctx.in(0) - ctx.in(1);
    Matrix<T> gs(dd.rows(), dd.cols());
    for (Eigen::Index i = 0; i < dd.size(); ++i) {
      const T x = dd.data()[i];
      // PyTorch's backward: x < -delta ? -delta : (x > delta ? delta : x).
      gs.data()[i] = g.data()[i] * (x < -dl ? -dl : (x > dl ? dl : x));
    }
    if (ctx.wants(1)) ctx.accumulate(1, Matrix<T>(-gs));
    if (ctx.wants(0)) ctx.accumulate(0, gs);
  };
  return reduce(BasicTensor<T>::make_result("huber", std::move(l), {&input, &target}, backward), reduction);
}

template <typename T>
BasicTensor<T> cross_entropy(const BasicTensor<T>& input, const std::vector<int>& target,
                             const CrossEntropyOptions& options) {
  std::vector<T> w = class_weights("cross_entropy", input, target, options.weight(), options.ignore_index());
  const int ignore = options.ignore_index();
  const double smoothing = options.label_smoothing();
  if (!(smoothing >= 0.0 && smoothing <= 1.0)) {
    throw Error("cross_entropy: label_smoothing must be in [0, 1], got " + std::to_string(smoothing));
  }
  const Reduction reduction = options.reduction();
  const Matrix<T>& x = input.value();
  const Eigen::Index n = x.rows();
  const Eigen::Index k = x.cols();
  // log_softmax of each row, as autograd::log_softmax computes it.
  Matrix<T> lp = x.colwise() - x.rowwise().maxCoeff();
  const Eigen::Matrix<T, Eigen::Dynamic, 1> lse = lp.array().exp().rowwise().sum().log();
  lp.colwise() -= lse;
  // The smoothing's share of class c is (s / K) w_c; the target's (1 - s) w_t.
  const T s_k = static_cast<T>(smoothing) / static_cast<T>(k);
  const T keep = T(1) - static_cast<T>(smoothing);
  Matrix<T> l(n, 1);
  T denom = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int t = target[static_cast<std::size_t>(i)];
    if (t == ignore) {
      l(i, 0) = T(0);
      continue;
    }
    const T wt = w[static_cast<std::size_t>(t)];
    denom += wt;
    T smooth = 0;
    if (s_k != T(0)) {
      for (Eigen::Index c = 0; c < k; ++c) smooth -= w[static_cast<std::size_t>(c)] * lp(i, c);
    }
    l(i, 0) = keep * (-wt * lp(i, t)) + s_k * smooth;
  }
  T w_all = 0;
  for (const T wc : w) w_all += wc;
  // Sum and None scale each row's gradient by 1, Mean by 1 / sum_i w_{t_i}.
  const T scale = reduction == Reduction::Mean ? T(1) / denom : T(1);
  Matrix<T> value = reduction == Reduction::None ? std::move(l) : Matrix<T>::Constant(1, 1, l.sum() * scale);
  return BasicTensor<T>::make_result(
      "cross_entropy", std::move(value), {&input},
      [lp = std::move(lp), w = std::move(w), target, ignore, s_k, keep, w_all, scale, reduction](
          const Matrix<T>& g, BackwardContext<T>& ctx) {
        const Eigen::Index rows = lp.rows();
        const Eigen::Index cols = lp.cols();
        Matrix<T> d(rows, cols);
        for (Eigen::Index i = 0; i < rows; ++i) {
          const int t = target[static_cast<std::size_t>(i)];
          if (t == ignore) {
            d.row(i).setZero();
            continue;
          }
          const T wt = w[static_cast<std::size_t>(t)];
          const T gi = (reduction == Reduction::None ? g(i, 0) : g(0, 0)) * scale;
          const T row_sum = keep * wt + s_k * w_all;  // sum_c a_ic
          for (Eigen::Index c = 0; c < cols; ++c) {
            d(i, c) = gi * (std::exp(lp(i, c)) * row_sum - s_k * w[static_cast<std::size_t>(c)]);
          }
          d(i, t) -= gi * keep * wt;
        }
        ctx.accumulate(0, d);
      });
}

template <typename T>
BasicTensor<T> nll_loss(const BasicTensor<T>& input, const std::vector<int>& target, const NLLLossOptions& options) {
  std::vector<T> w = class_weights("nll_loss", input, target, options.weight(), options.ignore_index());
  const int ignore = options.ignore_index();
  const Reduction reduction = options.reduction();
  const Matrix<T>& x = input.value();
  Matrix<T> l(x.rows(), 1);
  T denom = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const int t = target[static_cast<std::size_t>(i)];
    if (t == ignore) {
      l(i, 0) = T(0);
      continue;
    }
    const T wt = w[static_cast<std::size_t>(t)];
    denom += wt;
    l(i, 0) = -wt * x(i, t);
  }
  const T scale = reduction == Reduction::Mean ? T(1) / denom : T(1);
  Matrix<T> value = reduction == Reduction::None ? std::move(l) : Matrix<T>::Constant(1, 1, l.sum() * scale);
  return BasicTensor<T>::make_result(
      "nll_loss", std::move(value), {&input},
      [w = std::move(w), target, ignore, scale, reduction](const Matrix<T>& g, BackwardContext<T>& ctx) {
        Matrix<T>& buf = ctx.buffer(0);
        for (std::size_t i = 0; i < target.size(); ++i) {
          if (target[i] == ignore) continue;
          const auto r = static_cast<Eigen::Index>(i);
          const T gi = reduction == Reduction::None ? g(r, 0) : g(0, 0);
          buf(r, target[i]) -= gi * scale * w[static_cast<std::size_t>(target[i])];
        }
      });
}

template <typename T>
BasicTensor<T> layer_norm(const BasicTensor<T>& x, const BasicTensor<T>& weight, const BasicTensor<T>& bias,
                          double eps) {
  check_defined("layer_norm", "x", x);
  for (const auto& [arg, t] : {std::pair<const char*, const BasicTensor<T>*>{"weight", &weight}, {"bias", &bias}}) {
    if (t->defined() && (t->rows() != 1 || t->cols() != x.cols())) {
      throw Error(std::string("layer_norm: ") + arg + " is " + shape_of(*t) + " but x is " + shape_of(x) + "; " + arg +
                  " must be [1 x " + std::to_string(x.cols()) + "]");
    }
  }
  if (!(eps >= 0.0)) throw Error("layer_norm: eps must be >= 0, got " + std::to_string(eps));
  const Matrix<T>& v = x.value();
  const T n = static_cast<T>(v.cols());
  Matrix<T> xhat = v.colwise() - v.rowwise().mean();
  const Eigen::Matrix<T, Eigen::Dynamic, 1> rstd =
      ((xhat.array().square().rowwise().sum() / n) + static_cast<T>(eps)).rsqrt();
  xhat.array().colwise() *= rstd.array();
  Matrix<T> y = xhat;
  const bool has_w = weight.defined();
  const bool has_b = bias.defined();
  if (has_w) y.array().rowwise() *= weight.value().row(0).array();
  if (has_b) y.rowwise() += bias.value().row(0);
  // Inputs: 0 = x, then weight and bias when present.
  std::vector<BasicTensor<T>> inputs{x};
  if (has_w) inputs.push_back(weight);
  if (has_b) inputs.push_back(bias);
  const std::size_t b_index = has_w ? 2 : 1;
  return BasicTensor<T>::make_result(
      "layer_norm", std::move(y), inputs,
      [xhat = std::move(xhat), rstd, has_w, has_b, b_index](const Matrix<T>& g, BackwardContext<T>& ctx) {
        if (ctx.wants(0)) {
          Matrix<T> gh = g;
          if (has_w) gh.array().rowwise() *= ctx.in(1).row(0).array();
          const T cols = static_cast<T>(gh.cols());
          const Eigen::Matrix<T, Eigen::Dynamic, 1> mean_gh = gh.rowwise().sum() / cols;
          const Eigen::Matrix<T, Eigen::Dynamic, 1> mean_ghx = gh.cwiseProduct(xhat).rowwise().sum() / cols;
          Matrix<T> dx = gh;
          dx.colwise() -= mean_gh;
          dx -= (xhat.array().colwise() * mean_ghx.array()).matrix();
          dx.array().colwise() *= rstd.array();
          ctx.accumulate(0, dx);
        }
        if (has_w && ctx.wants(1)) ctx.accumulate(1, Matrix<T>(g.cwiseProduct(xhat).colwise().sum()));
        if (has_b && ctx.wants(b_index)) ctx.accumulate(b_index, Matrix<T>(g.colwise().sum()));
      });
}

template <typename T>
BasicTensor<T> embedding(const std::vector<int>& indices, const BasicTensor<T>& weight,
                         std::optional<Eigen::Index> padding_idx) {
  check_defined("embedding", "weight", weight);
  const Matrix<T>& w = weight.value();
  Matrix<T> y(static_cast<Eigen::Index>(indices.size()), w.cols());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] < 0 || indices[i] >= w.rows()) {
      throw Error("embedding: index " + std::to_string(indices[i]) + " at position " + std::to_string(i) +
                  " is outside [0, " + std::to_string(w.rows()) + ") (weight is " + shape_of(weight) + ")");
    }
    y.row(static_cast<Eigen::Index>(i)) = w.row(indices[i]);
  }
  const Eigen::Index skip = padding_idx.value_or(-1);
  return BasicTensor<T>::make_result("embedding", std::move(y), {&weight},
                                     [indices, skip](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       Matrix<T>& buf = ctx.buffer(0);
                                       for (std::size_t i = 0; i < indices.size(); ++i) {
                                         if (indices[i] == skip) continue;
                                         buf.row(indices[i]) += g.row(static_cast<Eigen::Index>(i));
                                       }
                                     });
}

template <typename T>
BasicTensor<T> binary_cross_entropy(const BasicTensor<T>& input, const BasicTensor<T>& target, Reduction reduction,
                                    const BasicTensor<T>& weight) {
  check_same_shape("binary_cross_entropy", input, target);
  Matrix<T> w = expanded_constant("binary_cross_entropy", "weight", input, weight);
  const Matrix<T>& p = input.value();
  const Matrix<T>& t = target.value();
  Matrix<T> l(p.rows(), p.cols());
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const T pi = p.data()[i];
    if (!(pi >= T(0) && pi <= T(1))) {
      throw Error("binary_cross_entropy: input entry " + std::to_string(i) + " is " + std::to_string(pi) +
                  "; every input must be a probability in [0, 1]");
    }
    // PyTorch clamps each log to >= -100, so p = 0 or 1 gives a finite loss.
    const T log_p = std::max(std::log(pi), T(-100));
    const T log_q = std::max(std::log1p(-pi), T(-100));
    const T ti = t.data()[i];
    const T wi = w.size() == 0 ? T(1) : w.data()[i];
    l.data()[i] = -wi * (ti * log_p + (T(1) - ti) * log_q);
  }
  auto backward = [w = std::move(w)](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& pp = ctx.in(0);
    const Matrix<T>& tt = ctx.in(1);
    const bool want_p = ctx.wants(0);
    const bool want_t = ctx.wants(1);
    Matrix<T> dp(want_p ? pp.rows() : 0, want_p ? pp.cols() : 0);
    Matrix<T> dt(want_t ? pp.rows() : 0, want_t ? pp.cols() : 0);
    for (Eigen::Index i = 0; i < pp.size(); ++i) {
      const T pi = pp.data()[i];
      const T gw = g.data()[i] * (w.size() == 0 ? T(1) : w.data()[i]);
      // PyTorch's backward: g w (p - t) / max((1 - p) p, 1e-12).
      if (want_p) dp.data()[i] = gw * (pi - tt.data()[i]) / std::max((T(1) - pi) * pi, T(1e-12));
      if (want_t) dt.data()[i] = gw * (std::max(std::log1p(-pi), T(-100)) - std::max(std::log(pi), T(-100)));
    }
    if (want_p) ctx.accumulate(0, dp);
    if (want_t) ctx.accumulate(1, dt);
  };
  return reduce(BasicTensor<T>::make_result("binary_cross_entropy", std::move(l), {&input, &target}, backward),
                reduction);
}

template <typename T>
BasicTensor<T> binary_cross_entropy_with_logits(const BasicTensor<T>& input, const BasicTensor<T>& target,
                                                Reduction reduction, const BasicTensor<T>& weight,
                                                const BasicTensor<T>& pos_weight) {
  const char* fn = "binary_cross_entropy_with_logits";
  check_same_shape(fn, input, target);
  Matrix<T> w = expanded_constant(fn, "weight", input, weight);
  Matrix<T> pw = expanded_constant(fn, "pos_weight", input, pos_weight);
  const Matrix<T>& x = input.value();
  const Matrix<T>& t = target.value();
  Matrix<T> l(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const T xi = x.data()[i];
    const T ti = t.data()[i];
    const T q = pw.size() == 0 ? T(1) : (pw.data()[i] - T(1)) * ti + T(1);
    // Note [stable softplus]: softplus(-x) = log1p(exp(-|x|)) + max(-x, 0)
    // never exponentiates a positive number, so no overflow for any x.
    const T sp_neg = std::log1p(std::exp(-std::abs(xi))) + std::max(-xi, T(0));
    const T wi = w.size() == 0 ? T(1) : w.data()[i];
    l.data()[i] = wi * ((T(1) - ti) * xi + q * sp_neg);
  }
  auto backward = [w = std::move(w), pw = std::move(pw)](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& xx = ctx.in(0);
    const Matrix<T>& tt = ctx.in(1);
    const bool want_x = ctx.wants(0);
    const bool want_t = ctx.wants(1);
    Matrix<T> dx(want_x ? xx.rows() : 0, want_x ? xx.cols() : 0);
    Matrix<T> dt(want_t ? xx.rows() : 0, want_t ? xx.cols() : 0);
    for (Eigen::Index i = 0; i < xx.size(); ++i) {
      const T xi = xx.data()[i];
      const T ti = tt.data()[i];
      const T pwi = pw.size() == 0 ? T(1) : pw.data()[i];
      const T gw = g.data()[i] * (w.size() == 0 ? T(1) : w.data()[i]);
      const T e = std::exp(-std::abs(xi));
      const T sig = xi >= T(0) ? T(1) / (T(1) + e) : e / (T(1) + e);  // sigmoid(x), stable
      const T sp_neg = std::log1p(e) + std::max(-xi, T(0));           // softplus(-x)
      // d/dx = w (q sigmoid(x) - pos_weight t), q = (pos_weight - 1) t + 1.
      if (want_x) dx.data()[i] = gw * (((pwi - T(1)) * ti + T(1)) * sig - pwi * ti);
      // d/dt = w (pos_weight softplus(-x) - softplus(x)), softplus(x) = x + softplus(-x).
      if (want_t) dt.data()[i] = gw * (pwi * sp_neg - (xi + sp_neg));
    }
    if (want_x) ctx.accumulate(0, dx);
    if (want_t) ctx.accumulate(1, dt);
  };
  return reduce(BasicTensor<T>::make_result(fn, std::move(l), {&input, &target}, backward), reduction);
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

#define MSP_NN_FUNCTIONAL_INSTANTIATE(T)                                                                             \
  template BasicTensor<T> linear(const BasicTensor<T>&, const BasicTensor<T>&, const BasicTensor<T>&);               \
  template BasicTensor<T> linear(const autograd::SparseMatrix<T>&, const BasicTensor<T>&, const BasicTensor<T>&);    \
  template BasicTensor<T> softmax(const BasicTensor<T>&);                                                            \
  template BasicTensor<T> log_softmax(const BasicTensor<T>&);                                                        \
  template BasicTensor<T> reduce(const BasicTensor<T>&, Reduction);                                                  \
  template BasicTensor<T> mse_loss(const BasicTensor<T>&, const BasicTensor<T>&, Reduction);                         \
  template BasicTensor<T> smooth_l1_loss(const BasicTensor<T>&, const BasicTensor<T>&, Reduction, double);           \
  template BasicTensor<T> huber_loss(const BasicTensor<T>&, const BasicTensor<T>&, Reduction, double);               \
  template BasicTensor<T> cross_entropy(const BasicTensor<T>&, const std::vector<int>&, const CrossEntropyOptions&); \
  template BasicTensor<T> nll_loss(const BasicTensor<T>&, const std::vector<int>&, const NLLLossOptions&);           \
  template BasicTensor<T> binary_cross_entropy(const BasicTensor<T>&, const BasicTensor<T>&, Reduction,              \
                                               const BasicTensor<T>&);                                               \
  template BasicTensor<T> binary_cross_entropy_with_logits(const BasicTensor<T>&, const BasicTensor<T>&, Reduction,  \
                                                           const BasicTensor<T>&, const BasicTensor<T>&);            \
  template BasicTensor<T> entropy_from_log_probs(const BasicTensor<T>&);                                             \
  template BasicTensor<T> entropy(const BasicTensor<T>&);                                                            \
  template BasicTensor<T> layer_norm(const BasicTensor<T>&, const BasicTensor<T>&, const BasicTensor<T>&, double);   \
  template BasicTensor<T> embedding(const std::vector<int>&, const BasicTensor<T>&, std::optional<Eigen::Index>);

MSP_NN_FUNCTIONAL_INSTANTIATE(float)
MSP_NN_FUNCTIONAL_INSTANTIATE(double)
#undef MSP_NN_FUNCTIONAL_INSTANTIATE

}  // namespace nn::functional
