// Optimizers: every option against PyTorch 1.13's update written out
// element by element, state export/import by name, argument checks, and
// clip_grad_norm_. (The plain Adam/SGD/RMSprop paths are also compared with
// PyTorch itself in golden_test.cpp.)

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn::optim::NamedMatrices;

// The test objective f(p) = sum(A p^2) + sum(C p), gradient 2 A p + C, with
// A > 0 so that it has a minimum.
struct Problem {
  MatD A, C, p0;
  explicit Problem(std::uint64_t seed) : A(3, 4), C(3, 4), p0(3, 4) {
    std::mt19937_64 rng(seed);
    for (Eigen::Index i = 0; i < A.size(); ++i) {
      A.data()[i] = 0.2 + nn::init::uniform01(rng);
      C.data()[i] = 2.0 * nn::init::uniform01(rng) - 1.0;
      p0.data()[i] = 2.0 * nn::init::uniform01(rng) - 1.0;
    }
  }
  MatD grad(const MatD& p) const { return (2.0 * A.array() * p.array() + C.array()).matrix(); }
  // One backward of f into p's gradient.
  template <typename T>
  void backward(autograd::BasicTensor<T>& p) const {
    using Tensor = autograd::BasicTensor<T>;
    const Tensor a = Tensor::constant(A.cast<T>()), c = Tensor::constant(C.cast<T>());
    autograd::add(autograd::sum(autograd::mul(a, autograd::mul(p, p))), autograd::sum(autograd::mul(c, p))).backward();
  }
};

// PyTorch 1.13's torch.optim._functional updates for one scalar parameter,
// transcribed from torch/optim/{adam,rmsprop,sgd}.py (_single_tensor_*).
struct RefAdam {
  double lr, b1, b2, eps, wd;
  bool amsgrad;
  double m = 0, v = 0, vmax = 0;
  int t = 0;
  void step(double& p, double g) {
    ++t;
    if (wd != 0) g = g + wd * p;
    m = m * b1 + (1 - b1) * g;
    v = v * b2 + (1 - b2) * g * g;
    const double bc1 = 1 - std::pow(b1, t), bc2 = 1 - std::pow(b2, t);
    double denom;
    if (amsgrad) {
      vmax = std::max(vmax, v);
      denom = std::sqrt(vmax) / std::sqrt(bc2) + eps;
    } else {
      denom = std::sqrt(v) / std::sqrt(bc2) + eps;
    }
    p = p - (lr / bc1) * m / denom;
  }
};

struct RefRMSprop {
  double lr, alpha, eps, wd, momentum;
  bool centered;
  double sq = 0, ga = 0, buf = 0;
  void step(double& p, double g) {
    if (wd != 0) g = g + wd * p;
    sq = alpha * sq + (1 - alpha) * g * g;
    double avg;
    if (centered) {
      ga = alpha * ga + (1 - alpha) * g;
      avg = std::sqrt(sq - ga * ga);
    } else {
      avg = std::sqrt(sq);
    }
    avg += eps;
    if (momentum > 0) {
      buf = momentum * buf + g / avg;
      p = p - lr * buf;
    } else {
      p = p - lr * g / avg;
    }
  }
};

struct RefSGD {
  double lr, momentum, dampening, wd;
  bool nesterov;
  bool has_buf = false;
  double buf = 0;
  void step(double& p, double g) {
    double d = g;
    if (wd != 0) d = d + wd * p;
    if (momentum != 0) {
      if (!has_buf) {
        buf = d;
        has_buf = true;
      } else {
        buf = momentum * buf + (1 - dampening) * d;
      }
      d = nesterov ? d + momentum * buf : buf;
    }
    p = p - lr * d;
  }
};

// Runs `steps` of `opt` on the problem and of one reference per entry.
template <class Ref>
void compare_with_reference(const Problem& prob, nn::optim::Optimizer<double>& opt, TensorD& p, const Ref& proto,
                            int steps = 15) {
  MatD ref_p = prob.p0;
  std::vector<Ref> refs(static_cast<std::size_t>(ref_p.size()), proto);
  for (int k = 0; k < steps; ++k) {
    opt.zero_grad();
    prob.backward(p);
    opt.step();
    const MatD g = prob.grad(ref_p);
    for (Eigen::Index i = 0; i < ref_p.size(); ++i)
      refs[static_cast<std::size_t>(i)].step(ref_p.data()[i], g.data()[i]);
    ASSERT_TRUE(nn_test::near(p.value(), ref_p, 1e-12)) << "after step " << k + 1;
  }
}

