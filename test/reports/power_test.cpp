// reports/power.h: quantiles, the one-sample t-test, the Wilson interval and
// the minimum detectable effect, against values computed independently with
// mpmath (30 digits; the script is in each test's comment) and, for the
// power formula, against a simulation of the test it describes.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "reports/analysis.h"
#include "reports/power.h"

namespace {

namespace sp = reports;

TEST(Power, QuantilesMatchTables) {
  EXPECT_NEAR(sp::normal_quantile(0.975), 1.9599639845400536, 1e-12);
  EXPECT_NEAR(sp::normal_quantile(0.8), 0.8416212335729144, 1e-12);
  EXPECT_NEAR(sp::normal_quantile(0.025), -1.9599639845400536, 1e-12);
  EXPECT_EQ(sp::normal_quantile(0.5), 0.0);
  // mpmath: findroot(lambda t: tcdf(t, 4) - q, 1) with tcdf from betainc.
  EXPECT_NEAR(sp::student_t_quantile(0.975, 4), 2.77644510519779349, 1e-9);
  EXPECT_NEAR(sp::student_t_quantile(0.8, 4), 0.940964577235181364, 1e-9);
  EXPECT_NEAR(sp::student_t_quantile(0.025, 4), -2.77644510519779349, 1e-9);
  // df = 1 is the Cauchy distribution: tan(pi (q - 1/2)).
  EXPECT_NEAR(sp::student_t_quantile(0.9, 1), std::tan(M_PI * 0.4), 1e-9);
  // Large df approaches the normal.
  EXPECT_NEAR(sp::student_t_quantile(0.975, 1e7), 1.9599639845400536, 1e-6);
  EXPECT_THROW(sp::student_t_quantile(1.0, 4), sp::AnalysisError);
  EXPECT_THROW(sp::student_t_quantile(0.5, 0), sp::AnalysisError);
  EXPECT_THROW(sp::normal_quantile(0.0), sp::AnalysisError);
}

TEST(Power, OneSampleTTestByHand) {
  // x = 1..5 against mu = 2: mean 3, s = sqrt(2.5), t = 1 / (s / sqrt 5) = sqrt 2,
  // df = 4; mpmath: 2 * (1 - tcdf(sqrt 2, 4)) = 0.230199641080498981 (R's
  // t.test(1:5, mu = 2) prints p-value = 0.2302).
  const std::vector<double> x{1, 2, 3, 4, 5};
  const sp::OneSampleTResult r = sp::one_sample_t_test(x, 2.0);
  EXPECT_NEAR(r.t, std::sqrt(2.0), 1e-12);
  EXPECT_EQ(r.df, 4.0);
  EXPECT_NEAR(r.p, 0.230199641080498981, 1e-10);
  // Against its own mean: t = 0, p = 1; a constant sample degenerates.
  EXPECT_NEAR(sp::one_sample_t_test(x, 3.0).p, 1.0, 1e-12);
  const std::vector<double> c{2, 2, 2};
  EXPECT_EQ(sp::one_sample_t_test(c, 2.0).p, 1.0);
  EXPECT_EQ(sp::one_sample_t_test(c, 1.0).p, 0.0);
  EXPECT_TRUE(std::isinf(sp::one_sample_t_test(c, 1.0).t));
  EXPECT_THROW(sp::one_sample_t_test(std::vector<double>{1.0}, 0.0), sp::AnalysisError);
}

TEST(Power, WilsonIntervalByHand) {
  // mpmath, z = 1.959963984540054: centre (p + z^2/2n) / (1 + z^2/n) -+
  // z / (1 + z^2/n) * sqrt(p(1-p)/n + z^2/4n^2).
  const sp::Interval a = sp::wilson_interval(7, 20);
  EXPECT_DOUBLE_EQ(a.estimate, 0.35);
  EXPECT_NEAR(a.lo, 0.181191824101082064, 1e-12);
  EXPECT_NEAR(a.hi, 0.567145723314763742, 1e-12);
  const sp::Interval none = sp::wilson_interval(0, 20);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, 0.161125158052819355, 1e-12);
  const sp::Interval all = sp::wilson_interval(20, 20);
  EXPECT_NEAR(all.lo, 0.838874841947180645, 1e-12);
  EXPECT_EQ(all.hi, 1.0);
  // Wider at higher confidence, narrower with more trials.
  EXPECT_LT(sp::wilson_interval(7, 20, 0.99).lo, a.lo);
  EXPECT_GT(sp::wilson_interval(70, 200).lo, a.lo);
  EXPECT_THROW(sp::wilson_interval(3, 2), sp::AnalysisError);
  EXPECT_THROW(sp::wilson_interval(0, 0), sp::AnalysisError);
  EXPECT_THROW(sp::wilson_interval(1, 2, 1.0), sp::AnalysisError);
}

