// sparse_matmul, sparse_linear and sparse_solve: values against dense
// references, gradcheck of every differentiable input, and their errors.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "autograd_test_util.h"

namespace {

using namespace agt;
namespace ag = autograd;

using SpRow = ag::SparseMatrix<double>;     // row-major: observations
using SpCol = Eigen::SparseMatrix<double>;  // column-major: sparse_solve's A

template <typename Sp>
Sp sparse_from(Eigen::Index rows, Eigen::Index cols, const std::vector<Eigen::Triplet<double>>& t) {
  Sp m(rows, cols);
  m.setFromTriplets(t.begin(), t.end());
  m.makeCompressed();
  return m;
}

/// A sparse batch where column 2 and column 7 are used by several rows.
SpRow observation_batch() {
  return sparse_from<SpRow>(
      3, 10, {{0, 2, 1.0}, {0, 7, 0.5}, {1, 2, -2.0}, {1, 4, 1.0}, {1, 7, 3.0}, {2, 2, 1.5}, {2, 9, -1.5}});
}

// --- sparse_matmul -------------------------------------------------------------

TEST(SparseMatmul, ValueAndGradcheck) {
  Rng rng(31);
  const SpRow a = observation_batch();
  const MatD w = random(rng, 10, 3);
  const TensorD W = param(w);
  const TensorD y = ag::sparse_matmul(a, W);
  EXPECT_LT(max_abs_diff(y.value(), MatD(MatD(a) * w)), 1e-15);
  EXPECT_TRUE(gradcheck_ok([&a](const std::vector<TensorD>& in) { return ag::sparse_matmul(a, in[0]); }, {W}));
}

TEST(SparseMatmul, ShapeErrorNamesBothShapes) {
  const SpRow a = observation_batch();
  try {
    ag::sparse_matmul(a, TensorD::zeros(9, 2));
    FAIL() << "expected ShapeError";
  } catch (const ag::ShapeError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("sparse_matmul: A is [3 x 10] but W is [9 x 2]", 0), 0u) << e.what();
  }
}

// --- sparse_linear ---------------------------------------------------------------

TEST(SparseLinear, MatchesDenseAndPassesGradcheckWithBias) {
  Rng rng(32);
  const SpRow x = observation_batch();
  const MatD w = random(rng, 4, 10), b = random(rng, 1, 4);
  const TensorD W = param(w), B = param(b);
  const TensorD y = ag::sparse_linear(x, W, B);
  const MatD dense = (MatD(x) * w.transpose()).rowwise() + b.row(0);
  EXPECT_LT(max_abs_diff(y.value(), dense), 1e-15);
  EXPECT_TRUE(
      gradcheck_ok([&x](const std::vector<TensorD>& in) { return ag::sparse_linear(x, in[0], in[1]); }, {W, B}));
  // Only touched columns receive gradient; the rest are exactly zero.
  ag::sum(ag::sparse_linear(x, W, B)).backward();
  ASSERT_EQ(W.grad().rows(), 4);
  ASSERT_EQ(W.grad().cols(), 10);
  for (int j : {0, 1, 3, 5, 6, 8}) EXPECT_TRUE(W.grad().col(j).isZero(0.0)) << "column " << j;
  // d sum(y) / dW(o, j) = sum_i x(i, j): column 2 is used by all three rows.
  EXPECT_TRUE(mat_eq(W.grad().col(2), MatD::Constant(4, 1, 1.0 - 2.0 + 1.5)));
  EXPECT_TRUE(mat_eq(W.grad().col(7), MatD::Constant(4, 1, 0.5 + 3.0)));
  EXPECT_TRUE(mat_eq(B.grad(), MatD::Constant(1, 4, 3.0)));
}

TEST(SparseLinear, WithoutBias) {
  Rng rng(33);
  const SpRow x = observation_batch();
  const TensorD W = param(random(rng, 5, 10));
  const TensorD y = ag::sparse_linear(x, W, TensorD());
  EXPECT_LT(max_abs_diff(y.value(), MatD(MatD(x) * W.value().transpose())), 1e-15);
  EXPECT_TRUE(
      gradcheck_ok([&x](const std::vector<TensorD>& in) { return ag::sparse_linear(x, in[0], TensorD()); }, {W}));
  // A constant bias: W still gets its gradient.
  const TensorD b = TensorD::constant(random(rng, 1, 5));
  EXPECT_TRUE(
      gradcheck_ok([&x, &b](const std::vector<TensorD>& in) { return ag::tanh(ag::sparse_linear(x, in[0], b)); }, {W}));
}

