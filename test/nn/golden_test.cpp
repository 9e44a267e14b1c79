// Every case of test/data/reference/torch_golden.json (PyTorch 1.13, float64)
// reproduced with the nn layer: to 1e-10 in double, to 1e-5 in float.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using nn_test::col;
using nn_test::golden_case;
using nn_test::golden_tol;
using nn_test::json;
using nn_test::mat;
using nn_test::near;
using nn_test::near_scalar;
using nn_test::row;
using nn_test::seq;

template <typename T>
class Golden : public ::testing::Test {
 protected:
  using Tensor = autograd::BasicTensor<T>;
  using Mat = autograd::Matrix<T>;
  static constexpr double tol = golden_tol<T>();
};

using Precisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(Golden, Precisions);

// A new case in the file must get a test here, not be skipped silently.
TEST(GoldenFile, EveryCaseIsCovered) {
  std::set<std::string> names;
  for (const auto& [name, value] : nn_test::golden().at("cases").items()) names.insert(name);
  // class_losses, class_losses_ignore_index, binary_losses and huber_loss:
  // test/nn/loss_test.cpp; optim_groups_schedulers, schedulers_long:
  // test/nn/optim_groups_test.cpp; layer_norm_embedding: test/nn/layers_test.cpp;
  // reductions_comparisons, activations: test/autograd/golden_test.cpp
  // (and test/nn/activation_test.cpp); factories:
  // test/autograd/factory_test.cpp.
  const std::set<std::string> covered{"linear",
                                      "elementwise",
                                      "softmax",
                                      "categorical",
                                      "losses",
                                      "lstm",
                                      "optim",
                                      "reinforce_reference_loss",
                                      "class_losses",
                                      "binary_losses",
                                      "huber_loss",
                                      "reductions_comparisons",
                                      "factories",
                                      "activations",
                                      "class_losses_ignore_index",
                                      "optim_groups_schedulers",
                                      "schedulers_long",
                                      "layer_norm_embedding"};
  EXPECT_EQ(names, covered);
}

TYPED_TEST(Golden, Linear) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("linear");
  const auto x_val = mat<T>(c["x"]);
  nn::BasicLinear<T> linear(x_val.cols(), c["weight"].size());
  linear.weight().value() = mat<T>(c["weight"]);
  linear.bias().value() = row<T>(c["bias"]);

  Tensor x = Tensor::leaf(x_val, true);
  Tensor y = linear.forward(x);
  EXPECT_TRUE(near(y.value(), mat<double>(c["y"]), TestFixture::tol));
  y.backward(mat<T>(c["upstream"]));
  EXPECT_TRUE(near(x.grad(), mat<double>(c["grad_x"]), TestFixture::tol));
  EXPECT_TRUE(near(linear.weight().grad(), mat<double>(c["grad_weight"]), TestFixture::tol));
  EXPECT_TRUE(near(linear.bias().grad(), row<double>(c["grad_bias"]), TestFixture::tol));

  // The same batch as a sparse input: same value and parameter gradients.
  linear.zero_grad();
  const autograd::SparseMatrix<T> sx = x_val.sparseView();
  Tensor sy = linear.forward(sx);
  EXPECT_TRUE(near(sy.value(), mat<double>(c["y"]), TestFixture::tol));
  sy.backward(mat<T>(c["upstream"]));
  EXPECT_TRUE(near(linear.weight().grad(), mat<double>(c["grad_weight"]), TestFixture::tol));
  EXPECT_TRUE(near(linear.bias().grad(), row<double>(c["grad_bias"]), TestFixture::tol));
}

TYPED_TEST(Golden, Elementwise) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("elementwise");
  const json& results = c["results"];
  nn::BasicReLU<T> relu;
  nn::BasicTanh<T> tanh;
  const std::vector<std::string> names{"relu", "tanh", "sigmoid", "exp", "log"};
  ASSERT_EQ(results.size(), names.size());
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const json& r = results.at(name);
    // log has its own (positive) input.
    Tensor x = Tensor::leaf(mat<T>(r.contains("x") ? r["x"] : c["x"]), true);
    Tensor y;
    if (name == "relu") y = relu.forward(x);
    if (name == "tanh") y = tanh.forward(x);
    if (name == "sigmoid") y = autograd::sigmoid(x);
    if (name == "exp") y = autograd::exp(x);
    if (name == "log") y = autograd::log(x);
    ASSERT_TRUE(y.defined());
    EXPECT_TRUE(near(y.value(), mat<double>(r["y"]), TestFixture::tol));
    y.backward(mat<T>(c["upstream"]));
    EXPECT_TRUE(near(x.grad(), mat<double>(r["grad_x"]), TestFixture::tol));
  }
}

