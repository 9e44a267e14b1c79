#pragma once
/// Statistics `msp report` adds to analysis.h for judging a design rather than
/// one sample: Student-t and normal quantiles, the one-sample t-test (our
/// seeds against a published number), the Wilson score interval of a
/// proportion (the fraction of seeds that solve a task), and the smallest
/// difference a design could detect at a given power (the "minimum detectable
/// effect" of a two-sample or one-sample t-test, from the observed spread).
///
/// Pure functions of their inputs. Errors are AnalysisError naming the
/// function and the argument.

#include <cstdint>
#include <span>

#include "reports/analysis.h"

namespace reports {

/// The q-quantile of the standard normal distribution, 0 < q < 1, by bisection
/// on std::erfc to 1e-15 (z = 1.959963984540054 for q = 0.975).
double normal_quantile(double q);

/// The q-quantile of Student's t with `df` > 0 degrees of freedom, 0 < q < 1,
/// by bisection on student_t_two_sided_p (t = 2.776445 for q = 0.975, df = 4).
double student_t_quantile(double q, double df);

/// The one-sample t-test of mean(x) = mu, two-sided.
struct OneSampleTResult {
  double t = 0.0;   ///< (mean(x) - mu) / (s / sqrt(n))
  double df = 0.0;  ///< n - 1
  double p = 1.0;   ///< two-sided p-value
};

/// One-sample t-test. A sample with zero spread degenerates as welch_t_test
/// does (mean == mu: t = 0, p = 1; otherwise t = +-inf, p = 0).
/// AnalysisError unless x has at least 2 values.
OneSampleTResult one_sample_t_test(std::span<const double> x, double mu);

/// The Wilson score interval of a binomial proportion `successes` / `n` at
/// two-sided `confidence` (Wilson 1927; no continuity correction). Unlike the
/// normal (Wald) interval it stays inside [0, 1] and is not a point at 0 or n
/// successes. `estimate` is successes / n. AnalysisError if n < 1, successes
/// outside [0, n] or confidence not in (0, 1).
Interval wilson_interval(std::int64_t successes, std::int64_t n, double confidence = 0.95);

/// Fisher's exact test of two proportions, `successes_a` of `n_a` against
/// `successes_b` of `n_b` (the 2x2 table's rows), two-sided as scipy's
/// `fisher_exact` defines it: the summed probability, under the
/// hypergeometric distribution of the table's margins, of every table no
/// more likely than the one observed (with scipy's relative tolerance of
/// 1e-7 for ties). 10 of 10 against 0 of 10 gives 2 / C(20, 10) =
/// 1.0825e-05. Counted in 64-bit integers when n_a + n_b <= 67, so exact to
/// the final division there (a table as likely as every other gives 1), by
/// lgamma above. AnalysisError if a count is outside [0, n] or n < 1.
double fisher_exact_two_sided(std::int64_t successes_a, std::int64_t n_a, std::int64_t successes_b, std::int64_t n_b);

/// Options of the minimum-detectable-effect formulas (chained setters).
class PowerOptions {
 public:
  /// Two-sided significance level (default 0.05).
  PowerOptions& alpha(double v) {
    alpha_ = v;
    return *this;
  }
  /// Probability of detecting the effect (default 0.8).
  PowerOptions& power(double v) {
    power_ = v;
    return *this;
  }
  double alpha() const { return alpha_; }
  double power() const { return power_; }

 private:
  double alpha_ = 0.05;
  double power_ = 0.8;
};

/// The smallest true difference of means that a two-sided Welch t-test at
/// level alpha detects with the given power, for samples of na and nb values
/// with standard deviations sa and sb:
///   delta = (t_{1 - alpha/2, nu} + t_{power, nu}) * sqrt(sa^2/na + sb^2/nb),
/// nu the Welch-Satterthwaite degrees of freedom of those spreads (the usual
/// normal-approximation formula with t quantiles in place of z, which is what
/// G*Power and R's power.t.test approach for moderate n). Zero spread gives 0.
/// AnalysisError unless na, nb >= 2, sa, sb >= 0 and the options are in (0, 1).
double minimum_detectable_difference(double sa, std::int64_t na, double sb, std::int64_t nb,
                                     const PowerOptions& options = {});

/// The same for a one-sample t-test of n values with standard deviation s
/// against a fixed number: (t_{1 - alpha/2, n-1} + t_{power, n-1}) * s / sqrt(n).
/// AnalysisError unless n >= 2, s >= 0 and the options are in (0, 1).
double minimum_detectable_shift(double s, std::int64_t n, const PowerOptions& options = {});

}  // namespace reports
