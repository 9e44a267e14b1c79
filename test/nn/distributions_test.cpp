// nn::Categorical: sampling frequencies and determinism, masked categories,
// argument checks, float/double agreement.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;

TEST(Categorical, SampleFrequenciesMatchProbabilities) {
  // 40 000 rows with the same logits, sampled once each.
  const Eigen::Index n = 40000;
  MatD logits(n, 4);
  const Eigen::RowVector4d p(0.1, 0.2, 0.3, 0.4);
  for (Eigen::Index i = 0; i < n; ++i) logits.row(i) = p.array().log().matrix() + Eigen::RowVector4d::Constant(1.7);
  nn::CategoricalD dist(TensorD::constant(logits));
  std::mt19937_64 rng(2024);
  const std::vector<int> a = dist.sample(rng);
  ASSERT_EQ(a.size(), static_cast<std::size_t>(n));
  std::vector<double> count(4, 0.0);
  for (int k : a) {
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 4);
    count[static_cast<std::size_t>(k)] += 1.0;
  }
  for (int k = 0; k < 4; ++k) {
    const double sd = std::sqrt(n * p[k] * (1 - p[k]));
    EXPECT_NEAR(count[static_cast<std::size_t>(k)], n * p[k], 5 * sd) << "category " << k;
  }
}

TEST(Categorical, SamplingIsDeterministicUnderASeed) {
  std::mt19937_64 gen(3);
  MatD logits(50, 6);
  for (Eigen::Index i = 0; i < logits.size(); ++i) logits.data()[i] = 4.0 * nn::init::uniform01(gen) - 2.0;
  nn::CategoricalD dist(TensorD::constant(logits));
  std::mt19937_64 a(9), b(9), c(10);
  const auto sa = dist.sample(a);
  EXPECT_EQ(sa, dist.sample(b));
  EXPECT_NE(sa, dist.sample(c));
  // One uniform per row: the generators stay in step.
  EXPECT_EQ(a(), b());
  // Any power-of-two URBG works, e.g. a 32-bit Mersenne twister.
  std::mt19937 d(1), e(1);
  EXPECT_EQ(dist.sample(d), dist.sample(e));
  // The float distribution draws the same actions from the same stream.
  nn::Categorical fdist(autograd::Tensor::constant(logits.cast<float>()));
  std::mt19937_64 f(9);
  const auto sf = fdist.sample(f);
  int differ = 0;
  for (std::size_t i = 0; i < sa.size(); ++i) differ += sa[i] != sf[i];
  EXPECT_LE(differ, 1);  // only a draw within float rounding of a boundary could differ
}

TEST(Categorical, MaskedCategoriesAreNeverSampled) {
  const double inf = std::numeric_limits<double>::infinity();
  MatD logits(3, 4);
  logits << -inf, 0.0, -inf, 0.0,  //
      5.0, -inf, -inf, -inf,       //
      -inf, -inf, -inf, -30.0;     // one finite logit: probability 1
  nn::CategoricalD dist(TensorD::constant(logits));
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 2000; ++trial) {
    const auto a = dist.sample(rng);
    EXPECT_TRUE(a[0] == 1 || a[0] == 3);
    EXPECT_EQ(a[1], 0);
    EXPECT_EQ(a[2], 3);
  }
  const TensorD ent = dist.entropy();
  EXPECT_NEAR(ent.value()(0, 0), std::log(2.0), 1e-15);
  EXPECT_EQ(ent.value()(1, 0), 0.0);
  EXPECT_EQ(ent.value()(2, 0), 0.0);
  EXPECT_EQ(dist.log_prob({3, 0, 3}).value()(2, 0), 0.0);
  EXPECT_EQ(dist.log_prob({0, 0, 3}).value()(0, 0), -inf);
}

TEST(Categorical, ProbsLogitsAndEntropyValues) {
  MatD logits(2, 3);
  logits << 1.0, 2.0, 3.0, 0.0, 0.0, 0.0;
  nn::CategoricalD dist(TensorD::constant(logits));
  const MatD p = dist.probs().value();
  EXPECT_NEAR(p.row(0).sum(), 1.0, 1e-15);
  const double z = std::exp(1.0) + std::exp(2.0) + std::exp(3.0);
  EXPECT_NEAR(p(0, 2), std::exp(3.0) / z, 1e-15);
  EXPECT_NEAR(dist.logits().value()(0, 0), 1.0 - std::log(z), 1e-15);
  EXPECT_NEAR(dist.entropy().value()(1, 0), std::log(3.0), 1e-15);  // uniform row
  EXPECT_EQ(dist.batch_size(), 2);
  EXPECT_EQ(dist.num_categories(), 3);
}

TEST(Categorical, RejectsBadArguments) {
  nn::CategoricalD dist(TensorD::constant(MatD::Zero(2, 3)));
  EXPECT_THROW((void)dist.log_prob({0}), nn::Error);
  EXPECT_THROW((void)dist.log_prob({0, 3}), nn::Error);
  EXPECT_THROW((void)dist.log_prob({-1, 0}), nn::Error);
  MatD bad = MatD::Zero(2, 3);
  bad(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(nn::CategoricalD{TensorD::constant(bad)}, nn::Error);
  bad(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(nn::CategoricalD{TensorD::constant(bad)}, nn::Error);
  EXPECT_THROW(nn::CategoricalD{TensorD::constant(MatD::Constant(1, 2, -std::numeric_limits<double>::infinity()))},
               nn::Error);
  EXPECT_THROW(nn::CategoricalD{TensorD::constant(MatD::Zero(2, 0))}, nn::Error);
  EXPECT_THROW(nn::CategoricalD{TensorD()}, nn::Error);
}

// Seeded "learns a tiny task": REINFORCE on a 3-armed bandit with Adam moves
// the policy onto the only rewarding arm.
TEST(Categorical, ReinforceLearnsABandit) {
  nn::ModuleD policy;
  TensorD& logits = policy.register_parameter("logits", TensorD::zeros(1, 3));
  nn::optim::AdamD adam(policy.named_parameters(), nn::optim::AdamOptions().lr(0.05));
  std::mt19937_64 rng(12);
  const std::vector<double> reward{0.0, 1.0, 0.2};
  for (int it = 0; it < 300; ++it) {
    nn::CategoricalD dist(logits);
    const std::vector<int> a = dist.sample(rng);
    const double r = reward[static_cast<std::size_t>(a[0])];
    adam.zero_grad();
    autograd::mul_scalar(autograd::sum(dist.log_prob(a)), -(r - 0.3)).backward();
    adam.step();
  }
  const double p1 = nn::CategoricalD(logits).probs().value()(0, 1);
  EXPECT_GT(p1, 0.9);
}

}  // namespace
