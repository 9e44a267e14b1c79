// Gradient checks (central differences, full Jacobian) for every dense op in
// autograd/ops.h, including each broadcast case, the scalar operand forms,
// composite expressions that reuse a node, and seeded random shapes.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "autograd_test_util.h"

namespace {

using namespace agt;
namespace ag = autograd;

// --- elementwise binary ops and broadcasting ---------------------------------

struct BinaryOp {
  const char* name;
  TensorD (*fn)(const TensorD&, const TensorD&);
  bool positive_b;  // keep the divisor away from 0
};

const BinaryOp kBinaryOps[] = {
    {"add", [](const TensorD& a, const TensorD& b) { return ag::add(a, b); }, false},
    {"sub", [](const TensorD& a, const TensorD& b) { return ag::sub(a, b); }, false},
    {"mul", [](const TensorD& a, const TensorD& b) { return ag::mul(a, b); }, false},
    {"div", [](const TensorD& a, const TensorD& b) { return ag::div(a, b); }, true},
    // The operator forms must be the same functions.
    {"operator+", [](const TensorD& a, const TensorD& b) { return a + b; }, false},
    {"operator-", [](const TensorD& a, const TensorD& b) { return a - b; }, false},
    {"operator*", [](const TensorD& a, const TensorD& b) { return a * b; }, false},
    {"operator/", [](const TensorD& a, const TensorD& b) { return a / b; }, true},
};

struct ShapePair {
  Eigen::Index ar, ac, br, bc;
};

// Same shapes, then every broadcast of a [B x N] batch, in both orders.
const ShapePair kShapePairs[] = {
    {3, 4, 3, 4},                // same
    {3, 4, 1, 4}, {1, 4, 3, 4},  // bias row
    {3, 4, 3, 1}, {3, 1, 3, 4},  // column
    {3, 4, 1, 1}, {1, 1, 3, 4},  // scalar tensor
    {3, 1, 1, 4}, {1, 4, 3, 1},  // outer broadcast: both operands expand
    {1, 1, 1, 1},
};

TEST(OpsGradcheck, BinaryOpsAllShapesAndBroadcasts) {
  Rng rng(1);
  for (const BinaryOp& op : kBinaryOps) {
    for (const ShapePair& s : kShapePairs) {
      SCOPED_TRACE(std::string(op.name) + " a " + ag::shape_str(s.ar, s.ac) + " b " + ag::shape_str(s.br, s.bc));
      const MatD a = random(rng, s.ar, s.ac, -2.0, 2.0);
      const MatD b = op.positive_b ? random_away(rng, s.br, s.bc, 0.5, 2.0) : random(rng, s.br, s.bc, -2.0, 2.0);
      const Fn f = [&op](const std::vector<TensorD>& in) { return op.fn(in[0], in[1]); };
      EXPECT_TRUE(gradcheck_ok(f, {param(a), param(b)}));
      // One operand constant: the other still gets its gradient, and the
      // op must not require a gradient for the constant.
      EXPECT_TRUE(gradcheck_ok(f, {param(a), TensorD::constant(b)}));
      EXPECT_TRUE(gradcheck_ok(f, {TensorD::constant(a), param(b)}));
    }
  }
}

TEST(OpsGradcheck, BinaryOpsWithTheSameTensorTwice) {
  Rng rng(2);
  const MatD x = random_away(rng, 2, 3, 0.5, 2.0);
  for (const BinaryOp& op : kBinaryOps) {
    SCOPED_TRACE(op.name);
    EXPECT_TRUE(gradcheck_ok([&op](const std::vector<TensorD>& in) { return op.fn(in[0], in[0]); }, {param(x)}));
  }
}

TEST(OpsGradcheck, ScalarOperandForms) {
  Rng rng(3);
  const MatD x = random_away(rng, 3, 2, 0.5, 2.0);  // away from 0 for s / t
  const std::vector<std::pair<const char*, Fn>> cases = {
      {"t + s", [](const std::vector<TensorD>& in) { return in[0] + 1.5; }},
      {"s + t", [](const std::vector<TensorD>& in) { return 1.5 + in[0]; }},
      {"t - s", [](const std::vector<TensorD>& in) { return in[0] - 0.25; }},
      {"s - t", [](const std::vector<TensorD>& in) { return 0.25 - in[0]; }},
      {"t * s", [](const std::vector<TensorD>& in) { return in[0] * -3.0; }},
      {"s * t", [](const std::vector<TensorD>& in) { return -3.0 * in[0]; }},
      {"t / s", [](const std::vector<TensorD>& in) { return in[0] / 4.0; }},
      {"s / t", [](const std::vector<TensorD>& in) { return 2.0 / in[0]; }},
      {"add_scalar", [](const std::vector<TensorD>& in) { return ag::add_scalar(in[0], -0.7); }},
      {"mul_scalar", [](const std::vector<TensorD>& in) { return ag::mul_scalar(in[0], 0.3); }},
      {"rdiv_scalar", [](const std::vector<TensorD>& in) { return ag::rdiv_scalar(-1.25, in[0]); }},
      {"template t * s", [](const std::vector<TensorD>& in) { return ag::operator*<double>(in[0], 2.5); }},
      {"template s / t", [](const std::vector<TensorD>& in) { return ag::operator/<double>(3.0, in[0]); }},
      {"neg", [](const std::vector<TensorD>& in) { return ag::neg(in[0]); }},
      {"unary -", [](const std::vector<TensorD>& in) { return -in[0]; }},
  };
  for (const auto& [name, f] : cases) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(gradcheck_ok(f, {param(x)}));
  }
  // The scalar forms compute what they say.
  const TensorD t = param(x);
  EXPECT_LT(max_abs_diff((2.0 / t).value(), (2.0 / x.array()).matrix()), 1e-15);
  EXPECT_LT(max_abs_diff((0.25 - t).value(), (0.25 - x.array()).matrix()), 1e-15);
  EXPECT_LT(max_abs_diff((t / 4.0).value(), (x.array() / 4.0).matrix()), 1e-15);
}

