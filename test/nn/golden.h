#pragma once
// Helpers shared by the nn tests: the PyTorch golden file, JSON -> Eigen
// conversion, and matrix comparison with a readable failure message.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "autograd/tensor.h"
#include "support/reference_data.h"

namespace nn_test {

using nlohmann::json;

/// test/data/reference/torch_golden.json, parsed once.
inline const json& golden() {
  static const json doc = json::parse(msp_test::read_file(msp_test::reference_dir() / "torch_golden.json"));
  return doc;
}

/// One case of the golden file; fails the test (throws) if absent.
inline const json& golden_case(const std::string& name) { return golden().at("cases").at(name); }

/// A nested list [rows][cols] as a matrix.
template <typename T>
autograd::Matrix<T> mat(const json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = rows == 0 ? Eigen::Index{0} : static_cast<Eigen::Index>(j.at(0).size());
  autograd::Matrix<T> m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const json& row = j.at(static_cast<std::size_t>(r));
    EXPECT_EQ(static_cast<Eigen::Index>(row.size()), cols) << "ragged matrix in the golden file";
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = static_cast<T>(row.at(static_cast<std::size_t>(c)).get<double>());
  }
  return m;
}

/// A 1-D list as a row vector [1 x n] (biases).
template <typename T>
autograd::Matrix<T> row(const json& j) {
  autograd::Matrix<T> m(1, static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) m(0, static_cast<Eigen::Index>(i)) = static_cast<T>(j[i].get<double>());
  return m;
}

/// A 1-D list as a column vector [n x 1] (one value per sample).
template <typename T>
autograd::Matrix<T> col(const json& j) {
  return row<T>(j).transpose();
}

/// A [T][B][F] list as T matrices [B x F].
template <typename T>
std::vector<autograd::Matrix<T>> seq(const json& j) {
  std::vector<autograd::Matrix<T>> out;
  for (const json& step : j) out.push_back(mat<T>(step));
  return out;
}

/// Absolute tolerance for comparisons with the float64 golden values:
/// 1e-10 in double; 1e-5 in float, relative to the magnitude for values
/// above 1 (see tolerance_ok).
template <typename T>
constexpr double golden_tol() {
  return sizeof(T) == sizeof(double) ? 1e-10 : 1e-5;
}

/// |a - b| <= tol max(1, |b|).
inline bool tolerance_ok(double a, double b, double tol) { return std::abs(a - b) <= tol * std::max(1.0, std::abs(b)); }

/// Compares two matrices entry by entry; the message names the worst entry.
template <typename A, typename B>
::testing::AssertionResult near(const A& actual, const B& expected, double tol) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure() << "shape [" << actual.rows() << " x " << actual.cols() << "] vs expected ["
                                         << expected.rows() << " x " << expected.cols() << "]";
  }
  double worst = 0.0;
  Eigen::Index wr = 0, wc = 0;
  bool ok = true;
  for (Eigen::Index r = 0; r < actual.rows(); ++r) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double a = static_cast<double>(actual(r, c));
      const double b = static_cast<double>(expected(r, c));
      const double err = std::abs(a - b) / std::max(1.0, std::abs(b));
      if (!tolerance_ok(a, b, tol) || std::isnan(a) != std::isnan(b)) {
        ok = false;
      }
      if (err > worst || std::isnan(err)) {
        worst = std::isnan(err) ? INFINITY : err;
        wr = r;
        wc = c;
      }
    }
  }
  if (ok) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << "worst entry (" << wr << ", " << wc << "): " << static_cast<double>(actual(wr, wc)) << " vs expected "
     << static_cast<double>(expected(wr, wc)) << " (scaled error " << worst << ", tolerance " << tol << ")";
  return ::testing::AssertionFailure() << os.str();
}

/// A scalar comparison in the same terms.
inline ::testing::AssertionResult near_scalar(double actual, double expected, double tol) {
  if (tolerance_ok(actual, expected, tol)) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os.precision(17);
  os << actual << " vs expected " << expected << " (tolerance " << tol << ")";
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace nn_test