TYPED_TEST(Golden, Softmax) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("softmax");
  for (const std::string name : {"softmax", "log_softmax"}) {
    SCOPED_TRACE(name);
    const json& r = c["results"].at(name);
    Tensor x = Tensor::leaf(mat<T>(c["x"]), true);
    Tensor y = name == "softmax" ? nn::functional::softmax(x) : nn::functional::log_softmax(x);
    EXPECT_TRUE(near(y.value(), mat<double>(r["y"]), TestFixture::tol));
    y.backward(mat<T>(c["upstream"]));
    EXPECT_TRUE(near(x.grad(), mat<double>(r["grad_x"]), TestFixture::tol));
  }
}

// The case names no objective; grad_logits is d/dlogits of
// sum(log_prob(actions)) + 0.5 sum(entropy()), which is what it matches.
TYPED_TEST(Golden, Categorical) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("categorical");
  Tensor logits = Tensor::leaf(mat<T>(c["logits"]), true);
  nn::BasicCategorical<T> dist(logits);
  const std::vector<int> actions = c["actions"].get<std::vector<int>>();
  Tensor lp = dist.log_prob(actions);
  Tensor ent = dist.entropy();
  EXPECT_TRUE(near(lp.value(), col<double>(c["log_prob"]), TestFixture::tol));
  EXPECT_TRUE(near(ent.value(), col<double>(c["entropy"]), TestFixture::tol));
  // The functional entropy agrees with the distribution's.
  EXPECT_TRUE(near(nn::functional::entropy(logits).value(), col<double>(c["entropy"]), TestFixture::tol));
  autograd::add(autograd::sum(lp), autograd::mul_scalar(autograd::sum(ent), T(0.5))).backward();
  EXPECT_TRUE(near(logits.grad(), mat<double>(c["grad_logits"]), TestFixture::tol));
}

TYPED_TEST(Golden, Losses) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  using nn::functional::Reduction;
  const json& c = golden_case("losses");
  const auto pred = mat<T>(c["pred"]);
  const Tensor target = Tensor::constant(mat<T>(c["target"]));
  const double n = static_cast<double>(pred.size());
  for (const std::string name : {"smooth_l1", "mse"}) {
    SCOPED_TRACE(name);
    auto loss = [&](const Tensor& p, Reduction r) {
      return name == "mse" ? nn::functional::mse_loss(p, target, r) : nn::functional::smooth_l1_loss(p, target, r);
    };
    const double expected = c[name].get<double>();
    const auto expected_grad = mat<double>(c["grad_" + name]);

    Tensor p = Tensor::leaf(pred, true);
    Tensor mean = loss(p, Reduction::Mean);
    EXPECT_TRUE(near_scalar(mean.item(), expected, TestFixture::tol));
    mean.backward();
    EXPECT_TRUE(near(p.grad(), expected_grad, TestFixture::tol));

    // Sum is N times the mean; None keeps the elementwise losses.
    Tensor ps = Tensor::leaf(pred, true);
    Tensor sum = loss(ps, Reduction::Sum);
    EXPECT_TRUE(near_scalar(sum.item(), n * expected, TestFixture::tol));
    sum.backward();
    EXPECT_TRUE(near(ps.grad(), Eigen::MatrixXd(n * expected_grad), TestFixture::tol));

    Tensor none = loss(Tensor::constant(pred), Reduction::None);
    EXPECT_EQ(none.rows(), pred.rows());
    EXPECT_EQ(none.cols(), pred.cols());
    EXPECT_TRUE(near_scalar(static_cast<double>(none.value().sum()), n * expected, TestFixture::tol));
  }
}