TEST(Adam, EveryOptionMatchesPyTorchFormula) {
  const Problem prob(1);
  struct Case {
    nn::optim::AdamOptions o;
    RefAdam ref;
  };
  const std::vector<Case> cases{
      {nn::optim::AdamOptions(), {1e-3, 0.9, 0.999, 1e-8, 0.0, false}},
      {nn::optim::AdamOptions().lr(0.05).amsgrad(true), {0.05, 0.9, 0.999, 1e-8, 0.0, true}},
      {nn::optim::AdamOptions().lr(0.02).betas(0.5, 0.9).eps(1e-3).weight_decay(0.3).amsgrad(true),
       {0.02, 0.5, 0.9, 1e-3, 0.3, true}},
      {nn::optim::AdamOptions().lr(0.1).weight_decay(0.05), {0.1, 0.9, 0.999, 1e-8, 0.05, false}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    TensorD p = TensorD::leaf(prob.p0, true);
    nn::optim::AdamD adam(std::vector<TensorD>{p}, cases[i].o);
    compare_with_reference(prob, adam, p, cases[i].ref);
  }
}

TEST(Adam, AmsgradKeepsTheMaximum) {
  const Problem prob(2);
  TensorD p = TensorD::leaf(prob.p0, true);
  nn::optim::AdamD adam({{"p", p}}, nn::optim::AdamOptions().lr(0.3).amsgrad(true));
  for (int k = 0; k < 20; ++k) {
    adam.zero_grad();
    prob.backward(p);
    adam.step();
  }
  const NamedMatrices<double> s = adam.state();
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].first, "p.step");
  EXPECT_EQ(s[1].first, "p.exp_avg");
  EXPECT_EQ(s[2].first, "p.exp_avg_sq");
  EXPECT_EQ(s[3].first, "p.max_exp_avg_sq");
  EXPECT_TRUE((s[3].second.array() >= s[2].second.array()).all());
  EXPECT_TRUE((s[3].second.array() > s[2].second.array()).any());  // the second moment fell somewhere
}