// The two-sided p as scipy.stats.fisher_exact defines it (tables no more likely
// than the observed, relative tolerance 1e-7), the values computed with exact
// fractions by that rule (scipy is not installed here), and 2 / C(20, 10) by hand.
TEST(Power, FisherExactTestMatchesScipy) {
  struct Case {
    std::int64_t a, na, b, nb;
    double p;
  };
  for (const Case& c :
       {Case{10, 10, 0, 10, 1.082508822446903e-05}, Case{0, 10, 10, 10, 1.082508822446903e-05},
        Case{2, 10, 0, 10, 0.47368421052631576}, Case{13, 20, 13, 20, 1.0}, Case{15, 20, 13, 20, 0.7310941471119446},
        Case{18, 20, 15, 20, 0.4074844074844075}, Case{1, 3, 0, 3, 1.0}, Case{3, 3, 0, 3, 0.1}, Case{0, 5, 0, 5, 1.0},
        Case{7, 12, 2, 9, 0.1842343415098833}}) {
    EXPECT_NEAR(reports::fisher_exact_two_sided(c.a, c.na, c.b, c.nb), c.p, 1e-12 * std::max(1.0, c.p) + 1e-15)
        << c.a << "/" << c.na << " vs " << c.b << "/" << c.nb;
  }
  // Up to 67 runs in all the tables are counted in integers (Note [Fisher's test in integers]): every
  // table as likely as the observed one gives exactly 1, and 2 / C(20, 10) is the division's double.
  EXPECT_EQ(reports::fisher_exact_two_sided(19, 20, 20, 20), 1.0);
  EXPECT_EQ(reports::fisher_exact_two_sided(10, 10, 0, 10), 2.0 / 184756.0);
  // 33 of 34 against 20 of 33 (67 runs, the largest counted in integers) and 30 of 40 against 20 of 40
  // (80 runs, by lgamma), both by the same exact fractions.
  EXPECT_NEAR(reports::fisher_exact_two_sided(33, 34, 20, 33), 0.00022172374698071917, 1e-17);
  EXPECT_NEAR(reports::fisher_exact_two_sided(30, 40, 20, 40), 0.036834833076223074, 1e-14);
  EXPECT_THROW(reports::fisher_exact_two_sided(11, 10, 0, 10), reports::AnalysisError);
  EXPECT_THROW(reports::fisher_exact_two_sided(0, 0, 0, 10), reports::AnalysisError);
}

TEST(Power, MinimumDetectableEffectFormula) {
  // sa = 1, na = 20, sb = 2, nb = 10: Welch df = 11.3069387755102, and mpmath
  // (t_{.975,df} + t_{.8,df}) * sqrt(1/20 + 4/10) = 2.05827423789501576.
  EXPECT_NEAR(sp::minimum_detectable_difference(1.0, 20, 2.0, 10), 2.05827423789501576, 1e-8);
  // Symmetric in the two samples; scales with the spread; no spread, no floor.
  EXPECT_NEAR(sp::minimum_detectable_difference(2.0, 10, 1.0, 20), 2.05827423789501576, 1e-8);
  EXPECT_NEAR(sp::minimum_detectable_difference(3.0, 20, 6.0, 10), 3 * 2.05827423789501576, 1e-7);
  EXPECT_EQ(sp::minimum_detectable_difference(0.0, 5, 0.0, 5), 0.0);
  // One sample, s = 2, n = 5: (2.776445 + 0.940965) * 2 / sqrt 5 = 3.32495230005441503.
  EXPECT_NEAR(sp::minimum_detectable_shift(2.0, 5), 3.32495230005441503, 1e-8);
  // Higher power or a stricter alpha needs a larger effect.
  EXPECT_GT(sp::minimum_detectable_shift(2.0, 5, sp::PowerOptions().power(0.9)), sp::minimum_detectable_shift(2.0, 5));
  EXPECT_GT(sp::minimum_detectable_shift(2.0, 5, sp::PowerOptions().alpha(0.01)), sp::minimum_detectable_shift(2.0, 5));
  EXPECT_THROW(sp::minimum_detectable_difference(1.0, 1, 1.0, 5), sp::AnalysisError);
  EXPECT_THROW(sp::minimum_detectable_shift(-1.0, 5), sp::AnalysisError);
  EXPECT_THROW(sp::minimum_detectable_shift(1.0, 5, sp::PowerOptions().power(1.0)), sp::AnalysisError);
}

TEST(Power, WelchDetectsTheMinimumDetectableEffectAboutEightyPercentOfTheTime) {
  // Simulate the design the formula describes: two normal samples of 10 with
  // sd 1 whose means differ by the MDE; Welch at alpha 0.05 should reject in
  // about 80% of 4000 trials (the formula is an approximation to the
  // noncentral t: it gives 0.78-0.80 at this n; the band allows for it and for
  // the simulation's +-0.013 standard error at 2 sigma).
  const double delta = sp::minimum_detectable_difference(1.0, 10, 1.0, 10);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  int rejected = 0;
  constexpr int kTrials = 4000;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<double> a(10), b(10);
    for (double& v : a) v = normal(rng) + delta;
    for (double& v : b) v = normal(rng);
    if (sp::welch_t_test(a, b).p < 0.05) ++rejected;
  }
  const double power = static_cast<double>(rejected) / kTrials;
  EXPECT_GT(power, 0.75);
  EXPECT_LT(power, 0.84);
  // Half the effect is detected far less often.
  int half = 0;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<double> a(10), b(10);
    for (double& v : a) v = normal(rng) + delta / 2;
    for (double& v : b) v = normal(rng);
    if (sp::welch_t_test(a, b).p < 0.05) ++half;
  }
  EXPECT_LT(static_cast<double>(half) / kTrials, 0.4);
}

}  // namespace