TYPED_TEST(Golden, LSTM) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("lstm");
  ASSERT_EQ(c["gate_order"].get<std::string>(), "i,f,g,o");
  const auto in = c["input_size"].get<Eigen::Index>();
  const auto hidden = c["hidden_size"].get<Eigen::Index>();
  nn::BasicLSTM<T> lstm(in, hidden);
  lstm.parameter("weight_ih").value() = mat<T>(c["weight_ih"]);
  lstm.parameter("weight_hh").value() = mat<T>(c["weight_hh"]);
  lstm.parameter("bias_ih").value() = row<T>(c["bias_ih"]);
  lstm.parameter("bias_hh").value() = row<T>(c["bias_hh"]);

  std::vector<Tensor> xs;
  for (const auto& m : seq<T>(c["x"])) xs.push_back(Tensor::leaf(m, true));
  ASSERT_EQ(xs.size(), c["seq_len"].get<std::size_t>());
  Tensor h0 = Tensor::leaf(mat<T>(c["h0"]), true);
  Tensor c0 = Tensor::leaf(mat<T>(c["c0"]), true);
  auto [outputs, last] = lstm.forward(xs, nn::BasicLSTMState<T>{h0, c0});

  const auto expected_out = seq<double>(c["output"]);
  const auto upstream_out = seq<T>(c["upstream_output"]);
  ASSERT_EQ(outputs.size(), expected_out.size());
  // Objective: sum_t sum(output_t * up_t) + sum(h_n * up_h) + sum(c_n * up_c).
  Tensor objective = autograd::add(autograd::sum(autograd::mul(last.h, Tensor::constant(mat<T>(c["upstream_h"])))),
                                   autograd::sum(autograd::mul(last.c, Tensor::constant(mat<T>(c["upstream_c"])))));
  for (std::size_t t = 0; t < outputs.size(); ++t) {
    EXPECT_TRUE(near(outputs[t].value(), expected_out[t], TestFixture::tol)) << "output step " << t;
    objective = autograd::add(objective, autograd::sum(autograd::mul(outputs[t], Tensor::constant(upstream_out[t]))));
  }
  EXPECT_TRUE(near(last.h.value(), mat<double>(c["h_n"]), TestFixture::tol));
  EXPECT_TRUE(near(last.c.value(), mat<double>(c["c_n"]), TestFixture::tol));
  objective.backward();

  const auto grad_x = seq<double>(c["grad_x"]);
  for (std::size_t t = 0; t < xs.size(); ++t) {
    EXPECT_TRUE(near(xs[t].grad(), grad_x[t], TestFixture::tol)) << "grad_x step " << t;
  }
  EXPECT_TRUE(near(h0.grad(), mat<double>(c["grad_h0"]), TestFixture::tol));
  EXPECT_TRUE(near(c0.grad(), mat<double>(c["grad_c0"]), TestFixture::tol));
  EXPECT_TRUE(near(lstm.parameter("weight_ih").grad(), mat<double>(c["grad_weight_ih"]), TestFixture::tol));
  EXPECT_TRUE(near(lstm.parameter("weight_hh").grad(), mat<double>(c["grad_weight_hh"]), TestFixture::tol));
  EXPECT_TRUE(near(lstm.parameter("bias_ih").grad(), row<double>(c["grad_bias_ih"]), TestFixture::tol));
  EXPECT_TRUE(near(lstm.parameter("bias_hh").grad(), row<double>(c["grad_bias_hh"]), TestFixture::tol));

  // The same sequence through LSTMCell step by step gives the same states.
  nn::BasicLSTMCell<T> cell(in, hidden);
  for (const std::string name : {"weight_ih", "weight_hh", "bias_ih", "bias_hh"}) {
    cell.parameter(name).value() = lstm.parameter(name).value();
  }
  nn::BasicLSTMState<T> s{Tensor::constant(mat<T>(c["h0"])), Tensor::constant(mat<T>(c["c0"]))};
  for (std::size_t t = 0; t < xs.size(); ++t) {
    s = cell.forward(Tensor::constant(xs[t].value()), s);
    EXPECT_TRUE(near(s.h.value(), expected_out[t], TestFixture::tol)) << "cell step " << t;
  }
  EXPECT_TRUE(near(s.c.value(), mat<double>(c["c_n"]), TestFixture::tol));
}

