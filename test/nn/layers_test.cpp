// Dropout, LayerNorm, Embedding and ModuleDict: full-Jacobian gradient
// checks, PyTorch 1.13's values and gradients (the layer_norm_embedding case
// of test/data/reference/torch_golden.json) in double and in float, Dropout's
// mask statistics, scaling and train()/eval(), and the names and lookups of
// a ModuleDict.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn_test::golden_case;
using nn_test::golden_tol;
using nn_test::json;
using nn_test::mat;
using nn_test::near;
using nn_test::row;

MatD layers_uniform(std::mt19937_64& rng, Eigen::Index r, Eigen::Index c, double lo, double hi) {
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = lo + (hi - lo) * nn::init::uniform01(rng);
  return m;
}

TensorD layers_leaf(const MatD& m) { return TensorD::leaf(m, true); }

// --- Dropout ---------------------------------------------------------------------

TEST(Dropout, MaskStatisticsAndScaling) {
  for (const double p : {0.1, 0.5, 0.8}) {
    SCOPED_TRACE("p " + std::to_string(p));
    nn::DropoutD drop(p, std::uint64_t{7});
    const MatD x = MatD::Constant(200, 100, 3.0);
    const TensorD y = drop.forward(TensorD::constant(x));
    Eigen::Index kept = 0;
    for (Eigen::Index i = 0; i < y.value().size(); ++i) {
      const double v = y.value().data()[i];
      if (v != 0.0) {
        ++kept;
        EXPECT_EQ(v, 3.0 * (1.0 / (1.0 - p)));  // kept elements are scaled by 1 / (1 - p)
      }
    }
    // 20 000 Bernoulli(1 - p) draws: the kept share is within 5 standard deviations.
    const double n = 20000.0;
    const double share = static_cast<double>(kept) / n;
    EXPECT_NEAR(share, 1.0 - p, 5.0 * std::sqrt(p * (1.0 - p) / n));
    // The expectation is kept: the mean of y is close to the mean of x.
    EXPECT_NEAR(y.value().mean(), 3.0, 5.0 * 3.0 * std::sqrt(p / (1.0 - p) / n));
  }
}

TEST(Dropout, EvalIsIdentityAndTrainDrawsNewMasks) {
  nn::DropoutD drop(0.5, std::uint64_t{3});
  const TensorD x = layers_leaf(MatD::Constant(4, 6, 1.5));
  const TensorD a = drop.forward(x);
  const TensorD b = drop.forward(x);
  EXPECT_NE(a.value(), b.value());  // a fresh mask per call
  drop.eval();
  EXPECT_FALSE(drop.is_training());
  const TensorD e = drop.forward(x);
  EXPECT_EQ(e.impl(), x.impl());  // x itself, no node
  drop.train();
  EXPECT_NE(drop.forward(x).impl(), x.impl());
  // eval() reaches a Dropout inside a Sequential.
  nn::SequentialD seq;
  seq.emplace_back<nn::DropoutD>(0.9, std::uint64_t{1});
  seq.eval();
  EXPECT_EQ(seq.forward(x).value(), x.value());
  // p = 0 passes through; p = 1 gives zeros (PyTorch's).
  nn::DropoutD none(0.0, std::uint64_t{1}), all(1.0, std::uint64_t{1});
  EXPECT_EQ(none.forward(x).value(), x.value());
  EXPECT_EQ(all.forward(x).value(), MatD::Zero(4, 6));
  EXPECT_THROW(nn::DropoutD(1.5, std::uint64_t{1}), nn::Error);
  EXPECT_THROW(nn::DropoutD(-0.1, std::uint64_t{1}), nn::Error);
}

TEST(Dropout, SeedFixesTheMasks) {
  std::mt19937_64 rng_a(5), rng_b(5);
  nn::DropoutD a(0.3, rng_a), b(0.3, rng_b);
  const TensorD x = TensorD::constant(MatD::Ones(8, 8));
  EXPECT_EQ(a.forward(x).value(), b.forward(x).value());
  a.manual_seed(11);
  b.manual_seed(11);
  EXPECT_EQ(a.forward(x).value(), b.forward(x).value());
  nn::DropoutD c(0.3, std::uint64_t{12});
  c.manual_seed(11);
  a.manual_seed(11);
  EXPECT_EQ(a.forward(x).value(), c.forward(x).value());
}

