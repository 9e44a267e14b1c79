#include "autograd/ops.h"

#include <cmath>
#include <string>
#include <tuple>

#include "autograd/broadcast.h"

namespace autograd {

using detail::Shape;

namespace {

template <typename T>
Shape shape_of(const BasicTensor<T>& t) {
  return {t.rows(), t.cols()};
}

template <typename T>
void check_same_shape(const char* op, const BasicTensor<T>& a, const Matrix<T>& g) {
  if (a.rows() != g.rows() || a.cols() != g.cols()) {
    throw ShapeError(std::string(op) + ": shape " + shape_str(g.rows(), g.cols()) + " vs " +
                     shape_str(a.rows(), a.cols()));
  }
}

template <typename T>
void check_dim(const char* op, int dim) {
  if (dim != 0 && dim != 1) {
    throw ValueError(std::string(op) + ": dim must be 0 (per column) or 1 (per row), got " + std::to_string(dim));
  }
}

}  // namespace

// --- elementwise arithmetic ------------------------------------------------

template <typename T>
BasicTensor<T> add(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const Shape s = detail::broadcast_shape("add", shape_of(a), shape_of(b));
  Matrix<T> v = (shape_of(a) == s && shape_of(b) == s)
                    ? Matrix<T>(a.value() + b.value())
                    : Matrix<T>(detail::expand(a.value(), s) + detail::expand(b.value(), s));
  return BasicTensor<T>::make_result("add", std::move(v), {&a, &b}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    ctx.accumulate(0, g);
    ctx.accumulate(1, g);
  });
}

template <typename T>
BasicTensor<T> sub(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const Shape s = detail::broadcast_shape("sub", shape_of(a), shape_of(b));
  Matrix<T> v = (shape_of(a) == s && shape_of(b) == s)
                    ? Matrix<T>(a.value() - b.value())
                    : Matrix<T>(detail::expand(a.value(), s) - detail::expand(b.value(), s));
  return BasicTensor<T>::make_result("sub", std::move(v), {&a, &b}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    ctx.accumulate(0, g);
    if (ctx.wants(1)) ctx.accumulate(1, -g);
  });
}

template <typename T>
BasicTensor<T> mul(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const Shape s = detail::broadcast_shape("mul", shape_of(a), shape_of(b));
  Matrix<T> v = detail::expand(a.value(), s).cwiseProduct(detail::expand(b.value(), s));
  return BasicTensor<T>::make_result("mul", std::move(v), {&a, &b}, [s](const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (ctx.wants(0)) ctx.accumulate(0, g.cwiseProduct(detail::expand(ctx.in(1), s)));
    if (ctx.wants(1)) ctx.accumulate(1, g.cwiseProduct(detail::expand(ctx.in(0), s)));
  });
}

template <typename T>
BasicTensor<T> div(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const Shape s = detail::broadcast_shape("div", shape_of(a), shape_of(b));
  Matrix<T> v = detail::expand(a.value(), s).cwiseQuotient(detail::expand(b.value(), s));
  return BasicTensor<T>::make_result("div", std::move(v), {&a, &b}, [s](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T> bb = detail::expand(ctx.in(1), s);
    if (ctx.wants(0)) ctx.accumulate(0, g.cwiseQuotient(bb));
    if (ctx.wants(1)) {
      // -g * a / b^2 = -g * y / b
      ctx.accumulate(1, -(g.cwiseProduct(ctx.out())).cwiseQuotient(bb));
    }
  });
}

template <typename T>
BasicTensor<T> neg(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("neg", -a.value(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, -g); });
}

template <typename T>
BasicTensor<T> add_scalar(const BasicTensor<T>& a, std::type_identity_t<T> s) {
  return BasicTensor<T>::make_result("add_scalar", (a.value().array() + s).matrix(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g); });
}

template <typename T>
BasicTensor<T> mul_scalar(const BasicTensor<T>& a, std::type_identity_t<T> s) {
  return BasicTensor<T>::make_result("mul_scalar", a.value() * s, {&a},
                                     [s](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g * s); });
}

template <typename T>
BasicTensor<T> rdiv_scalar(std::type_identity_t<T> s, const BasicTensor<T>& a) {
  Matrix<T> v = (s / a.value().array()).matrix();
  return BasicTensor<T>::make_result("rdiv_scalar", std::move(v), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       // d(s/a) = -s/a^2 = -y/a
                                       ctx.accumulate(0, -(g.cwiseProduct(ctx.out())).cwiseQuotient(ctx.in(0)));
                                     });
}

