// Holding a variable number of layers: nn::ModuleList, std::vector of
// modules (modules are movable, Note [moving modules] in nn/module.cpp), and
// a vector of user modules whose members are registered children. Each
// trains, names its parameters as PyTorch does, and saves and loads.

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <utility>
#include <vector>

#include "nn/nn.h"
#include "nn_test_util.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;

// A toy regression: y = sin(x0) + x1 x2 on seeded inputs.
struct Data {
  MatD x, y;
};

Data make_data(std::mt19937_64& rng) {
  Data d{MatD(64, 3), MatD(64, 1)};
  for (Eigen::Index i = 0; i < d.x.size(); ++i) d.x.data()[i] = 2.0 * nn::init::uniform01(rng) - 1.0;
  for (Eigen::Index i = 0; i < 64; ++i) d.y(i, 0) = std::sin(d.x(i, 0)) + d.x(i, 1) * d.x(i, 2);
  return d;
}

// Trains `forward` with Adam for `steps` steps; returns (first loss, last loss).
template <class Forward>
std::pair<double, double> train(nn::ModuleD& net, Forward forward, const Data& d, int steps) {
  nn::optim::AdamD adam(net.named_parameters(), nn::optim::AdamOptions().lr(1e-2));
  double first = 0, last = 0;
  for (int s = 0; s < steps; ++s) {
    const TensorD loss = nn::functional::mse_loss(forward(TensorD::constant(d.x)), TensorD::constant(d.y));
    if (s == 0) first = loss.item();
    last = loss.item();
    adam.zero_grad();
    loss.backward();
    adam.step();
  }
  return {first, last};
}

TEST(ModuleList, ConfigurableDepthTrainsNamesAndSavesLikePyTorch) {
  for (const int depth : {1, 3}) {
    SCOPED_TRACE("depth " + std::to_string(depth));
    std::mt19937_64 rng(1);
    const Data d = make_data(rng);
    struct Net : nn::ModuleD {
      nn::ModuleListD layers;
      Net(int depth, std::mt19937_64& rng) {
        register_module("layers", layers);
        int in = 3;
        for (int i = 0; i < depth; ++i) {
          layers.emplace_back<nn::LinearD>(in, 16, rng);
          in = 16;
        }
        layers.emplace_back<nn::LinearD>(in, 1, rng);  // grows after registration
      }
      TensorD forward(TensorD h) const {
        for (std::size_t i = 0; i + 1 < layers.size(); ++i) h = autograd::tanh(layers.at<nn::LinearD>(i).forward(h));
        return layers.at<nn::LinearD>(layers.size() - 1).forward(h);
      }
    } net(depth, rng);
    ASSERT_EQ(net.layers.size(), static_cast<std::size_t>(depth + 1));
    const auto names = net.named_parameters();
    ASSERT_EQ(names.size(), 2u * (depth + 1));
    EXPECT_EQ(names[0].first, "layers.0.weight");
    EXPECT_EQ(names.back().first, "layers." + std::to_string(depth) + ".bias");
    const auto [first, last] = train(
        net, [&net](const TensorD& x) { return net.forward(x); }, d, 200);
    EXPECT_LT(last, 0.5 * first);

    nn_test::TempDir dir;
    nn::save_weights(net, dir.file("net.safetensors"));
    std::mt19937_64 other(99);
    Net copy(depth, other);
    EXPECT_NE(copy.parameter("layers.0.weight").value(), net.parameter("layers.0.weight").value());
    nn::load_weights(copy, dir.file("net.safetensors"));
    for (const auto& [name, p] : net.named_parameters()) EXPECT_EQ(copy.parameter(name).value(), p.value()) << name;
    const TensorD x = TensorD::constant(d.x);
    EXPECT_EQ(copy.forward(x).value(), net.forward(x).value());
  }
  nn::ModuleListD empty;
  EXPECT_THROW(empty[0], nn::Error);
  EXPECT_THROW(empty.push_back(std::unique_ptr<nn::LinearD>()), nn::Error);
  empty.emplace_back<nn::TanhD>();
  EXPECT_THROW(empty.at<nn::LinearD>(0), nn::Error);
}

