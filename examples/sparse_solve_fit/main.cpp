// Recovers the parameters of a sparse linear system from its solution,
// differentiating through autograd::sparse_solve (SuiteSparse CHOLMOD).
//
// A 1-D chain of 40 nodes in 4 regions: A(theta) x = b with
//   A(i, i) = 2 + theta[region(i)],  A(i, i +- 1) = -1,
// symmetric positive definite for theta > 0 (theta = exp(phi) keeps it so).
// From the solutions x* of two right-hand sides under a hidden theta*, Adam
// on ||x(theta) - x*||^2 / ||x*||^2 must find theta* to 1e-3 (relative).
// Exits 0 on success, 1 on failure.
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/SparseCore>

#include "nn/nn.h"

int main() {
  using Mat = autograd::Matrix<double>;
  using autograd::TensorD;
  constexpr int kNodes = 40, kRegions = 4;
  const double theta_true[kRegions] = {0.5, 1.5, 0.2, 3.0};
  const auto region = [](int i) { return i * kRegions / kNodes; };

  // The sparsity pattern (values ignored by sparse_solve) ...
  std::vector<Eigen::Triplet<double>> entries;
  for (int i = 0; i < kNodes; ++i) {
    entries.emplace_back(i, i, 1.0);
    if (i > 0) entries.emplace_back(i, i - 1, 1.0);
    if (i + 1 < kNodes) entries.emplace_back(i, i + 1, 1.0);
  }
  Eigen::SparseMatrix<double> pattern(kNodes, kNodes);
  pattern.setFromTriplets(entries.begin(), entries.end());
  pattern.makeCompressed();

  // ... and values = S theta + c in the pattern's storage order (column by
  // column, rows ascending): S picks each diagonal entry's region.
  const Eigen::Index nnz = pattern.nonZeros();
  Mat S = Mat::Zero(nnz, kRegions), c(nnz, 1);
  Eigen::Index k = 0;
  for (int col = 0; col < pattern.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(pattern, col); it; ++it, ++k) {
      if (it.row() == it.col()) {
        S(k, region(col)) = 1.0;
        c(k, 0) = 2.0;
      } else {
        c(k, 0) = -1.0;
      }
    }
  }
  const TensorD select = TensorD::constant(S), offset = TensorD::constant(c);
  const auto values_of = [&](const TensorD& theta) { return autograd::matmul(select, theta) + offset; };

  Mat b(kNodes, 2);
  for (int i = 0; i < kNodes; ++i) {
    b(i, 0) = 1.0;
    b(i, 1) = std::sin(0.3 * i);
  }
  const TensorD rhs = TensorD::constant(b);

  // The observed solutions under the hidden parameters.
  Mat theta_star(kRegions, 1);
  for (int r = 0; r < kRegions; ++r) theta_star(r, 0) = theta_true[r];
  const TensorD x_star =
      autograd::sparse_solve(pattern, values_of(TensorD::constant(theta_star)), rhs, autograd::SolveMethod::Cholesky)
          .detach();
  const double scale = 1.0 / x_star.value().squaredNorm();

  // Fit phi = log theta from theta = 1.
  TensorD phi = TensorD::leaf(Mat::Zero(kRegions, 1), /*requires_grad=*/true);
  nn::optim::AdamD adam({phi}, nn::optim::AdamOptions().lr(0.05));
  double loss_value = 0.0;
  for (int step = 0; step < 3000; ++step) {
    const TensorD x =
        autograd::sparse_solve(pattern, values_of(autograd::exp(phi)), rhs, autograd::SolveMethod::Cholesky);
    TensorD loss = autograd::sum(autograd::square(x - x_star)) * scale;
    adam.zero_grad();
    loss.backward();
    adam.step();
    loss_value = loss.item();
  }

  double worst = 0.0;
  for (int r = 0; r < kRegions; ++r) {
    const double theta = std::exp(phi.value()(r, 0));
    const double err = std::abs(theta - theta_true[r]) / theta_true[r];
    std::printf("sparse_solve_fit: region %d theta %.6f (true %.6f)\n", r, theta, theta_true[r]);
    if (err > worst) worst = err;
  }
  std::printf("sparse_solve_fit: final loss %.3g, worst relative error %.3g\n", loss_value, worst);
  if (!(worst < 1e-3)) {
    std::printf("sparse_solve_fit: FAILED, theta not recovered to 1e-3\n");
    return 1;
  }
  std::printf("sparse_solve_fit: ok\n");
  return 0;
}