TEST(Dropout, GradientFlowsThroughTheMask) {
  std::mt19937_64 rng(21);
  const MatD x0 = layers_uniform(rng, 5, 4, -1.0, 1.0);
  nn::DropoutD drop(0.4, std::uint64_t{9});
  // gradcheck evaluates the function many times: the same seed, the same mask.
  const auto r = autograd::gradcheck(
      [&](const std::vector<TensorD>& in) {
        drop.manual_seed(9);
        return drop.forward(in[0]);
      },
      {layers_leaf(x0)});
  EXPECT_TRUE(r) << r.report;
  // The gradient is mask / (1 - p): zero where dropped, 1 / 0.6 where kept.
  drop.manual_seed(9);
  TensorD x = layers_leaf(x0);
  const TensorD y = drop.forward(x);
  autograd::sum(y).backward();
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    const bool kept = y.value().data()[i] != 0.0;
    EXPECT_EQ(x.grad().data()[i], kept ? 1.0 / (1.0 - 0.4) : 0.0);
  }
}

// --- LayerNorm -------------------------------------------------------------------

TEST(LayerNormGradcheck, AffineAndNot) {
  std::mt19937_64 rng(22);
  const MatD x = layers_uniform(rng, 3, 5, -2.0, 2.0);
  const MatD w = layers_uniform(rng, 1, 5, 0.5, 1.5);
  const MatD b = layers_uniform(rng, 1, 5, -1.0, 1.0);
  const auto affine = autograd::gradcheck(
      [](const std::vector<TensorD>& in) { return nn::functional::layer_norm(in[0], in[1], in[2], 1e-3); },
      {layers_leaf(x), layers_leaf(w), layers_leaf(b)});
  EXPECT_TRUE(affine) << affine.report;
  const auto plain = autograd::gradcheck(
      [](const std::vector<TensorD>& in) { return nn::functional::layer_norm(in[0], TensorD(), TensorD(), 1e-5); },
      {layers_leaf(x)});
  EXPECT_TRUE(plain) << plain.report;
}

TEST(LayerNorm, ModuleParametersAndChecks) {
  nn::LayerNormD ln(nn::LayerNormOptions(4).eps(1e-6));
  const auto named = ln.named_parameters();
  ASSERT_EQ(named.size(), 2u);
  EXPECT_EQ(named[0].first, "weight");
  EXPECT_EQ(named[0].second.value(), MatD::Ones(1, 4));
  EXPECT_EQ(named[1].first, "bias");
  EXPECT_EQ(named[1].second.value(), MatD::Zero(1, 4));
  nn::LayerNormD bare(nn::LayerNormOptions(4).elementwise_affine(false));
  EXPECT_TRUE(bare.named_parameters().empty());
  // Each row comes out with mean 0 and (biased) variance var / (var + eps).
  const TensorD y = bare.forward(TensorD::constant(MatD{{1.0, 2.0, 3.0, 6.0}, {-1.0, -1.0, 1.0, 1.0}}));
  for (Eigen::Index r = 0; r < 2; ++r) {
    EXPECT_NEAR(y.value().row(r).mean(), 0.0, 1e-15);
    EXPECT_NEAR(y.value().row(r).squaredNorm() / 4.0, 1.0, 1e-4);
  }
  EXPECT_THROW(ln.forward(TensorD::constant(MatD::Zero(2, 3))), nn::Error);
  EXPECT_THROW(nn::LayerNormOptions(0), nn::Error);
  EXPECT_THROW(nn::LayerNormD(nn::LayerNormOptions(3).eps(-1.0)), nn::Error);
  EXPECT_THROW(nn::functional::layer_norm(TensorD::constant(MatD::Zero(2, 3)), TensorD::constant(MatD::Ones(1, 2))),
               nn::Error);
}

// --- Embedding -------------------------------------------------------------------