// --- linear algebra ----------------------------------------------------------

template <typename T>
BasicTensor<T> matmul(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  if (a.cols() != b.rows()) {
    throw ShapeError("matmul: a is " + shape_str(a.rows(), a.cols()) + " but b is " + shape_str(b.rows(), b.cols()) +
                     "; a.cols must equal b.rows");
  }
  Matrix<T> v = a.value() * b.value();
  return BasicTensor<T>::make_result("matmul", std::move(v), {&a, &b}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (ctx.wants(0)) ctx.accumulate(0, g * ctx.in(1).transpose());
    if (ctx.wants(1)) ctx.accumulate(1, ctx.in(0).transpose() * g);
  });
}

template <typename T>
BasicTensor<T> transpose(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result(
      "transpose", a.value().transpose(), {&a},
      [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g.transpose()); });
}

// --- reductions -------------------------------------------------------------

template <typename T>
BasicTensor<T> sum(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("sum", Matrix<T>::Constant(1, 1, a.value().sum()), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const Matrix<T>& x = ctx.in(0);
                                       ctx.accumulate(0, Matrix<T>::Constant(x.rows(), x.cols(), g(0, 0)));
                                     });
}

template <typename T>
BasicTensor<T> sum(const BasicTensor<T>& a, int dim) {
  check_dim<T>("sum", dim);
  Matrix<T> v = dim == 0 ? Matrix<T>(a.value().colwise().sum()) : Matrix<T>(a.value().rowwise().sum());
  return BasicTensor<T>::make_result("sum_dim", std::move(v), {&a}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& x = ctx.in(0);
    ctx.accumulate(0, detail::expand(g, Shape{x.rows(), x.cols()}));
  });
}

template <typename T>
BasicTensor<T> mean(const BasicTensor<T>& a) {
  const T n = static_cast<T>(a.value().size());
  return BasicTensor<T>::make_result("mean", Matrix<T>::Constant(1, 1, a.value().sum() / n), {&a},
                                     [n](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const Matrix<T>& x = ctx.in(0);
                                       ctx.accumulate(0, Matrix<T>::Constant(x.rows(), x.cols(), g(0, 0) / n));
                                     });
}

template <typename T>
BasicTensor<T> mean(const BasicTensor<T>& a, int dim) {
  check_dim<T>("mean", dim);
  const T n = static_cast<T>(dim == 0 ? a.rows() : a.cols());
  Matrix<T> v = dim == 0 ? Matrix<T>(a.value().colwise().sum() / n) : Matrix<T>(a.value().rowwise().sum() / n);
  return BasicTensor<T>::make_result("mean_dim", std::move(v), {&a}, [n](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& x = ctx.in(0);
    ctx.accumulate(0, detail::expand(Matrix<T>(g / n), Shape{x.rows(), x.cols()}));
  });
}

// --- indices, max and min --------------------------------------------------

namespace {

// Whether v replaces the best value so far: larger (smaller) for max (min),
// or the first NaN, which then stays (PyTorch propagates NaN).
template <typename T>
bool better(T v, T best, bool largest) {
  if (std::isnan(best)) return false;
  if (std::isnan(v)) return true;
  return largest ? v > best : v < best;
}

template <typename T>
Eigen::Index flat_extreme(const char* op, const Matrix<T>& x, bool largest) {
  if (x.size() == 0) throw ValueError(std::string(op) + ": the tensor is empty " + shape_str(x.rows(), x.cols()));
  Eigen::Index best = 0;
  for (Eigen::Index k = 1; k < x.size(); ++k) {
    if (better(x.data()[k], x.data()[best], largest)) best = k;
  }
  return best;
}

// The extreme's index along `dim`, one per column (dim 0) or row (dim 1),
// as a [1 x n] / [m x 1] (keepdim) or row (not keepdim) matrix of T; its
// values into `values` (same shape) when not null.
template <typename T>
Matrix<T> extremes_along(const char* op, const Matrix<T>& x, int dim, bool keepdim, bool largest, Matrix<T>* values) {
  check_dim<T>(op, dim);
  const Eigen::Index along = dim == 0 ? x.rows() : x.cols();
  const Eigen::Index count = dim == 0 ? x.cols() : x.rows();
  if (along == 0) {
    throw ValueError(std::string(op) + ": cannot reduce an empty dimension of " + shape_str(x.rows(), x.cols()));
  }
  const bool column = dim == 1 && keepdim;
  Matrix<T> idx(column ? count : 1, column ? 1 : count);
  if (values != nullptr) values->resize(idx.rows(), idx.cols());
  for (Eigen::Index k = 0; k < count; ++k) {
    Eigen::Index best = 0;
    for (Eigen::Index j = 1; j < along; ++j) {
      const T v = dim == 0 ? x(j, k) : x(k, j);
      const T b = dim == 0 ? x(best, k) : x(k, best);
      if (better(v, b, largest)) best = j;
    }
    idx.data()[k] = static_cast<T>(best);
    if (values != nullptr) values->data()[k] = dim == 0 ? x(best, k) : x(k, best);
  }
  return idx;
}

template <typename T>
BasicTensor<T> extreme_all(const char* op, const BasicTensor<T>& a, bool largest) {
  const Matrix<T>& x = a.value();
  const T m = x.data()[flat_extreme(op, x, largest)];
  return BasicTensor<T>::make_result(
      op, Matrix<T>::Constant(1, 1, m), {&a}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
        // Even over ties (PyTorch 1.13's evenly_distribute_backward).
        const Matrix<T>& in = ctx.in(0);
        const T v = ctx.out()(0, 0);
        const Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> hit =
            std::isnan(v) ? Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(in.array().isNaN())
                          : Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>(in.array() == v);
        const T share = g(0, 0) / static_cast<T>(hit.count());
        ctx.accumulate(0, Matrix<T>(hit.template cast<T>().matrix() * share));
      });
}

