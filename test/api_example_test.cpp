#include "autograd/autograd.h"
#include "nn/nn.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <random>
#include <stdexcept>
#include <vector>

int main() {
  using autograd::TensorD;  // double precision; autograd::Tensor is float
  using Mat = Eigen::MatrixXd;
  auto check = [](bool ok, const char* what) {
    if (!ok) throw std::runtime_error(what);
  };

  TensorD x = TensorD::leaf(Mat::Random(3, 5), /*requires_grad=*/true);
  nn::LinearD linear(5, 4);  // "weight" [4 x 5], "bias" [1 x 4]
  linear.parameter("weight").value() = Mat::Random(4, 5);
  TensorD y = autograd::relu(linear.forward(x));
  TensorD loss = autograd::sum(autograd::log_softmax(y) * TensorD::constant(Mat::Random(3, 4)));
  loss.backward();
  check(x.grad().rows() == 3 && x.grad().cols() == 5, "grad of x");
  check(linear.parameter("bias").grad().cols() == 4, "grad of bias");
  check(linear.named_parameters().size() == 2, "named parameters");

  nn::LSTMD lstm(7, 4);  // "weight_ih" [16 x 7], "weight_hh" [16 x 4], "bias_ih", "bias_hh" [1 x 16]
  std::vector<TensorD> xs;
  for (int t = 0; t < 5; ++t) xs.push_back(TensorD::constant(Mat::Random(2, 7)));
  nn::LSTMStateD s0{TensorD::constant(Mat::Zero(2, 4)), TensorD::constant(Mat::Zero(2, 4))};
  auto [outputs, last] = lstm.forward(xs, s0);  // outputs[t] is [2 x 4]; last.h and last.c are [2 x 4]
  autograd::sum(last.h).backward();
  check(outputs.size() == 5, "lstm outputs");
  check(lstm.parameter("weight_hh").grad().rows() == 16, "lstm grad");

  std::mt19937_64 rng(7);
  nn::CategoricalD dist(TensorD::leaf(Mat::Random(2, 6), true));
  std::vector<int> actions = dist.sample(rng);  // one action per row
  TensorD lp = dist.log_prob(actions);          // [2 x 1]
  TensorD ent = dist.entropy();                 // [2 x 1]
  check(lp.rows() == 2 && ent.rows() == 2, "categorical");

  TensorD v = TensorD::leaf(Mat::Random(5, 1), true);
  TensorD critic = nn::functional::smooth_l1_loss(v, TensorD::constant(Mat::Zero(5, 1)));
  nn::optim::AdamD adam(linear.parameters(), nn::optim::AdamOptions().lr(1e-3));
  adam.zero_grad();
  autograd::sum(linear.forward(x)).backward();
  adam.step();
  critic.backward();

  Eigen::SparseMatrix<double, Eigen::RowMajor> sx(3, 5);
  sx.insert(0, 2) = 1.0;
  sx.insert(2, 4) = 1.0;
  TensorD sy = linear.forward(sx);  // sparse input batch, same result as the dense one
  check(sy.rows() == 3 && sy.cols() == 4, "sparse linear");

  {
    autograd::NoGradGuard no_grad;
    check(!linear.forward(x).requires_grad(), "no grad mode");
  }
  bool ok =
      autograd::gradcheck([](const std::vector<TensorD>& in) { return autograd::sum(autograd::tanh(in[0]) * in[1]); },
                          {TensorD::leaf(Mat::Random(3, 3), true), TensorD::leaf(Mat::Random(3, 3), true)});
  check(ok, "gradcheck");
  return 0;
}