TEST(MovableModules, VectorOfLinearTrains) {
  std::mt19937_64 rng(2);
  const Data d = make_data(rng);
  std::vector<nn::LinearD> layers;  // grows: every element is moved on reallocation
  layers.emplace_back(3, 16, rng);
  layers.emplace_back(16, 16, rng);
  layers.emplace_back(16, 1, rng);
  struct Net : nn::ModuleD {
    std::vector<nn::LinearD>& layers;
    explicit Net(std::vector<nn::LinearD>& l) : layers(l) {
      for (std::size_t i = 0; i < layers.size(); ++i) register_module(std::to_string(i), layers[i]);
    }
  } net(layers);
  auto forward = [&layers](TensorD h) {
    for (std::size_t i = 0; i + 1 < layers.size(); ++i) h = autograd::relu(layers[i].forward(h));
    return layers.back().forward(h);
  };
  const auto [first, last] = train(net, forward, d, 200);
  EXPECT_LT(last, 0.5 * first);
  EXPECT_EQ(net.named_parameters()[2].first, "1.weight");
  // A moved module keeps its tensors (an optimizer built before still updates them).
  const TensorD w = layers[0].weight();
  nn::LinearD moved(std::move(layers[0]));
  EXPECT_EQ(moved.weight().impl(), w.impl());
  EXPECT_TRUE(layers[0].named_parameters().empty());
}

// A user module whose children are members registered by reference.
struct Block : nn::ModuleD {
  nn::LinearD fc1, fc2;
  Block(int width, std::mt19937_64& rng) : fc1(width, width, rng), fc2(width, width, rng) {
    register_module("fc1", fc1);
    register_module("fc2", fc2);
  }
  TensorD forward(const TensorD& x) const { return autograd::add(x, fc2.forward(autograd::tanh(fc1.forward(x)))); }
};

TEST(MovableModules, VectorOfUserModulesFollowsItsMembers) {
  std::mt19937_64 rng(3);
  const Data d = make_data(rng);
  struct Net : nn::ModuleD {
    nn::LinearD in, out;
    std::vector<Block> blocks;
    Net(int depth, std::mt19937_64& rng) : in(3, 8, rng), out(8, 1, rng) {
      for (int i = 0; i < depth; ++i) blocks.emplace_back(8, rng);  // reallocates: Blocks move
      register_module("in", in);
      for (std::size_t i = 0; i < blocks.size(); ++i) register_module("block" + std::to_string(i), blocks[i]);
      register_module("out", out);
    }
    TensorD forward(const TensorD& x) const {
      TensorD h = in.forward(x);
      for (const Block& b : blocks) h = b.forward(h);
      return out.forward(h);
    }
  } net(5, rng);
  // Every registered child is the moved Block's own member, not a dangling one.
  for (const Block& b : net.blocks) {
    ASSERT_EQ(b.children().size(), 2u);
    EXPECT_EQ(b.children()[0].second, &b.fc1);
    EXPECT_EQ(b.children()[1].second, &b.fc2);
  }
  EXPECT_EQ(net.named_parameters().size(), 4u + 5u * 4u);
  EXPECT_EQ(&net.parameter("block4.fc2.bias"), &net.blocks[4].fc2.bias());
  const auto [first, last] = train(
      net, [&net](const TensorD& x) { return net.forward(x); }, d, 200);
  EXPECT_LT(last, 0.5 * first);

  nn_test::TempDir dir;
  nn::save_weights(net, dir.file("blocks.safetensors"));
  std::mt19937_64 other(7);
  Net copy(5, other);
  nn::load_weights(copy, dir.file("blocks.safetensors"));
  const TensorD x = TensorD::constant(d.x);
  EXPECT_EQ(copy.forward(x).value(), net.forward(x).value());

  // Moving a whole Sequential keeps its heap-owned children.
  nn::SequentialD seq;
  seq.emplace_back<nn::LinearD>(3, 2, rng);
  seq.emplace_back<nn::TanhD>();
  const MatD before = seq.forward(x).value();
  nn::SequentialD moved(std::move(seq));
  EXPECT_EQ(moved.forward(x).value(), before);
  EXPECT_EQ(moved.named_parameters().size(), 2u);
}

}  // namespace