TEST(RMSprop, EveryOptionMatchesPyTorchFormula) {
  const Problem prob(3);
  struct Case {
    nn::optim::RMSpropOptions o;
    RefRMSprop ref;
  };
  const std::vector<Case> cases{
      {nn::optim::RMSpropOptions(), {1e-2, 0.99, 1e-8, 0.0, 0.0, false}},
      {nn::optim::RMSpropOptions().lr(3e-3).alpha(0.97).eps(1e-6), {3e-3, 0.97, 1e-6, 0.0, 0.0, false}},
      {nn::optim::RMSpropOptions().momentum(0.8), {1e-2, 0.99, 1e-8, 0.0, 0.8, false}},
      {nn::optim::RMSpropOptions().centered(true).weight_decay(0.1), {1e-2, 0.99, 1e-8, 0.1, 0.0, true}},
      {nn::optim::RMSpropOptions().lr(0.02).centered(true).momentum(0.5).alpha(0.9), {0.02, 0.9, 1e-8, 0.0, 0.5, true}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    TensorD p = TensorD::leaf(prob.p0, true);
    nn::optim::RMSpropD opt(std::vector<TensorD>{p}, cases[i].o);
    compare_with_reference(prob, opt, p, cases[i].ref);
  }
}

TEST(SGD, EveryOptionMatchesPyTorchFormula) {
  const Problem prob(4);
  struct Case {
    nn::optim::SGDOptions o;
    RefSGD ref;
  };
  const std::vector<Case> cases{
      {nn::optim::SGDOptions(0.1), {0.1, 0.0, 0.0, 0.0, false}},
      {nn::optim::SGDOptions(0.05).momentum(0.9).nesterov(true), {0.05, 0.9, 0.0, 0.0, true}},
      {nn::optim::SGDOptions(0.05).momentum(0.7).dampening(0.3).weight_decay(0.2), {0.05, 0.7, 0.3, 0.2, false}},
      {nn::optim::SGDOptions(0.02).weight_decay(0.5), {0.02, 0.0, 0.0, 0.5, false}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    TensorD p = TensorD::leaf(prob.p0, true);
    nn::optim::SGDD opt(std::vector<TensorD>{p}, cases[i].o);
    compare_with_reference(prob, opt, p, cases[i].ref);
  }
}

// Each optimizer configuration, built over two named parameters.
using Factory =
    std::function<std::unique_ptr<nn::optim::Optimizer<double>>(std::vector<std::pair<std::string, TensorD>>)>;

std::vector<std::pair<std::string, Factory>> factories() {
  using namespace nn::optim;
  return {
      {"adam", [](auto p) { return std::make_unique<AdamD>(p, AdamOptions().lr(0.05)); }},
      {"adam_amsgrad_wd",
       [](auto p) { return std::make_unique<AdamD>(p, AdamOptions().lr(0.05).amsgrad(true).weight_decay(0.1)); }},
      {"rmsprop", [](auto p) { return std::make_unique<RMSpropD>(p, RMSpropOptions()); }},
      {"rmsprop_centered_momentum",
       [](auto p) { return std::make_unique<RMSpropD>(p, RMSpropOptions().centered(true).momentum(0.9)); }},
      {"sgd", [](auto p) { return std::make_unique<SGDD>(p, SGDOptions(0.05)); }},
      {"sgd_nesterov", [](auto p) { return std::make_unique<SGDD>(p, SGDOptions(0.05).momentum(0.9).nesterov(true)); }},
  };
}

TEST(OptimizerState, RoundTripContinuesTheSameTrajectory) {
  const Problem prob(5);
  for (const auto& [name, make] : factories()) {
    SCOPED_TRACE(name);
    TensorD a = TensorD::leaf(prob.p0, true), b = TensorD::leaf(prob.p0.transpose(), true);
    auto opt = make({{"actor.weight", a}, {"critic.weight", b}});
    auto run = [&](nn::optim::Optimizer<double>& o, TensorD& x, TensorD& y, int steps) {
      for (int k = 0; k < steps; ++k) {
        o.zero_grad();
        prob.backward(x);
        autograd::sum(autograd::square(y)).backward();
        o.step();
      }
    };
    run(*opt, a, b, 5);
    const NamedMatrices<double> saved = opt->state();
    // Names are "<param>.<slot>", parameter by parameter, step first.
    ASSERT_FALSE(saved.empty());
    EXPECT_EQ(saved.front().first, "actor.weight.step");
    EXPECT_EQ(saved.front().second(0, 0), 5.0);
    for (const auto& [key, m] : saved) {
      const bool actor = key.rfind("actor.weight.", 0) == 0, critic = key.rfind("critic.weight.", 0) == 0;
      EXPECT_TRUE(actor || critic) << key;
    }

    // A fresh optimizer over copies of the parameters, loaded with the state
    // (in reverse order: only names matter), continues identically.
    const MatD saved_a = a.value(), saved_b = b.value();
    TensorD a2 = TensorD::leaf(saved_a, true), b2 = TensorD::leaf(saved_b, true);
    auto opt2 = make({{"actor.weight", a2}, {"critic.weight", b2}});
    opt2->load_state(NamedMatrices<double>(saved.rbegin(), saved.rend()));
    run(*opt, a, b, 4);
    run(*opt2, a2, b2, 4);
    EXPECT_EQ(a.value(), a2.value());
    EXPECT_EQ(b.value(), b2.value());
    EXPECT_EQ(opt->state(), opt2->state());

    // Without the state, the same continuation differs (the state matters),
    // except for plain SGD, which has none.
    TensorD a4 = TensorD::leaf(saved_a, true), b4 = TensorD::leaf(saved_b, true);
    auto opt4 = make({{"actor.weight", a4}, {"critic.weight", b4}});
    run(*opt4, a4, b4, 4);
    if (name == "sgd") {
      EXPECT_EQ(a4.value(), a.value());
    } else {
      EXPECT_NE(a4.value(), a.value());
    }
  }
}

TEST(OptimizerState, LoadStateRejectsBadEntriesAndChangesNothing) {
  const Problem prob(6);
  TensorD p = TensorD::leaf(prob.p0, true);
  nn::optim::AdamD adam({{"w", p}}, nn::optim::AdamOptions().lr(0.1));
  for (int k = 0; k < 3; ++k) {
    adam.zero_grad();
    prob.backward(p);
    adam.step();
  }
  const NamedMatrices<double> good = adam.state();
  auto expect_error = [&](NamedMatrices<double> s, const std::string& part) {
    try {
      adam.load_state(s);
      ADD_FAILURE() << "no error for " << part;
    } catch (const nn::Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_EQ(adam.state(), good);  // unchanged
  };
  NamedMatrices<double> s = good;
  s.pop_back();
  expect_error(s, "'w.exp_avg_sq' is missing");
  s = good;
  s.emplace_back("w.momentum_buffer", prob.p0);
  expect_error(s, "unexpected state entry 'w.momentum_buffer'");
  s = good;
  s[1].second = MatD::Zero(4, 3);
  expect_error(s, "'w.exp_avg' is [4 x 3]");
  s = good;
  s[0].second(0, 0) = 2.5;
  expect_error(s, "non-negative integer");
  s = good;
  s[0].second(0, 0) = 2.1e20;  // an integer, but beyond std::int64_t (fuzz_checkpoint's finding)
  expect_error(s, "below 2^53");
  s = good;
  s[0].second(0, 0) = 9007199254740992.0;  // 2^53 itself
  expect_error(s, "below 2^53");
  s = good;
  s.push_back(good[1]);
  expect_error(s, "more than once");
  // An optimizer with other slots (amsgrad) refuses the plain Adam state.
  nn::optim::AdamD ams({{"w", p}}, nn::optim::AdamOptions().amsgrad(true));
  EXPECT_THROW(ams.load_state(good), nn::Error);
}

TEST(Optimizer, StateBeforeAnyStepAndUnnamedParameters) {
  TensorD a = TensorD::leaf(MatD::Ones(2, 2), true), b = TensorD::leaf(MatD::Ones(1, 3), true);
  nn::optim::SGDD sgd(std::vector<TensorD>{a, b}, nn::optim::SGDOptions(0.1).momentum(0.5));
  const auto s = sgd.state();
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].first, "0.step");
  EXPECT_EQ(s[1].first, "0.momentum_buffer");
  EXPECT_EQ(s[1].second, MatD::Zero(2, 2));
  EXPECT_EQ(s[2].first, "1.step");
  EXPECT_EQ(sgd.named_params()[1].first, "1");
}

TEST(Optimizer, SkipsParametersWithoutGradient) {
  TensorD used = TensorD::leaf(MatD::Ones(1, 2), true), unused = TensorD::leaf(MatD::Ones(1, 2), true);
  nn::optim::AdamD adam({{"used", used}, {"unused", unused}}, nn::optim::AdamOptions().lr(0.1));
  autograd::sum(used).backward();
  adam.step();
  EXPECT_EQ(unused.value(), MatD::Ones(1, 2));
  EXPECT_NE(used.value(), MatD::Ones(1, 2));
  const auto s = adam.state();
  EXPECT_EQ(s[0].second(0, 0), 1.0);  // used.step
  EXPECT_EQ(s[3].first, "unused.step");
  EXPECT_EQ(s[3].second(0, 0), 0.0);
  // zero_grad keeps zero gradients (PyTorch 1.13's set_to_none=False): a zero
  // gradient is still a step for Adam (its moments decay).
  adam.zero_grad();
  EXPECT_EQ(used.grad(), MatD::Zero(1, 2));
  const MatD before = used.value();
  adam.step();
  EXPECT_EQ(adam.state()[0].second(0, 0), 2.0);
  EXPECT_NE(used.value(), before);  // the first moment still moves it
}

TEST(Optimizer, LearningRateAndArgumentChecks) {
  TensorD p = TensorD::leaf(MatD::Ones(1, 2), true);
  nn::optim::AdamD adam({{"p", p}});
  EXPECT_EQ(adam.lr(), 1e-3);
  adam.set_lr(0.0);
  autograd::sum(p).backward();
  adam.step();
  EXPECT_EQ(p.value(), MatD::Ones(1, 2));  // lr 0 changes nothing
  EXPECT_THROW(adam.set_lr(-1.0), nn::Error);

  using namespace nn::optim;
  EXPECT_THROW(AdamD({{"p", p}}, AdamOptions().lr(-1)), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}}, AdamOptions().betas(1.0, 0.9)), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}}, AdamOptions().betas(0.9, -0.1)), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}}, AdamOptions().eps(-1)), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}}, AdamOptions().weight_decay(-1)), nn::Error);
  EXPECT_THROW(RMSpropD({{"p", p}}, RMSpropOptions().alpha(-0.5)), nn::Error);
  EXPECT_THROW(RMSpropD({{"p", p}}, RMSpropOptions().momentum(-0.5)), nn::Error);
  EXPECT_THROW(SGDD({{"p", p}}, SGDOptions(0.1).nesterov(true)), nn::Error);
  EXPECT_THROW(SGDD({{"p", p}}, SGDOptions(0.1).momentum(0.9).dampening(0.1).nesterov(true)), nn::Error);
  EXPECT_THROW(SGDD({{"p", p}}, SGDOptions(-0.1)), nn::Error);

  EXPECT_THROW(AdamD(std::vector<TensorD>{}), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}, {"p", TensorD::leaf(MatD::Ones(1, 1), true)}}), nn::Error);
  EXPECT_THROW(AdamD({{"p", p}, {"q", p}}), nn::Error);
  EXPECT_THROW(AdamD({{"s", autograd::add(p, p)}}), nn::Error);
  EXPECT_THROW(AdamD({{"", p}}), nn::Error);
}

