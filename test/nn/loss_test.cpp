// The classification and robust losses of nn/functional.h (cross_entropy,
// nll_loss, binary_cross_entropy, binary_cross_entropy_with_logits,
// huber_loss): full-Jacobian gradient checks, and the values and gradients of
// PyTorch 1.13 (the class_losses, class_losses_ignore_index, binary_losses and huber_loss cases of
// test/data/reference/torch_golden.json) in double and in float.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn::functional::CrossEntropyOptions;
using nn::functional::NLLLossOptions;
using nn::functional::Reduction;
using nn_test::col;
using nn_test::golden_case;
using nn_test::golden_tol;
using nn_test::json;
using nn_test::mat;
using nn_test::near;
using nn_test::near_scalar;
using nn_test::row;

MatD uniform_matrix(std::mt19937_64& rng, Eigen::Index r, Eigen::Index c, double lo = -1.0, double hi = 1.0) {
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = lo + (hi - lo) * nn::init::uniform01(rng);
  return m;
}

TensorD loss_leaf(const MatD& m) { return TensorD::leaf(m, true); }

const Reduction kReductions[] = {Reduction::None, Reduction::Mean, Reduction::Sum};

std::string name_of(Reduction r) { return r == Reduction::None ? "none" : r == Reduction::Mean ? "mean" : "sum"; }

// --- gradient checks ------------------------------------------------------------

TEST(LossGradcheck, CrossEntropyEveryOption) {
  std::mt19937_64 rng(11);
  const MatD x = uniform_matrix(rng, 5, 4, -2.0, 2.0);
  const std::vector<int> target{0, 3, 1, 1, 2};
  for (const Reduction r : kReductions) {
    for (const bool weighted : {false, true}) {
      for (const double s : {0.0, 0.2, 1.0}) {
        SCOPED_TRACE(name_of(r) + (weighted ? " weighted" : "") + " smoothing " + std::to_string(s));
        CrossEntropyOptions o = CrossEntropyOptions().reduction(r).label_smoothing(s);
        if (weighted) o.weight({0.5, 2.0, 1.0, 0.25});
        const auto res = autograd::gradcheck(
            [&](const std::vector<TensorD>& in) { return nn::functional::cross_entropy(in[0], target, o); },
            {loss_leaf(x)});
        EXPECT_TRUE(res) << res.report;
      }
    }
  }
}

TEST(LossGradcheck, NllLoss) {
  std::mt19937_64 rng(12);
  const MatD x = uniform_matrix(rng, 4, 3);
  const std::vector<int> target{2, 0, 2, 1};
  for (const Reduction r : kReductions) {
    for (const bool weighted : {false, true}) {
      SCOPED_TRACE(name_of(r) + (weighted ? " weighted" : ""));
      NLLLossOptions o = NLLLossOptions().reduction(r);
      if (weighted) o.weight({3.0, 0.5, 1.5});
      const auto res = autograd::gradcheck(
          [&](const std::vector<TensorD>& in) { return nn::functional::nll_loss(in[0], target, o); }, {loss_leaf(x)});
      EXPECT_TRUE(res) << res.report;
    }
  }
}

TEST(LossGradcheck, IgnoreIndexRows) {
  std::mt19937_64 rng(17);
  const MatD x = uniform_matrix(rng, 5, 4, -2.0, 2.0);
  const std::vector<int> target{0, -100, 1, -100, 2};
  for (const Reduction r : kReductions) {
    SCOPED_TRACE(name_of(r));
    const CrossEntropyOptions o = CrossEntropyOptions().reduction(r).label_smoothing(0.2).weight({0.5, 2.0, 1.0, 0.25});
    const auto ce = autograd::gradcheck(
        [&](const std::vector<TensorD>& in) { return nn::functional::cross_entropy(in[0], target, o); },
        {loss_leaf(x)});
    EXPECT_TRUE(ce) << ce.report;
    const NLLLossOptions no = NLLLossOptions().reduction(r).weight({3.0, 0.5, 1.5, 1.0}).ignore_index(1);
    const std::vector<int> target_1{0, 1, 1, 3, 2};
    const auto nll = autograd::gradcheck(
        [&](const std::vector<TensorD>& in) { return nn::functional::nll_loss(in[0], target_1, no); }, {loss_leaf(x)});
    EXPECT_TRUE(nll) << nll.report;
  }
}

