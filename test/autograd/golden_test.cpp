// Values and gradients against PyTorch 1.13 (float64), from
// test/data/reference/torch_golden.json: the `elementwise`, `softmax` and
// `linear` cases. Double must match to 1e-12, float to 1e-5.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "autograd_test_util.h"
#include "support/reference_data.h"

namespace {

using namespace agt;
namespace ag = autograd;
using nlohmann::json;

const json& golden() {
  static const json cases =
      json::parse(msp_test::read_file(msp_test::reference_dir() / "torch_golden.json")).at("cases");
  return cases;
}

/// A nested list [rows][cols], or a 1-D list as a row vector.
MatD matrix(const json& j) {
  if (!j.is_array() || j.empty()) throw std::runtime_error("golden: expected a non-empty list, got " + j.dump());
  if (!j[0].is_array()) {
    MatD m(1, static_cast<Eigen::Index>(j.size()));
    for (std::size_t c = 0; c < j.size(); ++c) m(0, static_cast<Eigen::Index>(c)) = j[c].get<double>();
    return m;
  }
  MatD m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j[0].size()));
  for (std::size_t r = 0; r < j.size(); ++r) {
    if (j[r].size() != j[0].size()) throw std::runtime_error("golden: ragged matrix");
    for (std::size_t c = 0; c < j[r].size(); ++c) {
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = j[r][c].get<double>();
    }
  }
  return m;
}