TEST(Optimizer, FloatMatchesDouble) {
  const Problem prob(7);
  TensorD pd = TensorD::leaf(prob.p0, true);
  autograd::Tensor pf = autograd::Tensor::leaf(prob.p0.cast<float>(), true);
  nn::optim::AdamD ad({{"p", pd}}, nn::optim::AdamOptions().lr(0.05).amsgrad(true));
  nn::optim::Adam af({{"p", pf}}, nn::optim::AdamOptions().lr(0.05).amsgrad(true));
  for (int k = 0; k < 20; ++k) {
    ad.zero_grad();
    af.zero_grad();
    prob.backward(pd);
    prob.backward(pf);
    ad.step();
    af.step();
  }
  EXPECT_TRUE(nn_test::near(pf.value(), pd.value(), 1e-5));
}

TEST(ClipGradNorm, ScalesToMaxNorm) {
  TensorD a = TensorD::leaf(MatD::Zero(1, 2), true), b = TensorD::leaf(MatD::Zero(1, 1), true);
  TensorD none = TensorD::leaf(MatD::Zero(1, 1), true);  // never gets a gradient
  // A backward gives a and b (zero) gradients; then set their values.
  autograd::sum(autograd::mul_scalar(a, 0.0)).backward();
  autograd::sum(autograd::mul_scalar(b, 0.0)).backward();
  ASSERT_TRUE(a.has_grad() && b.has_grad());
  a.mutable_grad() << 3.0, 4.0;
  b.mutable_grad() << 12.0;
  const double total = nn::optim::clip_grad_norm_<double>({a, b, none}, 6.5);
  EXPECT_DOUBLE_EQ(total, 13.0);
  const double coef = 6.5 / (13.0 + 1e-6);
  EXPECT_DOUBLE_EQ(a.grad()(0, 0), 3.0 * coef);
  EXPECT_DOUBLE_EQ(b.grad()(0, 0), 12.0 * coef);
  // Below the limit nothing changes.
  const double again = nn::optim::clip_grad_norm_({a, b}, 100.0);
  EXPECT_NEAR(again, 6.5, 1e-6);
  EXPECT_DOUBLE_EQ(b.grad()(0, 0), 12.0 * coef);
  EXPECT_THROW(nn::optim::clip_grad_norm_<double>({a}, -1.0), nn::Error);

  std::mt19937_64 rng(1);
  nn::Linear linear(3, 2, rng);
  autograd::sum(linear.forward(autograd::Tensor::constant(autograd::Matrix<float>::Ones(4, 3)))).backward();
  const double before = nn::optim::clip_grad_norm_(linear.parameters(), 1.0);
  EXPECT_GT(before, 1.0);
  EXPECT_NEAR(nn::optim::clip_grad_norm_(linear.parameters(), 1e9), 1.0, 1e-5);
}

