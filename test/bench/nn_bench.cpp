// A user's dense model, as issue 30's first-day user wrote it: a training step
// (forward, cross_entropy, zero_grad, backward, Adam) of a 2-W-2 tanh MLP on a
// batch of 256 points in double precision, W = 64 and 512. This binary never
// calls autograd::tune_allocator(): what it measures is the speed a user gets
// without the call (docs/performance.md, "Allocator tuning without a call").
// Compare with GLIBC_TUNABLES= (set, empty) for glibc's own defaults.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "nn/nn.h"

namespace {

using autograd::TensorD;

struct DenseMlp : nn::ModuleD {
  nn::LinearD l1, l2;
  DenseMlp(int width, std::mt19937_64& rng) : l1(2, width, rng), l2(width, 2, rng) {
    register_module("l1", l1);
    register_module("l2", l2);
  }
  TensorD forward(const TensorD& x) const { return l2.forward(autograd::tanh(l1.forward(x))); }
};

void BM_DenseMlpTrainStep(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  constexpr int kBatch = 256;
  std::mt19937_64 rng(5);
  DenseMlp net(width, rng);
  const TensorD x = autograd::randn<double>(kBatch, 2, rng);
  std::vector<int> y(kBatch);
  for (int i = 0; i < kBatch; ++i) y[static_cast<std::size_t>(i)] = i % 2;
  nn::optim::AdamD adam(net.named_parameters(), nn::optim::AdamOptions().lr(1e-3));
  for (auto _ : state) {
    TensorD loss = nn::functional::cross_entropy(net.forward(x), y);
    adam.zero_grad();
    loss.backward();
    adam.step();
    benchmark::DoNotOptimize(loss.value().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DenseMlpTrainStep)->Arg(64)->Arg(512);

}  // namespace