// --- linear algebra and reductions --------------------------------------------

TEST(OpsGradcheck, Matmul) {
  Rng rng(4);
  const std::vector<ShapePair> shapes = {{3, 5, 5, 2}, {1, 16, 16, 16}, {1, 4, 4, 1}, {4, 1, 1, 3}, {1, 1, 1, 1}};
  for (const ShapePair& s : shapes) {
    SCOPED_TRACE(ag::shape_str(s.ar, s.ac) + " x " + ag::shape_str(s.br, s.bc));
    const Fn f = [](const std::vector<TensorD>& in) { return ag::matmul(in[0], in[1]); };
    EXPECT_TRUE(gradcheck_ok(f, {param(random(rng, s.ar, s.ac)), param(random(rng, s.br, s.bc))}));
  }
  // A product of the same tensor: x x.
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::matmul(in[0], in[0]); },
                           {param(random(rng, 3, 3))}));
}

TEST(OpsGradcheck, Transpose) {
  Rng rng(5);
  EXPECT_TRUE(
      gradcheck_ok([](const std::vector<TensorD>& in) { return ag::transpose(in[0]); }, {param(random(rng, 3, 5))}));
  // Transpose feeding a shape-sensitive op.
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::matmul(ag::transpose(in[0]), in[1]); },
                           {param(random(rng, 3, 5)), param(random(rng, 3, 2))}));
}

TEST(OpsGradcheck, SumAndMeanAllAndPerDim) {
  Rng rng(6);
  const MatD x = random(rng, 3, 4);
  const std::vector<std::pair<const char*, Fn>> cases = {
      {"sum", [](const std::vector<TensorD>& in) { return ag::sum(in[0]); }},
      {"sum dim 0", [](const std::vector<TensorD>& in) { return ag::sum(in[0], 0); }},
      {"sum dim 1", [](const std::vector<TensorD>& in) { return ag::sum(in[0], 1); }},
      {"mean", [](const std::vector<TensorD>& in) { return ag::mean(in[0]); }},
      {"mean dim 0", [](const std::vector<TensorD>& in) { return ag::mean(in[0], 0); }},
      {"mean dim 1", [](const std::vector<TensorD>& in) { return ag::mean(in[0], 1); }},
  };
  for (const auto& [name, f] : cases) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(gradcheck_ok(f, {param(x)}));
  }
  const TensorD t = param(x);
  EXPECT_EQ(ag::sum(t, 0).rows(), 1);
  EXPECT_EQ(ag::sum(t, 0).cols(), 4);
  EXPECT_EQ(ag::mean(t, 1).rows(), 3);
  EXPECT_EQ(ag::mean(t, 1).cols(), 1);
  EXPECT_NEAR(ag::mean(t).item(), x.mean(), 1e-15);
  EXPECT_LT(max_abs_diff(ag::mean(t, 0).value(), MatD(x.colwise().mean())), 1e-15);
  EXPECT_THROW(ag::sum(t, 2), ag::ValueError);
  EXPECT_THROW(ag::mean(t, -1), ag::ValueError);
}