// Note [sparse sums in registers]: the forward and the weight's gradient are
// bit-identical (memcmp) to the plain loops sparse_linear had before issue
// 31's cuts 2 and 3, for output widths below, at and above the lane count,
// values other than 1, rows without nonzeros, and a row holding one column
// twice (uncompressed storage built by hand).
template <typename T>
void check_sparse_linear_bits() {
  using M = ag::Matrix<T>;
  using Sp = ag::SparseMatrix<T>;
  std::mt19937_64 gen(35);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const Eigen::Index B = 9, in = 23;
  for (Eigen::Index out = 1; out <= 70; ++out) {
    for (bool with_bias : {true, false}) {
      // Row 3 is empty; row 5 holds column 4 twice.
      Sp x(B, in);
      std::vector<int> outer{0}, inner;
      std::vector<T> vals;
      for (Eigen::Index i = 0; i < B; ++i) {
        if (i != 3) {
          for (int j = 0; j < in; ++j) {
            if (gen() % 3 == 0 || (i == 5 && j == 4)) {
              inner.push_back(j);
              vals.push_back(static_cast<T>(gen() % 4 == 0 ? 1.0 : u(gen)));
            }
          }
          if (i == 5) {
            inner.push_back(4);
            vals.push_back(static_cast<T>(u(gen)));
          }
        }
        outer.push_back(static_cast<int>(inner.size()));
      }
      x.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
      std::copy(outer.begin(), outer.end(), x.outerIndexPtr());
      std::copy(inner.begin(), inner.end(), x.innerIndexPtr());
      std::copy(vals.begin(), vals.end(), x.valuePtr());
      M w(out, in), b(1, out), g(B, out);
      for (Eigen::Index k = 0; k < w.size(); ++k) w.data()[k] = static_cast<T>(u(gen));
      for (Eigen::Index k = 0; k < b.size(); ++k) b.data()[k] = static_cast<T>(u(gen));
      for (Eigen::Index k = 0; k < g.size(); ++k) g.data()[k] = static_cast<T>(u(gen));
      // The loops before the cuts.
      const M wt = w.transpose();
      M want(B, out);
      if (with_bias) {
        want.rowwise() = b.row(0);
      } else {
        want.setZero();
      }
      for (Eigen::Index i = 0; i < B; ++i) {
        auto yi = want.row(i);
        for (typename Sp::InnerIterator it(x, i); it; ++it) yi += it.value() * wt.row(it.col());
      }
      M gwt = M::Zero(in, out);
      for (Eigen::Index i = 0; i < B; ++i) {
        const auto gi = g.row(i);
        for (typename Sp::InnerIterator it(x, i); it; ++it) gwt.row(it.col()) += it.value() * gi;
      }
      const M want_grad = gwt.transpose();

      const ag::BasicTensor<T> W = ag::BasicTensor<T>::leaf(w, true);
      const ag::BasicTensor<T> Bt = with_bias ? ag::BasicTensor<T>::leaf(b, true) : ag::BasicTensor<T>();
      const ag::BasicTensor<T> y = ag::sparse_linear(x, W, Bt);
      ASSERT_EQ(std::memcmp(y.value().data(), want.data(), sizeof(T) * static_cast<std::size_t>(want.size())), 0)
          << "forward, out = " << out << (with_bias ? ", bias" : "");
      ag::sum(y * ag::BasicTensor<T>::constant(g)).backward();
      ASSERT_EQ(std::memcmp(W.grad().data(), want_grad.data(), sizeof(T) * static_cast<std::size_t>(want_grad.size())),
                0)
          << "weight gradient, out = " << out << (with_bias ? ", bias" : "");
    }
  }
}

TEST(SparseLinear, BitIdenticalToThePlainLoopsFloat) { check_sparse_linear_bits<float>(); }
TEST(SparseLinear, BitIdenticalToThePlainLoopsDouble) { check_sparse_linear_bits<double>(); }

