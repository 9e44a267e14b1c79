// Fits a small MLP (1 -> 32 -> 32 -> 1, tanh) to y = sin(2x) on [-1.5, 1.5]
// with Adam, then checks that the mean squared error on points between the
// training points is below 1e-3. Exits 0 on success, 1 on failure.
#include <cmath>
#include <cstdio>
#include <random>

#include "nn/nn.h"

int main() {
  using Mat = autograd::Matrix<double>;
  constexpr int kTrain = 64, kTest = 63;
  Mat x(kTrain, 1), y(kTrain, 1), xt(kTest, 1), yt(kTest, 1);
  for (int i = 0; i < kTrain; ++i) {
    x(i, 0) = -1.5 + 3.0 * i / (kTrain - 1);
    y(i, 0) = std::sin(2.0 * x(i, 0));
  }
  for (int i = 0; i < kTest; ++i) {  // midpoints of the training grid
    xt(i, 0) = -1.5 + 3.0 * (i + 0.5) / (kTrain - 1);
    yt(i, 0) = std::sin(2.0 * xt(i, 0));
  }

  std::mt19937_64 rng(7);
  nn::SequentialD net;
  net.emplace_back<nn::LinearD>(1, 32, rng);
  net.emplace_back<nn::TanhD>();
  net.emplace_back<nn::LinearD>(32, 32, rng);
  net.emplace_back<nn::TanhD>();
  net.emplace_back<nn::LinearD>(32, 1, rng);
  nn::optim::AdamD adam(net.named_parameters(), nn::optim::AdamOptions().lr(1e-2));

  const autograd::TensorD inputs = autograd::TensorD::constant(x), targets = autograd::TensorD::constant(y);
  double loss_value = 0.0;
  for (int step = 0; step < 1500; ++step) {
    autograd::TensorD loss = nn::functional::mse_loss(net.forward(inputs), targets);
    adam.zero_grad();
    loss.backward();
    adam.step();
    loss_value = loss.item();
  }

  autograd::NoGradGuard no_grad;
  const double test_mse =
      nn::functional::mse_loss(net.forward(autograd::TensorD::constant(xt)), autograd::TensorD::constant(yt)).item();
  std::printf("mlp_fit: training MSE %.3g, test MSE %.3g\n", loss_value, test_mse);
  if (!(test_mse < 1e-3)) {
    std::printf("mlp_fit: FAILED, test MSE %.3g is not below 1e-3\n", test_mse);
    return 1;
  }
  std::printf("mlp_fit: ok\n");
  return 0;
}