/// |a - ref| <= tol (1 + |ref|) everywhere, with the worst entry on failure.
template <typename M>
::testing::AssertionResult close(const M& a, const MatD& ref, double tol) {
  if (a.rows() != ref.rows() || a.cols() != ref.cols()) {
    return ::testing::AssertionFailure() << "shape " << ag::shape_str(a.rows(), a.cols()) << " vs reference "
                                         << ag::shape_str(ref.rows(), ref.cols());
  }
  const MatD ad = a.template cast<double>();
  const MatD err = ((ad - ref).array().abs() / (1.0 + ref.array().abs())).matrix();
  Eigen::Index r = 0, c = 0;
  const double worst = err.size() > 0 ? err.maxCoeff(&r, &c) : 0.0;
  if (worst <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "entry (" << r << ", " << c << "): " << ad(r, c) << " vs reference "
                                       << ref(r, c) << " (scaled error " << worst << " > " << tol << ")";
}

template <typename T>
struct Golden {
  using Tn = ag::BasicTensor<T>;
  /// y = op(x) and d(sum(y * upstream))/dx.
  static std::pair<ag::Matrix<T>, ag::Matrix<T>> run(Tn (*op)(const Tn&), const MatD& x, const MatD& upstream) {
    const Tn t = Tn::leaf(x.cast<T>(), true);
    const Tn y = op(t);
    y.backward(upstream.cast<T>());
    return {y.value(), t.grad()};
  }
};

template <typename T>
void check_unary_case(const json& c,
                      const std::vector<std::pair<std::string, ag::BasicTensor<T> (*)(const ag::BasicTensor<T>&)>>& ops,
                      double tol) {
  const MatD up = matrix(c.at("upstream"));
  for (const auto& [name, op] : ops) {
    SCOPED_TRACE(name);
    const json& r = c.at("results").at(name);
    // A result may bring its own input (log: positive x).
    const MatD x = matrix(r.contains("x") ? r.at("x") : c.at("x"));
    const auto [y, g] = Golden<T>::run(op, x, up);
    EXPECT_TRUE(close(y, matrix(r.at("y")), tol));
    EXPECT_TRUE(close(g, matrix(r.at("grad_x")), tol));
  }
}

template <typename T>
std::vector<std::pair<std::string, ag::BasicTensor<T> (*)(const ag::BasicTensor<T>&)>> elementwise_ops() {
  return {{"relu", &ag::relu<T>},
          {"tanh", &ag::tanh<T>},
          {"sigmoid", &ag::sigmoid<T>},
          {"exp", &ag::exp<T>},
          {"log", &ag::log<T>}};
}

template <typename T>
std::vector<std::pair<std::string, ag::BasicTensor<T> (*)(const ag::BasicTensor<T>&)>> softmax_ops() {
  return {{"softmax", &ag::softmax<T>}, {"log_softmax", &ag::log_softmax<T>}};
}

TEST(TorchGolden, ElementwiseDouble) {
  const json& c = golden().at("elementwise");
  ASSERT_EQ(c.at("results").size(), 5u) << "the golden file has ops this test does not know";
  check_unary_case<double>(c, elementwise_ops<double>(), 1e-12);
}

TEST(TorchGolden, ElementwiseFloat) {
  check_unary_case<float>(golden().at("elementwise"), elementwise_ops<float>(), 1e-5);
}

TEST(TorchGolden, SoftmaxDouble) {
  const json& c = golden().at("softmax");
  ASSERT_EQ(c.at("results").size(), 2u);
  check_unary_case<double>(c, softmax_ops<double>(), 1e-12);
}

TEST(TorchGolden, SoftmaxFloat) { check_unary_case<float>(golden().at("softmax"), softmax_ops<float>(), 1e-5); }

// torch.nn.Linear through sparse_linear (the input made sparse) and through
// matmul + bias broadcast (which also gives grad_x).
template <typename T>
void check_linear(double tol) {
  using Tn = ag::BasicTensor<T>;
  const json& c = golden().at("linear");
  const MatD x = matrix(c.at("x")), w = matrix(c.at("weight")), b = matrix(c.at("bias")), up = matrix(c.at("upstream"));
  {
    const ag::SparseMatrix<T> xs = x.cast<T>().sparseView();
    const Tn W = Tn::leaf(w.cast<T>(), true), B = Tn::leaf(b.cast<T>(), true);
    const Tn y = ag::sparse_linear(xs, W, B);
    y.backward(up.cast<T>());
    EXPECT_TRUE(close(y.value(), matrix(c.at("y")), tol));
    EXPECT_TRUE(close(W.grad(), matrix(c.at("grad_weight")), tol));
    EXPECT_TRUE(close(B.grad(), matrix(c.at("grad_bias")), tol));
  }
  {
    const Tn X = Tn::leaf(x.cast<T>(), true), W = Tn::leaf(w.cast<T>(), true), B = Tn::leaf(b.cast<T>(), true);
    const Tn y = ag::matmul(X, ag::transpose(W)) + B;
    y.backward(up.cast<T>());
    EXPECT_TRUE(close(y.value(), matrix(c.at("y")), tol));
    EXPECT_TRUE(close(X.grad(), matrix(c.at("grad_x")), tol));
    EXPECT_TRUE(close(W.grad(), matrix(c.at("grad_weight")), tol));
    EXPECT_TRUE(close(B.grad(), matrix(c.at("grad_bias")), tol));
  }
}

TEST(TorchGolden, LinearDouble) { check_linear<double>(1e-12); }
TEST(TorchGolden, LinearFloat) { check_linear<float>(1e-5); }

// --- reductions_comparisons (added case) --------------------------------------------

template <typename T>
void check_reductions_comparisons(double tol) {
  const json& c = golden().at("reductions_comparisons");
  const json& r = c.at("results");
  using TT = ag::BasicTensor<T>;
  const TT x = TT::constant(matrix(c.at("x")).cast<T>());
  const TT ties = TT::constant(matrix(c.at("ties")).cast<T>());
  for (const std::string fn : {"argmax", "argmin"}) {
    SCOPED_TRACE(fn);
    const bool mx = fn == "argmax";
    auto all = [mx](const TT& a) { return mx ? ag::argmax(a) : ag::argmin(a); };
    auto along = [mx](const TT& a, int d, bool k) { return mx ? ag::argmax(a, d, k) : ag::argmin(a, d, k); };
    const json& e = r.at(fn);
    EXPECT_EQ(all(x).item(), e.at("all").get<double>());
    EXPECT_TRUE(close(along(x, 0, false).value(), matrix(e.at("dim0")), 0.0));
    EXPECT_TRUE(close(along(x, 1, false).value(), matrix(e.at("dim1")), 0.0));
    EXPECT_TRUE(close(along(x, 0, true).value(), matrix(e.at("dim0_keepdim")), 0.0));
    EXPECT_TRUE(close(along(x, 1, true).value(), matrix(e.at("dim1_keepdim")), 0.0));
    const json& et = r.at(fn + "_ties");
    EXPECT_EQ(all(ties).item(), et.at("all").get<double>());
    EXPECT_TRUE(close(along(ties, 0, false).value(), matrix(et.at("dim0")), 0.0));
    EXPECT_TRUE(close(along(ties, 1, false).value(), matrix(et.at("dim1")), 0.0));
  }
  for (const std::string fn : {"max", "min"}) {
    SCOPED_TRACE(fn);
    const bool mx = fn == "max";
    for (const std::string src : {"x", "ties"}) {
      TT a = TT::leaf(matrix(c.at(src)).cast<T>(), true);
      TT v = mx ? ag::max(a) : ag::min(a);
      EXPECT_TRUE(close(v.value(), matrix(json::array({r.at(fn + "_" + src).at("value")})), tol));
      v.backward();
      EXPECT_TRUE(close(a.grad(), matrix(r.at(fn + "_" + src).at("grad")), tol));
    }
    for (const int dim : {0, 1}) {
      const json& e = r.at(fn + "_dim" + std::to_string(dim));
      TT a = TT::leaf(matrix(c.at("x")).cast<T>(), true);
      auto [v, i] = mx ? ag::max(a, dim) : ag::min(a, dim);
      EXPECT_TRUE(close(v.value(), matrix(e.at("values")), tol));
      EXPECT_TRUE(close(i.value(), matrix(e.at("indices")), 0.0));
      v.backward(matrix(c.at("upstream_dim" + std::to_string(dim))).cast<T>());
      EXPECT_TRUE(close(a.grad(), matrix(e.at("grad")), tol));
    }
  }
  const TT y = TT::constant(matrix(c.at("y")).cast<T>());
  const TT row = TT::constant(matrix(c.at("row")).cast<T>());
  using Cmp = TT (*)(const TT&, const TT&);
  using CmpS = TT (*)(const TT&, std::type_identity_t<T>);
  const std::vector<std::tuple<std::string, Cmp, CmpS>> cmps{
      {"eq", ag::eq<T>, ag::eq<T>}, {"ne", ag::ne<T>, ag::ne<T>}, {"gt", ag::gt<T>, ag::gt<T>},
      {"lt", ag::lt<T>, ag::lt<T>}, {"ge", ag::ge<T>, ag::ge<T>}, {"le", ag::le<T>, ag::le<T>}};
  for (const auto& [name, f, fs] : cmps) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(close(f(x, y).value(), matrix(r.at(name).at("y")), 0.0));
    EXPECT_TRUE(close(f(x, row).value(), matrix(r.at(name).at("row")), 0.0));
    EXPECT_TRUE(close(fs(x, T(0)).value(), matrix(r.at(name).at("zero")), 0.0));
  }
  TT a = TT::leaf(matrix(c.at("x")).cast<T>(), true);
  TT b = TT::leaf(matrix(c.at("row")).cast<T>(), true);
  TT w = ag::where(TT::constant(matrix(c.at("mask")).cast<T>()), a, b);
  EXPECT_TRUE(close(w.value(), matrix(r.at("where").at("y")), tol));
  w.backward(matrix(c.at("upstream")).cast<T>());
  EXPECT_TRUE(close(a.grad(), matrix(r.at("where").at("grad_a")), tol));
  EXPECT_TRUE(close(b.grad(), matrix(r.at("where").at("grad_b")), tol));
}