TEST(LossGradcheck, BinaryCrossEntropyInputAndTarget) {
  std::mt19937_64 rng(13);
  const MatD p = uniform_matrix(rng, 4, 3, 0.05, 0.95);
  const MatD t = uniform_matrix(rng, 4, 3, 0.0, 1.0);
  const TensorD w = TensorD::constant(uniform_matrix(rng, 1, 3, 0.5, 2.0));
  for (const Reduction r : kReductions) {
    for (const bool weighted : {false, true}) {
      SCOPED_TRACE(name_of(r) + (weighted ? " weighted" : ""));
      const auto res = autograd::gradcheck(
          [&](const std::vector<TensorD>& in) {
            return nn::functional::binary_cross_entropy(in[0], in[1], r, weighted ? w : TensorD());
          },
          {loss_leaf(p), loss_leaf(t)});
      EXPECT_TRUE(res) << res.report;
    }
  }
}

TEST(LossGradcheck, BinaryCrossEntropyWithLogitsInputAndTarget) {
  std::mt19937_64 rng(14);
  const MatD x = uniform_matrix(rng, 4, 3, -6.0, 6.0);
  const MatD t = uniform_matrix(rng, 4, 3, 0.0, 1.0);
  const TensorD w = TensorD::constant(uniform_matrix(rng, 4, 1, 0.5, 2.0));   // per sample
  const TensorD pw = TensorD::constant(uniform_matrix(rng, 1, 3, 0.5, 3.0));  // per class
  for (const Reduction r : kReductions) {
    for (const bool weighted : {false, true}) {
      SCOPED_TRACE(name_of(r) + (weighted ? " weighted" : ""));
      const auto res = autograd::gradcheck(
          [&](const std::vector<TensorD>& in) {
            return weighted ? nn::functional::binary_cross_entropy_with_logits(in[0], in[1], r, w, pw)
                            : nn::functional::binary_cross_entropy_with_logits(in[0], in[1], r);
          },
          {loss_leaf(x), loss_leaf(t)});
      EXPECT_TRUE(res) << res.report;
    }
  }
}

TEST(LossGradcheck, HuberInputAndTarget) {
  std::mt19937_64 rng(15);
  // Differences kept away from the kinks at |d| = delta.
  const MatD a = uniform_matrix(rng, 3, 4, -2.0, 2.0);
  MatD b = a;
  const double delta = 0.8;
  for (Eigen::Index i = 0; i < b.size(); ++i) {
    const double d = (i % 2 == 0 ? 0.5 : 1.5) * delta * (i % 3 == 0 ? -1.0 : 1.0);
    b.data()[i] = a.data()[i] - d;
  }
  for (const Reduction r : kReductions) {
    SCOPED_TRACE(name_of(r));
    const auto res = autograd::gradcheck(
        [&](const std::vector<TensorD>& in) { return nn::functional::huber_loss(in[0], in[1], r, delta); },
        {loss_leaf(a), loss_leaf(b)});
    EXPECT_TRUE(res) << res.report;
  }
}

// --- semantics ------------------------------------------------------------------

TEST(Losses, CrossEntropyIsNllOfLogSoftmax) {
  std::mt19937_64 rng(16);
  const TensorD x = TensorD::constant(uniform_matrix(rng, 6, 5, -3.0, 3.0));
  const std::vector<int> target{4, 0, 1, 1, 3, 2};
  const std::vector<double> w{1.0, 2.0, 0.5, 3.0, 1.5};
  for (const Reduction r : kReductions) {
    const TensorD ce = nn::functional::cross_entropy(x, target, CrossEntropyOptions().weight(w).reduction(r));
    const TensorD nll =
        nn::functional::nll_loss(autograd::log_softmax(x), target, NLLLossOptions().weight(w).reduction(r));
    EXPECT_TRUE(near(ce.value(), nll.value(), 1e-14)) << name_of(r);
  }
  // Weighted mean: divided by the sum of the targets' weights, not by N.
  const TensorD sum =
      nn::functional::cross_entropy(x, target, CrossEntropyOptions().weight(w).reduction(Reduction::Sum));
  const TensorD mean = nn::functional::cross_entropy(x, target, CrossEntropyOptions().weight(w));
  EXPECT_NEAR(mean.item(), sum.item() / (1.5 + 1.0 + 2.0 + 2.0 + 3.0 + 0.5), 1e-14);
}