template <typename T>
std::tuple<BasicTensor<T>, BasicTensor<T>> extreme_along(const char* op, const BasicTensor<T>& a, int dim, bool keepdim,
                                                         bool largest) {
  Matrix<T> values;
  Matrix<T> idx = extremes_along(op, a.value(), dim, keepdim, largest, &values);
  std::vector<Eigen::Index> where;
  where.reserve(static_cast<std::size_t>(idx.size()));
  for (Eigen::Index k = 0; k < idx.size(); ++k) where.push_back(static_cast<Eigen::Index>(idx.data()[k]));
  BasicTensor<T> v = BasicTensor<T>::make_result(
      op, std::move(values), {&a}, [where = std::move(where), dim](const Matrix<T>& g, BackwardContext<T>& ctx) {
        Matrix<T>& buf = ctx.buffer(0);
        for (std::size_t k = 0; k < where.size(); ++k) {
          const auto kk = static_cast<Eigen::Index>(k);
          if (dim == 0) {
            buf(where[k], kk) += g.data()[kk];
          } else {
            buf(kk, where[k]) += g.data()[kk];
          }
        }
      });
  return {std::move(v), BasicTensor<T>::constant(std::move(idx))};
}

}  // namespace

template <typename T>
BasicTensor<T> argmax(const BasicTensor<T>& a) {
  return BasicTensor<T>::constant(Matrix<T>::Constant(1, 1, static_cast<T>(flat_extreme("argmax", a.value(), true))));
}

template <typename T>
BasicTensor<T> argmax(const BasicTensor<T>& a, int dim, bool keepdim) {
  return BasicTensor<T>::constant(extremes_along<T>("argmax", a.value(), dim, keepdim, true, nullptr));
}

template <typename T>
BasicTensor<T> argmin(const BasicTensor<T>& a) {
  return BasicTensor<T>::constant(Matrix<T>::Constant(1, 1, static_cast<T>(flat_extreme("argmin", a.value(), false))));
}

template <typename T>
BasicTensor<T> argmin(const BasicTensor<T>& a, int dim, bool keepdim) {
  return BasicTensor<T>::constant(extremes_along<T>("argmin", a.value(), dim, keepdim, false, nullptr));
}

template <typename T>
BasicTensor<T> max(const BasicTensor<T>& a) {
  return extreme_all("max", a, true);
}

template <typename T>
BasicTensor<T> min(const BasicTensor<T>& a) {
  return extreme_all("min", a, false);
}

template <typename T>
std::tuple<BasicTensor<T>, BasicTensor<T>> max(const BasicTensor<T>& a, int dim, bool keepdim) {
  return extreme_along("max_dim", a, dim, keepdim, true);
}

template <typename T>
std::tuple<BasicTensor<T>, BasicTensor<T>> min(const BasicTensor<T>& a, int dim, bool keepdim) {
  return extreme_along("min_dim", a, dim, keepdim, false);
}

// --- comparisons ----------------------------------------------------------------

