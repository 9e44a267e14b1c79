// An LSTM sequence model (float, the training precision): read a sequence of
// 10 random values in [-1, 1] and output, after the last one, the first one
// (a memory task: the LSTM must carry the first input across 9 distractors).
// nn::LSTM (PyTorch's gate order and initialisation) + nn::Linear read-out,
// Adam on the mean squared error. A model that ignores the first input
// cannot beat the variance of the target, 1/3; this one must reach 0.01 on
// fresh sequences. Exits 0 on success, 1 on failure.
#include <cstdio>
#include <random>
#include <vector>

#include "nn/nn.h"

namespace {

constexpr int kSteps = 10, kBatch = 32, kHidden = 16;

struct Model : nn::Module {
  explicit Model(std::mt19937_64& rng) : lstm(1, kHidden, rng), head(kHidden, 1, rng) {
    register_module("lstm", lstm);
    register_module("head", head);
  }
  autograd::Tensor forward(const std::vector<autograd::Tensor>& xs) const {
    return head.forward(lstm.forward(xs).last.h);  // [B x 1] from the last hidden state
  }
  nn::LSTM lstm;
  nn::Linear head;
};

/// A batch of sequences: xs[t] is [B x 1]; the target is xs[0].
struct Batch {
  std::vector<autograd::Tensor> xs;
  autograd::Tensor target;
};

Batch make_batch(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Batch b;
  for (int t = 0; t < kSteps; ++t) {
    autograd::Matrix<float> x(kBatch, 1);
    for (int i = 0; i < kBatch; ++i) x(i, 0) = u(rng);
    b.xs.push_back(autograd::Tensor::constant(x));
  }
  b.target = b.xs[0];
  return b;
}

}  // namespace

int main() {
  std::mt19937_64 rng(3);
  Model model(rng);
  nn::optim::Adam adam(model.named_parameters(), nn::optim::AdamOptions().lr(1e-2));
  for (int step = 0; step < 600; ++step) {
    const Batch b = make_batch(rng);
    autograd::Tensor loss = nn::functional::mse_loss(model.forward(b.xs), b.target);
    adam.zero_grad();
    loss.backward();
    nn::optim::clip_grad_norm_(model.parameters(), 1.0);
    adam.step();
  }

  autograd::NoGradGuard no_grad;
  double total = 0.0;
  constexpr int kEvalBatches = 20;
  for (int i = 0; i < kEvalBatches; ++i) {
    const Batch b = make_batch(rng);
    total += nn::functional::mse_loss(model.forward(b.xs), b.target).item();
  }
  const double mse = total / kEvalBatches;
  std::printf("lstm_sequence: MSE on fresh sequences %.4g (a model without memory: 0.333)\n", mse);
  if (!(mse < 0.01)) {
    std::printf("lstm_sequence: FAILED, MSE %.4g is not below 0.01\n", mse);
    return 1;
  }
  std::printf("lstm_sequence: ok\n");
  return 0;
}
