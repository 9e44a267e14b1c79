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
#include "selfplay/config.h"
#include "selfplay/kernels.h"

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

}  // namespace
