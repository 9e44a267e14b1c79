// autograd::sparse_solve: x = A^-1 b with A given by a sparsity pattern and a
// differentiable vector of its stored values, factorised by SuiteSparse.
//
// Note [sparse_solve factorisations]
// CHOLMOD (supernodal LL') is used for symmetric positive definite A and
// UMFPACK (LU with partial pivoting) otherwise. Both are called through
// their C APIs: Eigen's UmfPackLU cannot solve with A^T, and backward needs
// exactly A^-T g with the SAME numeric factorisation as forward (one
// factorisation per op, never one per backward). The factorisation is owned
// by a shared_ptr that the backward closure captures, so it lives as long as
// the graph (released by the first backward without retain_graph) and is
// freed by the RAII destructors below whichever way the graph dies.
//
// CHOLMOD is forced to the supernodal method because the supernodal code
// always computes LL' and stops at the first non-positive pivot. The default
// simplicial method computes LDL', which happily factorises many symmetric
// indefinite matrices; then "Cholesky" would not mean "positive definite".
//
// Note [sparse_solve threads]
// A factorisation is used by one op; backward through one graph is
// single-threaded, so the per-factorisation cholmod_common (which holds solve
// workspace) needs no lock. Two graphs never share a factorisation.

#include <cholmod.h>
#include <umfpack.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "autograd/sparse.h"

namespace autograd {

namespace {

using ColMatrix = Eigen::MatrixXd;  // column-major, SuiteSparse's dense layout

/// A in compressed-column form with the caller's values (converted to double).
struct Csc {
  int n = 0;
  std::vector<int> p;  ///< column pointers, size n + 1
  std::vector<int> i;  ///< row indices, ascending within each column
  std::vector<double> x;
};

/// A factorisation that can solve with A or with A^T.
class Factorization {
 public:
  virtual ~Factorization() = default;
  /// A^-1 B, or A^-T B when `transpose`. B is [n x k], column-major.
  virtual ColMatrix solve(const ColMatrix& B, bool transpose) = 0;
};

// --- CHOLMOD -----------------------------------------------------------------

const char* cholmod_status_name(int status) {
  switch (status) {
    case CHOLMOD_OK:
      return "CHOLMOD_OK";
    case CHOLMOD_NOT_INSTALLED:
      return "CHOLMOD_NOT_INSTALLED";
    case CHOLMOD_OUT_OF_MEMORY:
      return "CHOLMOD_OUT_OF_MEMORY";
    case CHOLMOD_TOO_LARGE:
      return "CHOLMOD_TOO_LARGE";
    case CHOLMOD_INVALID:
      return "CHOLMOD_INVALID";
    case CHOLMOD_GPU_PROBLEM:
      return "CHOLMOD_GPU_PROBLEM";
    case CHOLMOD_NOT_POSDEF:
      return "CHOLMOD_NOT_POSDEF";
    case CHOLMOD_DSMALL:
      return "CHOLMOD_DSMALL";
    default:
      return "unknown CHOLMOD status";
  }
}

/// Owns a cholmod_common and the factor L made with it (L must be freed with
/// the same common, before cholmod_finish).
class CholmodFactorization final : public Factorization {
 public:
  CholmodFactorization() {
    cholmod_start(&common_);
    common_.print = 0;                        // report through exceptions, never on stdout
    common_.supernodal = CHOLMOD_SUPERNODAL;  // see Note [sparse_solve factorisations]
  }
  ~CholmodFactorization() override {
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }
  CholmodFactorization(const CholmodFactorization&) = delete;
  CholmodFactorization& operator=(const CholmodFactorization&) = delete;

  /// Factorises the symmetric A (only its upper triangle is read). Returns
  /// false when A is not positive definite; throws NumericalError for any
  /// other CHOLMOD failure. `minor` receives the failing column.
  bool factorize(Csc& a, std::size_t& minor) {
    cholmod_sparse s{};
    s.nrow = s.ncol = static_cast<std::size_t>(a.n);
    s.nzmax = a.x.size();
    s.p = a.p.data();
    s.i = a.i.data();
    s.x = a.x.data();
    s.stype = 1;
    s.itype = CHOLMOD_INT;
    s.xtype = CHOLMOD_REAL;
    s.dtype = CHOLMOD_DOUBLE;
    s.sorted = 1;
    s.packed = 1;
    factor_ = cholmod_analyze(&s, &common_);
    if (factor_ == nullptr) fail("cholmod_analyze");
    cholmod_factorize(&s, factor_, &common_);
    if (common_.status < CHOLMOD_OK) fail("cholmod_factorize");
    if (common_.status == CHOLMOD_NOT_POSDEF || factor_->minor < factor_->n) {
      minor = factor_->minor;
      return false;
    }
    return true;
  }