TEST(SparseLinear, RepeatedColumnsAccumulateAcrossRowsAndCalls) {
  // Every row uses column 1: its gradient sums over rows.
  const SpRow x = sparse_from<SpRow>(4, 3, {{0, 1, 1.0}, {1, 1, 2.0}, {2, 1, 3.0}, {3, 1, 4.0}, {3, 0, 1.0}});
  Rng rng(34);
  const TensorD W = param(random(rng, 2, 3)), b = param(random(rng, 1, 2));
  EXPECT_TRUE(gradcheck_ok(
      [&x](const std::vector<TensorD>& in) { return ag::square(ag::sparse_linear(x, in[0], in[1])); }, {W, b}));
  ag::sum(ag::sparse_linear(x, W, b)).backward();
  ASSERT_EQ(W.grad().rows(), 2);
  ASSERT_EQ(W.grad().cols(), 3);
  EXPECT_DOUBLE_EQ(W.grad()(0, 1), 10.0);
  EXPECT_DOUBLE_EQ(W.grad()(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(W.grad()(1, 2), 0.0);
  ag::sum(ag::sparse_linear(x, W, b)).backward();  // accumulates into the same buffer
  EXPECT_DOUBLE_EQ(W.grad()(0, 1), 20.0);
}

TEST(SparseLinear, ShapeErrors) {
  const SpRow x = observation_batch();
  try {
    ag::sparse_linear(x, TensorD::zeros(4, 9), TensorD());
    FAIL() << "expected ShapeError";
  } catch (const ag::ShapeError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("sparse_linear: x is [3 x 10] but weight is [4 x 9]", 0), 0u) << e.what();
  }
  EXPECT_THROW(ag::sparse_linear(x, TensorD::zeros(4, 10), TensorD::zeros(1, 3)), ag::ShapeError);
  EXPECT_THROW(ag::sparse_linear(x, TensorD::zeros(4, 10), TensorD::zeros(4, 1)), ag::ShapeError);
}

// --- sparse_solve ------------------------------------------------------------------

/// The stored values of a compressed A, in storage order, as [nnz x 1].
MatD values_of(const SpCol& a) {
  MatD v(a.nonZeros(), 1);
  for (Eigen::Index k = 0; k < a.nonZeros(); ++k) v(k, 0) = a.valuePtr()[k];
  return v;
}

/// A 6 x 6 symmetric positive definite A (diagonally dominant), stored in full.
SpCol spd_matrix() {
  std::vector<Eigen::Triplet<double>> t;
  const int n = 6;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, 4.0 + 0.5 * i);
  const double off[][3] = {{0, 1, -1.0}, {1, 2, 0.7}, {2, 3, -0.4}, {3, 4, 1.1},
                           {4, 5, -0.9}, {0, 5, 0.3}, {1, 4, 0.6}};
  for (const auto& e : off) {
    t.emplace_back(static_cast<int>(e[0]), static_cast<int>(e[1]), e[2]);
    t.emplace_back(static_cast<int>(e[1]), static_cast<int>(e[0]), e[2]);
  }
  return sparse_from<SpCol>(n, n, t);
}

/// A 5 x 5 non-symmetric, nonsingular A with one explicitly stored zero.
SpCol nonsymmetric_matrix() {
  return sparse_from<SpCol>(5, 5,
                            {{0, 0, 3.0},
                             {0, 2, 1.0},
                             {1, 0, -2.0},
                             {1, 1, 2.5},
                             {2, 1, 1.5},
                             {2, 2, -4.0},
                             {2, 4, 0.5},
                             {3, 3, 2.0},
                             {3, 0, 0.8},
                             {4, 4, 1.2},
                             {4, 3, -0.6},
                             {1, 3, 0.0}});
}

Eigen::MatrixXd dense_solve(const SpCol& a, const MatD& b) {
  return Eigen::MatrixXd(a).fullPivLu().solve(Eigen::MatrixXd(b));
}

TEST(SparseSolve, SolvesSpdWithEveryMethod) {
  Rng rng(41);
  const SpCol a = spd_matrix();
  const MatD b = random(rng, 6, 3);
  const Eigen::MatrixXd ref = dense_solve(a, b);
  for (ag::SolveMethod m : {ag::SolveMethod::Auto, ag::SolveMethod::Cholesky, ag::SolveMethod::LU}) {
    const TensorD x = ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(b), m);
    EXPECT_LT(max_abs_diff(x.value(), ref), 1e-12) << "method " << static_cast<int>(m);
  }
}