TEST(TorchGolden, ReductionsAndComparisonsDouble) { check_reductions_comparisons<double>(1e-12); }
TEST(TorchGolden, ReductionsAndComparisonsFloat) { check_reductions_comparisons<float>(1e-5); }

// --- activations (added case) -----------------------------------------------------

template <typename T>
void check_activations(double tol) {
  using TT = ag::BasicTensor<T>;
  const json& c = golden().at("activations");
  const std::vector<std::pair<std::string, std::function<TT(const TT&)>>> ops{
      {"sqrt", [](const TT& x) { return ag::sqrt(x); }},
      {"log1p", [](const TT& x) { return ag::log1p(x); }},
      {"expm1", [](const TT& x) { return ag::expm1(x); }},
      {"sigmoid", [](const TT& x) { return ag::sigmoid(x); }},
      {"softplus", [](const TT& x) { return ag::softplus(x); }},
      {"softplus_beta2_threshold5", [](const TT& x) { return ag::softplus(x, 2, 5); }},
      {"gelu", [](const TT& x) { return ag::gelu(x); }},
      {"gelu_tanh", [](const TT& x) { return ag::gelu(x, "tanh"); }},
      {"leaky_relu", [](const TT& x) { return ag::leaky_relu(x); }},
      {"leaky_relu_0.2", [](const TT& x) { return ag::leaky_relu(x, 0.2); }},
      {"elu", [](const TT& x) { return ag::elu(x); }},
      {"elu_alpha0.5", [](const TT& x) { return ag::elu(x, 0.5); }},
  };
  ASSERT_EQ(c.at("results").size(), ops.size());
  for (const auto& [name, op] : ops) {
    SCOPED_TRACE(name);
    const json& r = c.at("results").at(name);
    TT x = TT::leaf(matrix(c.at(r.at("input").get<std::string>())).cast<T>(), true);
    TT y = op(x);
    EXPECT_TRUE(close(y.value(), matrix(r.at("y")), tol));
    y.backward(matrix(c.at("upstream")).cast<T>());
    EXPECT_TRUE(close(x.grad(), matrix(r.at("grad_x")), tol));
  }
}

TEST(TorchGolden, ActivationsDouble) { check_activations<double>(1e-12); }
TEST(TorchGolden, ActivationsFloat) { check_activations<float>(1e-5); }

}  // namespace