  ColMatrix solve(const ColMatrix& B, bool /*transpose: A is symmetric*/) override {
    cholmod_dense b{};
    b.nrow = static_cast<std::size_t>(B.rows());
    b.ncol = static_cast<std::size_t>(B.cols());
    b.nzmax = b.d = b.nrow;
    b.nzmax *= b.ncol;
    b.x = const_cast<double*>(B.data());  // cholmod_solve only reads B
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    cholmod_dense* x = cholmod_solve(CHOLMOD_A, factor_, &b, &common_);
    if (x == nullptr) fail("cholmod_solve");
    ColMatrix out = Eigen::Map<const ColMatrix>(static_cast<const double*>(x->x), B.rows(), B.cols());
    cholmod_free_dense(&x, &common_);
    return out;
  }

 private:
  [[noreturn]] void fail(const char* call) const {
    throw NumericalError(std::string("sparse_solve: CHOLMOD Cholesky failed: ") + call + " reported " +
                         cholmod_status_name(common_.status) + " (status " + std::to_string(common_.status) + ")");
  }

  cholmod_common common_{};
  cholmod_factor* factor_ = nullptr;
};

// --- UMFPACK -----------------------------------------------------------------

const char* umfpack_status_name(int status) {
  switch (status) {
    case UMFPACK_OK:
      return "UMFPACK_OK";
    case UMFPACK_WARNING_singular_matrix:
      return "UMFPACK_WARNING_singular_matrix";
    case UMFPACK_ERROR_out_of_memory:
      return "UMFPACK_ERROR_out_of_memory";
    case UMFPACK_ERROR_invalid_Numeric_object:
      return "UMFPACK_ERROR_invalid_Numeric_object";
    case UMFPACK_ERROR_invalid_Symbolic_object:
      return "UMFPACK_ERROR_invalid_Symbolic_object";
    case UMFPACK_ERROR_argument_missing:
      return "UMFPACK_ERROR_argument_missing";
    case UMFPACK_ERROR_n_nonpositive:
      return "UMFPACK_ERROR_n_nonpositive";
    case UMFPACK_ERROR_invalid_matrix:
      return "UMFPACK_ERROR_invalid_matrix";
    case UMFPACK_ERROR_different_pattern:
      return "UMFPACK_ERROR_different_pattern";
    case UMFPACK_ERROR_invalid_system:
      return "UMFPACK_ERROR_invalid_system";
    case UMFPACK_ERROR_invalid_permutation:
      return "UMFPACK_ERROR_invalid_permutation";
    case UMFPACK_ERROR_internal_error:
      return "UMFPACK_ERROR_internal_error";
    case UMFPACK_ERROR_file_IO:
      return "UMFPACK_ERROR_file_IO";
    case UMFPACK_ERROR_ordering_failed:
      return "UMFPACK_ERROR_ordering_failed";
    default:
      return "unknown UMFPACK status";
  }
}

/// RAII for one UMFPACK object (Symbolic or Numeric), freed by `Free`.
template <void (*Free)(void**)>
struct UmfpackHandle {
  void* ptr = nullptr;
  UmfpackHandle() = default;
  ~UmfpackHandle() {
    if (ptr != nullptr) Free(&ptr);
  }
  UmfpackHandle(const UmfpackHandle&) = delete;
  UmfpackHandle& operator=(const UmfpackHandle&) = delete;
};

/// Owns the UMFPACK numeric object and the matrix it was computed from
/// (umfpack_di_solve reads A again for iterative refinement).
class UmfpackFactorization final : public Factorization {
 public:
  /// Factorises A; NumericalError when UMFPACK fails or reports A singular.
  /// `context` is appended to failure messages (why LU was chosen).
  UmfpackFactorization(Csc a, std::string context) : a_(std::move(a)), context_(std::move(context)) {
    // Members are destroyed if this constructor throws, so the handles free
    // whatever UMFPACK created (it creates a Numeric even for singular A).
    UmfpackHandle<umfpack_di_free_symbolic> symbolic;
    int status =
        umfpack_di_symbolic(a_.n, a_.n, a_.p.data(), a_.i.data(), a_.x.data(), &symbolic.ptr, nullptr, nullptr);
    if (status != UMFPACK_OK) fail("umfpack_di_symbolic", status);
    status = umfpack_di_numeric(a_.p.data(), a_.i.data(), a_.x.data(), symbolic.ptr, &numeric_.ptr, nullptr, nullptr);
    if (status != UMFPACK_OK) fail("umfpack_di_numeric", status);
  }