namespace {

template <typename T, class Cmp>
BasicTensor<T> compare(const char* op, const BasicTensor<T>& a, const BasicTensor<T>& b, Cmp cmp) {
  const Shape s = detail::broadcast_shape(op, shape_of(a), shape_of(b));
  Matrix<T> m(s.rows, s.cols);
  const Matrix<T>& x = a.value();
  const Matrix<T>& y = b.value();
  for (Eigen::Index r = 0; r < s.rows; ++r) {
    for (Eigen::Index c = 0; c < s.cols; ++c) {
      const T u = x(x.rows() == 1 ? 0 : r, x.cols() == 1 ? 0 : c);
      const T v = y(y.rows() == 1 ? 0 : r, y.cols() == 1 ? 0 : c);
      m(r, c) = cmp(u, v) ? T(1) : T(0);
    }
  }
  return BasicTensor<T>::constant(std::move(m));
}

template <typename T, class Cmp>
BasicTensor<T> compare_scalar(const BasicTensor<T>& a, T s, Cmp cmp) {
  return BasicTensor<T>::constant(a.value().unaryExpr([s, cmp](T u) { return cmp(u, s) ? T(1) : T(0); }));
}

}  // namespace

#define MSP_AUTOGRAD_COMPARISON(name, expr)                                 \
  template <typename T>                                                     \
  BasicTensor<T> name(const BasicTensor<T>& a, const BasicTensor<T>& b) {   \
    return compare(#name, a, b, [](T u, T v) { return expr; });             \
  }                                                                         \
  template <typename T>                                                     \
  BasicTensor<T> name(const BasicTensor<T>& a, std::type_identity_t<T> s) { \
    return compare_scalar(a, s, [](T u, T v) { return expr; });             \
  }
MSP_AUTOGRAD_COMPARISON(eq, u == v)
MSP_AUTOGRAD_COMPARISON(ne, u != v)
MSP_AUTOGRAD_COMPARISON(gt, u > v)
MSP_AUTOGRAD_COMPARISON(lt, u < v)
MSP_AUTOGRAD_COMPARISON(ge, u >= v)
MSP_AUTOGRAD_COMPARISON(le, u <= v)
#undef MSP_AUTOGRAD_COMPARISON

template <typename T>
BasicTensor<T> where(const BasicTensor<T>& mask, const BasicTensor<T>& a, const BasicTensor<T>& b) {
  const Shape s =
      detail::broadcast_shape("where", detail::broadcast_shape("where", shape_of(mask), shape_of(a)), shape_of(b));
  Matrix<T> m = detail::expand(mask.value(), s);
  Matrix<T> v = (m.array() != T(0)).select(detail::expand(a.value(), s), detail::expand(b.value(), s));
  return BasicTensor<T>::make_result("where", std::move(v), {&a, &b},
                                     [m = std::move(m)](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const auto on = m.array() != T(0);
                                       if (ctx.wants(0)) ctx.accumulate(0, Matrix<T>(on.select(g, T(0))));
                                       if (ctx.wants(1)) ctx.accumulate(1, Matrix<T>(on.select(T(0), g)));
                                     });
}

// --- elementwise functions --------------------------------------------------

template <typename T>
BasicTensor<T> relu(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("relu", a.value().cwiseMax(T(0)), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       ctx.accumulate(0, (ctx.in(0).array() > T(0)).select(g, T(0)));
                                     });
}

template <typename T>
BasicTensor<T> tanh(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("tanh", a.value().array().tanh().matrix(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const auto y = ctx.out().array();
                                       ctx.accumulate(0, (g.array() * (T(1) - y * y)).matrix());
                                     });
}

template <typename T>
BasicTensor<T> sigmoid(const BasicTensor<T>& a) {
  Matrix<T> v = (T(1) / (T(1) + (-a.value().array()).exp())).matrix();
  return BasicTensor<T>::make_result("sigmoid", std::move(v), {&a}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const auto y = ctx.out().array();
    ctx.accumulate(0, (g.array() * y * (T(1) - y)).matrix());
  });
}

template <typename T>
BasicTensor<T> exp(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result(
      "exp", a.value().array().exp().matrix(), {&a},
      [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g.cwiseProduct(ctx.out())); });
}

template <typename T>
BasicTensor<T> log(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result(
      "log", a.value().array().log().matrix(), {&a},
      [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g.cwiseQuotient(ctx.in(0))); });
}

