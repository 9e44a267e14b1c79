// Classifies two interleaved spirals with an MLP whose depth is a parameter
// (hidden layers in an nn::ModuleListD), trained with cross_entropy (label
// smoothing 0.05) and Adam; accuracy through argmax and eq. The points come
// from the factories (linspace for the angle, randn from a seeded generator
// for the noise). Checks that the accuracy on fresh points is above 0.95.
// Exits 0 on success, 1 on failure.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "nn/nn.h"

using autograd::TensorD;

// A model of configurable depth: `depth` tanh layers of `width`, then logits.
struct Classifier : nn::ModuleD {
  nn::ModuleListD hidden;
  nn::LinearD head;
  Classifier(int depth, int width, std::mt19937_64& rng) : head(width, 2, rng) {
    int in = 2;
    for (int i = 0; i < depth; ++i) {
      hidden.emplace_back<nn::LinearD>(in, width, rng);
      in = width;
    }
    register_module("hidden", hidden);  // parameters hidden.0.weight, ...
    register_module("head", head);
  }
  TensorD forward(TensorD h) const {
    for (std::size_t i = 0; i < hidden.size(); ++i) h = autograd::tanh(hidden.at<nn::LinearD>(i).forward(h));
    return head.forward(h);
  }
};

// n points per spiral: angle t in [0.25, 3 pi], radius t / (3 pi), class k
// rotated by k pi, plus N(0, 0.02^2) noise per coordinate.
void spirals(int n, std::mt19937_64& rng, TensorD& points, std::vector<int>& labels) {
  const TensorD t = autograd::linspace<double>(0.25, 3.0 * M_PI, n);
  const TensorD noise = autograd::randn<double>(2 * n, 2, rng);
  autograd::Matrix<double> p(2 * n, 2);
  labels.assign(static_cast<std::size_t>(2 * n), 0);
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < n; ++i) {
      const double a = t.value()(0, i) + k * M_PI;
      const double r = t.value()(0, i) / (3.0 * M_PI);
      const int row = k * n + i;
      p(row, 0) = r * std::cos(a) + 0.02 * noise.value()(row, 0);
      p(row, 1) = r * std::sin(a) + 0.02 * noise.value()(row, 1);
      labels[static_cast<std::size_t>(row)] = k;
    }
  }
  points = TensorD::constant(p);
}

double accuracy(const Classifier& net, const TensorD& x, const std::vector<int>& labels) {
  autograd::NoGradGuard no_grad;
  autograd::Matrix<double> y(1, static_cast<Eigen::Index>(labels.size()));
  for (std::size_t i = 0; i < labels.size(); ++i) y(0, static_cast<Eigen::Index>(i)) = labels[i];
  // argmax over each row's logits is a [1 x B] row of class indices.
  return autograd::mean(autograd::eq(autograd::argmax(net.forward(x), 1), TensorD::constant(y))).item();
}

int main() {
  std::mt19937_64 rng(11);
  TensorD x, xt;
  std::vector<int> y, yt;
  spirals(100, rng, x, y);
  spirals(100, rng, xt, yt);  // fresh noise

  Classifier net(/*depth=*/3, /*width=*/32, rng);
  nn::optim::AdamD adam(net.named_parameters(), nn::optim::AdamOptions().lr(1e-2));
  const auto options = nn::functional::CrossEntropyOptions().label_smoothing(0.05);
  double loss_value = 0.0;
  for (int step = 0; step < 1500; ++step) {
    TensorD loss = nn::functional::cross_entropy(net.forward(x), y, options);
    adam.zero_grad();
    loss.backward();
    adam.step();
    loss_value = loss.item();
  }
  const double train_acc = accuracy(net, x, y);
  const double test_acc = accuracy(net, xt, yt);
  std::printf("spiral_classifier: %zu parameter tensors, loss %.3g, accuracy %.3f (train) %.3f (fresh points)\n",
              net.named_parameters().size(), loss_value, train_acc, test_acc);
  if (!(test_acc > 0.95)) {
    std::printf("spiral_classifier: FAILED, accuracy %.3f is not above 0.95\n", test_acc);
    return 1;
  }
  std::printf("spiral_classifier: ok\n");
  return 0;
}
