// msp's side of the LibTorch comparison (docs/performance.md, "Against
// LibTorch 1.13"): one training step (forward, cross_entropy, zero_grad,
// backward, Adam) of a 2-64-2 or 2-512-2 tanh MLP on two spirals, or of a
// one-layer LSTM classifier counting the ones in bit strings, in float32,
// written as a user writes it through the installed package (find_package(msp)
// alone, no C++ standard set, no allocator call: the start-up tuning of Note
// [tuned at start] is what a user gets). One process is one measurement; it
// prints one JSON line (workload.h).
//
//   msp_step --model mlp64|mlp512|lstm --steps N [--warmup N]
#include <string>
#include <vector>

#include "nn/nn.h"
#include "workload.h"

namespace {

using autograd::Tensor;

/// Linear(2, W) -> tanh -> Linear(W, 2), as torch_step.cpp's TwoSpiralsMlp.
struct TwoSpiralsMlp : nn::Module {
  nn::Linear l1, l2;
  explicit TwoSpiralsMlp(int width) : l1(2, width), l2(width, 2) {
    register_module("l1", l1);
    register_module("l2", l2);
  }
  Tensor forward(const Tensor& x) const { return l2.forward(autograd::tanh(l1.forward(x))); }
};

/// LSTM(1, H) over the bits, then Linear(H, classes) on the last hidden state.
struct BitCounter : nn::Module {
  nn::LSTM lstm;
  nn::Linear head;
  BitCounter() : lstm(1, compare::kLstmHidden), head(compare::kLstmHidden, compare::kLstmClasses) {
    register_module("lstm", lstm);
    register_module("head", head);
  }
  Tensor forward(const std::vector<Tensor>& steps) const { return head.forward(lstm.forward(steps).last.h); }
};

const char* tuning_name(autograd::AllocatorTuning t) {
  switch (t) {
    case autograd::AllocatorTuning::Applied:
      return "applied";
    case autograd::AllocatorTuning::KeptUserTunables:
      return "kept GLIBC_TUNABLES";
    case autograd::AllocatorTuning::Unsupported:
      return "unsupported";
    case autograd::AllocatorTuning::Declined:
      return "declined (MSP_MALLOC=default)";
  }
  return "?";
}

}  // namespace

int main(int argc, char** argv) {
  const compare::Args args = compare::parse_args(argc, argv);
  const std::string extra =
      std::string("\"allocator_at_start\": \"") + tuning_name(autograd::allocator_tuning_at_start()) + "\"";

  if (args.model == "lstm") {
    BitCounter net;
    const std::vector<float> bits = compare::bit_strings();
    std::vector<Tensor> steps;
    for (int t = 0; t < compare::kSeqLen; ++t) {
      autograd::Matrix<float> column(compare::kLstmBatch, 1);
      for (int i = 0; i < compare::kLstmBatch; ++i) {
        column(i, 0) = bits[static_cast<std::size_t>(t * compare::kLstmBatch + i)];
      }
      steps.push_back(Tensor::constant(column));
    }
    const std::vector<int> counts = compare::bit_counts();
    nn::optim::Adam adam(net.named_parameters(), nn::optim::AdamOptions().lr(compare::kLr));
    compare::measure_and_print(
        "msp", args,
        [&] {
          Tensor loss = nn::functional::cross_entropy(net.forward(steps), counts);
          adam.zero_grad();
          loss.backward();
          adam.step();
          return static_cast<double>(loss.item());
        },
        extra);
    return 0;
  }

  TwoSpiralsMlp net(compare::mlp_width(args.model));
  const std::vector<float> xy = compare::spiral_points();
  autograd::Matrix<float> points(compare::kMlpBatch, 2);
  for (int i = 0; i < compare::kMlpBatch; ++i) {
    points(i, 0) = xy[static_cast<std::size_t>(2 * i)];
    points(i, 1) = xy[static_cast<std::size_t>(2 * i + 1)];
  }
  const Tensor x = Tensor::constant(points);
  const std::vector<int> labels = compare::spiral_labels();
  nn::optim::Adam adam(net.named_parameters(), nn::optim::AdamOptions().lr(compare::kLr));
  compare::measure_and_print(
      "msp", args,
      [&] {
        Tensor loss = nn::functional::cross_entropy(net.forward(x), labels);
        adam.zero_grad();
        loss.backward();
        adam.step();
        return static_cast<double>(loss.item());
      },
      extra);
  return 0;
}