// --- elementwise functions ----------------------------------------------------

TEST(OpsGradcheck, UnaryFunctions) {
  Rng rng(7);
  struct Case {
    const char* name;
    Fn f;
    MatD x;
  };
  const std::vector<Case> cases = {
      {"relu", [](const std::vector<TensorD>& in) { return ag::relu(in[0]); }, random_away(rng, 3, 4, 0.1, 2.0)},
      {"tanh", [](const std::vector<TensorD>& in) { return ag::tanh(in[0]); }, random(rng, 3, 4, -3.0, 3.0)},
      {"sigmoid", [](const std::vector<TensorD>& in) { return ag::sigmoid(in[0]); }, random(rng, 3, 4, -4.0, 4.0)},
      {"exp", [](const std::vector<TensorD>& in) { return ag::exp(in[0]); }, random(rng, 3, 4, -2.0, 2.0)},
      {"log", [](const std::vector<TensorD>& in) { return ag::log(in[0]); }, random(rng, 3, 4, 0.2, 3.0)},
      {"square", [](const std::vector<TensorD>& in) { return ag::square(in[0]); }, random(rng, 3, 4, -2.0, 2.0)},
      {"abs", [](const std::vector<TensorD>& in) { return ag::abs(in[0]); }, random_away(rng, 3, 4, 0.1, 2.0)},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(gradcheck_ok(c.f, {param(c.x)}));
  }
}

TEST(OpsGradcheck, ClampInsideAndOnBothSides) {
  // Entries below lo, inside, and above hi, none within 0.05 of a bound.
  MatD x(2, 4);
  x << -2.0, -0.8, -0.3, 0.1, 0.35, 0.6, 1.5, -0.45;
  const Fn f = [](const std::vector<TensorD>& in) { return ag::clamp(in[0], -0.5, 0.5); };
  EXPECT_TRUE(gradcheck_ok(f, {param(x)}));
  const TensorD t = param(x);
  const TensorD y = ag::clamp(t, -0.5, 0.5);
  EXPECT_DOUBLE_EQ(y.value()(0, 0), -0.5);
  EXPECT_DOUBLE_EQ(y.value()(1, 2), 0.5);
  EXPECT_DOUBLE_EQ(y.value()(0, 2), -0.3);
  ag::sum(y).backward();
  MatD expected(2, 4);
  expected << 0, 0, 1, 1, 1, 0, 0, 1;
  EXPECT_TRUE(mat_eq(t.grad(), expected));
  EXPECT_THROW(ag::clamp(t, 1.0, -1.0), ag::ValueError);
}

TEST(OpsGradcheck, PowSeveralExponents) {
  Rng rng(8);
  const MatD x = random(rng, 3, 3, 0.3, 2.5);  // positive base
  for (double p : {2.0, 3.0, 1.0, 0.5, 1.5, -1.0, -2.5, 0.0, 7.25}) {
    SCOPED_TRACE("p = " + std::to_string(p));
    EXPECT_TRUE(gradcheck_ok([p](const std::vector<TensorD>& in) { return ag::pow(in[0], p); }, {param(x)}));
  }
}

// --- row-wise softmax ---------------------------------------------------------

TEST(OpsGradcheck, SoftmaxAndLogSoftmax) {
  Rng rng(9);
  for (const auto& [r, c] : std::vector<std::pair<int, int>>{{4, 5}, {1, 12}, {3, 1}}) {
    SCOPED_TRACE(ag::shape_str(r, c));
    const MatD x = random(rng, r, c, -4.0, 4.0);
    EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::softmax(in[0]); }, {param(x)}));
    EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::log_softmax(in[0]); }, {param(x)}));
  }
  // Large logits: the max shift keeps both finite and normalised.
  MatD big(1, 3);
  big << 1000.0, 999.0, -1000.0;
  const TensorD s = ag::softmax(TensorD::constant(big));
  EXPECT_NEAR(s.value().sum(), 1.0, 1e-15);
  EXPECT_TRUE(ag::log_softmax(TensorD::constant(big)).value().allFinite());
}