TEST(EmbeddingGradcheck, WeightThroughRepeatedIndices) {
  std::mt19937_64 rng(23);
  const MatD table = layers_uniform(rng, 5, 3, -1.0, 1.0);
  const std::vector<int> idx{3, 0, 3, 4, 1, 3};
  const auto r = autograd::gradcheck(
      [&](const std::vector<TensorD>& in) { return nn::functional::embedding(idx, in[0]); }, {layers_leaf(table)});
  EXPECT_TRUE(r) << r.report;
  // With padding_idx the padding row's gradient is 0 by definition (PyTorch's
  // padding_idx), not the derivative: gradcheck must see exactly that row
  // differ, and agree everywhere else.
  const auto padded = autograd::gradcheck(
      [&](const std::vector<TensorD>& in) { return nn::functional::embedding(idx, in[0], Eigen::Index{3}); },
      {layers_leaf(table)});
  EXPECT_FALSE(padded);
  const auto other = autograd::gradcheck(
      [&](const std::vector<TensorD>& in) {
        return nn::functional::embedding({0, 4, 1, 4}, in[0], Eigen::Index{3});
      },
      {layers_leaf(table)});
  EXPECT_TRUE(other) << other.report;
}

TEST(Embedding, ModuleInitPaddingAndChecks) {
  std::mt19937_64 rng(24), same(24);
  nn::EmbeddingD emb(nn::EmbeddingOptions(10, 4).padding_idx(-1), rng);
  EXPECT_EQ(emb.options().padding_idx(), 9);
  ASSERT_EQ(emb.named_parameters().size(), 1u);
  EXPECT_EQ(emb.named_parameters()[0].first, "weight");
  // N(0, 1) as autograd::randn from the same generator, padding row zeroed.
  MatD want = autograd::randn<double>(10, 4, same).value();
  want.row(9).setZero();
  EXPECT_EQ(emb.weight().value(), want);
  // The padding row is looked up like any other but never receives gradient.
  const TensorD y = emb.forward({9, 2, 2});
  EXPECT_EQ(y.value().row(0), MatD::Zero(1, 4));
  EXPECT_EQ(y.value().row(1), want.row(2));
  autograd::sum(y).backward();
  EXPECT_EQ(emb.weight().grad().row(9), MatD::Zero(1, 4));
  EXPECT_EQ(emb.weight().grad().row(2), MatD::Constant(1, 4, 2.0));
  EXPECT_EQ(emb.weight().grad().row(0), MatD::Zero(1, 4));
  EXPECT_THROW(emb.forward({10}), nn::Error);
  EXPECT_THROW(emb.forward({-1}), nn::Error);
  EXPECT_THROW(nn::EmbeddingOptions(0, 4), nn::Error);
  EXPECT_THROW(nn::EmbeddingOptions(3, 4).padding_idx(3), nn::Error);
  EXPECT_THROW(nn::EmbeddingOptions(3, 4).padding_idx(-4), nn::Error);
}

// --- PyTorch golden values -------------------------------------------------------

template <typename T>
class LayersGolden : public ::testing::Test {};
using LayersPrecisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(LayersGolden, LayersPrecisions);

TYPED_TEST(LayersGolden, LayerNormAndEmbedding) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  const double tol = golden_tol<T>();
  const json& c = golden_case("layer_norm_embedding");
  const json& r = c["results"];
  ASSERT_EQ(r.size(), 4u);
  const auto up = mat<T>(c["upstream"]);
  for (const bool affine : {true, false}) {
    SCOPED_TRACE(affine ? "layer_norm" : "layer_norm_no_affine");
    const json& e = r.at(affine ? "layer_norm" : "layer_norm_no_affine");
    const auto x0 = mat<T>(c["x"]);
    nn::BasicLayerNorm<T> ln(nn::LayerNormOptions(x0.cols()).eps(c["eps"].get<double>()).elementwise_affine(affine));
    if (affine) {
      ln.parameter("weight").value() = row<T>(c["weight"]);
      ln.parameter("bias").value() = row<T>(c["bias"]);
    }
    Tensor x = Tensor::leaf(x0, true);
    const Tensor y = ln.forward(x);
    EXPECT_TRUE(near(y.value(), mat<double>(e["y"]), tol));
    y.backward(up);
    EXPECT_TRUE(near(x.grad(), mat<double>(e["grad_x"]), tol));
    if (affine) {
      EXPECT_TRUE(near(ln.parameter("weight").grad(), row<double>(e["grad_weight"]), tol));
      EXPECT_TRUE(near(ln.parameter("bias").grad(), row<double>(e["grad_bias"]), tol));
    }
  }
  const auto idx = c["indices"].get<std::vector<int>>();
  const auto up_e = mat<T>(c["upstream_embedding"]);
  for (const bool padded : {false, true}) {
    SCOPED_TRACE(padded ? "embedding_padding" : "embedding");
    const json& e = r.at(padded ? "embedding_padding" : "embedding");
    Tensor table = Tensor::leaf(mat<T>(c["table"]), true);
    const Tensor y = nn::functional::embedding(
        idx, table, padded ? std::optional<Eigen::Index>(c["padding_idx"].get<Eigen::Index>()) : std::nullopt);
    EXPECT_TRUE(near(y.value(), mat<double>(e["y"]), tol));
    y.backward(up_e);
    EXPECT_TRUE(near(table.grad(), mat<double>(e["grad_weight"]), tol));
  }
}

