#pragma once
/// Row/column broadcasting of 2-D operands (numpy rules restricted to 2-D):
/// each dimension must be equal, or 1 in one of the operands.

#include <string>

#include "autograd/error.h"
#include "autograd/tensor.h"

namespace autograd::detail {

struct Shape {
  Eigen::Index rows;
  Eigen::Index cols;
  bool operator==(const Shape&) const = default;
};

/// The broadcast shape of a and b; ShapeError naming `op` and both shapes.
inline Shape broadcast_shape(const char* op, Shape a, Shape b) {
  auto dim = [&](Eigen::Index x, Eigen::Index y) -> Eigen::Index {
    if (x == y || y == 1) return x;
    if (x == 1) return y;
    throw ShapeError(std::string(op) + ": a is " + shape_str(a.rows, a.cols) + " but b is " +
                     shape_str(b.rows, b.cols) + "; shapes must match or broadcast (a 1 in a dimension)");
  };
  return {dim(a.rows, b.rows), dim(a.cols, b.cols)};
}

/// `m` repeated to `s` (which must be a broadcast of m's shape).
template <typename T>
Matrix<T> expand(const Matrix<T>& m, Shape s) {
  if (m.rows() == s.rows && m.cols() == s.cols) return m;
  return m.replicate(s.rows / m.rows(), s.cols / m.cols());
}

/// Sums `g` back to shape `s`: the inverse of expand (flashlight's sumAs).
template <typename T>
Matrix<T> sum_to(const Matrix<T>& g, Shape s) {
  if (g.rows() == s.rows && g.cols() == s.cols) return g;
  const bool rows_ok = g.rows() == s.rows || s.rows == 1;
  const bool cols_ok = g.cols() == s.cols || s.cols == 1;
  if (!rows_ok || !cols_ok) {
    throw ShapeError("gradient of shape " + shape_str(g.rows(), g.cols()) + " cannot be summed to " +
                     shape_str(s.rows, s.cols));
  }
  if (s.rows == 1 && s.cols == 1) return Matrix<T>::Constant(1, 1, g.sum());
  if (s.rows == 1) return g.colwise().sum();
  return g.rowwise().sum();
}

}  // namespace autograd::detail