TEST(SparseSolve, SolvesNonsymmetricWithLuAndAuto) {
  Rng rng(42);
  const SpCol a = nonsymmetric_matrix();
  const MatD b = random(rng, 5, 2);
  const Eigen::MatrixXd ref = dense_solve(a, b);
  for (ag::SolveMethod m : {ag::SolveMethod::Auto, ag::SolveMethod::LU}) {
    const TensorD x = ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(b), m);
    EXPECT_LT(max_abs_diff(x.value(), ref), 1e-12);
  }
}

// The Cholesky path is checked through a symmetric parametrisation: each
// stored entry (i, j) reads the lower-triangle parameter of {i, j}, so a
// finite-difference step perturbs A(i, j) and A(j, i) together and A stays
// symmetric positive definite (CHOLMOD) at every probe.
TEST(SparseSolve, GradcheckSpdThroughCholmod) {
  Rng rng(43);
  const SpCol a = spd_matrix();
  std::vector<Eigen::Index> param_of;  // stored entry -> lower-triangle parameter
  std::vector<double> lower;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> lower_pos;
  for (Eigen::Index j = 0; j < a.outerSize(); ++j) {
    for (SpCol::InnerIterator it(a, j); it; ++it) {
      const auto key = std::make_pair(std::max(it.row(), it.col()), std::min(it.row(), it.col()));
      auto found = std::find(lower_pos.begin(), lower_pos.end(), key);
      if (found == lower_pos.end()) {
        lower_pos.push_back(key);
        lower.push_back(it.value());
        found = lower_pos.end() - 1;
      }
      param_of.push_back(found - lower_pos.begin());
    }
  }
  const MatD w = Eigen::Map<const MatD>(lower.data(), static_cast<Eigen::Index>(lower.size()), 1);
  const auto values = [param_of](const TensorD& w) {
    std::vector<TensorD> parts;
    for (Eigen::Index p : param_of) parts.push_back(ag::slice_rows(w, p, 1));
    return ag::concat_rows(parts);
  };
  const MatD b = random(rng, 6, 2);
  EXPECT_TRUE(gradcheck_ok(
      [&](const std::vector<TensorD>& in) {
        return ag::sparse_solve(a, values(in[0]), in[1], ag::SolveMethod::Cholesky);
      },
      {param(w), param(b)}));
}

// Auto with free values: the analytic pass factorises with CHOLMOD, the
// finite-difference probes make A non-symmetric and so go through UMFPACK;
// both must agree.
TEST(SparseSolve, GradcheckSpdValuesAndRhsWithAuto) {
  Rng rng(44);
  const SpCol a = spd_matrix();
  const MatD b = random(rng, 6, 3);
  EXPECT_TRUE(gradcheck_ok([&a](const std::vector<TensorD>& in) { return ag::sparse_solve(a, in[0], in[1]); },
                           {param(values_of(a)), param(b)}));
}

TEST(SparseSolve, GradcheckNonsymmetricThroughUmfpack) {
  Rng rng(45);
  const SpCol a = nonsymmetric_matrix();
  for (int k : {1, 3}) {  // one and several right-hand sides
    SCOPED_TRACE("k = " + std::to_string(k));
    const MatD b = random(rng, 5, k);
    const Fn f = [&a](const std::vector<TensorD>& in) {
      return ag::sparse_solve(a, in[0], in[1], ag::SolveMethod::LU);
    };
    EXPECT_TRUE(gradcheck_ok(f, {param(values_of(a)), param(b)}));
    EXPECT_TRUE(gradcheck_ok(f, {TensorD::constant(values_of(a)), param(b)}));  // b only
    EXPECT_TRUE(gradcheck_ok(f, {param(values_of(a)), TensorD::constant(b)}));  // values only
  }
}

// The backward formulas against dense linear algebra, with a non-trivial
// upstream: g_b = A^-T g, g_values[k] = -(A^-T g)(row_k, :) . x(col_k, :).
TEST(SparseSolve, BackwardMatchesDenseFormulas) {
  Rng rng(46);
  for (const SpCol& a : {spd_matrix(), nonsymmetric_matrix()}) {
    const Eigen::Index n = a.rows();
    const MatD b = random(rng, n, 2), g = random(rng, n, 2);
    const TensorD v = param(values_of(a)), B = param(b);
    const TensorD x = ag::sparse_solve(a, v, B);
    x.backward(g);
    ASSERT_EQ(v.grad().rows(), a.nonZeros());
    const Eigen::MatrixXd ad(a);
    const Eigen::MatrixXd lambda = ad.transpose().fullPivLu().solve(Eigen::MatrixXd(g));
    const Eigen::MatrixXd xd = ad.fullPivLu().solve(Eigen::MatrixXd(b));
    EXPECT_LT(max_abs_diff(B.grad(), lambda), 1e-12);
    Eigen::Index k = 0;
    for (Eigen::Index j = 0; j < a.outerSize(); ++j) {
      for (SpCol::InnerIterator it(a, j); it; ++it, ++k) {
        EXPECT_NEAR(v.grad()(k, 0), -lambda.row(it.row()).dot(xd.row(j)), 1e-12) << "entry " << k;
      }
    }
  }
}

