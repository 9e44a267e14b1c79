// nn::functional: reductions, smooth-L1 beta and kink conventions, shape
// errors, linear.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn::functional::Reduction;

TEST(Functional, ReductionsAgree) {
  MatD a(2, 3), b(2, 3);
  a << 0.5, -1.0, 3.0, 0.0, 2.0, -0.25;
  b << 0.0, 0.5, 0.0, 1.5, 2.0, 0.25;  // d = 0.5, -1.5, 3, -1.5, 0, -0.5
  const TensorD x = TensorD::constant(a), y = TensorD::constant(b);
  const MatD none = nn::functional::mse_loss(x, y, Reduction::None).value();
  MatD expected(2, 3);
  expected << 0.25, 2.25, 9.0, 2.25, 0.0, 0.25;
  EXPECT_EQ(none, expected);
  EXPECT_DOUBLE_EQ(nn::functional::mse_loss(x, y, Reduction::Sum).item(), expected.sum());
  EXPECT_DOUBLE_EQ(nn::functional::mse_loss(x, y).item(), expected.sum() / 6.0);

  const MatD sl1 = nn::functional::smooth_l1_loss(x, y, Reduction::None).value();
  MatD expected_sl1(2, 3);
  expected_sl1 << 0.125, 1.0, 2.5, 1.0, 0.0, 0.125;
  EXPECT_EQ(sl1, expected_sl1);
  EXPECT_DOUBLE_EQ(nn::functional::smooth_l1_loss(x, y).item(), expected_sl1.sum() / 6.0);
  EXPECT_DOUBLE_EQ(nn::functional::smooth_l1_loss(x, y, Reduction::Sum).item(), expected_sl1.sum());
}

TEST(Functional, SmoothL1BetaAndKinks) {
  MatD d(1, 5);
  d << -3.0, -2.0, -0.5, 2.0, 1.0;
  // beta 2: 0.5 d^2 / 2 inside |d| < 2, |d| - 1 outside.
  const TensorD zero = TensorD::constant(MatD::Zero(1, 5));
  TensorD x = TensorD::leaf(d, true);
  TensorD l = nn::functional::smooth_l1_loss(x, zero, Reduction::None, 2.0);
  MatD expected(1, 5);
  expected << 2.0, 1.0, 0.0625, 1.0, 0.25;
  EXPECT_EQ(l.value(), expected);
  l.backward(MatD::Ones(1, 5));
  MatD grad(1, 5);
  grad << -1.0, -1.0, -0.25, 1.0, 0.5;  // at |d| = beta PyTorch's d / beta = +-1
  EXPECT_EQ(x.grad(), grad);

  // beta 0 is L1, with gradient sign(d) and 0 at d = 0.
  MatD e(1, 3);
  e << -2.0, 0.0, 0.5;
  TensorD y = TensorD::leaf(e, true);
  TensorD l1 = nn::functional::smooth_l1_loss(y, TensorD::constant(MatD::Zero(1, 3)), Reduction::None, 0.0);
  EXPECT_EQ(l1.value(), e.cwiseAbs());
  l1.backward(MatD::Ones(1, 3));
  MatD sign(1, 3);
  sign << -1.0, 0.0, 1.0;
  EXPECT_EQ(y.grad(), sign);

  // The target gets the opposite gradient.
  TensorD p = TensorD::leaf(MatD::Constant(1, 1, 0.4), true), t = TensorD::leaf(MatD::Constant(1, 1, 0.1), true);
  nn::functional::smooth_l1_loss(p, t).backward();
  EXPECT_DOUBLE_EQ(p.grad()(0, 0), 0.4 - 0.1);
  EXPECT_DOUBLE_EQ(t.grad()(0, 0), -(0.4 - 0.1));
}

TEST(Functional, ShapeAndArgumentErrors) {
  const TensorD a = TensorD::zeros(3, 1), b = TensorD::zeros(1, 3);
  EXPECT_THROW((void)nn::functional::mse_loss(a, b), nn::Error);
  EXPECT_THROW((void)nn::functional::smooth_l1_loss(a, b), nn::Error);
  EXPECT_THROW((void)nn::functional::smooth_l1_loss(a, a, Reduction::Mean, -1.0), nn::Error);
  EXPECT_THROW((void)nn::functional::mse_loss(a, TensorD()), nn::Error);
  EXPECT_THROW((void)nn::functional::linear(TensorD::zeros(2, 3), TensorD::zeros(4, 2), TensorD()), nn::Error);
  EXPECT_THROW((void)nn::functional::linear(TensorD::zeros(2, 3), TensorD::zeros(4, 3), TensorD::zeros(1, 3)),
               nn::Error);
  try {
    (void)nn::functional::linear(TensorD::zeros(2, 3), TensorD::zeros(4, 2), TensorD());
  } catch (const nn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("x is [2 x 3] but weight is [4 x 2]"), std::string::npos) << e.what();
  }
}

TEST(Functional, LinearMatchesMatmulAndSparse) {
  std::mt19937_64 rng(3);
  MatD x(4, 3), w(2, 3), b(1, 2);
  for (MatD* m : {&x, &w, &b}) {
    for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = nn::init::uniform01(rng) - 0.5;
  }
  x(1, 1) = 0.0;
  const MatD expected = (x * w.transpose()).rowwise() + b.row(0);
  const TensorD W = TensorD::constant(w), B = TensorD::constant(b);
  EXPECT_TRUE(nn_test::near(nn::functional::linear(TensorD::constant(x), W, B).value(), expected, 1e-15));
  const autograd::SparseMatrix<double> sx = x.sparseView();
  EXPECT_TRUE(nn_test::near(nn::functional::linear(sx, W, B).value(), expected, 1e-15));
  EXPECT_TRUE(nn_test::near(nn::functional::linear(sx, W, TensorD()).value(), MatD(x * w.transpose()), 1e-15));
}

TEST(Functional, EntropyOfLogits) {
  MatD z(2, 4);
  z << 0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0;
  const MatD h = nn::functional::entropy(TensorD::constant(z)).value();
  EXPECT_EQ(h.rows(), 2);
  EXPECT_EQ(h.cols(), 1);
  EXPECT_NEAR(h(0, 0), std::log(4.0), 1e-15);
  const double p0 = std::exp(10.0) / (std::exp(10.0) + 3.0), q = 1.0 / (std::exp(10.0) + 3.0);
  EXPECT_NEAR(h(1, 0), -(p0 * std::log(p0) + 3.0 * q * std::log(q)), 1e-14);
}

}  // namespace