// Builds the optimizer a golden run names, from its options object; an
// option this test does not know fails the test.
template <typename T>
std::unique_ptr<nn::optim::Optimizer<T>> make_optimizer(const std::string& run, const json& options,
                                                        const autograd::BasicTensor<T>& p) {
  std::vector<std::pair<std::string, autograd::BasicTensor<T>>> params{{"p", p}};
  auto number = [&](const char* key, double fallback) {
    return options.contains(key) ? options[key].get<double>() : fallback;
  };
  auto known = [&](std::set<std::string> keys) {
    for (const auto& [k, v] : options.items()) EXPECT_TRUE(keys.count(k)) << run << ": unknown option " << k;
  };
  if (run.rfind("adam", 0) == 0) {
    known({"lr", "weight_decay", "betas", "eps", "amsgrad"});
    nn::optim::AdamOptions o;
    o.lr(number("lr", o.lr())).weight_decay(number("weight_decay", 0.0)).eps(number("eps", o.eps()));
    if (options.contains("betas")) o.betas(options["betas"][0].get<double>(), options["betas"][1].get<double>());
    if (options.contains("amsgrad")) o.amsgrad(options["amsgrad"].get<bool>());
    return std::make_unique<nn::optim::BasicAdam<T>>(params, o);
  }
  if (run.rfind("sgd", 0) == 0) {
    known({"lr", "momentum", "dampening", "weight_decay", "nesterov"});
    nn::optim::SGDOptions o(options.at("lr").get<double>());
    o.momentum(number("momentum", 0.0)).dampening(number("dampening", 0.0)).weight_decay(number("weight_decay", 0.0));
    if (options.contains("nesterov")) o.nesterov(options["nesterov"].get<bool>());
    return std::make_unique<nn::optim::BasicSGD<T>>(params, o);
  }
  if (run.rfind("rmsprop", 0) == 0) {
    known({"lr", "alpha", "eps", "weight_decay", "momentum", "centered"});
    nn::optim::RMSpropOptions o;
    o.lr(number("lr", o.lr())).alpha(number("alpha", o.alpha())).eps(number("eps", o.eps()));
    o.weight_decay(number("weight_decay", 0.0)).momentum(number("momentum", 0.0));
    if (options.contains("centered")) o.centered(options["centered"].get<bool>());
    return std::make_unique<nn::optim::BasicRMSprop<T>>(params, o);
  }
  ADD_FAILURE() << "unknown optimizer run " << run;
  return nullptr;
}

TYPED_TEST(Golden, OptimRuns) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  const json& c = golden_case("optim");
  ASSERT_EQ(c["objective"].get<std::string>(), "sum(A*p*p) + sum(C*p)");
  const Tensor A = Tensor::constant(mat<T>(c["A"]));
  const Tensor C = Tensor::constant(mat<T>(c["C"]));
  ASSERT_GE(c["runs"].size(), 5u);
  for (const auto& [run, spec] : c["runs"].items()) {
    SCOPED_TRACE(run);
    Tensor p = Tensor::leaf(mat<T>(c["p0"]), true);
    auto opt = make_optimizer<T>(run, spec["options"], p);
    ASSERT_NE(opt, nullptr);
    const json& after = spec["params_after_each_step"];
    ASSERT_EQ(after.size(), 12u);
    for (std::size_t k = 0; k < after.size(); ++k) {
      opt->zero_grad();
      Tensor f =
          autograd::add(autograd::sum(autograd::mul(A, autograd::mul(p, p))), autograd::sum(autograd::mul(C, p)));
      f.backward();
      opt->step();
      EXPECT_TRUE(near(p.value(), mat<double>(after[k]), TestFixture::tol)) << "after step " << k + 1;
    }
    // The exported step count is the number of steps taken.
    for (const auto& [name, m] : opt->state()) {
      if (name == "p.step") {
        EXPECT_EQ(m(0, 0), T(12));
      }
    }
  }
}

