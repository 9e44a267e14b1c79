// Micro-benchmarks of the tape: the cost of recording and backpropagating one
// small op (so the per-op overhead over the bare Eigen arithmetic is visible),
// and one small-MLP step of the maze agent's shape (a sparse 15600-wide
// observation with ~80 nonzeros -> 50 -> relu -> 12 logits -> log_softmax ->
// pick -> backward). All in float, the training type.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "autograd/autograd.h"

namespace {

namespace ag = autograd;
using ag::Tensor;
using MatF = ag::Matrix<float>;

MatF random_matrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols) {
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  MatF m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

// --- one small op -------------------------------------------------------------

// Baseline: the same arithmetic in bare Eigen (value plus both gradients).
void BM_EigenAdd1x16(benchmark::State& state) {
  std::mt19937 rng(1);
  const MatF a = random_matrix(rng, 1, 16), b = random_matrix(rng, 1, 16), up = MatF::Ones(1, 16);
  MatF ga = MatF::Zero(1, 16), gb = MatF::Zero(1, 16);
  for (auto _ : state) {
    MatF y = a + b;
    benchmark::DoNotOptimize(y.data());
    ga += up;
    gb += up;
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_EigenAdd1x16);

// Forward only with recording off: allocation of the result tensor.
void BM_Add1x16NoGrad(benchmark::State& state) {
  std::mt19937 rng(1);
  const Tensor a = Tensor::leaf(random_matrix(rng, 1, 16), true), b = Tensor::leaf(random_matrix(rng, 1, 16), true);
  ag::NoGradGuard guard;
  for (auto _ : state) {
    Tensor y = a + b;
    benchmark::DoNotOptimize(y.value().data());
  }
}
BENCHMARK(BM_Add1x16NoGrad);

// Record the add, backpropagate an explicit upstream, free the graph.
void BM_Add1x16RecordBackward(benchmark::State& state) {
  std::mt19937 rng(1);
  const Tensor a = Tensor::leaf(random_matrix(rng, 1, 16), true), b = Tensor::leaf(random_matrix(rng, 1, 16), true);
  const MatF up = MatF::Ones(1, 16);
  for (auto _ : state) {
    Tensor y = a + b;
    y.backward(up);
    benchmark::DoNotOptimize(y.value().data());
  }
}
BENCHMARK(BM_Add1x16RecordBackward);

void BM_EigenMatmul1x16x16(benchmark::State& state) {
  std::mt19937 rng(2);
  const MatF x = random_matrix(rng, 1, 16), w = random_matrix(rng, 16, 16), up = MatF::Ones(1, 16);
  MatF gx = MatF::Zero(1, 16), gw = MatF::Zero(16, 16);
  for (auto _ : state) {
    MatF y = x * w;
    benchmark::DoNotOptimize(y.data());
    gx.noalias() += up * w.transpose();
    gw.noalias() += x.transpose() * up;
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_EigenMatmul1x16x16);

void BM_Matmul1x16x16RecordBackward(benchmark::State& state) {
  std::mt19937 rng(2);
  const Tensor x = Tensor::leaf(random_matrix(rng, 1, 16), true), w = Tensor::leaf(random_matrix(rng, 16, 16), true);
  const MatF up = MatF::Ones(1, 16);
  for (auto _ : state) {
    Tensor y = ag::matmul(x, w);
    y.backward(up);
    benchmark::DoNotOptimize(y.value().data());
  }
}
BENCHMARK(BM_Matmul1x16x16RecordBackward);

// --- a small MLP step -------------------------------------------------------------

struct Mlp {
  static constexpr Eigen::Index kIn = 15600, kHidden = 50, kActions = 12, kNonzeros = 80;
  Tensor w1, b1, w2, b2;
  ag::SparseMatrix<float> obs;

  Mlp() {
    std::mt19937 rng(3);
    w1 = Tensor::leaf(random_matrix(rng, kHidden, kIn), true);  // PyTorch Linear layout [out x in]
    b1 = Tensor::leaf(random_matrix(rng, 1, kHidden), true);
    w2 = Tensor::leaf(random_matrix(rng, kHidden, kActions), true);
    b2 = Tensor::leaf(random_matrix(rng, 1, kActions), true);
    std::vector<int> cols(kIn);
    for (int i = 0; i < static_cast<int>(kIn); ++i) cols[static_cast<std::size_t>(i)] = i;
    std::shuffle(cols.begin(), cols.end(), rng);
    cols.resize(kNonzeros);
    std::vector<Eigen::Triplet<float>> t;
    for (int c : cols) t.emplace_back(0, c, 1.0f);  // one-hot features
    obs.resize(1, kIn);
    obs.setFromTriplets(t.begin(), t.end());
  }

  /// -log pi(action | obs): 7 recorded ops.
  Tensor loss(int action) const {
    const Tensor h = ag::relu(ag::sparse_linear(obs, w1, b1));
    const Tensor logits = ag::matmul(h, w2) + b2;
    return -ag::pick(ag::log_softmax(logits), {action});
  }
};

void BM_MlpForwardNoGrad(benchmark::State& state) {
  const Mlp mlp;
  ag::NoGradGuard guard;
  for (auto _ : state) {
    Tensor l = mlp.loss(3);
    benchmark::DoNotOptimize(l.value().data());
  }
}
BENCHMARK(BM_MlpForwardNoGrad);

void BM_MlpStep(benchmark::State& state) {
  const Mlp mlp;
  for (auto _ : state) {
    Tensor l = mlp.loss(3);
    l.backward();
    benchmark::DoNotOptimize(l.value().data());
  }
}
BENCHMARK(BM_MlpStep);

// As above plus zero_grad of every parameter, as an optimizer step does:
// zeroing W1's dense [50 x 15600] gradient dominates the sparse work.
void BM_MlpStepWithZeroGrad(benchmark::State& state) {
  Mlp mlp;
  for (auto _ : state) {
    for (Tensor* p : {&mlp.w1, &mlp.b1, &mlp.w2, &mlp.b2}) p->zero_grad();
    Tensor l = mlp.loss(3);
    l.backward();
    benchmark::DoNotOptimize(l.value().data());
  }
}
BENCHMARK(BM_MlpStepWithZeroGrad);

}  // namespace