  ColMatrix solve(const ColMatrix& B, bool transpose) override {
    ColMatrix X(B.rows(), B.cols());
    const int sys = transpose ? UMFPACK_At : UMFPACK_A;
    for (Eigen::Index c = 0; c < B.cols(); ++c) {
      const int status = umfpack_di_solve(sys, a_.p.data(), a_.i.data(), a_.x.data(), X.col(c).data(), B.col(c).data(),
                                          numeric_.ptr, nullptr, nullptr);
      if (status != UMFPACK_OK) fail("umfpack_di_solve", status);
    }
    return X;
  }

 private:
  [[noreturn]] void fail(const char* call, int status) const {
    std::string what = std::string("sparse_solve: UMFPACK LU failed: ") + call + " reported " +
                       umfpack_status_name(status) + " (status " + std::to_string(status) + ")";
    if (status == UMFPACK_WARNING_singular_matrix) what += "; the matrix is singular";
    throw NumericalError(what + context_);
  }

  Csc a_;
  std::string context_;
  UmfpackHandle<umfpack_di_free_numeric> numeric_;
};

// --- helpers -------------------------------------------------------------------

/// Whether A equals A^T exactly, in pattern and in value.
bool is_symmetric(const Csc& a) {
  for (int j = 0; j < a.n; ++j) {
    for (int k = a.p[j]; k < a.p[j + 1]; ++k) {
      const int i = a.i[k];
      if (i == j) continue;
      // Look for (j, i): row j in column i.
      const auto first = a.i.begin() + a.p[i];
      const auto last = a.i.begin() + a.p[i + 1];
      const auto it = std::lower_bound(first, last, j);
      if (it == last || *it != j) return false;
      if (a.x[static_cast<std::size_t>(it - a.i.begin())] != a.x[k]) return false;
    }
  }
  return true;
}

template <typename T>
Csc make_csc(const Eigen::SparseMatrix<double>& pattern, const Matrix<T>& values) {
  Csc a;
  a.n = static_cast<int>(pattern.cols());
  a.p.reserve(static_cast<std::size_t>(a.n) + 1);
  a.i.reserve(static_cast<std::size_t>(values.rows()));
  a.x.reserve(static_cast<std::size_t>(values.rows()));
  a.p.push_back(0);
  for (Eigen::Index j = 0; j < pattern.outerSize(); ++j) {
    int previous = -1;
    for (Eigen::SparseMatrix<double>::InnerIterator it(pattern, j); it; ++it) {
      const int row = static_cast<int>(it.row());
      if (row <= previous) {
        throw ValueError("sparse_solve: pattern column " + std::to_string(j) +
                         " has row indices out of order or repeated; they must be strictly ascending");
      }
      previous = row;
      a.x.push_back(static_cast<double>(values(static_cast<Eigen::Index>(a.i.size()), 0)));
      a.i.push_back(row);
    }
    a.p.push_back(static_cast<int>(a.i.size()));
  }
  return a;
}

std::shared_ptr<Factorization> factorize(Csc a, SolveMethod method) {
  if (method == SolveMethod::Cholesky || method == SolveMethod::Auto) {
    const bool symmetric = is_symmetric(a);
    if (method == SolveMethod::Cholesky && !symmetric) {
      throw ValueError(
          "sparse_solve: method Cholesky needs a symmetric A (equal values at (i, j) and (j, i), both stored), "
          "but A is not symmetric; use SolveMethod::LU or SolveMethod::Auto");
    }
    if (symmetric) {
      auto chol = std::make_shared<CholmodFactorization>();
      std::size_t minor = 0;
      if (chol->factorize(a, minor)) return chol;
      if (method == SolveMethod::Cholesky) {
        throw NumericalError(
            "sparse_solve: CHOLMOD Cholesky failed: the matrix is not positive definite "
            "(CHOLMOD_NOT_POSDEF at column " +
            std::to_string(minor) + " of " + std::to_string(a.n) + "); use SolveMethod::LU for indefinite matrices");
      }
      // Auto: symmetric but indefinite (or singular), so LU decides.
      return std::make_shared<UmfpackFactorization>(
          std::move(a), " (method Auto: A is symmetric but CHOLMOD found it not positive definite, so LU was used)");
    }
  }
  return std::make_shared<UmfpackFactorization>(std::move(a), "");
}

}  // namespace

template <typename T>
BasicTensor<T> sparse_solve(const Eigen::SparseMatrix<double>& pattern, const BasicTensor<T>& values,
                            const BasicTensor<T>& b, SolveMethod method) {
  const Eigen::Index n = pattern.rows();
  if (pattern.cols() != n) {
    throw ShapeError("sparse_solve: pattern is " + shape_str(pattern.rows(), pattern.cols()) + "; A must be square");
  }
  const Eigen::Index nnz = pattern.nonZeros();
  if (values.rows() != nnz || values.cols() != 1) {
    throw ShapeError("sparse_solve: values is " + shape_str(values.rows(), values.cols()) + " but pattern " +
                     shape_str(n, n) + " stores " + std::to_string(nnz) + " entries; values must be " +
                     shape_str(nnz, 1));
  }
  if (b.rows() != n) {
    throw ShapeError("sparse_solve: A is " + shape_str(n, n) + " but b is " + shape_str(b.rows(), b.cols()) +
                     "; b.rows must equal A.rows");
  }
  if (n > std::numeric_limits<int>::max() || nnz > std::numeric_limits<int>::max()) {
    throw ValueError("sparse_solve: A " + shape_str(n, n) + " with " + std::to_string(nnz) +
                     " entries exceeds SuiteSparse's int indices");
  }
  if (n == 0) {  // SuiteSparse rejects n = 0; the empty system has the empty solution
    return BasicTensor<T>::make_result("sparse_solve", Matrix<T>(0, b.cols()), {&values, &b},
                                       [](const Matrix<T>&, BackwardContext<T>&) {});
  }

  Csc a = make_csc(pattern, values.value());
  // (row, col) of each stored entry, for the value gradient (the Csc itself
  // moves into the factorisation).
  auto entries = std::make_shared<std::vector<std::pair<int, int>>>();
  entries->reserve(static_cast<std::size_t>(nnz));
  for (int j = 0; j < a.n; ++j) {
    for (int k = a.p[j]; k < a.p[j + 1]; ++k) entries->emplace_back(a.i[static_cast<std::size_t>(k)], j);
  }
  std::shared_ptr<Factorization> factor = factorize(std::move(a), method);

  const ColMatrix x = factor->solve(b.value().template cast<double>(), false);
  Matrix<T> y = x.template cast<T>();

  // g_b = A^-T g; g_values[k] = -(A^-T g)(row_k, :) . x(col_k, :). The
  // closure keeps x in double: for float tensors it is more accurate than
  // the rounded output.
  auto backward = [factor, x, entries = std::shared_ptr<const std::vector<std::pair<int, int>>>(entries)](
                      const Matrix<T>& g, BackwardContext<T>& ctx) {
    if (!ctx.wants(0) && !ctx.wants(1)) return;
    const ColMatrix lambda = factor->solve(g.template cast<double>(), true);
    if (ctx.wants(0)) {
      Matrix<T> gv(static_cast<Eigen::Index>(entries->size()), 1);
      for (std::size_t k = 0; k < entries->size(); ++k) {
        const auto [row, col] = (*entries)[k];
        gv(static_cast<Eigen::Index>(k), 0) = static_cast<T>(-lambda.row(row).dot(x.row(col)));
      }
      ctx.accumulate(0, gv);
    }
    if (ctx.wants(1)) ctx.accumulate(1, Matrix<T>(lambda.template cast<T>()));
  };
  return BasicTensor<T>::make_result("sparse_solve", std::move(y), {&values, &b}, std::move(backward));
}

template BasicTensor<float> sparse_solve(const Eigen::SparseMatrix<double>&, const BasicTensor<float>&,
                                         const BasicTensor<float>&, SolveMethod);
template BasicTensor<double> sparse_solve(const Eigen::SparseMatrix<double>&, const BasicTensor<double>&,
                                          const BasicTensor<double>&, SolveMethod);

}  // namespace autograd
