// Returns and the actor-critic loss of docs/selfplay.md, Returns and losses on hand-computed episodes.
#include <gtest/gtest.h>

#include <cmath>

#include "autograd/autograd.h"
#include "selfplay/loss.h"

namespace {

using autograd::TensorD;
using Mat = autograd::Matrix<double>;

TEST(Returns, DiscountedWithinEachEpisode) {
  // Two episodes: [1, 0, 2] and [-1, 3].
  const std::vector<double> r{1, 0, 2, -1, 3};
  const auto g = selfplay::discounted_returns(r, {0, 3, 5}, 0.5);
  ASSERT_EQ(g.size(), 5u);
  EXPECT_DOUBLE_EQ(g[2], 2.0);
  EXPECT_DOUBLE_EQ(g[1], 0.0 + 0.5 * 2.0);
  EXPECT_DOUBLE_EQ(g[0], 1.0 + 0.5 * 1.0);
  EXPECT_DOUBLE_EQ(g[4], 3.0);
  EXPECT_DOUBLE_EQ(g[3], -1.0 + 0.5 * 3.0);  // does not leak into the first episode
}

TEST(Returns, GammaOneIsRewardToGo) {
  const auto g = selfplay::discounted_returns({0, 0, 0, 0.7}, {0, 4}, 1.0);
  for (double v : g) EXPECT_DOUBLE_EQ(v, 0.7);
}

TEST(Returns, RejectsInconsistentStarts) {
  EXPECT_THROW(selfplay::discounted_returns({1, 2}, {0, 1}, 0.9), selfplay::Error);
  EXPECT_THROW(selfplay::discounted_returns({1, 2}, {1, 2}, 0.9), selfplay::Error);
  EXPECT_THROW(selfplay::discounted_returns({1, 2}, {0, 2, 1, 2}, 0.9), selfplay::Error);
}

// Hand computation of the loss for 3 steps, 2 actions.
struct Hand {
  Mat logits{{0.2, -0.4}, {1.0, 0.5}, {-0.3, 0.3}};
  Mat values{{0.1}, {-0.5}, {2.0}};
  std::vector<int> actions{1, 0, 1};
  std::vector<double> returns{0.5, 0.2, -1.0};

  double logp(int i) const {
    const double a = logits(i, 0), b = logits(i, 1);
    const double m = std::max(a, b);
    const double lse = m + std::log(std::exp(a - m) + std::exp(b - m));
    return logits(i, actions[static_cast<std::size_t>(i)]) - lse;
  }
  double entropy(int i) const {
    const double a = logits(i, 0), b = logits(i, 1);
    const double pa = std::exp(a) / (std::exp(a) + std::exp(b)), pb = 1 - pa;
    return -(pa * std::log(pa) + pb * std::log(pb));
  }
  static double smooth_l1(double d) { return std::abs(d) < 1 ? 0.5 * d * d : std::abs(d) - 0.5; }
};

TEST(ActorCriticLoss, MatchesHandComputation) {
  Hand h;
  selfplay::LossOptions o;
  o.critic_lambda = 0.3;
  o.entropy_beta = 0.05;
  o.batch_size = 2;
  TensorD logits = TensorD::leaf(h.logits, true);
  TensorD values = TensorD::leaf(h.values, true);
  const auto loss = selfplay::actor_critic_loss(logits, values, h.actions, h.returns, o);
  double actor = 0, critic = 0, ent = 0;
  for (int i = 0; i < 3; ++i) {
    const double adv = h.returns[static_cast<std::size_t>(i)] - h.values(i, 0);
    actor += -h.logp(i) * adv;
    critic += Hand::smooth_l1(h.values(i, 0) - h.returns[static_cast<std::size_t>(i)]);
    ent += h.entropy(i);
  }
  EXPECT_NEAR(loss.actor, actor / 2, 1e-12);
  EXPECT_NEAR(loss.critic, critic / 2, 1e-12);
  EXPECT_NEAR(loss.entropy, ent / 3, 1e-12);
  EXPECT_NEAR(loss.total.item(), (actor + 0.3 * critic - 0.05 * ent) / 2, 1e-12);

  // The baseline is detached: d total / d V comes from the critic alone.
  loss.total.backward();
  for (int i = 0; i < 3; ++i) {
    const double d = h.values(i, 0) - h.returns[static_cast<std::size_t>(i)];
    const double dl = std::abs(d) < 1 ? d : (d > 0 ? 1 : -1);
    EXPECT_NEAR(values.grad()(i, 0), 0.3 * dl / 2, 1e-12) << "step " << i;
  }
}

TEST(ActorCriticLoss, MseCriticAndBatchNormalisedAdvantage) {
  Hand h;
  selfplay::LossOptions o;
  o.critic = selfplay::CriticLoss::Mse;
  o.normalize_advantage = selfplay::AdvantageNorm::Batch;
  o.critic_lambda = 1.0;
  const auto loss =
      selfplay::actor_critic_loss(TensorD::constant(h.logits), TensorD::constant(h.values), h.actions, h.returns, o);
  std::vector<double> adv(3);
  double mean = 0;
  for (int i = 0; i < 3; ++i)
    mean += (adv[static_cast<std::size_t>(i)] = h.returns[static_cast<std::size_t>(i)] - h.values(i, 0)) / 3;
  double var = 0;
  for (double a : adv) var += (a - mean) * (a - mean) / 3;
  double actor = 0, critic = 0;
  for (int i = 0; i < 3; ++i) {
    actor += -h.logp(i) * (adv[static_cast<std::size_t>(i)] - mean) / (std::sqrt(var) + 1e-8);
    critic += std::pow(h.values(i, 0) - h.returns[static_cast<std::size_t>(i)], 2);
  }
  EXPECT_NEAR(loss.actor, actor, 1e-12);
  EXPECT_NEAR(loss.critic, critic, 1e-12);
  EXPECT_NEAR(loss.total.item(), actor + critic, 1e-12);
}

TEST(ActorCriticLoss, GradcheckThroughLogits) {
  Hand h;
  selfplay::LossOptions o;
  o.entropy_beta = 0.1;
  const TensorD values = TensorD::constant(h.values);
  const bool ok = autograd::gradcheck(
      [&](const std::vector<TensorD>& in) {
        return selfplay::actor_critic_loss(in[0], values, h.actions, h.returns, o).total;
      },
      {TensorD::leaf(h.logits, true)});
  EXPECT_TRUE(ok);
}

TEST(ActorCriticLoss, RejectsMismatchedSizes) {
  Hand h;
  EXPECT_THROW(
      selfplay::actor_critic_loss(TensorD::constant(h.logits), TensorD::constant(h.values), {0, 1}, h.returns, {}),
      selfplay::Error);
}

}  // namespace