// --- ModuleDict ------------------------------------------------------------------

TEST(ModuleDict, NamesLookupsAndTraining) {
  std::mt19937_64 rng(25);
  struct Net : nn::ModuleD {
    nn::ModuleDictD heads;
    explicit Net(std::mt19937_64& rng) {
      register_module("heads", heads);
      heads.emplace<nn::LinearD>("actor", 3, 2, rng);
      heads.emplace<nn::LinearD>("critic", 3, 1, rng);
      heads.emplace<nn::LayerNormD>("norm", 3);
    }
  } net(rng);
  std::vector<std::string> names;
  for (const auto& [n, p] : net.named_parameters()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"heads.actor.weight", "heads.actor.bias", "heads.critic.weight",
                                             "heads.critic.bias", "heads.norm.weight", "heads.norm.bias"}));
  EXPECT_EQ(net.heads.keys(), (std::vector<std::string>{"actor", "critic", "norm"}));
  EXPECT_EQ(net.heads.size(), 3u);
  EXPECT_TRUE(net.heads.contains("critic"));
  EXPECT_FALSE(net.heads.contains("value"));
  EXPECT_THROW(net.heads["value"], nn::Error);
  EXPECT_THROW(net.heads.at<nn::LinearD>("norm"), nn::Error);
  EXPECT_THROW(net.heads.emplace<nn::LinearD>("actor", 3, 2, rng), nn::Error);  // duplicate key
  EXPECT_THROW(net.heads.emplace<nn::LinearD>("a.b", 3, 2, rng), nn::Error);    // dotted key

  // The critic learns a target through the dict's lookups.
  const TensorD x = TensorD::constant(layers_uniform(rng, 16, 3, -1.0, 1.0));
  const TensorD target = TensorD::constant(MatD::Constant(16, 1, 0.5));
  nn::optim::AdamWD opt(net.named_parameters(), nn::optim::AdamWOptions().lr(0.05));
  double first = 0.0, last = 0.0;
  for (int s = 0; s < 100; ++s) {
    const TensorD h = net.heads.at<nn::LayerNormD>("norm").forward(x);
    const TensorD loss = nn::functional::mse_loss(net.heads.at<nn::LinearD>("critic").forward(h), target);
    if (s == 0) first = loss.item();
    last = loss.item();
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  EXPECT_LT(last, 0.1 * first);
}

}  // namespace

// --- Buffers ---------------------------------------------------------------------

namespace {

// A module with a parameter, a buffer of its own and a child with a buffer,
// as a user writes running statistics.
struct BufferedChild : nn::ModuleD {
  BufferedChild() { register_buffer("count", TensorD::constant(MatD::Constant(1, 1, 3.0))); }
};

struct BufferedNet : nn::ModuleD {
  BufferedChild child;
  explicit BufferedNet(double fill) {
    register_parameter("weight", TensorD::leaf(MatD::Constant(2, 2, fill)));
    register_buffer("running_mean", TensorD::constant(MatD::Constant(1, 2, fill)));
    register_module("child", child);
  }
};

}  // namespace

