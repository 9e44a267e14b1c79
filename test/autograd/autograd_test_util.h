#pragma once
/// Shared helpers of the autograd tests: a seeded portable RNG, random
/// matrices kept away from kinks, and a gradcheck assertion that prints
/// gradcheck's report on failure.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "autograd/autograd.h"

namespace agt {

using autograd::Tensor;
using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using MatF = autograd::Matrix<float>;
using Fn = std::function<TensorD(const std::vector<TensorD>&)>;

/// A seeded generator whose output does not depend on the standard library
/// (std:: distributions are implementation-defined; the engine is not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : gen_(seed) {}
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) {
    const double u = static_cast<double>(gen_() >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  /// Uniform integer in [0, n).
  int index(int n) { return static_cast<int>(gen_() % static_cast<std::uint64_t>(n)); }
  /// +1 or -1 with equal probability.
  double sign() { return (gen_() & 1U) != 0 ? 1.0 : -1.0; }

 private:
  std::mt19937_64 gen_;
};

/// Entries uniform in [lo, hi).
inline MatD random(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo = -1.0, double hi = 1.0) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(lo, hi);
  return m;
}

/// Entries with |x| uniform in [lo, hi) and a random sign: inputs on both
/// sides of a kink at 0 but never near it.
inline MatD random_away(Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo, double hi) {
  MatD m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.sign() * rng.uniform(lo, hi);
  return m;
}

inline TensorD param(const MatD& m) { return TensorD::leaf(m, true); }

/// gradcheck with the default options; fails (printing the report) unless
/// every Jacobian entry agrees and at least one entry was compared.
inline ::testing::AssertionResult gradcheck_ok(const Fn& fn, const std::vector<TensorD>& inputs,
                                               const autograd::GradcheckOptions& options = {}) {
  const autograd::GradcheckResult r = autograd::gradcheck(fn, inputs, options);
  if (r.ok && r.checked > 0) return ::testing::AssertionSuccess() << r.report;
  return ::testing::AssertionFailure() << r.report;
}

/// Max |a - b| over all entries; infinity on a shape mismatch.
template <typename A, typename B>
double max_abs_diff(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return INFINITY;
  if (a.size() == 0) return 0.0;
  return (a.template cast<double>() - b.template cast<double>()).cwiseAbs().maxCoeff();
}

/// Exact equality of two matrices, shapes first (Eigen's == on mismatched
/// shapes is undefined behaviour in a Release build).
template <typename A, typename B>
::testing::AssertionResult mat_eq(const A& a, const B& b) {
  const MatD da = a.template cast<double>(), db = b.template cast<double>();
  if (da.rows() == db.rows() && da.cols() == db.cols() && da == db) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << autograd::shape_str(da.rows(), da.cols()) << "\n"
                                       << da << "\nis not " << autograd::shape_str(db.rows(), db.cols()) << "\n"
                                       << db;
}

}  // namespace agt