template <typename T>
BasicTensor<T> clamp(const BasicTensor<T>& a, std::type_identity_t<T> lo, std::type_identity_t<T> hi) {
  if (!(lo <= hi)) {
    throw ValueError("clamp: lo (" + std::to_string(lo) + ") must not exceed hi (" + std::to_string(hi) + ")");
  }
  return BasicTensor<T>::make_result("clamp", a.value().cwiseMax(lo).cwiseMin(hi), {&a},
                                     [lo, hi](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const auto x = ctx.in(0).array();
                                       ctx.accumulate(0, ((x >= lo) && (x <= hi)).select(g, T(0)));
                                     });
}

template <typename T>
BasicTensor<T> pow(const BasicTensor<T>& a, std::type_identity_t<T> p) {
  return BasicTensor<T>::make_result("pow", a.value().array().pow(p).matrix(), {&a},
                                     [p](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       if (p == T(0)) {
                                         ctx.accumulate(0, Matrix<T>::Zero(g.rows(), g.cols()));
                                         return;
                                       }
                                       ctx.accumulate(0, (g.array() * p * ctx.in(0).array().pow(p - T(1))).matrix());
                                     });
}

template <typename T>
BasicTensor<T> square(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("square", a.value().array().square().matrix(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       ctx.accumulate(0, (g.array() * T(2) * ctx.in(0).array()).matrix());
                                     });
}

template <typename T>
BasicTensor<T> abs(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result(
      "abs", a.value().cwiseAbs(), {&a},
      [](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, g.cwiseProduct(ctx.in(0).cwiseSign())); });
}

template <typename T>
BasicTensor<T> sqrt(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("sqrt", a.value().cwiseSqrt(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       ctx.accumulate(0, (g.array() / (T(2) * ctx.out().array())).matrix());
                                     });
}

template <typename T>
BasicTensor<T> log1p(const BasicTensor<T>& a) {
  return BasicTensor<T>::make_result("log1p", a.value().array().log1p().matrix(), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       ctx.accumulate(0, (g.array() / (T(1) + ctx.in(0).array())).matrix());
                                     });
}

template <typename T>
BasicTensor<T> expm1(const BasicTensor<T>& a) {
  Matrix<T> y = a.value().unaryExpr([](T x) { return std::expm1(x); });
  return BasicTensor<T>::make_result("expm1", std::move(y), {&a}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    ctx.accumulate(0, (g.array() * (ctx.out().array() + T(1))).matrix());
  });
}

template <typename T>
BasicTensor<T> softplus(const BasicTensor<T>& a, std::type_identity_t<T> beta, std::type_identity_t<T> threshold) {
  if (!(beta > T(0))) throw ValueError("softplus: beta must be > 0, got " + std::to_string(beta));
  // PyTorch's kernel: x beta > threshold ? x : log1p(exp(x beta)) / beta.
  Matrix<T> y = a.value().unaryExpr(
      [beta, threshold](T x) { return x * beta > threshold ? x : std::log1p(std::exp(x * beta)) / beta; });
  return BasicTensor<T>::make_result("softplus", std::move(y), {&a},
                                     [beta, threshold](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const Matrix<T>& x = ctx.in(0);
                                       Matrix<T> d(x.rows(), x.cols());
                                       for (Eigen::Index i = 0; i < x.size(); ++i) {
                                         const T xb = x.data()[i] * beta;
                                         const T z = std::exp(xb);
                                         d.data()[i] = xb > threshold ? g.data()[i] : g.data()[i] * z / (z + T(1));
                                       }
                                       ctx.accumulate(0, d);
                                     });
}

template <typename T>
BasicTensor<T> gelu(const BasicTensor<T>& a, const char* approximate) {
  const std::string mode = approximate == nullptr ? "" : approximate;
  if (mode != "none" && mode != "tanh") {
    throw ValueError("gelu: approximate must be \"none\" or \"tanh\", got \"" + mode + "\"");
  }
  const bool tanh_form = mode == "tanh";
  // PyTorch's constants: kBeta = sqrt(2 / pi), kKappa = 0.044715.
  constexpr double kBeta = 0.7978845608028654;
  constexpr double kKappa = 0.044715;
  constexpr double kSqrtHalf = 0.7071067811865476;
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  Matrix<T> y = a.value().unaryExpr([tanh_form](T x) {
    if (tanh_form) {
      const T inner = T(kBeta) * (x + T(kKappa) * x * x * x);
      return T(0.5) * x * (T(1) + std::tanh(inner));
    }
    return x * T(0.5) * (T(1) + std::erf(x * T(kSqrtHalf)));
  });
  return BasicTensor<T>::make_result(
      "gelu", std::move(y), {&a}, [tanh_form](const Matrix<T>& g, BackwardContext<T>& ctx) {
        const Matrix<T>& x = ctx.in(0);
        Matrix<T> d(x.rows(), x.cols());
        for (Eigen::Index i = 0; i < x.size(); ++i) {
          const T v = x.data()[i];
          T dy;
          if (tanh_form) {
            // PyTorch's GeluBackward (approximate = "tanh").
            const T x_sq = v * v;
            const T inner = T(kBeta) * (v + T(kKappa) * x_sq * v);
            const T t = std::tanh(inner);
            const T left_derivative = T(0.5) * (T(1) + t);
            const T right_derivative = T(0.5) * v * (T(1) - t * t) * T(kBeta) * (T(1) + T(3) * T(kKappa) * x_sq);
            dy = left_derivative + right_derivative;
          } else {
            const T cdf = T(0.5) * (T(1) + std::erf(v * T(kSqrtHalf)));
            const T pdf = T(kInvSqrt2Pi) * std::exp(T(-0.5) * v * v);
            dy = cdf + v * pdf;
          }
          d.data()[i] = g.data()[i] * dy;
        }
        ctx.accumulate(0, d);
      });
}

