// The rollout kernels of selfplay/kernels.h against the plain loops they
// replaced, bit for bit (memcmp, not a tolerance): issue 31's cuts keep every
// output's floating-point operations in their order, so the logs, the
// checkpoints and the golden traces stay byte-identical. Each reference below
// is the kernel as it was before its cut.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include "autograd/tensor.h"
#include "envs/env.h"
#include "selfplay/agent.h"
#include "selfplay/config.h"
#include "selfplay/kernels.h"
#include "selfplay/memory.h"

namespace {

using selfplay::Activation;
namespace kernels = selfplay::kernels;

template <typename T>
using KMat = autograd::Matrix<T>;

template <typename T>
KMat<T> kernels_test_random(std::mt19937_64& rng, Eigen::Index rows, Eigen::Index cols, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  KMat<T> m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<T>(u(rng));
  return m;
}

template <typename T>
bool kernels_test_same_bits(const T* a, const T* b, Eigen::Index n) {
  return std::memcmp(a, b, static_cast<std::size_t>(n) * sizeof(T)) == 0;
}

// kernels::sparse_features before cut 1: h accumulated in memory.
template <typename T>
void reference_sparse_features(const KMat<T>& Wt, const T* b, std::span<const std::int32_t> first,
                               std::span<const std::int32_t> second, Eigen::Index offset, Activation act, T* h) {
  const Eigen::Index F = Wt.cols();
  for (Eigen::Index f = 0; f < F; ++f) h[f] = b[f];
  for (std::int32_t j : first) {
    const T* row = Wt.data() + static_cast<Eigen::Index>(j) * F;
    for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
  }
  for (std::int32_t j : second) {
    const T* row = Wt.data() + (static_cast<Eigen::Index>(j) + offset) * F;
    for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
  }
  for (Eigen::Index f = 0; f < F; ++f) h[f] = kernels::activate(h[f], act);
}

template <typename T>
void check_sparse_features_bits() {
  std::mt19937_64 rng(31);
  const Eigen::Index D = 37;
  for (Eigen::Index F = 1; F <= 70; ++F) {
    const KMat<T> wt = kernels_test_random<T>(rng, 2 * D, F, 2.0);
    const KMat<T> b = kernels_test_random<T>(rng, 1, F);
    for (Activation act : {Activation::Relu, Activation::Tanh, Activation::ReluTanh}) {
      for (int trial = 0; trial < 4; ++trial) {
        std::vector<std::int32_t> first, second;
        for (std::int32_t j = 0; j < D; ++j) {
          if (rng() % 3 == 0) first.push_back(j);
          if (trial % 2 == 1 && rng() % 4 == 0) second.push_back(j);
        }
        std::vector<T> got(static_cast<std::size_t>(F)), want(static_cast<std::size_t>(F));
        kernels::sparse_features<T>(wt, b.data(), first, second, D, act, got.data());
        reference_sparse_features<T>(wt, b.data(), first, second, D, act, want.data());
        ASSERT_TRUE(kernels_test_same_bits(got.data(), want.data(), F))
            << "F = " << F << ", activation " << static_cast<int>(act) << ", trial " << trial;
      }
    }
  }
}

TEST(RolloutKernels, SparseFeaturesBitIdenticalToThePlainLoopFloat) { check_sparse_features_bits<float>(); }
TEST(RolloutKernels, SparseFeaturesBitIdenticalToThePlainLoopDouble) { check_sparse_features_bits<double>(); }

// relu's `v > 0 ? v : 0` for -0 and NaN sums, and no ones at all (h = act(b)).
TEST(RolloutKernels, SparseFeaturesSignedZeroNaNAndNoOnes) {
  const Eigen::Index F = 50;
  KMat<float> wt = KMat<float>::Zero(4, F);
  std::vector<float> b(static_cast<std::size_t>(F), -0.0f);
  b[3] = std::numeric_limits<float>::quiet_NaN();
  b[49] = 1.5f;
  wt(1, 7) = -2.0f;
  const std::vector<std::int32_t> one{1};
  for (std::span<const std::int32_t> ones : {std::span<const std::int32_t>(), std::span<const std::int32_t>(one)}) {
    std::vector<float> got(static_cast<std::size_t>(F)), want(static_cast<std::size_t>(F));
    kernels::sparse_features<float>(wt, b.data(), ones, {}, 2, Activation::Relu, got.data());
    reference_sparse_features<float>(wt, b.data(), ones, {}, 2, Activation::Relu, want.data());
    EXPECT_TRUE(kernels_test_same_bits(got.data(), want.data(), F)) << ones.size() << " ones";
    EXPECT_EQ(got[49], 1.5f);
    EXPECT_FALSE(std::signbit(got[0]));
  }
}

// kernels::dense_features before cut 5: each input converted in every row.
template <typename T>
void reference_dense_features(const KMat<T>& W, const T* b, const double* x1, Eigen::Index n1, const double* x2,
                              Eigen::Index n2, Activation act, T* h) {
  const Eigen::Index F = W.rows();
  for (Eigen::Index f = 0; f < F; ++f) {
    const T* row = W.data() + f * W.cols();
    T acc = b[f];
    for (Eigen::Index i = 0; i < n1; ++i) acc += row[i] * static_cast<T>(x1[i]);
    if (x2 != nullptr) {
      for (Eigen::Index i = 0; i < n2; ++i) acc += row[n1 + i] * static_cast<T>(x2[i]);
    }
    h[f] = kernels::activate(acc, act);
  }
}

// The fixed widths 1..8 (Note [dense inputs of fixed width]) and the generic
// loop beyond, with and without the goal half, and a goal half of another
// width (the generic loop).
template <typename T>
void check_dense_features_bits() {
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (Eigen::Index n = 1; n <= 10; ++n) {
    for (Eigen::Index F : {1, 3, 10, 50}) {
      for (Eigen::Index n2 : {Eigen::Index{0}, n, n + 1}) {
        const KMat<T> w = kernels_test_random<T>(rng, F, n + n2, 2.0);
        const KMat<T> b = kernels_test_random<T>(rng, 1, F);
        std::vector<double> x1(static_cast<std::size_t>(n)), x2(static_cast<std::size_t>(n2 + 1));
        for (double& v : x1) v = u(rng);
        for (double& v : x2) v = u(rng);
        const double* goal = n2 == 0 ? nullptr : x2.data();
        for (Activation act : {Activation::Relu, Activation::Tanh, Activation::ReluTanh}) {
          std::vector<T> got(static_cast<std::size_t>(F)), want(static_cast<std::size_t>(F));
          kernels::dense_features<T>(w, b.data(), x1.data(), n, goal, n2, act, got.data());
          reference_dense_features<T>(w, b.data(), x1.data(), n, goal, n2, act, want.data());
          ASSERT_TRUE(kernels_test_same_bits(got.data(), want.data(), F))
              << "n1 = " << n << ", n2 = " << n2 << ", F = " << F << ", activation " << static_cast<int>(act);
        }
      }
    }
  }
}

TEST(RolloutKernels, DenseFeaturesBitIdenticalToThePlainLoopFloat) { check_dense_features_bits<float>(); }
TEST(RolloutKernels, DenseFeaturesBitIdenticalToThePlainLoopDouble) { check_dense_features_bits<double>(); }

// Note [rollout parameter pointers]: Agent::logits reads the parameters'
// values through pointers refresh() takes, so a value written in place (as
// the optimizer and a checkpoint load do) is seen without a refresh, and a
// moved agent reads its own parameters.
TEST(RolloutKernels, AgentLogitsFollowInPlaceWritesAndMoves) {
  selfplay::AgentSpec spec;
  spec.obs_kind = envs::ObsKind::Dense;
  spec.obs_dim = 6;
  spec.num_actions = 3;
  spec.features = 10;
  std::mt19937_64 rng(41);
  selfplay::Agent<float> agent(spec, rng);
  envs::Observation s(envs::ObsKind::Dense, 6, 0);
  for (int i = 0; i < 6; ++i) s.values()[static_cast<std::size_t>(i)] = 0.3 * i - 0.7;
  auto logits_of = [&](selfplay::Agent<float>& a) {
    const float* l = a.logits(s, nullptr, nullptr);
    return std::vector<float>(l, l + 3);
  };
  const std::vector<float> before = logits_of(agent);
  agent.actor.bias().value()(0, 1) += 1.0f;
  agent.features.weight().value()(2, 3) += 0.5f;
  const std::vector<float> written = logits_of(agent);
  EXPECT_NE(written, before);
  // The same values through the tape's path, which reads the parameters by name.
  selfplay::StepBuffer steps(envs::ObsKind::Dense, 6);
  steps.add_step(s, nullptr, 0);
  const KMat<float> tape = agent.forward_batch(steps, autograd::Tensor()).logits.value();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(written[static_cast<std::size_t>(a)], tape(0, a), 1e-5f) << a;
  selfplay::Agent<float> moved(std::move(agent));
  EXPECT_EQ(logits_of(moved), written);
  moved.actor.bias().value()(0, 0) -= 2.0f;
  EXPECT_NE(logits_of(moved)[0], written[0]);
}

// kernels::lstm_step before cut 4: each gate row a sequential dot product of
// W_ih [4H x in] and W_hh [4H x H].
template <typename T>
void reference_lstm_step(const KMat<T>& W_ih, const KMat<T>& W_hh, const KMat<T>& b_ih, const KMat<T>& b_hh, const T* x,
                         T* h, T* c, T* gates) {
  const Eigen::Index H = W_hh.cols(), in = W_ih.cols();
  for (Eigen::Index r = 0; r < 4 * H; ++r) {
    T acc = b_ih(0, r) + b_hh(0, r);
    const T* wi = W_ih.data() + r * in;
    for (Eigen::Index k = 0; k < in; ++k) acc += wi[k] * x[k];
    const T* wh = W_hh.data() + r * H;
    for (Eigen::Index k = 0; k < H; ++k) acc += wh[k] * h[k];
    gates[r] = acc;
  }
  auto sig = [](T v) { return T(1) / (T(1) + std::exp(-v)); };
  for (Eigen::Index k = 0; k < H; ++k) {
    const T i = sig(gates[k]);
    const T f = sig(gates[H + k]);
    const T g = std::tanh(gates[2 * H + k]);
    const T o = sig(gates[3 * H + k]);
    c[k] = f * c[k] + i * g;
    h[k] = o * std::tanh(c[k]);
  }
}

// Several steps in a row (h and c carried), input widths equal to H and not.
template <typename T>
void check_lstm_step_bits() {
  std::mt19937_64 rng(43);
  for (Eigen::Index H : {1, 2, 3, 7, 13, 50, 53}) {
    for (Eigen::Index in : {Eigen::Index{1}, H, H + 5}) {
      const KMat<T> w_ih = kernels_test_random<T>(rng, 4 * H, in), w_hh = kernels_test_random<T>(rng, 4 * H, H);
      const KMat<T> b_ih = kernels_test_random<T>(rng, 1, 4 * H), b_hh = kernels_test_random<T>(rng, 1, 4 * H);
      const KMat<T> w_ih_t = w_ih.transpose(), w_hh_t = w_hh.transpose();
      KMat<T> h1 = kernels_test_random<T>(rng, 1, H), c1 = kernels_test_random<T>(rng, 1, H, 3.0);
      KMat<T> h2 = h1, c2 = c1, h3 = h1, c3 = c1;
      std::vector<T> g1(static_cast<std::size_t>(4 * H)), g2(static_cast<std::size_t>(4 * H));
      std::vector<T> g3(static_cast<std::size_t>(4 * H)), input_gates(static_cast<std::size_t>(4 * H));
      for (int step = 0; step < 5; ++step) {
        const KMat<T> x = kernels_test_random<T>(rng, 1, in, 2.0);
        reference_lstm_step<T>(w_ih, w_hh, b_ih, b_hh, x.data(), h1.data(), c1.data(), g1.data());
        kernels::lstm_step<T>(w_ih_t, w_hh_t, b_ih, b_hh, x.data(), h2.data(), c2.data(), g2.data());
        // The same step in two parts (Note [the window's input gates]).
        kernels::lstm_input_gates<T>(w_ih_t, b_ih, b_hh, x.data(), input_gates.data());
        kernels::lstm_step_from_input_gates<T>(w_hh_t, input_gates.data(), h3.data(), c3.data(), g3.data());
        ASSERT_TRUE(kernels_test_same_bits(g1.data(), g2.data(), 4 * H)) << "H = " << H << ", in = " << in;
        ASSERT_TRUE(kernels_test_same_bits(h1.data(), h2.data(), H)) << "H = " << H << ", in = " << in;
        ASSERT_TRUE(kernels_test_same_bits(c1.data(), c2.data(), H)) << "H = " << H << ", in = " << in;
        ASSERT_TRUE(kernels_test_same_bits(g1.data(), g3.data(), 4 * H)) << "H = " << H << ", in = " << in;
        ASSERT_TRUE(kernels_test_same_bits(h1.data(), h3.data(), H)) << "H = " << H << ", in = " << in;
        ASSERT_TRUE(kernels_test_same_bits(c1.data(), c3.data(), H)) << "H = " << H << ", in = " << in;
      }
    }
  }
}

TEST(RolloutKernels, LstmStepBitIdenticalToTheRowLoopFloat) { check_lstm_step_bits<float>(); }
TEST(RolloutKernels, LstmStepBitIdenticalToTheRowLoopDouble) { check_lstm_step_bits<double>(); }

// EpisodicMemory::write and window_summary read the transposed copies that
// refresh() makes: after the LSTM's weights change they follow only once
// refreshed, and then equal a fresh memory's with the same weights.
TEST(RolloutKernels, MemoryReadsItsTransposedWeightsAfterRefresh) {
  const int F = 5;
  std::mt19937_64 rng(47);
  selfplay::EpisodicMemory<float> memory(selfplay::MemoryKind::Lstm, F, 1, rng, 3);
  const KMat<float> enc = kernels_test_random<float>(rng, 3, F);
  std::vector<float> before(F), stale(F), after(F);
  memory.window_summary(enc.data(), 3, before.data());
  memory.lstm().parameter("weight_hh").value() *= 0.5f;
  memory.window_summary(enc.data(), 3, stale.data());
  EXPECT_EQ(stale, before);
  memory.refresh();
  memory.window_summary(enc.data(), 3, after.data());
  EXPECT_NE(after, before);
  // The kernel on the changed weights, step by step from zeros.
  const KMat<float> w_ih_t = memory.lstm().parameter("weight_ih").value().transpose();
  const KMat<float> w_hh_t = memory.lstm().parameter("weight_hh").value().transpose();
  std::vector<float> h(F, 0.0f), c(F, 0.0f), gates(4 * F);
  for (int j = 0; j < 3; ++j) {
    kernels::lstm_step<float>(w_ih_t, w_hh_t, memory.lstm().parameter("bias_ih").value(),
                              memory.lstm().parameter("bias_hh").value(), enc.data() + j * F, h.data(), c.data(),
                              gates.data());
  }
  EXPECT_EQ(after, h);
}

// The window summary from kept input gates is window_summary's, bit for bit,
// for every window length, the gate rows passed in any memory order.
TEST(RolloutKernels, WindowSummaryFromInputGatesIsWindowSummary) {
  const int F = 50, W = 10;
  std::mt19937_64 rng(59);
  selfplay::EpisodicMemory<float> memory(selfplay::MemoryKind::Lstm, F, 1, rng, W);
  const KMat<float> enc = kernels_test_random<float>(rng, W, F, 2.0);
  // Kept in reverse slot order, read oldest first through the pointers.
  std::vector<float> kept(static_cast<std::size_t>(W) * 4 * F);
  std::vector<const float*> rows(W);
  for (int j = 0; j < W; ++j) {
    float* slot = kept.data() + static_cast<std::size_t>(W - 1 - j) * 4 * F;
    memory.input_gates(enc.data() + j * F, slot);
    rows[static_cast<std::size_t>(j)] = slot;
  }
  for (int n = 0; n <= W; ++n) {
    std::vector<float> want(F), got(F, 1.0f);
    memory.window_summary(enc.data(), n, want.data());
    memory.window_summary_from_input_gates(rows.data(), n, got.data());
    ASSERT_TRUE(kernels_test_same_bits(want.data(), got.data(), F)) << "n = " << n;
  }
  std::vector<float> out(F);
  EXPECT_THROW(memory.window_summary_from_input_gates(rows.data(), W + 1, out.data()), selfplay::Error);
  selfplay::EpisodicMemory<float> last(selfplay::MemoryKind::Last, F, 1, rng, 1);
  EXPECT_THROW(last.input_gates(enc.data(), kept.data()), selfplay::Error);
}

// kernels::linear_transposed (cut 6) against kernels::linear, the row loop,
// for output counts below and above the lane count and not a multiple of it.
template <typename T>
void check_linear_transposed_bits() {
  std::mt19937_64 rng(53);
  for (Eigen::Index out = 1; out <= 70; ++out) {
    for (Eigen::Index in : {1, 10, 50, 100}) {
      const KMat<T> w = kernels_test_random<T>(rng, out, in, 2.0);
      const KMat<T> wt = w.transpose();
      const KMat<T> b = kernels_test_random<T>(rng, 1, out), x = kernels_test_random<T>(rng, 1, in, 3.0);
      std::vector<T> got(static_cast<std::size_t>(out)), want(static_cast<std::size_t>(out));
      kernels::linear_transposed<T>(wt, b.data(), x.data(), got.data());
      kernels::linear<T>(w, b.data(), x.data(), want.data());
      ASSERT_TRUE(kernels_test_same_bits(got.data(), want.data(), out)) << "out = " << out << ", in = " << in;
    }
  }
}

TEST(RolloutKernels, LinearTransposedBitIdenticalToTheRowLoopFloat) { check_linear_transposed_bits<float>(); }
TEST(RolloutKernels, LinearTransposedBitIdenticalToTheRowLoopDouble) { check_linear_transposed_bits<double>(); }

// softmax_weights (Note [the largest logit's weight]) against the plain loop
// it replaced, exp(logit - max) for every entry: random logits, ties with the
// max, signed zeros, infinities and NaN, 1 to 9 actions, float and double.
template <typename T>
void check_softmax_weights_bits() {
  std::mt19937_64 rng(59);
  const T specials[] = {T(0),
                        -T(0),
                        std::numeric_limits<T>::infinity(),
                        -std::numeric_limits<T>::infinity(),
                        std::numeric_limits<T>::quiet_NaN(),
                        T(1e30),
                        T(-1e30),
                        T(3)};
  std::uniform_int_distribution<int> pick(0, 11);
  std::normal_distribution<double> normal(0.0, 4.0);
  for (int trial = 0; trial < 4000; ++trial) {
    const int n = 1 + trial % 9;
    T logits[9];
    for (int i = 0; i < n; ++i) {
      const int p = pick(rng);
      if (p < 8) {
        logits[i] = specials[p];
      } else if (p < 10) {
        logits[i] = i > 0 ? logits[i - 1] : T(3);  // a tie with the entry before
      } else {
        logits[i] = static_cast<T>(normal(rng));
      }
    }
    double mx = static_cast<double>(logits[0]);
    for (int i = 1; i < n; ++i) mx = std::max(mx, static_cast<double>(logits[i]));
    double want[9], got[9], want_total = 0.0;
    for (int i = 0; i < n; ++i) {
      want[i] = std::exp(static_cast<double>(logits[i]) - mx);
      want_total += want[i];
    }
    const double got_total = kernels::softmax_weights(logits, n, got);
    ASSERT_TRUE(kernels_test_same_bits(got, want, n)) << "trial " << trial;
    // A NaN total's sign depends on which operand of an addition the compiler
    // puts first (both are NaN), in either loop; sample_softmax only compares it.
    const bool both_nan = std::isnan(got_total) && std::isnan(want_total);
    ASSERT_TRUE(both_nan || kernels_test_same_bits(&got_total, &want_total, 1))
        << "trial " << trial << ": " << got_total << " against " << want_total;
  }
}

TEST(RolloutKernels, SoftmaxWeightsBitIdenticalToThePlainLoopFloat) { check_softmax_weights_bits<float>(); }
TEST(RolloutKernels, SoftmaxWeightsBitIdenticalToThePlainLoopDouble) { check_softmax_weights_bits<double>(); }

}  // namespace