TEST(Buffers, StateDictSavesAndLoadsThemButOptimizersDoNotSeeThem) {
  BufferedNet net(1.0);
  EXPECT_EQ(net.named_parameters().size(), 1u);
  std::vector<std::string> names;
  for (const auto& [n, t] : net.state_dict()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"weight", "running_mean", "child.count"}));
  names.clear();
  for (const auto& [n, t] : net.named_buffers()) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"running_mean", "child.count"}));
  EXPECT_FALSE(net.buffer("running_mean").requires_grad());
  EXPECT_THROW(net.buffer("weight"), nn::Error);  // a parameter, not a buffer
  EXPECT_THROW(net.register_buffer("weight", TensorD::constant(MatD::Zero(1, 1))), nn::Error);

  // A checkpoint and a safetensors file carry the buffers.
  net.buffer("child.count").value()(0, 0) = 7.0;
  nn::Checkpoint ck;
  ck.add_module("net", net);
  BufferedNet back(0.0);
  ck.restore_module("net", back);
  EXPECT_EQ(back.buffer("running_mean").value(), MatD::Constant(1, 2, 1.0));
  EXPECT_EQ(back.buffer("child.count").value()(0, 0), 7.0);
  EXPECT_EQ(back.parameter("weight").value(), MatD::Constant(2, 2, 1.0));

  const std::string path = ::testing::TempDir() + "/msp_layers_buffers.safetensors";
  nn::save_weights(net, path);
  BufferedNet from_file(0.0);
  nn::load_weights(from_file, path);
  EXPECT_EQ(from_file.buffer("child.count").value()(0, 0), 7.0);
  // A module without the buffer does not take the file (unexpected names).
  struct Plain : nn::ModuleD {
    Plain() { register_parameter("weight", TensorD::leaf(MatD::Zero(2, 2))); }
  } plain;
  EXPECT_THROW(nn::load_weights(plain, path), nn::Error);
  std::remove(path.c_str());
}

// --- clone(), to<U>(), copy_state ------------------------------------------------

TEST(Clone, DeepCopiesOfBuiltInModulesAndContainers) {
  std::mt19937_64 rng(26);
  struct Net : nn::ModuleD {
    nn::ModuleListD blocks;
    explicit Net(std::mt19937_64& rng) {
      register_module("blocks", blocks);
      blocks.emplace_back<nn::LinearD>(3, 4, rng);
      blocks.emplace_back<nn::LayerNormD>(4);
      blocks.emplace_back<nn::GELUD>("tanh");
      blocks.emplace_back<nn::DropoutD>(0.5, rng);
      auto& heads = blocks.emplace_back<nn::ModuleDictD>();
      heads.emplace<nn::EmbeddingD>("emb", 5, 4, rng);
      heads.emplace<nn::LSTMD>("lstm", 4, 2, rng);
    }
  } net(rng);
  net.blocks.eval();
  const std::unique_ptr<nn::ModuleD> copy = net.blocks.clone();
  const auto a = net.blocks.state_dict();
  const auto b = copy->state_dict();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_EQ(a[i].second.value(), b[i].second.value());
    EXPECT_NE(a[i].second.impl(), b[i].second.impl());  // new tensors, not shared
  }
  EXPECT_FALSE(copy->is_training());
  // Changing the copy leaves the original alone.
  copy->parameter("0.weight").value().setZero();
  EXPECT_NE(net.blocks.at<nn::LinearD>(0).weight().value(), MatD::Zero(4, 3));
  // The copy computes the same function (its Dropout is in eval mode).
  auto& list = dynamic_cast<nn::ModuleListD&>(*copy);
  copy->parameter("0.weight").value() = net.blocks.at<nn::LinearD>(0).weight().value();
  const TensorD x = TensorD::constant(layers_uniform(rng, 2, 3, -1.0, 1.0));
  auto run = [&](nn::ModuleListD& l) {
    TensorD h = l.at<nn::LinearD>(0).forward(x);
    h = l.at<nn::LayerNormD>(1).forward(h);
    h = l.at<nn::GELUD>(2).forward(h);
    return l.at<nn::DropoutD>(3).forward(h);
  };
  EXPECT_EQ(run(list).value(), run(net.blocks).value());
  // A Dropout's twin continues its engine: the same masks in training mode.
  nn::DropoutD drop(0.5, std::uint64_t{4});
  const auto twin = drop.clone();
  const TensorD ones = TensorD::constant(MatD::Ones(6, 6));
  EXPECT_EQ(dynamic_cast<nn::DropoutD&>(*twin).forward(ones).value(), drop.forward(ones).value());
}

