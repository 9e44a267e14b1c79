// nn/nn.h alone is enough for the example of docs/nn.md: this file includes
// nothing else of ours and runs that example (with data of its own).

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "nn/nn.h"

namespace {

struct ActorCritic : nn::ModuleD {
  ActorCritic(int in, int features, int actions, std::mt19937_64& rng)
      : shared(in, features, rng), actor(features, actions, rng), critic(features, 1, rng) {
    register_module("shared", shared);
    register_module("actor", actor);
    register_module("critic", critic);
  }
  nn::LinearD shared, actor, critic;
};

TEST(NnHeader, TheDocsExampleNeedsOnlyNnH) {
  std::mt19937_64 rng(42);
  ActorCritic net(12, 16, 3, rng);
  nn::optim::AdamD adam(net.named_parameters(), nn::optim::AdamOptions().lr(1e-3));

  const autograd::Matrix<double> observations = autograd::Matrix<double>::Constant(4, 12, 0.25);
  const autograd::TensorD advantage = autograd::TensorD::constant(autograd::Matrix<double>::Constant(4, 1, 0.5));
  const autograd::TensorD returns = autograd::TensorD::constant(autograd::Matrix<double>::Constant(4, 1, 1.0));

  autograd::TensorD x = autograd::TensorD::constant(observations);
  autograd::TensorD h = autograd::relu(net.shared.forward(x));
  nn::CategoricalD pi(net.actor.forward(h));
  std::vector<int> a = pi.sample(rng);
  autograd::TensorD v = net.critic.forward(h);
  autograd::TensorD loss = autograd::add(autograd::neg(autograd::sum(autograd::mul(pi.log_prob(a), advantage))),
                                         nn::functional::smooth_l1_loss(v, returns, nn::functional::Reduction::Sum));
  adam.zero_grad();
  loss.backward();
  const double norm = nn::optim::clip_grad_norm_(net.parameters(), 0.5);
  adam.step();
  EXPECT_GT(norm, 0.0);
  EXPECT_EQ(a.size(), 4u);
  // gradcheck and the allocator call come with nn/nn.h too.
  EXPECT_TRUE(autograd::gradcheck([](const std::vector<autograd::TensorD>& in) { return autograd::tanh(in[0]); },
                                  {autograd::TensorD::leaf(autograd::Matrix<double>::Constant(1, 2, 0.3), true)}));
  EXPECT_STRNE(autograd::to_string(autograd::AllocatorTuning::Applied), "");
}

}  // namespace