template <typename T>
BasicTensor<T> leaky_relu(const BasicTensor<T>& a, std::type_identity_t<T> negative_slope) {
  Matrix<T> y = a.value().unaryExpr([negative_slope](T x) { return x > T(0) ? x : x * negative_slope; });
  return BasicTensor<T>::make_result("leaky_relu", std::move(y), {&a},
                                     [negative_slope](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       ctx.accumulate(0, (ctx.in(0).array() > T(0)).select(g, g * negative_slope));
                                     });
}

template <typename T>
BasicTensor<T> elu(const BasicTensor<T>& a, std::type_identity_t<T> alpha) {
  Matrix<T> y = a.value().unaryExpr([alpha](T x) { return x > T(0) ? x : alpha * std::expm1(x); });
  return BasicTensor<T>::make_result("elu", std::move(y), {&a}, [alpha](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& x = ctx.in(0);
    Matrix<T> d(x.rows(), x.cols());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const T v = x.data()[i];
      d.data()[i] = v > T(0) ? g.data()[i] : g.data()[i] * alpha * std::exp(v);
    }
    ctx.accumulate(0, d);
  });
}

// --- row-wise softmax ---------------------------------------------------------

template <typename T>
BasicTensor<T> softmax(const BasicTensor<T>& a) {
  const Matrix<T>& x = a.value();
  Matrix<T> y = (x.colwise() - x.rowwise().maxCoeff()).array().exp().matrix();
  y.array().colwise() /= y.rowwise().sum().array();
  return BasicTensor<T>::make_result("softmax", std::move(y), {&a}, [](const Matrix<T>& g, BackwardContext<T>& ctx) {
    const Matrix<T>& y = ctx.out();
    const Eigen::Matrix<T, Eigen::Dynamic, 1> dot = g.cwiseProduct(y).rowwise().sum();
    ctx.accumulate(0, y.cwiseProduct(Matrix<T>(g.colwise() - dot)));
  });
}

template <typename T>
BasicTensor<T> log_softmax(const BasicTensor<T>& a) {
  const Matrix<T>& x = a.value();
  Matrix<T> shifted = x.colwise() - x.rowwise().maxCoeff();
  const Eigen::Matrix<T, Eigen::Dynamic, 1> lse = shifted.array().exp().rowwise().sum().log();
  Matrix<T> y = shifted.colwise() - lse;
  return BasicTensor<T>::make_result("log_softmax", std::move(y), {&a},
                                     [](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       const Matrix<T> p = ctx.out().array().exp().matrix();
                                       const Eigen::Matrix<T, Eigen::Dynamic, 1> gs = g.rowwise().sum();
                                       ctx.accumulate(0, g - Matrix<T>(p.array().colwise() * gs.array()));
                                     });
}

// --- structure --------------------------------------------------------------

