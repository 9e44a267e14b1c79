// A measurement aid for docs/performance.md ("Where the trainer's time goes",
// "What to cut first"), not part of the build and not library code: the
// rollout kernels of selfplay/kernels.h as they were before issue 31's cuts
// (copied here, the `_now` functions, since the library has the cut versions
// now; test/selfplay/kernels_test.cpp holds the same copies), beside variants that keep
// every output's floating-point operations in the same order, run on varying
// inputs and compared bit for bit. Under callgrind the inclusive cost of each
// function divided by the calls gives the instructions per call the document
// quotes.
//
//   g++ -I. -isystem /usr/include/eigen3 -O3 -DNDEBUG -ffp-contract=off -std=c++20
//       -o /tmp/kernel_variants bench/profile/kernel_variants.cpp   (one line)
//   /tmp/kernel_variants 2000    # prints the mismatches (0 expected)
//   valgrind --tool=callgrind --callgrind-out-file=/tmp/kv.out /tmp/kernel_variants 2000
//   callgrind_annotate --inclusive=yes --threshold=100 /tmp/kv.out | grep -E 'kv_'
//
// Each function is called N times (the argument, default 1000).

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <span>
#include <vector>

#include "selfplay/kernels.h"

namespace {

using MatF = autograd::Matrix<float>;
namespace kernels = selfplay::kernels;

// --- the sparse first layer (maze: F = 50, 40 ones) ---------------------------------

__attribute__((noinline)) void kv_sparse_now(const MatF& wt, const float* b, std::span<const std::int32_t> ones,
                                             float* h) {
  const Eigen::Index F = wt.cols();
  for (Eigen::Index f = 0; f < F; ++f) h[f] = b[f];
  for (std::int32_t j : ones) {
    const float* row = wt.data() + static_cast<Eigen::Index>(j) * F;
    for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
  }
  for (Eigen::Index f = 0; f < F; ++f) h[f] = h[f] > 0.f ? h[f] : 0.f;
}

// F = 50 held in 12 SSE registers and 2 scalars; the rows are added in index
// order, as kernels::sparse_features adds them. _mm_max_ps(v, 0) is relu's
// `v > 0 ? v : 0` (both give +0 for -0 and for NaN).
__attribute__((noinline)) void kv_sparse_registers(const MatF& wt, const float* b, std::span<const std::int32_t> ones,
                                                   float* h) {
  const Eigen::Index F = wt.cols();
  __m128 a[12];
  for (int k = 0; k < 12; ++k) a[k] = _mm_loadu_ps(b + 4 * k);
  float t0 = b[48], t1 = b[49];
  for (std::int32_t j : ones) {
    const float* r = wt.data() + static_cast<Eigen::Index>(j) * F;
    for (int k = 0; k < 12; ++k) a[k] = _mm_add_ps(a[k], _mm_loadu_ps(r + 4 * k));
    t0 += r[48];
    t1 += r[49];
  }
  const __m128 zero = _mm_setzero_ps();
  for (int k = 0; k < 12; ++k) _mm_storeu_ps(h + 4 * k, _mm_max_ps(a[k], zero));
  h[48] = t0 > 0.f ? t0 : 0.f;
  h[49] = t1 > 0.f ? t1 : 0.f;
}

// --- the actor (maze: 11 x 50) ------------------------------------------------------

__attribute__((noinline)) void kv_linear_now(const MatF& w, const float* b, const float* x, float* y) {
  kernels::linear<float>(w, b, x, y);
}

// W transposed [in x out]: every output still accumulates b + w0 x0 + w1 x1 + ...
__attribute__((noinline)) void kv_linear_transposed(const MatF& wt, const float* b, const float* x, float* y) {
  const Eigen::Index in = wt.rows(), out = wt.cols();
  float acc[64];
  for (Eigen::Index o = 0; o < out; ++o) acc[o] = b[o];
  for (Eigen::Index i = 0; i < in; ++i) {
    const float xi = x[i];
    const float* row = wt.data() + i * out;
    for (Eigen::Index o = 0; o < out; ++o) acc[o] += row[o] * xi;
  }
  for (Eigen::Index o = 0; o < out; ++o) y[o] = acc[o];
}

// --- Acrobot's dense first layer (6 inputs, F = 10, goal half zero) ---------------------

__attribute__((noinline)) void kv_dense_now(const MatF& w, const float* b, const double* x, float* h) {
  for (Eigen::Index f = 0; f < w.rows(); ++f) {
    const float* row = w.data() + f * w.cols();
    float acc = b[f];
    for (Eigen::Index i = 0; i < 6; ++i) acc += row[i] * static_cast<float>(x[i]);
    h[f] = kernels::activate(acc, selfplay::Activation::Relu);
  }
}

// --- one LSTM step (50, 50), the rollout's memory ---------------------------------------

__attribute__((noinline)) void kv_lstm_now(const MatF& w_ih, const MatF& w_hh, const MatF& b_ih, const MatF& b_hh,
                                           const float* x, float* h, float* c, float* gates) {
  const Eigen::Index H = w_hh.cols(), in = w_ih.cols();
  for (Eigen::Index r = 0; r < 4 * H; ++r) {
    float acc = b_ih(0, r) + b_hh(0, r);
    const float* wi = w_ih.data() + r * in;
    for (Eigen::Index k = 0; k < in; ++k) acc += wi[k] * x[k];
    const float* wh = w_hh.data() + r * H;
    for (Eigen::Index k = 0; k < H; ++k) acc += wh[k] * h[k];
    gates[r] = acc;
  }
  auto sig = [](float v) { return 1.f / (1.f + std::exp(-v)); };
  for (Eigen::Index k = 0; k < H; ++k) {
    const float i = sig(gates[k]), f = sig(gates[H + k]), g = std::tanh(gates[2 * H + k]), o = sig(gates[3 * H + k]);
    c[k] = f * c[k] + i * g;
    h[k] = o * std::tanh(c[k]);
  }
}

// The gate rows from transposed weights ([in x 4H], [H x 4H]): each row still
// accumulates b_ih + b_hh, then W_ih x in input order, then W_hh h.
__attribute__((noinline)) void kv_lstm_transposed(const MatF& w_ih_t, const MatF& w_hh_t, const MatF& b_ih,
                                                  const MatF& b_hh, const float* x, float* h, float* c, float* gates) {
  const Eigen::Index G = w_ih_t.cols(), in = w_ih_t.rows(), H = w_hh_t.rows();
  for (Eigen::Index r = 0; r < G; ++r) gates[r] = b_ih(0, r) + b_hh(0, r);
  for (Eigen::Index k = 0; k < in; ++k) {
    const float xk = x[k];
    const float* row = w_ih_t.data() + k * G;
    for (Eigen::Index r = 0; r < G; ++r) gates[r] += row[r] * xk;
  }
  for (Eigen::Index k = 0; k < H; ++k) {
    const float hk = h[k];
    const float* row = w_hh_t.data() + k * G;
    for (Eigen::Index r = 0; r < G; ++r) gates[r] += row[r] * hk;
  }
  auto sig = [](float v) { return 1.f / (1.f + std::exp(-v)); };
  for (Eigen::Index k = 0; k < H; ++k) {
    const float i = sig(gates[k]), f = sig(gates[H + k]), g = std::tanh(gates[2 * H + k]), o = sig(gates[3 * H + k]);
    c[k] = f * c[k] + i * g;
    h[k] = o * std::tanh(c[k]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1000;
  std::srand(3);  // Eigen's Random
  const MatF wt = MatF::Random(15600, 50);
  const std::vector<float> b(256, 0.01f);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> col(0, 7799);
  std::vector<std::int32_t> ones;
  for (int i = 0; i < 40; ++i) ones.push_back(col(rng));
  std::sort(ones.begin(), ones.end());
  std::vector<float> h1(50), h2(50);

  const MatF actor = MatF::Random(11, 50);
  const MatF actor_t = actor.transpose();
  std::vector<float> z(50), y1(11), y2(11);
  for (int i = 0; i < 50; ++i) z[static_cast<std::size_t>(i)] = 0.01f * static_cast<float>(i) - 0.2f;

  const MatF dense = MatF::Random(10, 12);
  double xs[6] = {0.99, 0.1, 0.98, -0.2, 0.3, -1.1};
  std::vector<float> d1(10);

  const MatF w_ih = MatF::Random(200, 50), w_hh = MatF::Random(200, 50);
  const MatF b_ih = MatF::Random(1, 200), b_hh = MatF::Random(1, 200);
  const MatF w_ih_t = w_ih.transpose(), w_hh_t = w_hh.transpose();
  std::vector<float> lx(50, 0.1f), lh1(50, 0.f), lc1(50, 0.f), lh2(50, 0.f), lc2(50, 0.f), gates(200);

  long mismatches = 0;
  for (int it = 0; it < n; ++it) {
    auto& j = ones[static_cast<std::size_t>(it % 40)];
    j = (j + 13) % 7800;  // indices need not stay sorted for the sum
    kv_sparse_now(wt, b.data(), ones, h1.data());
    kv_sparse_registers(wt, b.data(), ones, h2.data());
    mismatches += std::memcmp(h1.data(), h2.data(), 50 * sizeof(float)) != 0;

    z[static_cast<std::size_t>(it % 50)] += 0.001f;
    kv_linear_now(actor, b.data(), z.data(), y1.data());
    kv_linear_transposed(actor_t, b.data(), z.data(), y2.data());
    mismatches += std::memcmp(y1.data(), y2.data(), 11 * sizeof(float)) != 0;

    xs[it % 6] += 0.01;
    kv_dense_now(dense, b.data(), xs, d1.data());

    kv_lstm_now(w_ih, w_hh, b_ih, b_hh, lx.data(), lh1.data(), lc1.data(), gates.data());
    kv_lstm_transposed(w_ih_t, w_hh_t, b_ih, b_hh, lx.data(), lh2.data(), lc2.data(), gates.data());
    mismatches += std::memcmp(lh1.data(), lh2.data(), 50 * sizeof(float)) != 0 ||
                  std::memcmp(lc1.data(), lc2.data(), 50 * sizeof(float)) != 0;
  }
  std::printf("mismatches %ld of %d comparisons (dense: %g)\n", mismatches, 3 * n, static_cast<double>(d1[0]));
  return mismatches == 0 ? 0 : 1;
}
