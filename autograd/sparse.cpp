#include "autograd/sparse.h"

#include <memory>
#include <string>

namespace autograd {

template <typename T>
BasicTensor<T> sparse_matmul(const SparseMatrix<T>& A, const BasicTensor<T>& W) {
  if (A.cols() != W.rows()) {
    throw ShapeError("sparse_matmul: A is " + shape_str(A.rows(), A.cols()) + " but W is " +
                     shape_str(W.rows(), W.cols()) + "; A.cols must equal W.rows");
  }
  Matrix<T> v = A * W.value();
  auto a = std::make_shared<const SparseMatrix<T>>(A);
  return BasicTensor<T>::make_result(
      "sparse_matmul", std::move(v), {&W},
      [a](const Matrix<T>& g, BackwardContext<T>& ctx) { ctx.accumulate(0, Matrix<T>(a->transpose() * g)); });
}

template <typename T>
BasicTensor<T> sparse_linear(const SparseMatrix<T>& x, const BasicTensor<T>& W, const BasicTensor<T>& b) {
  if (x.cols() != W.cols()) {
    throw ShapeError("sparse_linear: x is " + shape_str(x.rows(), x.cols()) + " but weight is " +
                     shape_str(W.rows(), W.cols()) + "; x.cols must equal weight.cols (in_features)");
  }
  const bool has_bias = b.defined();
  if (has_bias && (b.rows() != 1 || b.cols() != W.rows())) {
    throw ShapeError("sparse_linear: bias is " + shape_str(b.rows(), b.cols()) + " but weight is " +
                     shape_str(W.rows(), W.cols()) + "; bias must be [1 x out_features]");
  }
  // Note [input-major accumulation]: Matrix is row-major, so a column
  // W(:, j) of PyTorch's [out x in] layout strides by `in` (15 600 floats on
  // MazeBase): every nonzero would touch `out` cache lines. One dense
  // transpose per call makes it the contiguous row Wt(j, :) instead, and the
  // backward accumulates into a contiguous [in x out] buffer that it adds,
  // transposed, to W's gradient once. The per-element summation order is
  // unchanged (over the nonzeros of a row, in storage order), so results are
  // identical to the direct loops.
  const Eigen::Index out = W.rows();
  const Matrix<T> wt = W.value().transpose();
  Matrix<T> y(x.rows(), out);
  if (has_bias) {
    y.rowwise() = b.value().row(0);
  } else {
    y.setZero();
  }
  for (Eigen::Index i = 0; i < x.outerSize(); ++i) {
    auto yi = y.row(i);
    for (typename SparseMatrix<T>::InnerIterator it(x, i); it; ++it) {
      yi += it.value() * wt.row(it.col());
    }
  }
  auto xs = std::make_shared<const SparseMatrix<T>>(x);
  auto backward = [xs, has_bias](const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (ctx.wants(0)) {
      Matrix<T> gwt = Matrix<T>::Zero(xs->cols(), g.cols());  // see Note [input-major accumulation]
      for (Eigen::Index i = 0; i < xs->outerSize(); ++i) {
        const auto gi = g.row(i);
        for (typename SparseMatrix<T>::InnerIterator it(*xs, i); it; ++it) {
          gwt.row(it.col()) += it.value() * gi;
        }
      }
      ctx.buffer(0) += gwt.transpose();
    }
    if (has_bias && ctx.wants(1)) ctx.accumulate(1, Matrix<T>(g.colwise().sum()));
  };
  if (has_bias) return BasicTensor<T>::make_result("sparse_linear", std::move(y), {&W, &b}, backward);
  return BasicTensor<T>::make_result("sparse_linear", std::move(y), {&W}, backward);
}

template BasicTensor<float> sparse_matmul(const SparseMatrix<float>&, const BasicTensor<float>&);
template BasicTensor<double> sparse_matmul(const SparseMatrix<double>&, const BasicTensor<double>&);
template BasicTensor<float> sparse_linear(const SparseMatrix<float>&, const BasicTensor<float>&,
                                          const BasicTensor<float>&);
template BasicTensor<double> sparse_linear(const SparseMatrix<double>&, const BasicTensor<double>&,
                                           const BasicTensor<double>&);

}  // namespace autograd