// The REINFORCE-with-baseline loss of the paper's reference code
// (docs/reference-code.md, "Returns and losses") for one episode, built
// from nn modules and ops: features relu(W1 x + b1), actor softmax(Wa h + ba),
// critic Wc h + bc; returns G_t = r_t + gamma G_{t+1}; per-episode
// normalisation with the population std and float32 epsilon; actor loss
// sum_t -log pi(a_t) (G^_t - V_t.detach()) gamma^t; critic loss
// sum_t smooth_l1(V_t, G^_t); loss = actor + lam critic.
TYPED_TEST(Golden, ReinforceReferenceLoss) {
  using T = TypeParam;
  using Tensor = typename TestFixture::Tensor;
  using Mat = typename TestFixture::Mat;
  const json& c = golden_case("reinforce_reference_loss");
  const double gamma = c["gamma"].get<double>();
  const double lam = c["lam"].get<double>();
  const auto W1 = mat<T>(c["W1"]);
  const auto Wa = mat<T>(c["Wa"]);
  const auto Wc = mat<T>(c["Wc"]);
  nn::BasicLinear<T> shared(W1.cols(), W1.rows()), actor(Wa.cols(), Wa.rows()), critic(Wc.cols(), Wc.rows());
  shared.weight().value() = W1;
  shared.bias().value() = row<T>(c["b1"]);
  actor.weight().value() = Wa;
  actor.bias().value() = row<T>(c["ba"]);
  critic.weight().value() = Wc;
  critic.bias().value() = row<T>(c["bc"]);

  const Tensor X = Tensor::constant(mat<T>(c["X"]));
  const std::vector<int> actions = c["actions"].get<std::vector<int>>();
  const std::vector<double> rewards = c["rewards"].get<std::vector<double>>();
  const std::size_t L = rewards.size();
  ASSERT_EQ(static_cast<std::size_t>(X.rows()), L);

  // Returns and their per-episode normalisation (in T, as the code's tensors).
  Mat G(static_cast<Eigen::Index>(L), 1);
  T acc = 0;
  for (std::size_t t = L; t-- > 0;) {
    acc = static_cast<T>(rewards[t]) + static_cast<T>(gamma) * acc;
    G(static_cast<Eigen::Index>(t), 0) = acc;
  }
  EXPECT_TRUE(near(G, col<double>(c["returns"]), TestFixture::tol));
  const T mean = G.mean();
  const T std_pop = std::sqrt((G.array() - mean).square().mean());
  const Mat G_hat = ((G.array() - mean) / (std_pop + T(std::numeric_limits<float>::epsilon()))).matrix();
  EXPECT_TRUE(near(G_hat, col<double>(c["normalized_returns"]), TestFixture::tol));
  Mat discount(static_cast<Eigen::Index>(L), 1);
  for (std::size_t t = 0; t < L; ++t) discount(static_cast<Eigen::Index>(t), 0) = static_cast<T>(std::pow(gamma, t));

  const Tensor h = autograd::relu(shared.forward(X));
  nn::BasicCategorical<T> pi(actor.forward(h));
  const Tensor V = critic.forward(h);  // [L x 1]
  const Tensor target = Tensor::constant(G_hat);
  const Tensor advantage = autograd::sub(target, V.detach());
  const Tensor actor_loss = autograd::neg(
      autograd::sum(autograd::mul(autograd::mul(pi.log_prob(actions), advantage), Tensor::constant(discount))));
  const Tensor critic_loss = nn::functional::smooth_l1_loss(V, target, nn::functional::Reduction::Sum);
  const Tensor loss = autograd::add(actor_loss, autograd::mul_scalar(critic_loss, static_cast<T>(lam)));

  EXPECT_TRUE(near_scalar(actor_loss.item(), c["actor_loss"].get<double>(), TestFixture::tol));
  EXPECT_TRUE(near_scalar(critic_loss.item(), c["critic_loss"].get<double>(), TestFixture::tol));
  EXPECT_TRUE(near_scalar(loss.item(), c["loss"].get<double>(), TestFixture::tol));
  loss.backward();
  EXPECT_TRUE(near(shared.weight().grad(), mat<double>(c["grad_W1"]), TestFixture::tol));
  EXPECT_TRUE(near(shared.bias().grad(), row<double>(c["grad_b1"]), TestFixture::tol));
  EXPECT_TRUE(near(actor.weight().grad(), mat<double>(c["grad_Wa"]), TestFixture::tol));
  EXPECT_TRUE(near(actor.bias().grad(), row<double>(c["grad_ba"]), TestFixture::tol));
  EXPECT_TRUE(near(critic.weight().grad(), mat<double>(c["grad_Wc"]), TestFixture::tol));
  EXPECT_TRUE(near(critic.bias().grad(), row<double>(c["grad_bc"]), TestFixture::tol));
}

}  // namespace
