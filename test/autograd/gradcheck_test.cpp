// gradcheck itself: it must catch a wrong backward and point at the worst
// entry, pass a right one, and leave the caller's tensors untouched.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "autograd_test_util.h"

namespace {

using namespace agt;
namespace ag = autograd;

/// x^2 elementwise with a deliberately wrong derivative (x instead of 2x)
/// when `wrong`, built the way any op is: make_result plus a closure.
TensorD custom_square(const TensorD& x, bool wrong) {
  return TensorD::make_result("custom_square", MatD(x.value().array().square()), {&x},
                              [wrong](const MatD& g, ag::BackwardContext<double>& ctx) {
                                const double k = wrong ? 1.0 : 2.0;
                                ctx.accumulate(0, MatD(k * g.array() * ctx.in(0).array()));
                              });
}

TEST(Gradcheck, DetectsAWrongGradientAndReportsTheWorstEntry) {
  MatD x0(2, 3);
  x0 << 0.5, -1.0, 0.25, 2.0, -0.75, 1.5;  // the largest |x| is at (1, 0)
  const ag::GradcheckResult r =
      ag::gradcheck([](const std::vector<TensorD>& in) { return custom_square(in[0], true); }, {param(x0)});
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(static_cast<bool>(r));
  EXPECT_EQ(r.checked, 36u);  // 6 outputs x 6 inputs
  EXPECT_EQ(r.failures, 6u);  // the diagonal: every x != 0
  EXPECT_EQ(r.worst_input, 0u);
  EXPECT_EQ(r.worst_row, 1);
  EXPECT_EQ(r.worst_col, 0);
  EXPECT_EQ(r.worst_output, 3);  // row-major flat index of output (1, 0)
  EXPECT_NEAR(r.worst_analytic, 2.0, 1e-12);
  EXPECT_NEAR(r.worst_numeric, 4.0, 1e-6);
  EXPECT_GT(r.worst_ratio, 1.0);
  EXPECT_NE(r.report.find("FAILED"), std::string::npos) << r.report;
  EXPECT_NE(r.report.find("entry (1, 0)"), std::string::npos) << r.report;
  EXPECT_NE(r.report.find("analytic 2"), std::string::npos) << r.report;
}

TEST(Gradcheck, PassesTheCorrectCustomOp) {
  MatD x0(2, 3);
  x0 << 0.5, -1.0, 0.25, 2.0, -0.75, 1.5;
  const ag::GradcheckResult r =
      ag::gradcheck([](const std::vector<TensorD>& in) { return custom_square(in[0], false); }, {param(x0)});
  EXPECT_TRUE(r.ok) << r.report;
  EXPECT_EQ(r.failures, 0u);
  EXPECT_LE(r.worst_ratio, 1.0);
  EXPECT_NE(r.report.find("passed"), std::string::npos) << r.report;
}

TEST(Gradcheck, ConvertsToBoolAndLeavesInputsUntouched) {
  const TensorD x = param(MatD::Constant(1, 2, 0.3));
  const TensorD c = TensorD::constant(MatD::Constant(1, 2, 2.0));
  const std::vector<TensorD> inputs{x, c};
  bool ok = ag::gradcheck([](const std::vector<TensorD>& in) { return ag::tanh(in[0]) * in[1]; }, inputs);
  EXPECT_TRUE(ok);
  EXPECT_FALSE(x.has_grad());
  EXPECT_TRUE(mat_eq(x.value(), MatD::Constant(1, 2, 0.3)));
  bool bad = ag::gradcheck([](const std::vector<TensorD>& in) { return custom_square(in[0], true); }, inputs);
  EXPECT_FALSE(bad);
}

TEST(Gradcheck, AMissingGradientFails) {
  // An op whose backward forgets one input: the numeric derivative is not 0.
  const auto forgetful = [](const std::vector<TensorD>& in) {
    return TensorD::make_result(
        "forgetful_mul", MatD(in[0].value().cwiseProduct(in[1].value())), {&in[0], &in[1]},
        [](const MatD& g, ag::BackwardContext<double>& ctx) { ctx.accumulate(0, MatD(g.cwiseProduct(ctx.in(1)))); });
  };
  const ag::GradcheckResult r =
      ag::gradcheck(forgetful, {param(MatD::Constant(1, 2, 0.5)), param(MatD::Constant(1, 2, 3.0))});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.worst_input, 1u) << r.report;
}

