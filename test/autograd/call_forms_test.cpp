// The call forms a user writes without naming T: brace lists for the
// list-taking ops, plain literals for scalar arguments (Note [scalar
// arguments] in autograd/ops.h). These are compile-time properties; the
// values are checked so that each call is also exercised.

#include <gtest/gtest.h>

#include <cmath>

#include "autograd/autograd.h"

namespace {

namespace ag = autograd;
using MatD = ag::Matrix<double>;
using MatF = ag::Matrix<float>;

TEST(CallForms, BraceListsDeduceTheScalarType) {
  const ag::TensorD a = ag::TensorD::constant(MatD::Constant(2, 1, 1.0));
  const ag::TensorD b = ag::TensorD::constant(MatD::Constant(2, 2, 2.0));
  const ag::TensorD cols = ag::concat_cols({a, b, a});
  EXPECT_EQ(cols.rows(), 2);
  EXPECT_EQ(cols.cols(), 4);
  EXPECT_EQ(cols.value()(1, 3), 1.0);
  const ag::Tensor f = ag::Tensor::constant(MatF::Constant(1, 3, 0.5f));
  const ag::Tensor rows = ag::concat_rows({f, f});
  EXPECT_EQ(rows.rows(), 2);
  EXPECT_EQ(rows.value()(1, 2), 0.5f);
}

TEST(CallForms, ScalarArgumentsTakeAnyLiteral) {
  const ag::Tensor x = ag::Tensor::constant(MatF::Constant(1, 2, 3.0f));
  EXPECT_EQ(ag::pow(x, 2).value()(0, 0), 9.0f);                     // int literal, float tensor
  EXPECT_FLOAT_EQ(ag::pow(x, 0.5).value()(0, 1), std::sqrt(3.0f));  // double literal, float tensor
  EXPECT_EQ(ag::clamp(x, 0, 1).value()(0, 0), 1.0f);
  EXPECT_EQ(ag::add_scalar(x, 1).value()(0, 0), 4.0f);
  EXPECT_EQ(ag::mul_scalar(x, 0.5).value()(0, 0), 1.5f);
  EXPECT_EQ(ag::rdiv_scalar(6, x).value()(0, 0), 2.0f);
  const ag::TensorD xd = ag::TensorD::constant(MatD::Constant(1, 1, -2.0));
  EXPECT_EQ(ag::pow(xd, 2).value()(0, 0), 4.0);
  EXPECT_EQ(ag::clamp(xd, -1, 1).value()(0, 0), -1.0);
}

}  // namespace