TEST(SparseSolve, RetainedGraphReusesTheFactorisation) {
  Rng rng(47);
  const SpCol a = nonsymmetric_matrix();
  const TensorD v = param(values_of(a)), b = param(random(rng, 5, 1));
  const TensorD f = ag::sum(ag::sparse_solve(a, v, b));
  f.backward(ag::BackwardOptions{.retain_graph = true});
  const MatD gv = v.grad(), gb = b.grad();
  f.backward();
  EXPECT_LT(max_abs_diff(v.grad(), MatD(2.0 * gv)), 1e-14);
  EXPECT_LT(max_abs_diff(b.grad(), MatD(2.0 * gb)), 1e-14);
  EXPECT_THROW(f.backward(), ag::GraphError);
}

TEST(SparseSolve, FloatAgreesWithDouble) {
  Rng rng(48);
  for (const SpCol& a : {spd_matrix(), nonsymmetric_matrix()}) {
    const Eigen::Index n = a.rows();
    const MatD b = random(rng, n, 3), g = random(rng, n, 3);
    const TensorD vd = param(values_of(a)), bd = param(b);
    const Tensor vf = Tensor::leaf(values_of(a).cast<float>(), true), bf = Tensor::leaf(b.cast<float>(), true);
    const TensorD xd = ag::sparse_solve(a, vd, bd);
    const Tensor xf = ag::sparse_solve(a, vf, bf);
    xd.backward(g);
    xf.backward(g.cast<float>());
    EXPECT_LT(max_abs_diff(xf.value(), xd.value()), 1e-5);
    EXPECT_LT(max_abs_diff(vf.grad(), vd.grad()), 1e-5);
    EXPECT_LT(max_abs_diff(bf.grad(), bd.grad()), 1e-5);
  }
}

TEST(SparseSolve, UncompressedPatternGivesTheSameResult) {
  Rng rng(49);
  const SpCol a = nonsymmetric_matrix();
  SpCol loose(a.rows(), a.cols());
  loose.reserve(Eigen::VectorXi::Constant(a.cols(), 4));  // slack: stays uncompressed
  for (Eigen::Index j = 0; j < a.outerSize(); ++j) {
    for (SpCol::InnerIterator it(a, j); it; ++it) loose.insert(it.row(), it.col()) = 123.0;  // values ignored
  }
  ASSERT_FALSE(loose.isCompressed());
  const MatD b = random(rng, 5, 2);
  const TensorD x1 = ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(b));
  const TensorD x2 = ag::sparse_solve(loose, TensorD::constant(values_of(a)), TensorD::constant(b));
  EXPECT_LT(max_abs_diff(x1.value(), x2.value()), 1e-15);
}

TEST(SparseSolve, IndefiniteSymmetric) {
  // Symmetric, nonsingular, not positive definite.
  const SpCol a = sparse_from<SpCol>(3, 3, {{0, 0, 1.0}, {0, 1, 2.0}, {1, 0, 2.0}, {1, 1, 1.0}, {2, 2, -3.0}});
  const MatD b = MatD::Ones(3, 1);
  try {
    ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(b), ag::SolveMethod::Cholesky);
    FAIL() << "expected NumericalError";
  } catch (const ag::NumericalError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("CHOLMOD"), std::string::npos) << what;
    EXPECT_NE(what.find("not positive definite"), std::string::npos) << what;
  }
  // Auto falls back to LU.
  const TensorD x = ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(b));
  EXPECT_LT(max_abs_diff(x.value(), dense_solve(a, b)), 1e-12);
  EXPECT_TRUE(gradcheck_ok([&a](const std::vector<TensorD>& in) { return ag::sparse_solve(a, in[0], in[1]); },
                           {param(values_of(a)), param(b)}));
}

