#pragma once
/// Sparse operands: a constant sparse left operand (a batch of sparse
/// observations), and a differentiable sparse linear solve (SuiteSparse).

#include <Eigen/SparseCore>

#include "autograd/tensor.h"

namespace autograd {

/// The sparse matrix type of inputs: row-major, so a row is one sample.
template <typename T>
using SparseMatrix = Eigen::SparseMatrix<T, Eigen::RowMajor>;

/// A W for a constant sparse A [m x k] and W [k x n] -> [m x n].
/// d/dW = A^T g; A receives no gradient.
/// ShapeError: `sparse_matmul: A is [m x k] but W is [k' x n]; A.cols must equal W.rows`.
template <typename T>
BasicTensor<T> sparse_matmul(const SparseMatrix<T>& A, const BasicTensor<T>& W);

/// x W^T + b for a constant sparse batch x [B x in], W [out x in] (PyTorch's
/// Linear layout) and b [1 x out] (an undefined b means no bias).
/// Only the columns of W that x touches are read, and only they receive
/// gradient: d/dW(:, j) = sum_i x(i, j) g(i, :)^T over the nonzeros of x;
/// d/db = column sums of g. Cost O(nnz(x) * out), never O(B * in * out).
template <typename T>
BasicTensor<T> sparse_linear(const SparseMatrix<T>& x, const BasicTensor<T>& W, const BasicTensor<T>& b);

/// Which SuiteSparse factorisation sparse_solve uses.
enum class SolveMethod {
  Auto,      ///< CHOLMOD if A is symmetric and the Cholesky factorisation succeeds, else UMFPACK
  Cholesky,  ///< CHOLMOD (A must be symmetric positive definite)
  LU,        ///< UMFPACK (any nonsingular square A)
};

/// x = A^-1 b, where A [n x n] has the sparsity pattern of `pattern` (its
/// values are ignored) and its nonzero values are the tensor `values`
/// [nnz x 1], in the order of `pattern`'s storage (column-major: column by
/// column, rows ascending). b is [n x k]. The factorisation is computed once
/// and reused by backward:
///   g_b = A^-T g,   g_A(i, j) = -(A^-T g)(i, :) . x(j, :) on the pattern only.
/// Float tensors are solved in double (SuiteSparse's precision) and rounded.
/// NumericalError when A is singular (or not positive definite for Cholesky);
/// ShapeError on mismatched sizes; ValueError when Cholesky is requested for
/// an A that is not symmetric (Auto and Cholesky compare the stored values of
/// (i, j) and (j, i) exactly).
template <typename T>
BasicTensor<T> sparse_solve(const Eigen::SparseMatrix<double>& pattern, const BasicTensor<T>& values,
                            const BasicTensor<T>& b, SolveMethod method = SolveMethod::Auto);

}  // namespace autograd