// An ignored row counts as if it were not in the batch: same loss (also the
// weighted, smoothed mean) and the same gradient for the kept rows, zero for
// the ignored ones.
TEST(Losses, IgnoredRowsAreAsIfRemoved) {
  std::mt19937_64 rng(18);
  const MatD x = uniform_matrix(rng, 6, 5, -3.0, 3.0);
  const std::vector<int> target{4, -100, 1, 3, -100, 2};
  const std::vector<int> kept_target{4, 1, 3, 2};
  const std::vector<Eigen::Index> kept_rows{0, 2, 3, 5};
  MatD kept(4, 5);
  for (std::size_t i = 0; i < kept_rows.size(); ++i) kept.row(static_cast<Eigen::Index>(i)) = x.row(kept_rows[i]);
  const std::vector<double> w{1.0, 2.0, 0.5, 3.0, 1.5};
  for (const Reduction r : {Reduction::Mean, Reduction::Sum}) {
    SCOPED_TRACE(name_of(r));
    const CrossEntropyOptions o = CrossEntropyOptions().weight(w).label_smoothing(0.3).reduction(r);
    TensorD all = loss_leaf(x);
    TensorD part = loss_leaf(kept);
    const TensorD la = nn::functional::cross_entropy(all, target, o);
    const TensorD lp = nn::functional::cross_entropy(part, kept_target, o);
    EXPECT_NEAR(la.item(), lp.item(), 1e-14);
    la.backward();
    lp.backward();
    for (std::size_t i = 0; i < kept_rows.size(); ++i) {
      EXPECT_TRUE(near(MatD(all.grad().row(kept_rows[i])), MatD(part.grad().row(static_cast<Eigen::Index>(i))), 1e-14));
    }
    EXPECT_EQ(all.grad().row(1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(all.grad().row(4).cwiseAbs().maxCoeff(), 0.0);
  }
  // None: the ignored rows' losses are 0; every row ignored: a NaN mean (PyTorch).
  const TensorD none =
      nn::functional::cross_entropy(TensorD::constant(x), target, CrossEntropyOptions().reduction(Reduction::None));
  EXPECT_EQ(none.value()(1, 0), 0.0);
  EXPECT_GT(none.value()(0, 0), 0.0);
  const std::vector<int> nothing(6, -100);
  EXPECT_TRUE(std::isnan(nn::functional::cross_entropy(TensorD::constant(x), nothing).item()));
  EXPECT_TRUE(std::isnan(nn::functional::nll_loss(TensorD::constant(x), nothing).item()));
  EXPECT_EQ(nn::functional::nll_loss(TensorD::constant(x), nothing, NLLLossOptions().reduction(Reduction::Sum)).item(),
            0.0);
}

TEST(Losses, BinaryCrossEntropyWithLogitsIsStableForLargeLogits) {
  const TensorD x = TensorD::constant(MatD{{-1000.0, 1000.0, 0.0}});
  const TensorD t = TensorD::constant(MatD{{0.0, 1.0, 1.0}});
  const TensorD l = nn::functional::binary_cross_entropy_with_logits(x, t, Reduction::None);
  EXPECT_EQ(l.value()(0, 0), 0.0);
  EXPECT_EQ(l.value()(0, 1), 0.0);
  EXPECT_NEAR(l.value()(0, 2), std::log(2.0), 1e-15);
  // The probability form clamps its logs at -100 (PyTorch), so p = 0 is finite.
  const TensorD p = TensorD::constant(MatD{{0.0, 1.0}});
  const TensorD bad = TensorD::constant(MatD{{1.0, 0.0}});
  const TensorD b = nn::functional::binary_cross_entropy(p, bad, Reduction::None);
  EXPECT_EQ(b.value()(0, 0), 100.0);
  EXPECT_EQ(b.value()(0, 1), 100.0);
}

TEST(Losses, ArgumentErrors) {
  const TensorD x = TensorD::constant(MatD::Zero(2, 3));
  EXPECT_THROW(nn::functional::cross_entropy(x, {0}), nn::Error);
  EXPECT_THROW(nn::functional::cross_entropy(x, {0, 3}), nn::Error);
  EXPECT_THROW(nn::functional::cross_entropy(x, {0, -1}), nn::Error);
  EXPECT_THROW(nn::functional::cross_entropy(x, {0, 1}, CrossEntropyOptions().weight({1.0, 2.0})), nn::Error);
  EXPECT_THROW(nn::functional::cross_entropy(x, {0, 1}, CrossEntropyOptions().label_smoothing(1.5)), nn::Error);
  EXPECT_THROW(nn::functional::nll_loss(x, {0, 7}), nn::Error);
  try {
    nn::functional::cross_entropy(x, {0, 3});
    FAIL() << "no error";
  } catch (const nn::Error& e) {
    EXPECT_STREQ(e.what(), "cross_entropy: target 3 of row 1 is outside [0, 3) and is not ignore_index (-100)");
  }
  // -100 is only ignored while it is the ignore_index.
  EXPECT_NO_THROW(nn::functional::cross_entropy(x, {0, -100}));
  EXPECT_THROW(nn::functional::cross_entropy(x, {0, -100}, CrossEntropyOptions().ignore_index(1)), nn::Error);
  EXPECT_THROW(nn::functional::nll_loss(x, {0, -100}, NLLLossOptions().ignore_index(-1)), nn::Error);
  const TensorD p = TensorD::constant(MatD::Constant(2, 3, 1.5));
  EXPECT_THROW(nn::functional::binary_cross_entropy(p, x), nn::Error);
  EXPECT_THROW(
      nn::functional::binary_cross_entropy_with_logits(x, x, Reduction::Mean, TensorD::constant(MatD::Ones(1, 2))),
      nn::Error);
  EXPECT_THROW(nn::functional::huber_loss(x, x, Reduction::Mean, 0.0), nn::Error);
  EXPECT_THROW(nn::functional::huber_loss(x, TensorD::constant(MatD::Zero(3, 2))), nn::Error);
}

// --- PyTorch golden values ----------------------------------------------------------

template <typename T>
class LossGolden : public ::testing::Test {
 protected:
  static constexpr double tol = golden_tol<T>();
};
using Precisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(LossGolden, Precisions);

template <typename T>
autograd::BasicTensor<T> backward_of(const autograd::BasicTensor<T>& loss, Reduction r, const autograd::Matrix<T>& up) {
  if (r == Reduction::None) {
    loss.backward(up);
  } else {
    loss.backward();
  }
  return loss;
}

TYPED_TEST(LossGolden, ClassLosses) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const json& c = golden_case("class_losses");
  const std::vector<int> target = c["target"].get<std::vector<int>>();
  const std::vector<double> w = c["weight"].get<std::vector<double>>();
  const double s = c["label_smoothing"].get<double>();
  const autograd::Matrix<T> up = col<T>(c["upstream"]);
  ASSERT_EQ(c["results"].size(), 6u);
  for (const auto& [name, by_reduction] : c["results"].items()) {
    for (const Reduction r : kReductions) {
      SCOPED_TRACE(name + " " + name_of(r));
      const json& expected = by_reduction.at(name_of(r));
      Tensor x = Tensor::leaf(mat<T>(c["logits"]), true);
      Tensor loss;
      if (name.rfind("cross_entropy", 0) == 0) {
        CrossEntropyOptions o = CrossEntropyOptions().reduction(r);
        if (name.find("weighted") != std::string::npos) o.weight(w);
        if (name.find("smoothed") != std::string::npos) o.label_smoothing(s);
        loss = nn::functional::cross_entropy(x, target, o);
      } else {
        NLLLossOptions o = NLLLossOptions().reduction(r);
        if (name.find("weighted") != std::string::npos) o.weight(w);
        loss = nn::functional::nll_loss(x, target, o);
      }
      if (r == Reduction::None) {
        EXPECT_TRUE(near(loss.value(), col<double>(expected["loss"]), TestFixture::tol));
      } else {
        EXPECT_TRUE(near_scalar(loss.item(), expected["loss"].get<double>(), TestFixture::tol));
      }
      backward_of(loss, r, up);
      EXPECT_TRUE(near(x.grad(), mat<double>(expected["grad_input"]), TestFixture::tol));
    }
  }
}

TYPED_TEST(LossGolden, ClassLossesIgnoreIndex) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const json& c = golden_case("class_losses_ignore_index");
  const std::vector<double> w = c["weight"].get<std::vector<double>>();
  const double s = c["label_smoothing"].get<double>();
  const int ignore_class = c["ignore_class"].get<int>();
  const autograd::Matrix<T> up = col<T>(c["upstream"]);
  ASSERT_EQ(c["results"].size(), 6u);
  for (const auto& [name, by_reduction] : c["results"].items()) {
    const bool ignores_class = name.find("ignore_class") != std::string::npos;
    const bool weighted = name.find("weighted") != std::string::npos;
    const std::vector<int> target = c[ignores_class ? "target_ignore_class" : "target"].get<std::vector<int>>();
    for (const Reduction r : kReductions) {
      SCOPED_TRACE(name + " " + name_of(r));
      const json& expected = by_reduction.at(name_of(r));
      Tensor x = Tensor::leaf(mat<T>(c["logits"]), true);
      Tensor loss;
      if (name.rfind("cross_entropy", 0) == 0) {
        CrossEntropyOptions o = CrossEntropyOptions().reduction(r);
        if (weighted) o.weight(w);
        if (name.find("smoothed") != std::string::npos) o.label_smoothing(s);
        if (ignores_class) o.ignore_index(ignore_class);
        loss = nn::functional::cross_entropy(x, target, o);
      } else {
        NLLLossOptions o = NLLLossOptions().reduction(r);
        if (weighted) o.weight(w);
        if (ignores_class) o.ignore_index(ignore_class);
        loss = nn::functional::nll_loss(x, target, o);
      }
      if (r == Reduction::None) {
        EXPECT_TRUE(near(loss.value(), col<double>(expected["loss"]), TestFixture::tol));
      } else {
        EXPECT_TRUE(near_scalar(loss.item(), expected["loss"].get<double>(), TestFixture::tol));
      }
      backward_of(loss, r, up);
      EXPECT_TRUE(near(x.grad(), mat<double>(expected["grad_input"]), TestFixture::tol));
    }
  }
}