// --- structure ----------------------------------------------------------------

TEST(OpsGradcheck, ConcatColsAndRows) {
  Rng rng(10);
  const Fn cols = [](const std::vector<TensorD>& in) { return ag::concat_cols(in); };
  const Fn rows = [](const std::vector<TensorD>& in) { return ag::concat_rows(in); };
  EXPECT_TRUE(
      gradcheck_ok(cols, {param(random(rng, 3, 2)), TensorD::constant(random(rng, 3, 1)), param(random(rng, 3, 4))}));
  EXPECT_TRUE(
      gradcheck_ok(rows, {param(random(rng, 2, 3)), param(random(rng, 1, 3)), TensorD::constant(random(rng, 4, 3))}));
  // The same part twice, as a brace list (no <double>: the initializer_list
  // overloads deduce T from the parts).
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        return ag::concat_cols({in[0], in[0]});
      },
      {param(random(rng, 2, 2))}));
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        return ag::concat_rows({in[0], in[1], in[0]});
      },
      {param(random(rng, 2, 3)), param(random(rng, 1, 3))}));
  EXPECT_THROW(ag::concat_cols(std::vector<TensorD>{}), ag::ValueError);
}

TEST(OpsGradcheck, SliceColsAndRows) {
  Rng rng(11);
  const MatD x = random(rng, 4, 5);
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::slice_cols(in[0], 1, 3); }, {param(x)}));
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::slice_rows(in[0], 2, 2); }, {param(x)}));
  // A slice created before another use of x (whose backward runs first).
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        const TensorD sliced = ag::slice_rows(in[0], 1, 2);
        const TensorD later = ag::slice_rows(ag::tanh(in[0]), 0, 2);
        return sliced * later;
      },
      {param(x)}));
  // Overlapping slices of one tensor accumulate into the same buffer.
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        return ag::concat_cols<double>({ag::slice_cols(in[0], 0, 3), ag::slice_cols(in[0], 2, 3), ag::tanh(in[0])});
      },
      {param(x)}));
}

TEST(OpsGradcheck, Pick) {
  Rng rng(12);
  const MatD x = random(rng, 4, 3);
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::pick(in[0], {2, 0, 0, 1}); }, {param(x)}));
  // x also feeds an op created after pick, whose backward runs first: pick
  // must add to the gradient already there.
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        const TensorD picked = ag::pick(in[0], {0, 1, 2, 1});
        const TensorD later = ag::sum(ag::square(in[0]), 1);
        return picked + later;
      },
      {param(x)}));
  // pick after log_softmax, the policy-gradient pattern.
  EXPECT_TRUE(gradcheck_ok(
      [](const std::vector<TensorD>& in) {
        return ag::sum(ag::pick(ag::log_softmax(in[0]), {1, 1, 2, 0}));
      },
      {param(x)}));
}

// --- composites -----------------------------------------------------------------

TEST(OpsGradcheck, CompositeReusingOneNode) {
  Rng rng(13);
  const MatD x = random(rng, 3, 4, -2.0, 2.0);
  // y = tanh(x); f = sum(y * y + y): y feeds three edges.
  const Fn f = [](const std::vector<TensorD>& in) {
    const TensorD y = ag::tanh(in[0]);
    return ag::sum(y * y + y);
  };
  EXPECT_TRUE(gradcheck_ok(f, {param(x)}));
  // The analytic value: d/dx = (2 y + 1)(1 - y^2).
  const TensorD t = param(x);
  f({t}).backward();
  const MatD y = x.array().tanh().matrix();
  const MatD expected = ((2.0 * y.array() + 1.0) * (1.0 - y.array().square())).matrix();
  EXPECT_LT(max_abs_diff(t.grad(), expected), 1e-14);
}

TEST(OpsGradcheck, SmallMlpWithEveryKindOfEdge) {
  Rng rng(14);
  const Fn mlp = [](const std::vector<TensorD>& in) {
    const TensorD& x = in[0];
    const TensorD h = ag::tanh(ag::matmul(x, ag::transpose(in[1])) + in[2]);  // bias row broadcast
    const TensorD z = ag::concat_cols<double>({h, ag::sigmoid(h)});           // h used twice
    const TensorD logits = ag::matmul(z, in[3]);
    const TensorD lp = ag::log_softmax(logits);
    const TensorD value = ag::mean(ag::square(ag::slice_cols(logits, 0, 1) - 0.5));
    return ag::sum(ag::pick(lp, {0, 2})) * -1.0 + value + ag::mean(ag::exp(lp) * lp);
  };
  EXPECT_TRUE(gradcheck_ok(
      mlp, {param(random(rng, 2, 3)), param(random(rng, 4, 3)), param(random(rng, 1, 4)), param(random(rng, 8, 3))}));
}