TEST(SparseSolve, SingularMatrixIsANumericalError) {
  // Rows 0 and 1 are equal: singular (and symmetric, so Auto tries CHOLMOD first).
  const SpCol a = sparse_from<SpCol>(3, 3, {{0, 0, 1.0}, {0, 1, 1.0}, {1, 0, 1.0}, {1, 1, 1.0}, {2, 2, 2.0}});
  for (ag::SolveMethod m : {ag::SolveMethod::Auto, ag::SolveMethod::LU}) {
    try {
      ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(MatD::Ones(3, 1)), m);
      FAIL() << "expected NumericalError";
    } catch (const ag::NumericalError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("sparse_solve: UMFPACK LU failed", 0), 0u) << what;
      EXPECT_NE(what.find("UMFPACK_WARNING_singular_matrix"), std::string::npos) << what;
    }
  }
  // A structurally singular non-symmetric matrix (an empty column).
  const SpCol z = sparse_from<SpCol>(2, 2, {{0, 0, 1.0}, {1, 0, 1.0}});
  EXPECT_THROW(ag::sparse_solve(z, TensorD::constant(values_of(z)), TensorD::constant(MatD::Ones(2, 1))),
               ag::NumericalError);
  // Positive semidefinite but singular: Cholesky reports it.
  EXPECT_THROW(ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(MatD::Ones(3, 1)),
                                ag::SolveMethod::Cholesky),
               ag::NumericalError);
}

TEST(SparseSolve, CholeskyOnNonsymmetricIsAValueError) {
  const SpCol a = nonsymmetric_matrix();
  EXPECT_THROW(ag::sparse_solve(a, TensorD::constant(values_of(a)), TensorD::constant(MatD::Ones(5, 1)),
                                ag::SolveMethod::Cholesky),
               ag::ValueError);
  // Symmetric pattern, unequal values.
  const SpCol b = sparse_from<SpCol>(2, 2, {{0, 0, 2.0}, {0, 1, 1.0}, {1, 0, 1.5}, {1, 1, 2.0}});
  EXPECT_THROW(ag::sparse_solve(b, TensorD::constant(values_of(b)), TensorD::constant(MatD::Ones(2, 1)),
                                ag::SolveMethod::Cholesky),
               ag::ValueError);
  // ...which Auto solves by LU.
  const TensorD x = ag::sparse_solve(b, TensorD::constant(values_of(b)), TensorD::constant(MatD::Ones(2, 1)));
  EXPECT_LT(max_abs_diff(x.value(), dense_solve(b, MatD::Ones(2, 1))), 1e-14);
}

TEST(SparseSolve, ShapeErrors) {
  const SpCol a = nonsymmetric_matrix();  // 5 x 5, 12 stored entries
  const TensorD v = TensorD::constant(values_of(a));
  const auto expect_shape_error = [](auto&& call, const std::string& prefix) {
    try {
      call();
      ADD_FAILURE() << "expected ShapeError with prefix " << prefix;
    } catch (const ag::ShapeError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    }
  };
  expect_shape_error([&] { ag::sparse_solve(SpCol(3, 4), TensorD::zeros(0, 1), TensorD::zeros(3, 1)); },
                     "sparse_solve: pattern is [3 x 4]");
  expect_shape_error([&] { ag::sparse_solve(a, TensorD::zeros(11, 1), TensorD::zeros(5, 1)); },
                     "sparse_solve: values is [11 x 1] but pattern [5 x 5] stores 12 entries");
  expect_shape_error([&] { ag::sparse_solve(a, TensorD::zeros(12, 2), TensorD::zeros(5, 1)); },
                     "sparse_solve: values is [12 x 2]");
  expect_shape_error([&] { ag::sparse_solve(a, TensorD::zeros(1, 12), TensorD::zeros(5, 1)); },
                     "sparse_solve: values is [1 x 12]");
  expect_shape_error([&] { ag::sparse_solve(a, v, TensorD::zeros(4, 2)); },
                     "sparse_solve: A is [5 x 5] but b is [4 x 2]");
}

TEST(SparseSolve, EmptySystem) {
  const TensorD v = param(MatD(0, 1)), b = param(MatD(0, 2));
  const TensorD x = ag::sparse_solve(SpCol(0, 0), v, b);
  EXPECT_EQ(x.rows(), 0);
  EXPECT_EQ(x.cols(), 2);
}

}  // namespace
