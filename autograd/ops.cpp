#include "autograd/ops.h"

#include <cmath>
#include <string>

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
#define MSP_AUTOGRAD_INSTANTIATE(T)                                                      \
  template BasicTensor<T> add(const BasicTensor<T>&, const BasicTensor<T>&);             \
  template BasicTensor<T> sub(const BasicTensor<T>&, const BasicTensor<T>&);             \
  template BasicTensor<T> mul(const BasicTensor<T>&, const BasicTensor<T>&);             \
  template BasicTensor<T> div(const BasicTensor<T>&, const BasicTensor<T>&);             \
  template BasicTensor<T> neg(const BasicTensor<T>&);                                    \
  template BasicTensor<T> add_scalar(const BasicTensor<T>&, T);                          \
  template BasicTensor<T> mul_scalar(const BasicTensor<T>&, T);                          \
  template BasicTensor<T> rdiv_scalar(T, const BasicTensor<T>&);                         \
  template BasicTensor<T> matmul(const BasicTensor<T>&, const BasicTensor<T>&);          \
  template BasicTensor<T> transpose(const BasicTensor<T>&);                              \
  template BasicTensor<T> sum(const BasicTensor<T>&);                                    \
  template BasicTensor<T> sum(const BasicTensor<T>&, int);                               \
  template BasicTensor<T> mean(const BasicTensor<T>&);                                   \
  template BasicTensor<T> mean(const BasicTensor<T>&, int);                              \
  template BasicTensor<T> relu(const BasicTensor<T>&);                                   \
  template BasicTensor<T> tanh(const BasicTensor<T>&);                                   \
  template BasicTensor<T> sigmoid(const BasicTensor<T>&);                                \
  template BasicTensor<T> exp(const BasicTensor<T>&);                                    \
  template BasicTensor<T> log(const BasicTensor<T>&);                                    \
  template BasicTensor<T> clamp(const BasicTensor<T>&, T, T);                            \
  template BasicTensor<T> pow(const BasicTensor<T>&, T);                                 \
  template BasicTensor<T> square(const BasicTensor<T>&);                                 \
  template BasicTensor<T> abs(const BasicTensor<T>&);                                    \
  template BasicTensor<T> softmax(const BasicTensor<T>&);                                \
  template BasicTensor<T> log_softmax(const BasicTensor<T>&);                            \
  template BasicTensor<T> concat_cols(const std::vector<BasicTensor<T>>&);               \
  template BasicTensor<T> concat_rows(const std::vector<BasicTensor<T>>&);               \
  template BasicTensor<T> slice_cols(const BasicTensor<T>&, Eigen::Index, Eigen::Index); \
  template BasicTensor<T> slice_rows(const BasicTensor<T>&, Eigen::Index, Eigen::Index); \
  template BasicTensor<T> pick(const BasicTensor<T>&, const std::vector<int>&);

MSP_AUTOGRAD_INSTANTIATE(float)
MSP_AUTOGRAD_INSTANTIATE(double)
// NOLINTEND(bugprone-macro-parentheses)
#undef MSP_AUTOGRAD_INSTANTIATE

}  // namespace autograd