// --- seeded random shapes -----------------------------------------------------

// Property: for random shapes and a random broadcast pattern, every binary op
// and a random unary op after it pass gradcheck.
TEST(OpsGradcheck, RandomShapesAndBroadcasts) {
  Rng rng(20240611);
  using Unary = TensorD (*)(const TensorD&);
  const Unary unary[] = {
      [](const TensorD& t) { return ag::tanh(t); },        [](const TensorD& t) { return ag::sigmoid(t); },
      [](const TensorD& t) { return ag::square(t); },      [](const TensorD& t) { return ag::softmax(t); },
      [](const TensorD& t) { return ag::log_softmax(t); }, [](const TensorD& t) { return ag::sum(t, 0); },
      [](const TensorD& t) { return ag::mean(t, 1); },     [](const TensorD& t) { return ag::transpose(t); },
  };
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index r = 1 + rng.index(4), c = 1 + rng.index(4);
    // Each operand's dimension is either full or 1.
    const Eigen::Index ar = rng.index(3) == 0 ? 1 : r, ac = rng.index(3) == 0 ? 1 : c;
    const Eigen::Index br = rng.index(3) == 0 ? 1 : r, bc = rng.index(3) == 0 ? 1 : c;
    const BinaryOp& op = kBinaryOps[rng.index(4)];
    const int u = rng.index(8);
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + op.name + " " + ag::shape_str(ar, ac) + " " +
                 ag::shape_str(br, bc) + ", unary " + std::to_string(u));
    const MatD a = random(rng, ar, ac);
    const MatD b = op.positive_b ? random_away(rng, br, bc, 0.5, 2.0) : random(rng, br, bc);
    const Fn f = [&op, &unary, u](const std::vector<TensorD>& in) { return unary[u](op.fn(in[0], in[1])); };
    EXPECT_TRUE(gradcheck_ok(f, {param(a), param(b)}));
  }
}

// Property: a random matmul chain with random inner sizes passes gradcheck.
TEST(OpsGradcheck, RandomMatmulChains) {
  Rng rng(77);
  for (int trial = 0; trial < 15; ++trial) {
    const Eigen::Index m = 1 + rng.index(4), k = 1 + rng.index(4), n = 1 + rng.index(4), p = 1 + rng.index(3);
    SCOPED_TRACE("trial " + std::to_string(trial));
    const Fn f = [](const std::vector<TensorD>& in) {
      return ag::matmul(ag::relu(ag::matmul(in[0], in[1]) + 5.0), in[2]);  // |x w| <= 4: relu stays linear
    };
    EXPECT_TRUE(gradcheck_ok(f, {param(random(rng, m, k)), param(random(rng, k, n)), param(random(rng, n, p))}));
  }
}

// --- indices, max and min, comparisons, where ------------------------------------

TEST(OpsGradcheck, MaxMinAllAndAlongDims) {
  Rng rng(40);
  const MatD x = random(rng, 4, 5, -2.0, 2.0);  // distinct entries: no ties
  for (const bool keepdim : {false, true}) {
    for (const int dim : {0, 1}) {
      SCOPED_TRACE("dim " + std::to_string(dim) + (keepdim ? " keepdim" : ""));
      EXPECT_TRUE(gradcheck_ok(
          [&](const std::vector<TensorD>& in) { return std::get<0>(ag::max(in[0], dim, keepdim)); }, {param(x)}));
      EXPECT_TRUE(gradcheck_ok(
          [&](const std::vector<TensorD>& in) { return std::get<0>(ag::min(in[0], dim, keepdim)); }, {param(x)}));
    }
  }
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::max(in[0]); }, {param(x)}));
  EXPECT_TRUE(gradcheck_ok([](const std::vector<TensorD>& in) { return ag::min(in[0]); }, {param(x)}));
}

