// Classifies points of three noisy concentric rings with a regularised MLP,
// as one would in LibTorch: blocks of Linear -> LayerNorm -> GELU -> Dropout
// whose number is a parameter (argv[1], default 2; the blocks in an
// nn::ModuleListD), cross_entropy with some labels missing (ignore_index),
// AdamW with two parameter groups (weight decay on the weight matrices only,
// none on biases and LayerNorm, the usual recipe) and a cosine learning-rate
// schedule. Accuracy in eval() mode (Dropout off) through argmax and eq.
// Checks that the accuracy on fresh points is above 0.9 and that the rate
// ended at eta_min. Exits 0 on success, 1 on failure.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "nn/nn.h"

using autograd::TensorD;

// One hidden block: Linear, LayerNorm, GELU, Dropout.
struct Block : nn::ModuleD {
  nn::LinearD fc;
  nn::LayerNormD norm;
  nn::GELUD act;
  nn::DropoutD drop;
  Block(int in, int width, double p, std::mt19937_64& rng) : fc(in, width, rng), norm(width), drop(p, rng) {
    register_module("fc", fc);
    register_module("norm", norm);
    register_module("act", act);
    register_module("drop", drop);
  }
  TensorD forward(const TensorD& x) { return drop.forward(act.forward(norm.forward(fc.forward(x)))); }
};

// `depth` blocks of `width`, then a linear head to 3 logits.
struct Classifier : nn::ModuleD {
  nn::ModuleListD blocks;
  nn::LinearD head;
  Classifier(int depth, int width, double p, std::mt19937_64& rng) : head(width, 3, rng) {
    int in = 2;
    for (int i = 0; i < depth; ++i) {
      blocks.emplace_back<Block>(in, width, p, rng);
      in = width;
    }
    register_module("blocks", blocks);  // blocks.0.fc.weight, blocks.0.norm.bias, ...
    register_module("head", head);
  }
  TensorD forward(TensorD h) {
    for (std::size_t i = 0; i < blocks.size(); ++i) h = blocks.at<Block>(i).forward(h);
    return head.forward(h);
  }
};

// n points per ring k = 0, 1, 2: radius 0.3 + 0.35 k plus N(0, 0.08^2) (the rings overlap a little), a
// uniform angle. With `unlabeled` > 0 that share of the labels is -100 (the
// default ignore_index: left out of the loss).
void rings(int n, double unlabeled, std::mt19937_64& rng, TensorD& points, std::vector<int>& labels) {
  const TensorD noise = autograd::randn<double>(3 * n, 1, rng);
  const TensorD angle = autograd::rand<double>(3 * n, 1, rng);
  autograd::Matrix<double> p(3 * n, 2);
  labels.assign(static_cast<std::size_t>(3 * n), 0);
  for (int row = 0; row < 3 * n; ++row) {
    const int k = row / n;
    const double r = 0.3 + 0.35 * k + 0.08 * noise.value()(row, 0);
    const double a = 2.0 * M_PI * angle.value()(row, 0);
    p(row, 0) = r * std::cos(a);
    p(row, 1) = r * std::sin(a);
    labels[static_cast<std::size_t>(row)] = nn::init::uniform01(rng) < unlabeled ? -100 : k;
  }
  points = TensorD::constant(p);
}

double accuracy(Classifier& net, const TensorD& x, const std::vector<int>& labels) {
  autograd::NoGradGuard no_grad;
  net.eval();  // Dropout off
  autograd::Matrix<double> y(1, static_cast<Eigen::Index>(labels.size()));
  for (std::size_t i = 0; i < labels.size(); ++i) y(0, static_cast<Eigen::Index>(i)) = labels[i];
  const double acc = autograd::mean(autograd::eq(autograd::argmax(net.forward(x), 1), TensorD::constant(y))).item();
  net.train();
  return acc;
}

int main(int argc, char** argv) {
  const int depth = argc > 1 ? std::atoi(argv[1]) : 2;
  if (depth < 1) {
    std::printf("usage: regularized_classifier [depth >= 1]\n");
    return 1;
  }
  std::mt19937_64 rng(7);
  TensorD x, xt;
  std::vector<int> y, yt;
  rings(100, /*unlabeled=*/0.2, rng, x, y);
  rings(100, /*unlabeled=*/0.0, rng, xt, yt);  // fresh points, all labelled

  Classifier net(depth, /*width=*/32, /*dropout=*/0.1, rng);
  // Two groups: weight decay on the weight matrices of the Linear layers,
  // none on biases and LayerNorm parameters.
  std::vector<std::pair<std::string, TensorD>> decay, no_decay;
  for (const auto& [name, p] : net.named_parameters()) {
    const bool is_matrix = name.ends_with("weight") && name.find("norm") == std::string::npos;
    (is_matrix ? decay : no_decay).emplace_back(name, p);
  }
  using Group = nn::optim::ParamGroup<double, nn::optim::AdamWOptions>;
  nn::optim::AdamWD opt({Group(decay), Group(no_decay, nn::optim::AdamWOptions().lr(1e-2).weight_decay(0.0))},
                        nn::optim::AdamWOptions().lr(1e-2).weight_decay(1e-2));
  const int steps = 600;
  nn::optim::CosineAnnealingLR schedule(opt, /*T_max=*/steps, /*eta_min=*/1e-4);

  double loss_value = 0.0;
  for (int step = 0; step < steps; ++step) {
    TensorD loss = nn::functional::cross_entropy(net.forward(x), y);  // -100 labels are ignored
    opt.zero_grad();
    loss.backward();
    opt.step();
    schedule.step();
    loss_value = loss.item();
  }
  const double test_acc = accuracy(net, xt, yt);
  std::printf(
      "regularized_classifier: depth %d, %zu parameter tensors in %zu groups, loss %.3g, final lr %.3g, "
      "accuracy %.3f (fresh points)\n",
      depth, net.named_parameters().size(), opt.num_param_groups(), loss_value, opt.lr(), test_acc);
  if (!(test_acc > 0.9)) {
    std::printf("regularized_classifier: FAILED, accuracy %.3f is not above 0.9\n", test_acc);
    return 1;
  }
  if (std::abs(opt.lr(0) - 1e-4) > 1e-12 || std::abs(opt.lr(1) - 1e-4) > 1e-12) {
    std::printf("regularized_classifier: FAILED, the schedule did not end at eta_min\n");
    return 1;
  }
  std::printf("regularized_classifier: ok\n");
  return 0;
}