template <typename T>
BasicTensor<T> concat_cols(const std::vector<BasicTensor<T>>& parts) {
  if (parts.empty()) throw ValueError("concat_cols: no tensors to concatenate");
  const Eigen::Index rows = parts[0].rows();
  Eigen::Index cols = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].rows() != rows) {
      throw ShapeError("concat_cols: part 0 is " + shape_str(rows, parts[0].cols()) + " but part " + std::to_string(i) +
                       " is " + shape_str(parts[i].rows(), parts[i].cols()) + "; all parts must have the same rows");
    }
    cols += parts[i].cols();
  }
  Matrix<T> v(rows, cols);
  std::vector<Eigen::Index> offsets;
  offsets.reserve(parts.size());
  Eigen::Index c = 0;
  for (const auto& p : parts) {
    offsets.push_back(c);
    v.middleCols(c, p.cols()) = p.value();
    c += p.cols();
  }
  return BasicTensor<T>::make_result("concat_cols", std::move(v), parts,
                                     [offsets](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       for (std::size_t k = 0; k < offsets.size(); ++k) {
                                         if (!ctx.wants(k)) continue;
                                         ctx.accumulate(k, g.middleCols(offsets[k], ctx.in(k).cols()));
                                       }
                                     });
}

template <typename T>
BasicTensor<T> concat_rows(const std::vector<BasicTensor<T>>& parts) {
  if (parts.empty()) throw ValueError("concat_rows: no tensors to concatenate");
  const Eigen::Index cols = parts[0].cols();
  Eigen::Index rows = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].cols() != cols) {
      throw ShapeError("concat_rows: part 0 is " + shape_str(parts[0].rows(), cols) + " but part " + std::to_string(i) +
                       " is " + shape_str(parts[i].rows(), parts[i].cols()) + "; all parts must have the same cols");
    }
    rows += parts[i].rows();
  }
  Matrix<T> v(rows, cols);
  std::vector<Eigen::Index> offsets;
  offsets.reserve(parts.size());
  Eigen::Index r = 0;
  for (const auto& p : parts) {
    offsets.push_back(r);
    v.middleRows(r, p.rows()) = p.value();
    r += p.rows();
  }
  return BasicTensor<T>::make_result("concat_rows", std::move(v), parts,
                                     [offsets](const Matrix<T>& g, BackwardContext<T>& ctx) {
                                       for (std::size_t k = 0; k < offsets.size(); ++k) {
                                         if (!ctx.wants(k)) continue;
                                         ctx.accumulate(k, g.middleRows(offsets[k], ctx.in(k).rows()));
                                       }
                                     });
}

template <typename T>
BasicTensor<T> slice_cols(const BasicTensor<T>& a, Eigen::Index start, Eigen::Index count) {
  if (start < 0 || count < 0 || start + count > a.cols()) {
    throw ValueError("slice_cols: columns [" + std::to_string(start) + ", " + std::to_string(start + count) +
                     ") are outside a " + shape_str(a.rows(), a.cols()) + " tensor");
  }
  return BasicTensor<T>::make_result(
      "slice_cols", a.value().middleCols(start, count), {&a},
      [start, count](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.buffer(0).middleCols(start, count) += g; });
}

template <typename T>
BasicTensor<T> slice_rows(const BasicTensor<T>& a, Eigen::Index start, Eigen::Index count) {
  if (start < 0 || count < 0 || start + count > a.rows()) {
    throw ValueError("slice_rows: rows [" + std::to_string(start) + ", " + std::to_string(start + count) +
                     ") are outside a " + shape_str(a.rows(), a.cols()) + " tensor");
  }
  return BasicTensor<T>::make_result(
      "slice_rows", a.value().middleRows(start, count), {&a},
      [start, count](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.buffer(0).middleRows(start, count) += g; });
}

template <typename T>
BasicTensor<T> pick(const BasicTensor<T>& a, const std::vector<int>& index) {
  if (static_cast<Eigen::Index>(index.size()) != a.rows()) {
    throw ValueError("pick: " + std::to_string(index.size()) + " indices for a tensor with " +
                     std::to_string(a.rows()) + " rows; need one per row");
  }
  Matrix<T> v(a.rows(), 1);
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    const int j = index[static_cast<std::size_t>(i)];
    if (j < 0 || j >= a.cols()) {
      throw ValueError("pick: index " + std::to_string(j) + " in row " + std::to_string(i) + " is outside [0, " +
                       std::to_string(a.cols()) + ")");
    }
    v(i, 0) = a.value()(i, j);
  }
  return BasicTensor<T>::make_result("pick", std::move(v), {&a}, [index](const Matrix<T>& g, BackwardContext<T>& ctx) {
    Matrix<T>& buf = ctx.buffer(0);
    for (std::size_t i = 0; i < index.size(); ++i) {
      buf(static_cast<Eigen::Index>(i), index[i]) += g(static_cast<Eigen::Index>(i), 0);
    }
  });
}

// --- instantiations -----------------------------------------------------------