TEST(OpsGradcheck, MaxMinShapesIndicesAndTies) {
  const TensorD x = TensorD::constant(MatD{{1.0, 5.0, 5.0}, {7.0, -1.0, 0.0}});
  const auto [v1, i1] = ag::max(x, 1, true);
  EXPECT_TRUE(mat_eq(v1.value(), MatD{{5.0}, {7.0}}));
  EXPECT_TRUE(mat_eq(i1.value(), MatD{{1.0}, {0.0}}));  // the first of a tie
  const auto [v0, i0] = ag::min(x, 0);
  EXPECT_TRUE(mat_eq(v0.value(), MatD{{1.0, -1.0, 0.0}}));
  EXPECT_TRUE(mat_eq(i0.value(), MatD{{0.0, 1.0, 1.0}}));
  EXPECT_FALSE(i0.requires_grad());
  EXPECT_TRUE(mat_eq(ag::argmax(x, 1).value(), MatD{{1.0, 0.0}}));  // 1-D result as a row
  EXPECT_TRUE(mat_eq(ag::argmax(x, 1, true).value(), MatD{{1.0}, {0.0}}));
  EXPECT_TRUE(mat_eq(ag::argmin(x, 0, true).value(), MatD{{0.0, 1.0, 1.0}}));
  EXPECT_EQ(ag::argmax(x).item(), 3.0);  // flat row-major index of 7
  EXPECT_EQ(ag::argmin(x).item(), 4.0);
  // The gradient of the maximum is shared evenly by tied entries.
  TensorD t = param(MatD{{2.0, 2.0}, {1.0, 2.0}});
  ag::max(t).backward();
  EXPECT_TRUE(mat_eq(t.grad(), MatD{{1.0 / 3, 1.0 / 3}, {0.0, 1.0 / 3}}));
  // NaN is the largest and the smallest value, as in PyTorch.
  const TensorD n = TensorD::constant(MatD{{1.0, NAN, 3.0}});
  EXPECT_EQ(ag::argmax(n).item(), 1.0);
  EXPECT_EQ(ag::argmin(n).item(), 1.0);
  EXPECT_THROW(ag::argmax(x, 2), ag::ValueError);
  EXPECT_THROW(ag::max(TensorD::constant(MatD(0, 3))), ag::ValueError);
}

TEST(OpsGradcheck, ComparisonsAreConstantMasks) {
  const TensorD a = param(MatD{{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}});
  const TensorD row = TensorD::constant(MatD{{2.0, 2.0, 7.0}});
  EXPECT_TRUE(mat_eq(ag::eq(a, row).value(), MatD{{0, 1, 0}, {0, 0, 0}}));
  EXPECT_TRUE(mat_eq(ag::ne(a, row).value(), MatD{{1, 0, 1}, {1, 1, 1}}));
  EXPECT_TRUE(mat_eq(ag::gt(a, row).value(), MatD{{0, 0, 0}, {1, 1, 0}}));
  EXPECT_TRUE(mat_eq(ag::lt(a, row).value(), MatD{{1, 0, 1}, {0, 0, 1}}));
  EXPECT_TRUE(mat_eq(ag::ge(a, row).value(), MatD{{0, 1, 0}, {1, 1, 0}}));
  EXPECT_TRUE(mat_eq(ag::le(a, row).value(), MatD{{1, 1, 1}, {0, 0, 1}}));
  EXPECT_TRUE(mat_eq(ag::gt(a, 3.0).value(), MatD{{0, 0, 0}, {1, 1, 1}}));
  EXPECT_TRUE(mat_eq(ag::le(a, 2).value(), MatD{{1, 1, 0}, {0, 0, 0}}));
  EXPECT_FALSE(ag::eq(a, a).requires_grad());
  EXPECT_THROW(ag::eq(a, TensorD::constant(MatD::Zero(3, 2))), ag::ShapeError);
  // The accuracy idiom: mean(eq(argmax(logits, 1, true), labels)).
  const TensorD logits = TensorD::constant(MatD{{0.1, 2.0}, {3.0, -1.0}, {0.0, 0.5}});
  const TensorD labels = TensorD::constant(MatD{{1.0}, {1.0}, {1.0}});
  EXPECT_DOUBLE_EQ(ag::mean(ag::eq(ag::argmax(logits, 1, true), labels)).item(), 2.0 / 3.0);
}