TYPED_TEST(LossGolden, BinaryLosses) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const json& c = golden_case("binary_losses");
  const Tensor w = Tensor::constant(mat<T>(c["weight"]));
  const Tensor pw = Tensor::constant(mat<T>(c["pos_weight"]));
  const autograd::Matrix<T> up = mat<T>(c["upstream"]);
  ASSERT_EQ(c["results"].size(), 4u);
  for (const auto& [name, by_reduction] : c["results"].items()) {
    const bool logits = name.find("with_logits") != std::string::npos;
    const bool weighted = name.find("weighted") != std::string::npos;
    for (const Reduction r : kReductions) {
      SCOPED_TRACE(name + " " + name_of(r));
      const json& expected = by_reduction.at(name_of(r));
      Tensor x = Tensor::leaf(mat<T>(c[logits ? "logits" : "probs"]), true);
      Tensor t = Tensor::leaf(mat<T>(c["target"]), true);
      Tensor loss = logits ? nn::functional::binary_cross_entropy_with_logits(x, t, r, weighted ? w : Tensor(),
                                                                              weighted ? pw : Tensor())
                           : nn::functional::binary_cross_entropy(x, t, r, weighted ? w : Tensor());
      if (r == Reduction::None) {
        EXPECT_TRUE(near(loss.value(), mat<double>(expected["loss"]), TestFixture::tol));
      } else {
        EXPECT_TRUE(near_scalar(loss.item(), expected["loss"].get<double>(), TestFixture::tol));
      }
      backward_of(loss, r, up);
      EXPECT_TRUE(near(x.grad(), mat<double>(expected["grad_input"]), TestFixture::tol));
      EXPECT_TRUE(near(t.grad(), mat<double>(expected["grad_target"]), TestFixture::tol));
    }
  }
}

TYPED_TEST(LossGolden, HuberLoss) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const json& c = golden_case("huber_loss");
  const autograd::Matrix<T> up = mat<T>(c["upstream"]);
  for (const Reduction r : kReductions) {
    SCOPED_TRACE(name_of(r));
    const json& expected = c["results"].at(name_of(r));
    Tensor x = Tensor::leaf(mat<T>(c["input"]), true);
    Tensor t = Tensor::leaf(mat<T>(c["target"]), true);
    Tensor loss = nn::functional::huber_loss(x, t, r, c["delta"].get<double>());
    if (r == Reduction::None) {
      EXPECT_TRUE(near(loss.value(), mat<double>(expected["loss"]), TestFixture::tol));
    } else {
      EXPECT_TRUE(near_scalar(loss.item(), expected["loss"].get<double>(), TestFixture::tol));
    }
    backward_of(loss, r, up);
    EXPECT_TRUE(near(x.grad(), mat<double>(expected["grad_input"]), TestFixture::tol));
    EXPECT_TRUE(near(t.grad(), mat<double>(expected["grad_target"]), TestFixture::tol));
  }
}

}  // namespace