TEST(Clone, ToFloatAndBackAndTensorTo) {
  std::mt19937_64 rng(27);
  nn::LinearD lin(3, 2, rng);
  const std::unique_ptr<nn::Module> f = lin.to<float>();
  auto& lf = dynamic_cast<nn::Linear&>(*f);
  EXPECT_EQ(lf.weight().value(), lin.weight().value().cast<float>());
  const autograd::Tensor xf = TensorD::constant(MatD::Ones(1, 3)).to<float>();
  EXPECT_TRUE((lf.forward(xf).value().cast<double>() - lin.forward(TensorD::constant(MatD::Ones(1, 3))).value())
                  .cwiseAbs()
                  .maxCoeff() < 1e-6);
  const std::unique_ptr<nn::ModuleD> back = f->to<double>();
  EXPECT_EQ(dynamic_cast<nn::LinearD&>(*back).weight().value(), lin.weight().value().cast<float>().cast<double>());
  // Tensor::to: the same tensor for the same type, a constant copy otherwise.
  TensorD p = TensorD::leaf(MatD::Constant(2, 2, 0.1), true);
  EXPECT_EQ(p.to<double>().impl(), p.impl());
  const autograd::Tensor pf = p.to<float>();
  EXPECT_FALSE(pf.requires_grad());
  EXPECT_EQ(pf.value()(0, 0), 0.1f);
  // A user module without to_float()/to_double() says so; copy_state still works.
  struct Mine : nn::ModuleD {
    nn::LinearD fc;
    explicit Mine(std::mt19937_64& rng) : fc(3, 2, rng) { register_module("fc", fc); }
  } mine(rng);
  EXPECT_THROW(mine.clone(), nn::Error);
  struct MineF : nn::Module {
    nn::Linear fc;
    explicit MineF(std::mt19937_64& rng) : fc(3, 2, rng) { register_module("fc", fc); }
  } mine_f(rng);
  nn::copy_state(mine, mine_f);
  EXPECT_EQ(mine_f.fc.weight().value(), mine.fc.weight().value().cast<float>());
  nn::LinearD other(2, 2, rng);
  EXPECT_THROW(nn::copy_state(other, mine_f.fc), nn::Error);  // shapes differ
  EXPECT_THROW(nn::copy_state(mine, mine_f.fc), nn::Error);   // names differ
}

TEST(Clone, SequentialOfTemplatedModules) {
  std::mt19937_64 rng(28);
  nn::SequentialD seq;
  seq.emplace_back<nn::LinearD>(3, 4, rng);
  seq.emplace_back<nn::TanhD>();
  seq.push_back("out", std::make_unique<nn::LinearD>(4, 2, rng));
  const TensorD x = TensorD::constant(layers_uniform(rng, 5, 3, -1.0, 1.0));
  const std::unique_ptr<nn::ModuleD> copy = seq.clone();
  auto& s2 = dynamic_cast<nn::SequentialD&>(*copy);
  EXPECT_EQ(s2.size(), 3u);
  EXPECT_EQ(s2.named_parameters().back().first, "out.bias");
  EXPECT_EQ(s2.forward(x).value(), seq.forward(x).value());  // the same chain, the same function
  const std::unique_ptr<nn::Module> f = seq.to<float>();
  const MatD yf = dynamic_cast<nn::Sequential&>(*f).forward(x.to<float>()).value().cast<double>();
  EXPECT_LT((yf - seq.forward(x).value()).cwiseAbs().maxCoeff(), 1e-5);
  // A user's struct in the chain has no twin: the error names it.
  struct Doubler : nn::ModuleD {
    TensorD forward(const TensorD& v) const { return autograd::mul_scalar(v, 2.0); }
  };
  seq.push_back("doubler", std::make_unique<Doubler>());
  try {
    static_cast<void>(seq.clone());
    FAIL() << "no error";
  } catch (const nn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'doubler'"), std::string::npos) << e.what();
  }
}