// Seeded "learns a tiny task": Adam and RMSprop fit a linear regression.
TEST(Optimizer, FitsALinearRegression) {
  std::mt19937_64 rng(8);
  MatD X(64, 3), w_true(3, 1);
  w_true << 1.5, -2.0, 0.5;
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = 2.0 * nn::init::uniform01(rng) - 1.0;
  const TensorD x = TensorD::constant(X), y = TensorD::constant(MatD(X * w_true));
  for (int which = 0; which < 2; ++which) {
    nn::LinearD model(3, 1, rng);
    std::unique_ptr<nn::optim::Optimizer<double>> opt;
    if (which == 0)
      opt = std::make_unique<nn::optim::AdamD>(model.named_parameters(), nn::optim::AdamOptions().lr(0.05));
    if (which == 1) opt = std::make_unique<nn::optim::RMSpropD>(model.named_parameters());
    const double initial = nn::functional::mse_loss(model.forward(x), y).item();
    for (int k = 0; k < 400; ++k) {
      opt->zero_grad();
      nn::functional::mse_loss(model.forward(x), y).backward();
      opt->step();
    }
    const double final_loss = nn::functional::mse_loss(model.forward(x), y).item();
    EXPECT_LT(final_loss, 1e-3 * initial) << which;
    EXPECT_NEAR(model.weight().value()(0, 0), 1.5, 0.05) << which;
  }
}

}  // namespace