TEST(Gradcheck, TolerancesAreHonoured) {
  // Analytic 1.001 x 2x vs numeric 2x: within rtol 1e-2, outside rtol 1e-4.
  const auto slightly_off = [](const std::vector<TensorD>& in) {
    return TensorD::make_result("slightly_off", MatD(in[0].value().array().square()), {&in[0]},
                                [](const MatD& g, ag::BackwardContext<double>& ctx) {
                                  ctx.accumulate(0, MatD(2.002 * g.array() * ctx.in(0).array()));
                                });
  };
  const std::vector<TensorD> in{param(MatD::Constant(1, 1, 1.0))};
  EXPECT_TRUE(ag::gradcheck(slightly_off, in, ag::GradcheckOptions().set_rtol(1e-2)).ok);
  EXPECT_FALSE(ag::gradcheck(slightly_off, in, ag::GradcheckOptions().set_rtol(1e-4).set_atol(1e-8)).ok);
}

TEST(Gradcheck, SaysWhenTheFunctionValueIsNotFinite) {
  // log of a negative entry: the value itself is NaN, so no derivative can
  // be compared, and the report must say so rather than list NaN ratios.
  MatD x0(2, 3);
  x0 << 0.5, -1.0, 0.25, 2.0, -0.75, 1.5;
  const ag::GradcheckResult r =
      ag::gradcheck([](const std::vector<TensorD>& in) { return ag::log(in[0]); }, {param(x0)});
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.value_finite);
  EXPECT_EQ(r.checked, 0u);
  EXPECT_EQ(
      r.report.rfind("gradcheck: FAILED, the function value is not finite: output entry (0, 1) of [2 x 3] is ", 0), 0u)
      << r.report;
  EXPECT_NE(r.report.find("(2 of 6 entries are not finite)"), std::string::npos) << r.report;

  // An infinite value is caught the same way.
  const ag::GradcheckResult inf = ag::gradcheck(
      [](const std::vector<TensorD>& in) { return ag::rdiv_scalar(1.0, in[0]); }, {param(MatD::Zero(1, 1))});
  EXPECT_FALSE(inf.ok);
  EXPECT_FALSE(inf.value_finite);
  EXPECT_NE(inf.report.find("output entry (0, 0) of [1 x 1] is inf"), std::string::npos) << inf.report;
}

TEST(Gradcheck, NamesAPerturbedPointWhereTheValueIsNotFinite) {
  // log at 1e-7 is finite, but x - eps with eps = 1e-6 is negative.
  const ag::GradcheckResult r =
      ag::gradcheck([](const std::vector<TensorD>& in) { return ag::log(in[0]); }, {param(MatD::Constant(1, 2, 1e-7))});
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.value_finite);
  EXPECT_EQ(r.nonfinite_probes, 2u);
  EXPECT_NE(
      r.report.find("the function value is not finite at 2 perturbed point(s), first at input 0 entry (0, 0) - eps"),
      std::string::npos)
      << r.report;
  // A finite function reports no such point.
  const ag::GradcheckResult fine =
      ag::gradcheck([](const std::vector<TensorD>& in) { return ag::log(in[0]); }, {param(MatD::Constant(1, 2, 0.5))});
  EXPECT_TRUE(fine.ok) << fine.report;
  EXPECT_EQ(fine.nonfinite_probes, 0u);
  EXPECT_EQ(fine.report.find("not finite"), std::string::npos) << fine.report;
}

// GradcheckOptions::names: the report names an input as the user did, and by
// index past the names given.
TEST(Gradcheck, NamesInputsByTheNamesGiven) {
  const auto wrong_second = [](const std::vector<TensorD>& in) {
    return ag::mul(in[0], in[1]) + ag::mul(in[0], ag::TensorD::constant(in[1].value()));  // d/db misses a
  };
  const std::vector<TensorD> inputs{param(MatD::Constant(1, 2, 0.5)), param(MatD::Constant(1, 2, 2.0))};
  const ag::GradcheckResult named =
      ag::gradcheck(wrong_second, inputs, ag::GradcheckOptions().set_names({"weight", "scale"}));
  EXPECT_FALSE(named.ok);
  EXPECT_EQ(named.worst_input, 1u);
  EXPECT_NE(named.report.find("worst: input 'scale' entry ("), std::string::npos) << named.report;
  const ag::GradcheckResult partly = ag::gradcheck(wrong_second, inputs, ag::GradcheckOptions().set_names({"weight"}));
  EXPECT_NE(partly.report.find("worst: input 1 entry ("), std::string::npos) << partly.report;
}

}  // namespace
