// Modules: naming and lookup, seeded initialisation, zero_grad, Linear,
// LSTM and Sequential structure.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;

// Throws an nn::Error whose message contains `part`.
template <class F>
::testing::AssertionResult throws_nn_error(F&& f, const std::string& part) {
  try {
    f();
  } catch (const nn::Error& e) {
    if (std::string(e.what()).find(part) != std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "message '" << e.what() << "' lacks '" << part << "'";
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-nn::Error: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

struct Memory : nn::ModuleD {
  explicit Memory(std::mt19937_64& rng) : lstm(3, 2, rng) { register_module("lstm", lstm); }
  nn::LSTMD lstm;
};

struct Agent : nn::ModuleD {
  explicit Agent(std::mt19937_64& rng) : shared(4, 3, rng), actor(3, 2, rng), critic(3, 1, rng), memory(rng) {
    register_module("shared", shared);
    register_module("actor", actor);
    register_module("critic", critic);
    register_module("memory", memory);
    register_parameter("log_std", TensorD::zeros(1, 2));
  }
  nn::LinearD shared, actor, critic;
  Memory memory;
};

std::vector<std::string> names_of(const nn::ModuleD& m) {
  std::vector<std::string> out;
  for (const auto& [name, p] : m.named_parameters()) out.push_back(name);
  return out;
}

TEST(Module, NamedParametersOfNestedModules) {
  std::mt19937_64 rng(1);
  Agent agent(rng);
  const std::vector<std::string> expected{"log_std",
                                          "shared.weight",
                                          "shared.bias",
                                          "actor.weight",
                                          "actor.bias",
                                          "critic.weight",
                                          "critic.bias",
                                          "memory.lstm.weight_ih",
                                          "memory.lstm.weight_hh",
                                          "memory.lstm.bias_ih",
                                          "memory.lstm.bias_hh"};
  EXPECT_EQ(names_of(agent), expected);
  EXPECT_EQ(agent.parameters().size(), expected.size());
  // A path resolves to the submodule's own handle (same storage).
  EXPECT_EQ(agent.parameter("actor.weight").impl(), agent.actor.weight().impl());
  EXPECT_EQ(agent.parameter("memory.lstm.weight_hh").impl(), agent.memory.lstm.parameter("weight_hh").impl());
  EXPECT_EQ(agent.parameter("memory.lstm.weight_ih").rows(), 8);
  EXPECT_EQ(agent.parameter("memory.lstm.weight_ih").cols(), 3);
  for (const auto& p : agent.parameters()) EXPECT_TRUE(p.requires_grad());
}

TEST(Module, RejectsBadNames) {
  nn::ModuleD m;
  nn::LinearD child(2, 2);
  m.register_parameter("w", TensorD::zeros(1, 1));
  EXPECT_TRUE(throws_nn_error([&] { m.register_parameter("", TensorD::zeros(1, 1)); }, "empty"));
  EXPECT_TRUE(throws_nn_error([&] { m.register_parameter("a.b", TensorD::zeros(1, 1)); }, "'a.b'"));
  EXPECT_TRUE(throws_nn_error([&] { m.register_parameter("w", TensorD::zeros(1, 1)); }, "already"));
  EXPECT_TRUE(throws_nn_error([&] { m.register_module("w", child); }, "already"));
  EXPECT_TRUE(throws_nn_error([&] { m.register_module("", child); }, "empty"));
  EXPECT_TRUE(throws_nn_error([&] { m.register_module("x.y", child); }, "'x.y'"));
  m.register_module("child", child);
  EXPECT_TRUE(throws_nn_error([&] { m.register_parameter("child", TensorD::zeros(1, 1)); }, "already"));
  // Non-leaf tensors are not parameters.
  TensorD a = TensorD::leaf(MatD::Ones(1, 1), true);
  EXPECT_TRUE(throws_nn_error([&] { m.register_parameter("sum", autograd::add(a, a)); }, "leaf"));
  EXPECT_EQ(names_of(m), (std::vector<std::string>{"w", "child.weight", "child.bias"}));
}

TEST(Module, ParameterPathErrors) {
  std::mt19937_64 rng(2);
  Agent agent(rng);
  for (const std::string bad :
       {"nope", "actor", "actor.nope", "nope.weight", "actor.weight.x", "", ".weight", "actor.", "memory.weight_ih"}) {
    SCOPED_TRACE(bad);
    EXPECT_TRUE(throws_nn_error([&] { (void)agent.parameter(bad); }, "no parameter named"));
  }
  // The message lists the known names.
  EXPECT_TRUE(throws_nn_error([&] { (void)agent.parameter("actor.wieght"); }, "weight"));
}

TEST(Module, ZeroGradAndTrainEval) {
  std::mt19937_64 rng(3);
  Agent agent(rng);
  TensorD x = TensorD::constant(MatD::Random(5, 4));
  autograd::sum(agent.critic.forward(agent.shared.forward(x))).backward();
  ASSERT_TRUE(agent.shared.weight().has_grad());
  EXPECT_GT(agent.shared.weight().grad().norm(), 0.0);
  agent.zero_grad();
  for (const auto& [name, p] : agent.named_parameters()) {
    SCOPED_TRACE(name);
    if (!p.has_grad()) continue;  // never reached by backward (actor, memory)
    EXPECT_EQ(p.grad().rows(), p.rows());
    EXPECT_EQ(p.grad().norm(), 0.0);
  }
  EXPECT_TRUE(agent.is_training());
  agent.eval();
  EXPECT_FALSE(agent.memory.lstm.is_training());
  agent.train();
  EXPECT_TRUE(agent.actor.is_training());
}

TEST(Init, Uniform01IsExactAndPortable) {
  std::mt19937_64 a(11), b(11);
  for (int i = 0; i < 100; ++i) {
    const double u = nn::init::uniform01(a);
    EXPECT_EQ(u, static_cast<double>(b() >> 11) * 0x1.0p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
  // A 32-bit engine contributes 32 + 21 bits.
  std::mt19937 c(5), d(5);
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t hi = d(), lo = d();
    const double expected = static_cast<double>((hi << 21) | (lo >> 11)) * 0x1.0p-53;
    EXPECT_EQ(nn::init::uniform01(c), expected);
  }
}

TEST(Init, SeedFixesEveryWeight) {
  std::mt19937_64 r1(7), r2(7), r3(8);
  nn::LinearD a(6, 5, r1), b(6, 5, r2), c(6, 5, r3);
  EXPECT_EQ(a.weight().value(), b.weight().value());
  EXPECT_EQ(a.bias().value(), b.bias().value());
  EXPECT_NE(a.weight().value(), c.weight().value());
  // Float modules draw the same numbers, rounded.
  std::mt19937_64 r4(7);
  nn::Linear f(6, 5, r4);
  EXPECT_EQ(f.weight().value(), a.weight().value().cast<float>());
  EXPECT_EQ(f.bias().value(), a.bias().value().cast<float>());
  // The weight is drawn before the bias, from one stream, row-major.
  std::mt19937_64 r5(7);
  const double bound = 1.0 / std::sqrt(6.0);
  EXPECT_NEAR(a.weight().value()(0, 0), -bound + 2.0 * bound * nn::init::uniform01(r5), 1e-15);
  EXPECT_NEAR(a.weight().value()(0, 1), -bound + 2.0 * bound * nn::init::uniform01(r5), 1e-15);
  // reset_parameters with the same seed reproduces the weights.
  std::mt19937_64 r6(8);
  a.reset_parameters(r6);
  EXPECT_EQ(a.weight().value(), c.weight().value());

  std::mt19937_64 l1(9), l2(9);
  nn::LSTMD x(3, 4, l1);
  nn::LSTMCellD y(3, 4, l2);
  for (const std::string n : {"weight_ih", "weight_hh", "bias_ih", "bias_hh"}) {
    EXPECT_EQ(x.parameter(n).value(), y.parameter(n).value()) << n;
  }
}

TEST(Init, DefaultGeneratorIsDeterministic) {
  nn::init::manual_seed(123);
  nn::LinearD a(4, 3);
  nn::LSTMD la(2, 3);
  nn::init::manual_seed(123);
  nn::LinearD b(4, 3);
  nn::LSTMD lb(2, 3);
  EXPECT_EQ(a.weight().value(), b.weight().value());
  EXPECT_EQ(a.bias().value(), b.bias().value());
  EXPECT_EQ(la.parameter("weight_hh").value(), lb.parameter("weight_hh").value());
  // Successive modules get different weights (one stream, not one seed each).
  nn::LinearD c(4, 3);
  EXPECT_NE(c.weight().value(), b.weight().value());
  // Equivalent to drawing from a generator seeded the same way.
  nn::init::manual_seed(55);
  nn::LinearD d(4, 3);
  std::mt19937_64 g(55);
  nn::LinearD e(4, 3, g);
  EXPECT_EQ(d.weight().value(), e.weight().value());
}

TEST(Init, PyTorchDefaultBounds) {
  std::mt19937_64 rng(4);
  nn::LinearD linear(400, 30, rng);
  const double b = 1.0 / std::sqrt(400.0);
  for (const TensorD* t : {&linear.weight(), &linear.bias()}) {
    EXPECT_LE(t->value().cwiseAbs().maxCoeff(), b * (1 + 1e-12));
    EXPECT_GT(t->value().cwiseAbs().maxCoeff(), 0.9 * b);  // spread over the whole interval
  }
  // U(-b, b): mean 0, variance b^2 / 3 (12 000 draws: loose but failing bounds).
  const MatD& w = linear.weight().value();
  EXPECT_NEAR(w.mean(), 0.0, 0.05 * b);
  EXPECT_NEAR((w.array() - w.mean()).square().mean(), b * b / 3.0, 0.05 * b * b / 3.0);

  nn::LSTMD lstm(50, 16, rng);
  for (const auto& [name, p] : lstm.named_parameters()) {
    EXPECT_LE(p.value().cwiseAbs().maxCoeff(), 0.25) << name;
    EXPECT_GT(p.value().cwiseAbs().maxCoeff(), 0.2) << name;
  }

  TensorD x = TensorD::zeros(200, 300);
  nn::init::xavier_uniform_(x, rng);
  const double a = std::sqrt(6.0 / 500.0);
  EXPECT_LE(x.value().cwiseAbs().maxCoeff(), a * (1 + 1e-12));
  EXPECT_GT(x.value().cwiseAbs().maxCoeff(), 0.99 * a);
  EXPECT_NEAR((x.value().array() - x.value().mean()).square().mean(), a * a / 3.0, 0.02 * a * a / 3.0);
  nn::init::xavier_uniform_(x, rng, 2.0);
  EXPECT_GT(x.value().cwiseAbs().maxCoeff(), 1.98 * a);

  TensorD u = TensorD::zeros(50, 50);
  nn::init::uniform_(u, 2.0, 3.0, rng);
  EXPECT_GE(u.value().minCoeff(), 2.0);
  EXPECT_LT(u.value().maxCoeff(), 3.0);
  nn::init::zeros_(u);
  EXPECT_EQ(u.value().cwiseAbs().maxCoeff(), 0.0);
  EXPECT_TRUE(throws_nn_error([&] { nn::init::uniform_(u, 1.0, 0.0, rng); }, "low <= high"));
  EXPECT_TRUE(throws_nn_error([&] { nn::LinearD bad(0, 3); }, "positive"));
  EXPECT_TRUE(throws_nn_error([&] { nn::LSTMD bad(3, 0); }, "positive"));
}

TEST(Linear, ShapesOptionsAndErrors) {
  std::mt19937_64 rng(5);
  nn::LinearD linear(nn::LinearOptions(3, 2).bias(false), rng);
  EXPECT_EQ(names_of(linear), std::vector<std::string>{"weight"});
  EXPECT_FALSE(linear.has_bias());
  EXPECT_TRUE(throws_nn_error([&] { (void)linear.bias(); }, "bias(false)"));
  const MatD x = MatD::Random(4, 3);
  const TensorD y = linear.forward(TensorD::constant(x));
  EXPECT_TRUE(nn_test::near(y.value(), MatD(x * linear.weight().value().transpose()), 1e-14));
  const autograd::SparseMatrix<double> sx = x.sparseView();
  EXPECT_TRUE(nn_test::near(linear.forward(sx).value(), y.value(), 1e-14));
  EXPECT_TRUE(throws_nn_error([&] { (void)linear.forward(TensorD::zeros(4, 2)); }, "[4 x 2]"));
  EXPECT_TRUE(throws_nn_error([&] { (void)linear.forward(autograd::SparseMatrix<double>(4, 5)); }, "[4 x 5]"));
  EXPECT_TRUE(throws_nn_error([&] { (void)linear.forward(TensorD()); }, "undefined"));

  // Sparse and dense agree with a bias too, and under NoGradGuard nothing is recorded.
  nn::LinearD biased(3, 2, rng);
  EXPECT_TRUE(nn_test::near(biased.forward(sx).value(), biased.forward(TensorD::constant(x)).value(), 1e-14));
  autograd::NoGradGuard guard;
  EXPECT_FALSE(biased.forward(TensorD::constant(x)).requires_grad());
  EXPECT_FALSE(biased.forward(sx).requires_grad());
}

TEST(LSTM, ZeroStateAndErrors) {
  std::mt19937_64 rng(6);
  nn::LSTMD lstm(3, 2, rng);
  std::vector<TensorD> xs{TensorD::constant(MatD::Random(4, 3)), TensorD::constant(MatD::Random(4, 3))};
  const auto from_zero = lstm.forward(xs);
  const auto explicit_zero = lstm.forward(xs, lstm.initial_state(4));
  EXPECT_EQ(from_zero.last.h.value(), explicit_zero.last.h.value());
  EXPECT_EQ(from_zero.outputs.size(), 2u);
  EXPECT_EQ(from_zero.outputs.back().value(), from_zero.last.h.value());
  // Values stay in (-1, 1) for h and are not all zero.
  EXPECT_LT(from_zero.last.h.value().cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(from_zero.last.h.value().cwiseAbs().maxCoeff(), 0.0);

  EXPECT_TRUE(throws_nn_error([&] { (void)lstm.forward(std::vector<TensorD>{}); }, "empty"));
  std::vector<TensorD> ragged{TensorD::zeros(4, 3), TensorD::zeros(5, 3)};
  EXPECT_TRUE(throws_nn_error([&] { (void)lstm.forward(ragged); }, "batch size"));
  EXPECT_TRUE(throws_nn_error([&] { (void)lstm.forward({TensorD::zeros(4, 2)}); }, "input_size"));
  nn::LSTMStateD wrong{TensorD::zeros(4, 3), TensorD::zeros(4, 2)};
  EXPECT_TRUE(throws_nn_error([&] { (void)lstm.forward(xs, wrong); }, "state.h"));

  nn::LSTMCellD cell(nn::LSTMOptions(3, 2).bias(false), rng);
  EXPECT_EQ(names_of(cell), (std::vector<std::string>{"weight_ih", "weight_hh"}));
  const auto s = cell.forward(TensorD::constant(MatD::Random(4, 3)));
  EXPECT_EQ(s.h.rows(), 4);
  EXPECT_EQ(s.c.cols(), 2);
}

// The gate order is i, f, g, o: with every weight zero, the gate biases
// alone decide the step, so each block can be probed by its effect.
TEST(LSTM, GateOrderIsIFGO) {
  nn::LSTMCellD cell(1, 1);
  for (auto& p : cell.parameters()) p.value().setZero();
  MatD b(1, 4);
  b << 100, -100, 0.5, 100;  // i open, f closed, g = tanh(0.5), o open
  cell.parameter("bias_ih").value() = b;
  const nn::LSTMStateD s0{TensorD::constant(MatD::Constant(1, 1, 0.3)), TensorD::constant(MatD::Constant(1, 1, 7.0))};
  const auto s = cell.forward(TensorD::constant(MatD::Zero(1, 1)), s0);
  EXPECT_NEAR(s.c.item(), std::tanh(0.5), 1e-12);  // the old c (7) is forgotten
  EXPECT_NEAR(s.h.item(), std::tanh(std::tanh(0.5)), 1e-12);
  b << 100, 100, 0.5, -100;  // f open, o closed: c = 7 + tanh(0.5), h = 0
  cell.parameter("bias_ih").value() = b;
  const auto t = cell.forward(TensorD::constant(MatD::Zero(1, 1)), s0);
  EXPECT_NEAR(t.c.item(), 7.0 + std::tanh(0.5), 1e-12);
  EXPECT_NEAR(t.h.item(), 0.0, 1e-12);
}

TEST(Sequential, NamesForwardAndAccess) {
  std::mt19937_64 rng(8);
  nn::SequentialD seq;
  auto& first = seq.emplace_back<nn::LinearD>(4, 3, rng);
  seq.emplace_back<nn::ReLUD>();
  seq.push_back(std::make_unique<nn::LinearD>(3, 2, rng));
  seq.push_back("head", std::make_unique<nn::TanhD>());
  EXPECT_EQ(seq.size(), 4u);
  EXPECT_EQ(names_of(seq), (std::vector<std::string>{"0.weight", "0.bias", "2.weight", "2.bias"}));
  EXPECT_EQ(&seq.at<nn::LinearD>(0), &first);
  EXPECT_TRUE(throws_nn_error([&] { (void)seq.at<nn::LinearD>(1); }, "type"));
  EXPECT_TRUE(throws_nn_error([&] { (void)seq[4]; }, "out of range"));
  EXPECT_TRUE(throws_nn_error([&] { seq.push_back("head", std::make_unique<nn::ReLUD>()); }, "already"));
  EXPECT_EQ(seq.size(), 4u);

  const TensorD x = TensorD::constant(MatD::Random(5, 4));
  const TensorD manual = autograd::tanh(seq.at<nn::LinearD>(2).forward(autograd::relu(first.forward(x))));
  EXPECT_EQ(seq.forward(x).value(), manual.value());
  autograd::sum(seq.forward(x)).backward();
  EXPECT_TRUE(seq.parameter("2.bias").has_grad());

  nn::SequentialD empty;
  EXPECT_EQ(empty.forward(x).impl(), x.impl());
}

}  // namespace
