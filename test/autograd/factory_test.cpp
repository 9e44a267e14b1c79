// The tensor factories of autograd/factory.h: shapes, values, leaves versus
// constants, arange and linspace against PyTorch 1.13 (the `factories` case
// of test/data/reference/torch_golden.json), the random factories' streams,
// and factory tensors inside a gradient check.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "autograd_test_util.h"
#include "support/reference_data.h"

namespace {

using namespace agt;
namespace ag = autograd;
using nlohmann::json;

TEST(Factories, ShapesValuesAndLeaves) {
  const TensorD z = ag::zeros<double>(2, 3);
  EXPECT_TRUE(mat_eq(z.value(), MatD::Zero(2, 3)));
  EXPECT_FALSE(z.requires_grad());
  const Tensor o = ag::ones(3, 1);  // float by default, like LibTorch
  static_assert(std::is_same_v<decltype(o), const Tensor>);
  EXPECT_TRUE(mat_eq(o.value(), MatF::Ones(3, 1)));
  const TensorD f = ag::full<double>(2, 2, 1.5, true);
  EXPECT_TRUE(mat_eq(f.value(), MatD::Constant(2, 2, 1.5)));
  EXPECT_TRUE(f.requires_grad());
  EXPECT_TRUE(f.is_leaf());
  EXPECT_TRUE(mat_eq(ag::zeros_like(f).value(), MatD::Zero(2, 2)));
  EXPECT_TRUE(mat_eq(ag::ones_like(f).value(), MatD::Ones(2, 2)));
  EXPECT_TRUE(mat_eq(ag::arange<double>(4).value(), MatD{{0, 1, 2, 3}}));
  EXPECT_EQ(ag::arange<double>(2, 2).cols(), 0);
  EXPECT_EQ(ag::linspace<double>(0, 1, 0).cols(), 0);
  EXPECT_THROW(ag::zeros(-1, 2), ag::ValueError);
  EXPECT_THROW(ag::arange(0, 1, 0), ag::ValueError);
  EXPECT_THROW(ag::arange(0, 1, -1), ag::ValueError);
  EXPECT_THROW(ag::arange(0, INFINITY), ag::ValueError);
  EXPECT_THROW(ag::linspace(0, 1, -2), ag::ValueError);
}

template <typename T>
void check_ranges_against_torch(double arange_tol, double linspace_tol) {
  const json c =
      json::parse(msp_test::read_file(msp_test::reference_dir() / "torch_golden.json")).at("cases").at("factories");
  const json& r = c.at("results");
  ASSERT_EQ(c.at("arange").size(), r.at("arange").size());
  for (std::size_t k = 0; k < c.at("arange").size(); ++k) {
    const json& a = c.at("arange")[k];
    SCOPED_TRACE("arange " + a.dump());
    const auto y = ag::arange<T>(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
    const std::vector<double> ref = r.at("arange")[k].get<std::vector<double>>();
    ASSERT_EQ(y.rows(), 1);
    ASSERT_EQ(y.cols(), static_cast<Eigen::Index>(ref.size()));
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_NEAR(y.value()(0, static_cast<Eigen::Index>(i)), ref[i], arange_tol);
    }
  }
  for (std::size_t k = 0; k < c.at("linspace").size(); ++k) {
    const json& a = c.at("linspace")[k];
    SCOPED_TRACE("linspace " + a.dump());
    const auto y = ag::linspace<T>(a[0].get<double>(), a[1].get<double>(), a[2].get<Eigen::Index>());
    const std::vector<double> ref = r.at("linspace")[k].get<std::vector<double>>();
    ASSERT_EQ(y.cols(), static_cast<Eigen::Index>(ref.size()));
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_NEAR(y.value()(0, static_cast<Eigen::Index>(i)), ref[i], linspace_tol);
    }
  }
}

