// LibTorch's side of the comparison (docs/performance.md, "Against LibTorch
// 1.13"): the same three training steps as msp_step.cpp, written as a
// LibTorch user writes them (torch::nn modules, torch::optim::Adam,
// torch::nn::functional::cross_entropy), float32 (LibTorch's default dtype),
// on the same data (workload.h), with torch::set_num_threads(1) and
// set_num_interop_threads(1): one thread, as msp. No allocator call either:
// LibTorch's CPU allocator over glibc's defaults is what its user gets.
//
//   torch_step --model mlp64|mlp512|lstm --steps N [--warmup N]
#include <torch/torch.h>

#include <string>
#include <vector>

#include "workload.h"

namespace {

/// Linear(2, W) -> tanh -> Linear(W, 2), as msp_step.cpp's TwoSpiralsMlp.
struct TwoSpiralsMlpImpl : torch::nn::Module {
  torch::nn::Linear l1{nullptr}, l2{nullptr};
  explicit TwoSpiralsMlpImpl(int width) {
    l1 = register_module("l1", torch::nn::Linear(2, width));
    l2 = register_module("l2", torch::nn::Linear(width, 2));
  }
  torch::Tensor forward(const torch::Tensor& x) { return l2->forward(torch::tanh(l1->forward(x))); }
};
TORCH_MODULE(TwoSpiralsMlp);

/// LSTM(1, H) over the bits [T x B x 1], then Linear(H, classes) on h_n.
struct BitCounterImpl : torch::nn::Module {
  torch::nn::LSTM lstm{nullptr};
  torch::nn::Linear head{nullptr};
  BitCounterImpl() {
    lstm = register_module("lstm", torch::nn::LSTM(torch::nn::LSTMOptions(1, compare::kLstmHidden)));
    head = register_module("head", torch::nn::Linear(compare::kLstmHidden, compare::kLstmClasses));
  }
  torch::Tensor forward(const torch::Tensor& bits) {
    auto out = lstm->forward(bits);
    const torch::Tensor h_n = std::get<0>(std::get<1>(out));  // [1 x B x H]
    return head->forward(h_n.squeeze(0));
  }
};
TORCH_MODULE(BitCounter);

torch::Tensor labels_tensor(const std::vector<int>& y) {
  std::vector<int64_t> v(y.begin(), y.end());
  return torch::tensor(v, torch::kLong);
}

}  // namespace

int main(int argc, char** argv) {
  const compare::Args args = compare::parse_args(argc, argv);
  torch::set_num_threads(1);
  torch::set_num_interop_threads(1);
  const std::string extra = "\"torch_threads\": " + std::to_string(torch::get_num_threads());

  auto train = [&](auto& net, const torch::Tensor& x, const torch::Tensor& y) {
    torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(compare::kLr));
    compare::measure_and_print(
        "libtorch", args,
        [&] {
          torch::Tensor loss = torch::nn::functional::cross_entropy(net->forward(x), y);
          adam.zero_grad();
          loss.backward();
          adam.step();
          return loss.item<double>();
        },
        extra);
  };

  if (args.model == "lstm") {
    BitCounter net;
    std::vector<float> bits = compare::bit_strings();
    const torch::Tensor x = torch::from_blob(bits.data(), {compare::kSeqLen, compare::kLstmBatch, 1}).clone();
    train(net, x, labels_tensor(compare::bit_counts()));
    return 0;
  }
  TwoSpiralsMlp net(compare::mlp_width(args.model));
  std::vector<float> xy = compare::spiral_points();
  const torch::Tensor x = torch::from_blob(xy.data(), {compare::kMlpBatch, 2}).clone();
  train(net, x, labels_tensor(compare::spiral_labels()));
  return 0;
}