// The macro argument is a type inside template argument lists, where
// parentheses would not parse.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define MSP_AUTOGRAD_INSTANTIATE(T)                                                                   \
  template BasicTensor<T> add(const BasicTensor<T>&, const BasicTensor<T>&);                          \
  template BasicTensor<T> sub(const BasicTensor<T>&, const BasicTensor<T>&);                          \
  template BasicTensor<T> mul(const BasicTensor<T>&, const BasicTensor<T>&);                          \
  template BasicTensor<T> div(const BasicTensor<T>&, const BasicTensor<T>&);                          \
  template BasicTensor<T> neg(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> add_scalar(const BasicTensor<T>&, T);                                       \
  template BasicTensor<T> mul_scalar(const BasicTensor<T>&, T);                                       \
  template BasicTensor<T> rdiv_scalar(T, const BasicTensor<T>&);                                      \
  template BasicTensor<T> matmul(const BasicTensor<T>&, const BasicTensor<T>&);                       \
  template BasicTensor<T> transpose(const BasicTensor<T>&);                                           \
  template BasicTensor<T> sum(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> sum(const BasicTensor<T>&, int);                                            \
  template BasicTensor<T> mean(const BasicTensor<T>&);                                                \
  template BasicTensor<T> mean(const BasicTensor<T>&, int);                                           \
  template BasicTensor<T> argmax(const BasicTensor<T>&);                                              \
  template BasicTensor<T> argmax(const BasicTensor<T>&, int, bool);                                   \
  template BasicTensor<T> argmin(const BasicTensor<T>&);                                              \
  template BasicTensor<T> argmin(const BasicTensor<T>&, int, bool);                                   \
  template BasicTensor<T> max(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> min(const BasicTensor<T>&);                                                 \
  template std::tuple<BasicTensor<T>, BasicTensor<T>> max(const BasicTensor<T>&, int, bool);          \
  template std::tuple<BasicTensor<T>, BasicTensor<T>> min(const BasicTensor<T>&, int, bool);          \
  template BasicTensor<T> eq(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> ne(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> gt(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> lt(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> ge(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> le(const BasicTensor<T>&, const BasicTensor<T>&);                           \
  template BasicTensor<T> eq(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> ne(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> gt(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> lt(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> ge(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> le(const BasicTensor<T>&, T);                                               \
  template BasicTensor<T> where(const BasicTensor<T>&, const BasicTensor<T>&, const BasicTensor<T>&); \
  template BasicTensor<T> relu(const BasicTensor<T>&);                                                \
  template BasicTensor<T> tanh(const BasicTensor<T>&);                                                \
  template BasicTensor<T> sigmoid(const BasicTensor<T>&);                                             \
  template BasicTensor<T> exp(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> log(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> clamp(const BasicTensor<T>&, T, T);                                         \
  template BasicTensor<T> pow(const BasicTensor<T>&, T);                                              \
  template BasicTensor<T> square(const BasicTensor<T>&);                                              \
  template BasicTensor<T> abs(const BasicTensor<T>&);                                                 \
  template BasicTensor<T> sqrt(const BasicTensor<T>&);                                                \
  template BasicTensor<T> log1p(const BasicTensor<T>&);                                               \
  template BasicTensor<T> expm1(const BasicTensor<T>&);                                               \
  template BasicTensor<T> softplus(const BasicTensor<T>&, T, T);                                      \
  template BasicTensor<T> gelu(const BasicTensor<T>&, const char*);                                   \
  template BasicTensor<T> leaky_relu(const BasicTensor<T>&, T);                                       \
  template BasicTensor<T> elu(const BasicTensor<T>&, T);                                              \
  template BasicTensor<T> softmax(const BasicTensor<T>&);                                             \
  template BasicTensor<T> log_softmax(const BasicTensor<T>&);                                         \
  template BasicTensor<T> concat_cols(const std::vector<BasicTensor<T>>&);                            \
  template BasicTensor<T> concat_rows(const std::vector<BasicTensor<T>>&);                            \
  template BasicTensor<T> slice_cols(const BasicTensor<T>&, Eigen::Index, Eigen::Index);              \
  template BasicTensor<T> slice_rows(const BasicTensor<T>&, Eigen::Index, Eigen::Index);              \
  template BasicTensor<T> pick(const BasicTensor<T>&, const std::vector<int>&);

MSP_AUTOGRAD_INSTANTIATE(float)
MSP_AUTOGRAD_INSTANTIATE(double)
// NOLINTEND(bugprone-macro-parentheses)
#undef MSP_AUTOGRAD_INSTANTIATE

}  // namespace autograd