TEST(OpsGradcheck, WhereBothBranchesAndBroadcasts) {
  Rng rng(41);
  const TensorD mask = TensorD::constant(MatD{{1, 0, 1, 0}, {0, 0, 1, 1}, {1, 1, 0, 0}});
  const Fn f = [&mask](const std::vector<TensorD>& in) { return ag::where(mask, in[0], in[1]); };
  EXPECT_TRUE(gradcheck_ok(f, {param(random(rng, 3, 4)), param(random(rng, 3, 4))}));
  EXPECT_TRUE(gradcheck_ok(f, {param(random(rng, 3, 4)), param(random(rng, 1, 4))}));  // b a row
  EXPECT_TRUE(gradcheck_ok(f, {param(random(rng, 3, 1)), param(random(rng, 1, 1))}));  // a column, b a scalar
  // A column mask broadcast over rows.
  const TensorD col = TensorD::constant(MatD{{1}, {0}});
  const Fn g = [&col](const std::vector<TensorD>& in) { return ag::where(col, in[0], in[1]); };
  EXPECT_TRUE(gradcheck_ok(g, {param(random(rng, 2, 3)), param(random(rng, 2, 3))}));
  TensorD a = param(MatD{{1, 2}, {3, 4}});
  TensorD b = param(MatD{{-1, -2}, {-3, -4}});
  TensorD y = ag::where(TensorD::constant(MatD{{1, 0}, {0, 1}}), a, b);
  EXPECT_TRUE(mat_eq(y.value(), MatD{{1, -2}, {-3, 4}}));
  ag::sum(y).backward();
  EXPECT_TRUE(mat_eq(a.grad(), MatD{{1, 0}, {0, 1}}));
  EXPECT_TRUE(mat_eq(b.grad(), MatD{{0, 1}, {1, 0}}));
}

TEST(OpsGradcheck, MoreUnaryFunctions) {
  Rng rng(42);
  // Away from the kinks at 0 (leaky_relu, elu) and from the softplus
  // threshold (beta x = threshold).
  const MatD x = random_away(rng, 3, 4, 0.2, 2.5);
  const MatD pos = random(rng, 3, 4, 0.2, 3.0);
  const MatD wide = random_away(rng, 3, 4, 0.5, 4.0) * 6.0;  // both sides of threshold 5 with beta 2
  const std::vector<std::pair<const char*, std::pair<Fn, MatD>>> cases = {
      {"sqrt", {[](const std::vector<TensorD>& in) { return ag::sqrt(in[0]); }, pos}},
      {"log1p", {[](const std::vector<TensorD>& in) { return ag::log1p(in[0]); }, x.cwiseAbs() * 0.3}},
      {"expm1", {[](const std::vector<TensorD>& in) { return ag::expm1(in[0]); }, x}},
      {"softplus", {[](const std::vector<TensorD>& in) { return ag::softplus(in[0]); }, x}},
      {"softplus beta 2 threshold 5",
       {[](const std::vector<TensorD>& in) { return ag::softplus(in[0], 2.0, 5.0); }, wide}},
      {"gelu", {[](const std::vector<TensorD>& in) { return ag::gelu(in[0]); }, x}},
      {"gelu tanh", {[](const std::vector<TensorD>& in) { return ag::gelu(in[0], "tanh"); }, x}},
      {"leaky_relu", {[](const std::vector<TensorD>& in) { return ag::leaky_relu(in[0]); }, x}},
      {"leaky_relu 0.2", {[](const std::vector<TensorD>& in) { return ag::leaky_relu(in[0], 0.2); }, x}},
      {"elu", {[](const std::vector<TensorD>& in) { return ag::elu(in[0]); }, x}},
      {"elu alpha 0.5", {[](const std::vector<TensorD>& in) { return ag::elu(in[0], 0.5); }, x}},
  };
  for (const auto& [name, c] : cases) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(gradcheck_ok(c.first, {param(c.second)}));
  }
  EXPECT_THROW(ag::softplus(param(x), 0.0), ag::ValueError);
  EXPECT_THROW(ag::gelu(param(x), "erf"), ag::ValueError);
  // The kinks take PyTorch's side: leaky_relu and elu use the negative branch at 0.
  TensorD z = param(MatD::Zero(1, 2));
  ag::sum(ag::leaky_relu(z, 0.25)).backward();
  EXPECT_TRUE(mat_eq(z.grad(), MatD::Constant(1, 2, 0.25)));
}

}  // namespace
