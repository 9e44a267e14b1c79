// Full-Jacobian gradient checks (autograd::gradcheck, central differences in
// double) of every nn module, distribution and loss. Module parameters are
// checked by pointing the module's parameter handles at gradcheck's leaves.

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "autograd/autograd.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn::functional::Reduction;

MatD random(std::mt19937_64& rng, Eigen::Index r, Eigen::Index c, double scale = 1.0) {
  MatD m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = scale * (2.0 * nn::init::uniform01(rng) - 1.0);
  return m;
}

TensorD leaf(const MatD& m) { return TensorD::leaf(m, true); }

TEST(Gradcheck, LinearDense) {
  std::mt19937_64 rng(1);
  nn::LinearD linear(4, 3, rng);
  const std::vector<TensorD> inputs{leaf(random(rng, 5, 4)), leaf(linear.weight().value()),
                                    leaf(linear.bias().value())};
  auto fn = [&linear](const std::vector<TensorD>& in) {
    linear.parameter("weight") = in[1];
    linear.parameter("bias") = in[2];
    return autograd::tanh(linear.forward(in[0]));
  };
  const auto r = autograd::gradcheck(fn, inputs);
  EXPECT_TRUE(r) << r.report;
  EXPECT_EQ(r.checked, 15u * (20u + 12u + 3u));

  // Without a bias.
  nn::LinearD nobias(nn::LinearOptions(4, 3).bias(false), rng);
  auto fn2 = [&nobias](const std::vector<TensorD>& in) {
    nobias.parameter("weight") = in[1];
    return nobias.forward(in[0]);
  };
  const auto r2 = autograd::gradcheck(fn2, {leaf(random(rng, 2, 4)), leaf(nobias.weight().value())});
  EXPECT_TRUE(r2) << r2.report;
}

TEST(Gradcheck, LinearSparse) {
  std::mt19937_64 rng(2);
  nn::LinearD linear(6, 3, rng);
  autograd::SparseMatrix<double> x(4, 6);
  x.insert(0, 1) = 0.5;
  x.insert(0, 4) = -1.5;
  x.insert(2, 1) = 2.0;
  x.insert(3, 5) = 1.0;
  x.makeCompressed();
  auto fn = [&](const std::vector<TensorD>& in) {
    linear.parameter("weight") = in[0];
    linear.parameter("bias") = in[1];
    return autograd::tanh(linear.forward(x));
  };
  const auto r = autograd::gradcheck(fn, {leaf(linear.weight().value()), leaf(linear.bias().value())});
  EXPECT_TRUE(r) << r.report;
  // Columns of W that x never touches get exactly zero gradient (0, 2, 3).
  TensorD y = autograd::sum(linear.forward(x));
  linear.zero_grad();
  y.backward();
  EXPECT_EQ(linear.weight().grad().col(0).norm(), 0.0);
  EXPECT_EQ(linear.weight().grad().col(3).norm(), 0.0);
  EXPECT_GT(linear.weight().grad().col(1).norm(), 0.0);
}

TEST(Gradcheck, LSTMCell) {
  std::mt19937_64 rng(3);
  nn::LSTMCellD cell(3, 2, rng);
  std::vector<TensorD> inputs{leaf(random(rng, 2, 3)), leaf(random(rng, 2, 2, 0.5)), leaf(random(rng, 2, 2))};
  for (const std::string n : {"weight_ih", "weight_hh", "bias_ih", "bias_hh"}) {
    inputs.push_back(leaf(cell.parameter(n).value()));
  }
  auto fn = [&cell](const std::vector<TensorD>& in) {
    cell.parameter("weight_ih") = in[3];
    cell.parameter("weight_hh") = in[4];
    cell.parameter("bias_ih") = in[5];
    cell.parameter("bias_hh") = in[6];
    const nn::LSTMStateD s = cell.forward(in[0], nn::LSTMStateD{in[1], in[2]});
    return autograd::concat_cols<double>({s.h, s.c});
  };
  const auto r = autograd::gradcheck(fn, inputs);
  EXPECT_TRUE(r) << r.report;
}

TEST(Gradcheck, LSTMOverSeveralSteps) {
  std::mt19937_64 rng(4);
  nn::LSTMD lstm(3, 2, rng);
  const std::size_t steps = 4;
  std::vector<TensorD> inputs;
  for (std::size_t t = 0; t < steps; ++t) inputs.push_back(leaf(random(rng, 2, 3, 1.5)));
  inputs.push_back(leaf(random(rng, 2, 2, 0.5)));  // h0
  inputs.push_back(leaf(random(rng, 2, 2)));       // c0
  for (const std::string n : {"weight_ih", "weight_hh", "bias_ih", "bias_hh"}) {
    inputs.push_back(leaf(lstm.parameter(n).value()));
  }
  auto fn = [&lstm, steps](const std::vector<TensorD>& in) {
    lstm.parameter("weight_ih") = in[steps + 2];
    lstm.parameter("weight_hh") = in[steps + 3];
    lstm.parameter("bias_ih") = in[steps + 4];
    lstm.parameter("bias_hh") = in[steps + 5];
    const std::vector<TensorD> xs(in.begin(), in.begin() + static_cast<long>(steps));
    auto out = lstm.forward(xs, nn::LSTMStateD{in[steps], in[steps + 1]});
    std::vector<TensorD> parts = out.outputs;
    parts.push_back(out.last.c);
    return autograd::concat_cols(parts);
  };
  const auto r = autograd::gradcheck(fn, inputs);
  EXPECT_TRUE(r) << r.report;
}