// Double: arange bit for bit (Note [arange rounding]); linspace to the last
// bits (values up to 3, so 1e-15 is about 2 ulp): PyTorch's vectorised loop
// rounds some entries differently from its scalar formula, which we use.
TEST(Factories, ArangeAndLinspaceMatchTorchDouble) { check_ranges_against_torch<double>(0.0, 1e-15); }
TEST(Factories, ArangeAndLinspaceMatchTorchFloat) { check_ranges_against_torch<float>(1e-6, 1e-6); }

TEST(Factories, RandomFactoriesDrawFromTheirGenerator) {
  std::mt19937_64 a(7);
  std::mt19937_64 b(7);
  const TensorD x = ag::rand<double>(3, 5, a);
  const TensorD y = ag::rand<double>(3, 5, b);
  EXPECT_TRUE(mat_eq(x.value(), y.value()));  // same seed, same draws
  const TensorD x2 = ag::rand<double>(3, 5, a);
  EXPECT_GT(max_abs_diff(x.value(), x2.value()), 0.0);  // the stream moved on
  // Row-major, one uniform01 per entry.
  std::mt19937_64 c(7);
  EXPECT_EQ(x.value()(0, 1), (ag::uniform01(c), ag::uniform01(c)));
  // Float rounds the double draws.
  std::mt19937_64 d(7);
  const Tensor xf = ag::rand(3, 5, d);
  EXPECT_TRUE(mat_eq(xf.value(), x.value().cast<float>()));
  // randn: pairs of Box-Muller draws, an odd count drops the last sine.
  std::mt19937_64 e(9);
  std::mt19937_64 e2(9);
  const TensorD n = ag::randn<double>(1, 3, e);
  const auto p0 = ag::normal_pair(e2);
  const auto p1 = ag::normal_pair(e2);
  EXPECT_TRUE(mat_eq(n.value(), MatD{{p0.first, p0.second, p1.first}}));
  EXPECT_TRUE(ag::randn<double>(2, 2, e, true).requires_grad());
}

TEST(Factories, RandomFactoriesHaveTheirDistributions) {
  // Seeded, so these bounds are not a matter of luck: they hold for this
  // stream, and a broken transform (wrong scale, shift, or a constant) fails.
  std::mt19937_64 rng(2024);
  const MatD u = ag::rand<double>(200, 100, rng).value();
  EXPECT_GE(u.minCoeff(), 0.0);
  EXPECT_LT(u.maxCoeff(), 1.0);
  EXPECT_NEAR(u.mean(), 0.5, 0.01);
  EXPECT_NEAR((u.array() - u.mean()).square().mean(), 1.0 / 12.0, 0.005);
  const MatD z = ag::randn<double>(200, 100, rng).value();
  const double mean = z.mean();
  const double var = (z.array() - mean).square().mean();
  EXPECT_NEAR(mean, 0.0, 0.03);
  EXPECT_NEAR(var, 1.0, 0.03);
  EXPECT_NEAR((z.array() > 1.0).cast<double>().mean(), 0.1587, 0.01);  // P(Z > 1)
}

TEST(Factories, FactoryTensorsInAGradcheck) {
  std::mt19937_64 rng(3);
  const TensorD scale = ag::linspace<double>(-1, 1, 4);
  const TensorD shift = ag::randn<double>(3, 4, rng);
  const Fn f = [&](const std::vector<TensorD>& in) { return ag::tanh(in[0] * scale + shift) * in[1]; };
  EXPECT_TRUE(gradcheck_ok(f, {ag::rand<double>(3, 4, rng, true), ag::full<double>(1, 1, 0.5, true)}));
  // A factory leaf that requires grad accumulates like any parameter.
  TensorD w = ag::zeros<double>(1, 4, true);
  ag::sum(ag::mul(w, ag::arange<double>(1, 5))).backward();
  EXPECT_TRUE(mat_eq(w.grad(), MatD{{1, 2, 3, 4}}));
}

}  // namespace