TEST(Gradcheck, CategoricalLogProbAndEntropy) {
  std::mt19937_64 rng(5);
  const std::vector<int> actions{2, 0, 4};
  auto log_prob = [&](const std::vector<TensorD>& in) { return nn::CategoricalD(in[0]).log_prob(actions); };
  auto entropy = [](const std::vector<TensorD>& in) { return nn::CategoricalD(in[0]).entropy(); };
  auto probs = [](const std::vector<TensorD>& in) { return nn::CategoricalD(in[0]).probs(); };
  const std::vector<TensorD> logits{leaf(random(rng, 3, 5, 2.0))};
  for (const auto& [name, fn] :
       std::vector<std::pair<std::string, std::function<TensorD(const std::vector<TensorD>&)>>>{
           {"log_prob", log_prob},
           {"entropy", entropy},
           {"probs", probs},
           {"functional::entropy", [](const std::vector<TensorD>& in) { return nn::functional::entropy(in[0]); }},
           {"entropy_from_log_probs",
            [](const std::vector<TensorD>& in) { return nn::functional::entropy_from_log_probs(in[0]); }}}) {
    const auto r = autograd::gradcheck(fn, logits);
    EXPECT_TRUE(r) << name << ": " << r.report;
  }
  // A masked (-inf) category: the finite logits still check.
  MatD masked = random(rng, 2, 4);
  masked(1, 2) = -std::numeric_limits<double>::infinity();
  TensorD m = leaf(masked);
  TensorD ent = nn::CategoricalD(m).entropy();
  autograd::sum(ent).backward();
  EXPECT_TRUE(m.grad().allFinite());
  // Exactly 0 from the entropy; log_softmax's backward adds p * rowsum(g),
  // and Eigen's exp gives p ~ 5.6e-309 rather than 0 at -inf (see functional.cpp).
  EXPECT_LE(std::abs(m.grad()(1, 2)), 1e-300);
  // The masked category changes neither the value nor the other gradients.
  MatD kept_row1(1, 3);
  kept_row1 << masked(1, 0), masked(1, 1), masked(1, 3);
  TensorD k = leaf(kept_row1);
  TensorD kent = nn::CategoricalD(k).entropy();
  autograd::sum(kent).backward();
  EXPECT_NEAR(ent.value()(1, 0), kent.item(), 1e-15);
  EXPECT_NEAR(m.grad()(1, 3), k.grad()(0, 2), 1e-15);
}

TEST(Gradcheck, LossesEveryReduction) {
  std::mt19937_64 rng(6);
  // Differences input - target away from the smooth-L1 kinks at |d| = beta.
  MatD input(2, 3), target(2, 3);
  input << 0.3, -2.0, 1.6, 0.1, 2.5, -0.4;
  target << -0.2, 0.4, 0.1, 0.9, -0.3, 0.3;  // d = 0.5, -2.4, 1.5, -0.8, 2.8, -0.7
  const std::vector<TensorD> inputs{leaf(input), leaf(target)};
  for (Reduction red : {Reduction::None, Reduction::Mean, Reduction::Sum}) {
    SCOPED_TRACE(static_cast<int>(red));
    auto mse = [red](const std::vector<TensorD>& in) { return nn::functional::mse_loss(in[0], in[1], red); };
    const auto r1 = autograd::gradcheck(mse, inputs);
    EXPECT_TRUE(r1) << "mse: " << r1.report;
    for (double beta : {1.0, 2.0, 0.0}) {
      // beta 2 has its kink at |d| = 2; beta 0 at d = 0: none of the d above.
      auto sl1 = [red, beta](const std::vector<TensorD>& in) {
        return nn::functional::smooth_l1_loss(in[0], in[1], red, beta);
      };
      const auto r2 = autograd::gradcheck(sl1, inputs);
      EXPECT_TRUE(r2) << "smooth_l1 beta " << beta << ": " << r2.report;
    }
  }
}

TEST(Gradcheck, SequentialMlp) {
  std::mt19937_64 rng(7);
  nn::SequentialD seq;
  seq.emplace_back<nn::LinearD>(3, 4, rng);
  seq.emplace_back<nn::TanhD>();
  seq.emplace_back<nn::LinearD>(4, 2, rng);
  const std::vector<TensorD> inputs{leaf(random(rng, 3, 3)), leaf(seq.parameter("0.weight").value()),
                                    leaf(seq.parameter("2.weight").value())};
  auto fn = [&seq](const std::vector<TensorD>& in) {
    seq.parameter("0.weight") = in[1];
    seq.parameter("2.weight") = in[2];
    return seq.forward(in[0]);
  };
  const auto r = autograd::gradcheck(fn, inputs);
  EXPECT_TRUE(r) << r.report;
}

}  // namespace
