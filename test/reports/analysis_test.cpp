// reports/analysis.h: the statistics and the PCA behind `msp report`, checked
// against values computed by hand, closed forms, and brute force.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "reports/analysis.h"

namespace {

using namespace reports;

// ---------------------------------------------------------------------------
// Descriptive statistics and curves
// ---------------------------------------------------------------------------

TEST(Analysis, MeanStdIsTheSampleStandardDeviation) {
  const std::vector<double> x{2, 4, 4, 4, 5, 5, 7, 9};  // mean 5, sum of squares 32
  const MeanStd m = mean_std(x);
  EXPECT_EQ(m.n, 8u);
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_NEAR(m.std, std::sqrt(32.0 / 7.0), 1e-12);
  const MeanStd one = mean_std(std::vector<double>{3.5});
  EXPECT_DOUBLE_EQ(one.mean, 3.5);
  EXPECT_EQ(one.std, 0.0);
  EXPECT_THROW(mean_std(std::vector<double>{}), AnalysisError);
}

TEST(Analysis, InterquartileMeanTrimsAQuarterAtEachEnd) {
  // Sorted: 1 2 3 4 6 7 8 100 -> drop two at each end -> mean(3, 4, 6, 7) = 5.
  EXPECT_DOUBLE_EQ(interquartile_mean(std::vector<double>{100, 1, 7, 3, 8, 2, 6, 4}), 5.0);
  // Fewer than 4 values: nothing is trimmed.
  EXPECT_DOUBLE_EQ(interquartile_mean(std::vector<double>{1, 2, 10}), 13.0 / 3.0);
}

TEST(Analysis, QuantileInterpolatesLinearly) {
  const std::vector<double> x{1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(quantile_sorted(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile_sorted(x, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(quantile_sorted(x, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile_sorted(x, 1.0), 4.0);
  EXPECT_THROW(quantile_sorted(x, 1.5), AnalysisError);
}

TEST(Analysis, RunningMeanGrowsItsWindowAtTheStart) {
  const std::vector<double> x{1, 2, 3, 4, 5};
  const std::vector<double> expected{1.0, 1.5, 2.5, 3.5, 4.5};
  const auto rm = running_mean(x, 2);
  ASSERT_EQ(rm.size(), expected.size());
  for (std::size_t i = 0; i < rm.size(); ++i) EXPECT_DOUBLE_EQ(rm[i], expected[i]) << i;
  EXPECT_THROW(running_mean(x, 0), AnalysisError);
}

TEST(Analysis, WindowMeanAtACheckpoint) {
  const std::vector<double> x{1, 2, 3, 4, 5};
  double v = -1;
  ASSERT_TRUE(window_mean(x, 5, 3, v));
  EXPECT_DOUBLE_EQ(v, 4.0);  // (3 + 4 + 5) / 3
  ASSERT_TRUE(window_mean(x, 2, 3, v));
  EXPECT_DOUBLE_EQ(v, 1.5);  // truncated at the start
  v = -7;
  EXPECT_FALSE(window_mean(x, 6, 3, v));  // beyond what the run reached: no value
  EXPECT_FALSE(window_mean(x, 0, 3, v));
  EXPECT_EQ(v, -7);
}

TEST(Analysis, BestWindowMeanIsTheLargestFullWindowUpToEnd) {
  const std::vector<double> x{-5, -1, -1, -5, -5, -3};
  // Full windows of 2: -3, -1, -3, -5, -4: the best is -1 (episodes 2-3), whatever comes after.
  EXPECT_DOUBLE_EQ(best_window_mean(x, 6, 2), -1.0);
  EXPECT_DOUBLE_EQ(best_window_mean(x, 2, 2), -3.0);  // only the first window counts by episode 2
  EXPECT_DOUBLE_EQ(best_window_mean(x, 1, 2), -5.0);  // shorter than a window: the prefix's mean
  EXPECT_THROW((void)best_window_mean(x, 7, 2), AnalysisError);
  EXPECT_THROW((void)best_window_mean(x, 3, 0), AnalysisError);
  // Past the exact recomputation every 4096 steps: a step up at 5000 is found to the last digit.
  std::vector<double> y(9000, -1000.0);
  for (std::size_t i = 5000; i < 9000; ++i) y[i] = -85.0 - static_cast<double>(i % 3);
  EXPECT_DOUBLE_EQ(best_window_mean(y, 9000, 3), -86.0);
}

TEST(Analysis, FirstCrossingUsesFullWindowsAndCensors) {
  const std::vector<double> x{-5, -5, -1, -1, -1, -5};
  // Full windows of 2: -5, -3, -1 (at episode 4) ...
  Crossing c = first_crossing(x, 2, -2.0);
  EXPECT_TRUE(c.reached);
  EXPECT_EQ(c.episode, 4);
  // Within a horizon of 3 it is not reached: censored at 3.
  c = first_crossing(x, 2, -2.0, 3);
  EXPECT_FALSE(c.reached);
  EXPECT_EQ(c.episode, 3);
  // Never reached: censored at the run's length.
  c = first_crossing(x, 2, 0.0);
  EXPECT_FALSE(c.reached);
  EXPECT_EQ(c.episode, 6);
  // Reaching means >= (a window exactly at the threshold counts).
  c = first_crossing(std::vector<double>{-3, -1, -1}, 2, -1.0);
  EXPECT_TRUE(c.reached);
  EXPECT_EQ(c.episode, 3);
  // A lucky first episode alone does not count.
  c = first_crossing(std::vector<double>{0, -5, -5}, 2, -1.0);
  EXPECT_FALSE(c.reached);
}

TEST(Analysis, FirstCrossingMatchesBruteForceOnALongSeries) {
  std::mt19937_64 g(7);
  std::vector<double> x(20000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = -5.0 + 3.0 * static_cast<double>(i) / static_cast<double>(x.size()) +
           static_cast<double>(g() % 1000) / 250.0 - 2.0;
  }
  const std::int64_t w = 500;
  const double thr = -3.0;
  std::int64_t brute = -1;
  for (std::size_t i = w - 1; i < x.size() && brute < 0; ++i) {
    double s = 0;
    for (std::size_t j = i + 1 - w; j <= i; ++j) s += x[j];
    if (s / w >= thr) brute = static_cast<std::int64_t>(i) + 1;
  }
  ASSERT_GT(brute, 4096);  // past the first exact re-summation
  const Crossing c = first_crossing(x, w, thr);
  EXPECT_TRUE(c.reached);
  EXPECT_EQ(c.episode, brute);
}

TEST(Analysis, InterpolateLinearNeverExtrapolates) {
  const std::vector<double> xs{0, 10, 20}, ys{0, 1, 3};
  const std::vector<double> grid{-1, 0, 5, 10, 15, 20, 21};
  const auto v = interpolate_linear(xs, ys, grid);
  ASSERT_EQ(v.size(), grid.size());
  EXPECT_TRUE(std::isnan(v[0]));
  EXPECT_DOUBLE_EQ(v[1], 0.0);
  EXPECT_DOUBLE_EQ(v[2], 0.5);
  EXPECT_DOUBLE_EQ(v[3], 1.0);
  EXPECT_DOUBLE_EQ(v[4], 2.0);
  EXPECT_DOUBLE_EQ(v[5], 3.0);
  EXPECT_TRUE(std::isnan(v[6]));
  // Equal xs: the last y wins, and interpolation continues from it.
  const auto t = interpolate_linear(std::vector<double>{0, 10, 10, 20}, std::vector<double>{0, 1, 2, 4},
                                    std::vector<double>{10, 15});
  EXPECT_DOUBLE_EQ(t[0], 2.0);
  EXPECT_DOUBLE_EQ(t[1], 3.0);
  EXPECT_THROW(interpolate_linear(std::vector<double>{1, 0}, std::vector<double>{0, 0}, grid), AnalysisError);
  EXPECT_THROW(interpolate_linear(xs, std::vector<double>{1}, grid), AnalysisError);
}

// ---------------------------------------------------------------------------
// Bootstrap
// ---------------------------------------------------------------------------

TEST(Bootstrap, ConstantSampleGivesAPoint) {
  const std::vector<double> x(5, 0.1);
  const Interval ci = bootstrap_ci(x, Statistic::Mean);
  EXPECT_EQ(ci.lo, ci.estimate);
  EXPECT_EQ(ci.hi, ci.estimate);
  EXPECT_NEAR(ci.estimate, 0.1, 1e-15);
  const Interval d = bootstrap_difference_ci(std::vector<double>(3, 5.0), std::vector<double>(4, 3.0), Statistic::Mean);
  EXPECT_DOUBLE_EQ(d.estimate, 2.0);
  EXPECT_DOUBLE_EQ(d.lo, 2.0);
  EXPECT_DOUBLE_EQ(d.hi, 2.0);
}

TEST(Bootstrap, IntervalContainsTheMeanAndScalesWithSpread) {
  const std::vector<double> x{-5.4, -5.3, -5.25, -5.5, -5.1};
  std::vector<double> wide;
  const double m = mean_std(x).mean;
  for (double v : x) wide.push_back(m + 3.0 * (v - m));
  const Interval a = bootstrap_ci(x, Statistic::Mean);
  const Interval b = bootstrap_ci(wide, Statistic::Mean);
  EXPECT_DOUBLE_EQ(a.estimate, m);
  EXPECT_LT(a.lo, m);
  EXPECT_GT(a.hi, m);
  EXPECT_GE(a.lo, -5.5);  // a resampled mean never leaves the sample's range
  EXPECT_LE(a.hi, -5.1);
  // Same seed, same resampled indices: the interval scales exactly with the spread.
  EXPECT_NEAR(b.hi - b.lo, 3.0 * (a.hi - a.lo), 1e-9);
  // Seeded: the same options give the same interval, another seed another one.
  const Interval again = bootstrap_ci(x, Statistic::Mean);
  EXPECT_EQ(again.lo, a.lo);
  EXPECT_EQ(again.hi, a.hi);
  const Interval other = bootstrap_ci(x, Statistic::Mean, BootstrapOptions().seed(99));
  EXPECT_FALSE(other.lo == a.lo && other.hi == a.hi);
  // A narrower confidence level gives a narrower interval.
  const Interval c80 = bootstrap_ci(x, Statistic::Mean, BootstrapOptions().confidence(0.8));
  EXPECT_LT(c80.hi - c80.lo, a.hi - a.lo);
  EXPECT_THROW(bootstrap_ci(x, Statistic::Mean, BootstrapOptions().confidence(1.0)), AnalysisError);
  EXPECT_THROW(bootstrap_ci(std::vector<double>{}, Statistic::Mean), AnalysisError);
}

TEST(Bootstrap, TwoValuesGiveTheirRangeByHand) {
  // Resampled means of {-0.5, -2} are -0.5, -1.25, -2 with probabilities
  // 1/4, 1/2, 1/4, so the 2.5% and 97.5% quantiles are the two values.
  const Interval ci = bootstrap_ci(std::vector<double>{-0.5, -2.0}, Statistic::Mean);
  EXPECT_DOUBLE_EQ(ci.estimate, -1.25);
  EXPECT_DOUBLE_EQ(ci.lo, -2.0);
  EXPECT_DOUBLE_EQ(ci.hi, -0.5);
}

TEST(Bootstrap, CoversTheTrueMeanAboutAsOftenAsItSays) {
  // 300 samples of 30 draws from N(1, 2^2) (Box-Muller on a fixed stream).
  std::mt19937_64 g(2024);
  const auto unit = [&] { return (static_cast<double>(g() >> 11) + 0.5) * 0x1.0p-53; };
  int covered = 0;
  const int trials = 300;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> x(30);
    for (double& v : x) v = 1.0 + 2.0 * std::sqrt(-2.0 * std::log(unit())) * std::cos(2 * std::numbers::pi * unit());
    const Interval ci =
        bootstrap_ci(x, Statistic::Mean, BootstrapOptions().resamples(2000).seed(static_cast<std::uint64_t>(t)));
    if (ci.lo <= 1.0 && 1.0 <= ci.hi) ++covered;
  }
  const double rate = static_cast<double>(covered) / trials;
  EXPECT_GT(rate, 0.88);  // the percentile bootstrap under-covers a little at n = 30
  EXPECT_LT(rate, 0.99);
}

TEST(Bootstrap, InterquartileMeanIgnoresAnOutlierSeed) {
  const std::vector<double> x{1, 1.1, 0.9, 1.05, 0.95, 1.0, 50.0, 1.02};
  const Interval iqm = bootstrap_ci(x, Statistic::InterquartileMean);
  const Interval mean = bootstrap_ci(x, Statistic::Mean);
  EXPECT_NEAR(iqm.estimate, interquartile_mean(x), 1e-15);
  EXPECT_LT(iqm.hi - iqm.lo, mean.hi - mean.lo);
}

// ---------------------------------------------------------------------------
// Aggregates over runs and tasks: the values rliable and scipy give (issue 28)
// ---------------------------------------------------------------------------

/// rliable's [runs x tasks] matrix as TaskScores (one column per task).
TaskScores columns(const std::vector<std::vector<double>>& runs_by_tasks) {
  TaskScores out(runs_by_tasks.front().size());
  for (const auto& run : runs_by_tasks) {
    for (std::size_t t = 0; t < run.size(); ++t) out[t].push_back(run[t]);
  }
  return out;
}

TEST(Rliable, InterquartileMeanIsScipysTrimMeanOverAllRuns) {
  // scipy.stats.trim_mean(x, 0.25) of the whole matrix (rliable's aggregate_iqm).
  EXPECT_DOUBLE_EQ(aggregate_iqm(columns({{1, 2}, {2, 2}, {1, 1}, {2, 1}})), 1.5);
  EXPECT_DOUBLE_EQ(aggregate_iqm(columns({{1, 1}, {2, 2}, {3, 3}})), 2.0);
  // i^2 for i = 1..n, one task.
  const std::vector<std::pair<int, double>> want{{3, 4.666667}, {4, 6.5}, {5, 9.666667}, {10, 33.166667}, {20, 118.5}};
  for (const auto& [n, iqm] : want) {
    std::vector<double> squares;
    for (int i = 1; i <= n; ++i) squares.push_back(static_cast<double>(i * i));
    EXPECT_NEAR(aggregate_iqm(TaskScores{squares}), iqm, 5e-7) << "n = " << n;
    EXPECT_DOUBLE_EQ(aggregate_iqm(TaskScores{squares}), interquartile_mean(squares));
  }
  EXPECT_THROW(aggregate_iqm(TaskScores{}), AnalysisError);
  EXPECT_THROW(aggregate_iqm(TaskScores{{1.0}, {}}), AnalysisError);
}

TEST(Rliable, ProbabilityOfImprovementCountsTiesAsAHalf) {
  const std::vector<double> x{0.1, 0.5, 0.9, 0.9}, y{0.2, 0.9, 0.3};
  EXPECT_DOUBLE_EQ(probability_of_improvement_on_task(x, y), 7.0 / 12.0);
  EXPECT_DOUBLE_EQ(probability_of_improvement_on_task(y, x), 5.0 / 12.0);  // the two sum to 1
  EXPECT_DOUBLE_EQ(probability_of_improvement(TaskScores{x}, TaskScores{y}), 7.0 / 12.0);
  // Averaged over tasks: 7/12 on the first, 1 on the second.
  EXPECT_DOUBLE_EQ(probability_of_improvement(TaskScores{x, {5.0}}, TaskScores{y, {4.0, 3.0}}), (7.0 / 12.0 + 1.0) / 2);
  EXPECT_THROW(probability_of_improvement(TaskScores{x}, TaskScores{y, y}), AnalysisError);
  EXPECT_THROW(probability_of_improvement_on_task(x, std::vector<double>{}), AnalysisError);
  // Its interval: every resample's value lies in [0, 1] and the estimate is the plain one.
  const Interval ci = probability_of_improvement_ci(TaskScores{x}, TaskScores{y}, BootstrapOptions().resamples(2000));
  EXPECT_DOUBLE_EQ(ci.estimate, 7.0 / 12.0);
  EXPECT_GE(ci.lo, 0.0);
  EXPECT_LT(ci.lo, 7.0 / 12.0);
  EXPECT_GT(ci.hi, 7.0 / 12.0);
  EXPECT_LE(ci.hi, 1.0);
  // Separated samples improve with probability 1 in every resample.
  const Interval sure = probability_of_improvement_ci(TaskScores{{3, 4, 5}}, TaskScores{{0, 1, 2}});
  EXPECT_EQ(sure.lo, 1.0);
  EXPECT_EQ(sure.hi, 1.0);
}

TEST(Rliable, PercentileIntervalInterpolatesLinearly) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // any order
  const Interval ci = percentile_interval(v, 0.95);
  EXPECT_NEAR(ci.lo, 3.475, 1e-12);
  EXPECT_NEAR(ci.hi, 97.525, 1e-12);
  EXPECT_THROW(percentile_interval({}, 0.95), AnalysisError);
  EXPECT_THROW(percentile_interval(v, 0.0), AnalysisError);
}

TEST(Rliable, BootstrapResamplesWithinEachTask) {
  // Two tasks: one run scoring 0, three runs scoring 10. A stratified
  // resample always holds one run of the first and three of the second,
  // so every resampled mean is 7.5; resampling the four runs pooled would
  // draw 0 zero to four times and give means from 0 to 10.
  const TaskScores s{{0.0}, {10.0, 10.0, 10.0}};
  const Aggregate pooled_mean = [](const TaskScores& x) {
    double sum = 0.0, n = 0.0;
    for (const auto& t : x) {
      for (double v : t) sum += v, n += 1.0;
    }
    return sum / n;
  };
  const Interval ci = stratified_bootstrap_ci(s, pooled_mean);
  EXPECT_EQ(ci.estimate, 7.5);
  EXPECT_EQ(ci.lo, 7.5);
  EXPECT_EQ(ci.hi, 7.5);
  // The same for the IQM of two tasks with different levels.
  const Interval iqm = stratified_bootstrap_ci(TaskScores{{1, 1, 1, 1}, {2, 2, 2, 2}}, aggregate_iqm);
  EXPECT_EQ(iqm.lo, 1.5);
  EXPECT_EQ(iqm.hi, 1.5);
  // One task and the mean: exactly the draws of bootstrap_ci.
  const std::vector<double> x{-5.4, -5.3, -5.25, -5.5, -5.1, -4.0};
  const Interval one = stratified_bootstrap_ci(TaskScores{x}, pooled_mean, BootstrapOptions().seed(7));
  const Interval plain = bootstrap_ci(x, Statistic::Mean, BootstrapOptions().seed(7));
  EXPECT_NEAR(one.lo, plain.lo, 1e-12);
  EXPECT_NEAR(one.hi, plain.hi, 1e-12);
  EXPECT_LT(one.lo, one.hi);
  EXPECT_THROW(stratified_bootstrap_ci(TaskScores{{1.0}, {}}, aggregate_iqm), AnalysisError);
  EXPECT_THROW(stratified_bootstrap_ci(s, aggregate_iqm, BootstrapOptions().resamples(0)), AnalysisError);
}

TEST(Rliable, PerformanceProfileCountsRunsStrictlyAbove) {
  const std::vector<double> taus{0.0, 0.5, 0.9, 1.0};
  // 0.9 is not strictly above 0.9.
  const std::vector<double> p = performance_profile(TaskScores{{0.1, 0.5, 0.9, 0.9}}, taus);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_DOUBLE_EQ(p[0], 1.0);
  EXPECT_DOUBLE_EQ(p[1], 0.5);
  EXPECT_DOUBLE_EQ(p[2], 0.0);
  EXPECT_DOUBLE_EQ(p[3], 0.0);
  // Averaged over tasks: 1/2 of the first task's runs and all of the second's are above 0.4.
  const std::vector<double> two =
      performance_profile(TaskScores{{0.1, 0.5}, {0.6, 0.7, 0.8}}, std::vector<double>{0.4});
  EXPECT_DOUBLE_EQ(two[0], 0.75);
  const std::vector<Interval> ci = performance_profile_ci(TaskScores{{0.1, 0.5, 0.9, 0.9}}, taus);
  ASSERT_EQ(ci.size(), 4u);
  EXPECT_DOUBLE_EQ(ci[1].estimate, 0.5);
  EXPECT_LT(ci[1].lo, 0.5);
  EXPECT_GT(ci[1].hi, 0.5);
  EXPECT_EQ(ci[0].lo, 1.0);  // every run is above 0 in every resample
  EXPECT_EQ(ci[3].hi, 0.0);
}

// ---------------------------------------------------------------------------
// Tests between settings
// ---------------------------------------------------------------------------

TEST(Tests, IncompleteBetaClosedForms) {
  for (double x : {0.0, 0.1, 0.35, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(regularized_incomplete_beta(1, 1, x), x, 1e-13);
    EXPECT_NEAR(regularized_incomplete_beta(3, 1, x), x * x * x, 1e-13);
    EXPECT_NEAR(regularized_incomplete_beta(1, 4, x), 1 - std::pow(1 - x, 4), 1e-13);
  }
  // Symmetry I_x(a, b) = 1 - I_{1-x}(b, a).
  EXPECT_NEAR(regularized_incomplete_beta(2.5, 0.5, 0.3), 1 - regularized_incomplete_beta(0.5, 2.5, 0.7), 1e-13);
  EXPECT_THROW(regularized_incomplete_beta(0, 1, 0.5), AnalysisError);
}

TEST(Tests, StudentTMatchesClosedFormsAndTables) {
  for (double t : {0.0, 0.3, 1.0, 2.5, 10.0, -4.0}) {
    // df = 1 (Cauchy): p = 1 - (2/pi) atan|t|; df = 2: p = 1 - |t| / sqrt(2 + t^2).
    EXPECT_NEAR(student_t_two_sided_p(t, 1), 1 - 2 / std::numbers::pi * std::atan(std::fabs(t)), 1e-12) << t;
    EXPECT_NEAR(student_t_two_sided_p(t, 2), 1 - std::fabs(t) / std::sqrt(2 + t * t), 1e-12) << t;
  }
  // Critical values from the t table: two-sided 5%.
  EXPECT_NEAR(student_t_two_sided_p(12.7062047, 1), 0.05, 1e-7);
  EXPECT_NEAR(student_t_two_sided_p(2.228138852, 10), 0.05, 1e-8);
  EXPECT_NEAR(student_t_two_sided_p(1.959963985, 1e7), 0.05, 1e-6);
  EXPECT_EQ(student_t_two_sided_p(INFINITY, 3), 0.0);
}

TEST(Tests, WelchByHand) {
  // a: mean 3, var 2.5; b: mean 6, var 10 (n = 5 each).
  const std::vector<double> a{1, 2, 3, 4, 5}, b{2, 4, 6, 8, 10};
  const WelchResult r = welch_t_test(a, b);
  const double se2 = 2.5 / 5 + 10.0 / 5;
  EXPECT_NEAR(r.t, -3.0 / std::sqrt(se2), 1e-12);
  EXPECT_NEAR(r.df, se2 * se2 / (0.25 / 4 + 4.0 / 4), 1e-12);
  EXPECT_NEAR(r.p, student_t_two_sided_p(r.t, r.df), 1e-15);
  EXPECT_GT(r.p, 0.05);
  EXPECT_LT(r.p, 0.2);
}

TEST(Tests, WelchOnClearlyDifferentAndIdenticalSamples) {
  const std::vector<double> low{-5.51, -5.49, -5.50, -5.52, -5.48}, high{-4.01, -3.99, -4.00, -4.02, -3.98};
  EXPECT_LT(welch_t_test(high, low).p, 1e-6);
  EXPECT_GT(welch_t_test(high, low).t, 0);
  EXPECT_NEAR(welch_t_test(low, low).p, 1.0, 1e-12);
  // Zero variance on both sides: a degenerate but defined answer.
  EXPECT_EQ(welch_t_test(std::vector<double>{1, 1}, std::vector<double>{1, 1}).p, 1.0);
  EXPECT_EQ(welch_t_test(std::vector<double>{2, 2}, std::vector<double>{1, 1}).p, 0.0);
  EXPECT_THROW(welch_t_test(std::vector<double>{1}, low), AnalysisError);
}

TEST(Tests, ExactPermutationTestByHand) {
  // 3 vs 3: 20 splits; the observed one and its mirror are the most extreme.
  const PermutationResult r = permutation_test(std::vector<double>{1, 2, 3}, std::vector<double>{4, 5, 6});
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.splits, 20);
  EXPECT_DOUBLE_EQ(r.p, 0.1);
  EXPECT_DOUBLE_EQ(r.min_p, 0.1);
  // Identical samples: every split is at least as extreme as a zero difference.
  EXPECT_DOUBLE_EQ(permutation_test(std::vector<double>{1, 2, 3}, std::vector<double>{1, 2, 3}).p, 1.0);
  // 2 vs 2 over {0, -1} and {-0.5, -2}: |differences| 0.75, 1.25, 0.25, 0.25,
  // 1.25, 0.75; four of the six are >= the observed 0.75.
  const PermutationResult q = permutation_test(std::vector<double>{0, -1}, std::vector<double>{-0.5, -2});
  EXPECT_EQ(q.splits, 6);
  EXPECT_NEAR(q.p, 4.0 / 6.0, 1e-15);
  EXPECT_NEAR(q.min_p, 2.0 / 6.0, 1e-15);
}

TEST(Tests, MonteCarloPermutationTest) {
  std::vector<double> a, b, c;
  for (int i = 0; i < 12; ++i) {
    a.push_back(i * 0.1);
    b.push_back(5.0 + i * 0.1);
    c.push_back(0.05 + i * 0.1);
  }
  const auto opts = PermutationOptions().max_exact(100).resamples(5000);
  const PermutationResult far = permutation_test(a, b, opts);
  EXPECT_FALSE(far.exact);
  EXPECT_EQ(far.splits, 5000);
  EXPECT_NEAR(far.p, 1.0 / 5001.0, 1e-12);  // no random split is as extreme
  EXPECT_GT(permutation_test(a, c, opts).p, 0.5);
  // The exact test agrees with Monte Carlo where both run (C(24, 12) = 2 704 156 splits).
  const PermutationResult exact = permutation_test(a, c, PermutationOptions().max_exact(3000000));
  EXPECT_TRUE(exact.exact);
  EXPECT_NEAR(exact.p, permutation_test(a, c, opts).p, 0.03);
}

// ---------------------------------------------------------------------------
// PCA
// ---------------------------------------------------------------------------

TEST(Pca, PointsOnALineHaveOneComponent) {
  const Eigen::Vector3d c(1, -2, 0.5), d = Eigen::Vector3d(1, 2, 3).normalized();
  const std::vector<double> t{-2, -1, 0, 0.5, 3};
  Eigen::MatrixXd x(t.size(), 3);
  for (std::size_t i = 0; i < t.size(); ++i) x.row(static_cast<Eigen::Index>(i)) = (c + t[i] * d).transpose();
  const Pca p = fit_pca(x, 2);
  EXPECT_NEAR(p.explained(0), 1.0, 1e-12);
  EXPECT_NEAR(p.variance(1), 0.0, 1e-12);
  // Population variance of t: mean 0.1, sum of squares 14.25 - 5 * 0.01 = 14.2.
  EXPECT_NEAR(p.variance(0), 14.2 / 5, 1e-12);
  EXPECT_NEAR((p.components.col(0) - d).norm(), 0.0, 1e-12);  // sign: largest entry positive
  // Distances in PCA space are distances along the line.
  for (std::size_t i = 0; i < t.size(); ++i) {
    for (std::size_t j = 0; j < t.size(); ++j) {
      const double dist = (p.project(x.row(static_cast<Eigen::Index>(i)).transpose()) -
                           p.project(x.row(static_cast<Eigen::Index>(j)).transpose()))
                              .norm();
      EXPECT_NEAR(dist, std::fabs(t[i] - t[j]), 1e-12);
    }
  }
  // The centre projects to the origin.
  EXPECT_NEAR(p.project(p.mean).norm(), 0.0, 1e-12);
}

TEST(Pca, AxisAlignedCrossByHand) {
  // (+-2, 0) and (0, +-1): covariance diag(2, 0.5).
  Eigen::MatrixXd x(4, 2);
  x << 2, 0, -2, 0, 0, 1, 0, -1;
  const Pca p = fit_pca(x, 2);
  EXPECT_NEAR(p.variance(0), 2.0, 1e-12);
  EXPECT_NEAR(p.variance(1), 0.5, 1e-12);
  EXPECT_NEAR(p.total_variance, 2.5, 1e-12);
  EXPECT_NEAR(p.explained(0), 0.8, 1e-12);
  EXPECT_NEAR((p.components.col(0) - Eigen::Vector2d(1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((p.components.col(1) - Eigen::Vector2d(0, 1)).norm(), 0.0, 1e-12);
  EXPECT_THROW(fit_pca(x, 3), AnalysisError);
  EXPECT_THROW(fit_pca(Eigen::MatrixXd(1, 2), 1), AnalysisError);
}

// 0/1 rows with two strong patterns (columns 0-9 and 10-19) plus noise in 20-59.
std::vector<std::vector<std::int32_t>> patterned_rows(int n, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::vector<std::vector<std::int32_t>> rows;
  for (int r = 0; r < n; ++r) {
    std::vector<std::int32_t> row;
    if (g() % 2 == 0) {
      for (int i = 0; i < 10; ++i) row.push_back(i);
    }
    if (g() % 10 < 3) {
      for (int i = 10; i < 20; i += (r % 2 == 0 ? 1 : 2)) row.push_back(i);
    }
    for (int i = 20; i < 60; ++i) {
      if (g() % 20 == 0) row.push_back(i);
    }
    rows.push_back(row);
  }
  return rows;
}

Eigen::MatrixXd densify(const std::vector<std::vector<std::int32_t>>& rows, int dim) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), dim);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (auto i : rows[r]) x(static_cast<Eigen::Index>(r), i) = 1.0;
  }
  return x;
}

TEST(Pca, SparseMatchesDenseOnBothPaths) {
  const int dim = 80;  // columns 60-79 are never one
  const auto rows = patterned_rows(400, 3);
  const Pca dense = fit_pca(densify(rows, dim), 2);
  const Pca direct = fit_pca_sparse(rows, dim, 2);                                      // m <= max_dense
  const Pca iterative = fit_pca_sparse(rows, dim, 2, SparsePcaOptions().max_dense(0));  // subspace iteration
  EXPECT_TRUE(iterative.converged);
  for (const Pca* p : {&direct, &iterative}) {
    EXPECT_NEAR(p->total_variance, dense.total_variance, 1e-10);
    EXPECT_NEAR((p->mean - dense.mean).norm(), 0.0, 1e-12);
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(p->variance(j), dense.variance(j), 1e-8) << j;
      EXPECT_NEAR(std::fabs(p->components.col(j).dot(dense.components.col(j))), 1.0, 1e-6) << j;
    }
    // Unused columns get zero loadings.
    EXPECT_EQ(p->components.bottomRows(20).cwiseAbs().maxCoeff(), 0.0);
    // Start-to-end distances agree with the dense projection.
    for (std::size_t r = 0; r + 1 < 20; ++r) {
      Eigen::VectorXd a = Eigen::VectorXd::Zero(dim), b = Eigen::VectorXd::Zero(dim);
      for (auto i : rows[r]) a(i) = 1;
      for (auto i : rows[r + 1]) b(i) = 1;
      const double want = (dense.project(a) - dense.project(b)).norm();
      EXPECT_NEAR((p->project_indices(rows[r]) - p->project_indices(rows[r + 1])).norm(), want, 1e-6);
    }
  }
}

TEST(Pca, SparseRejectsBadRows) {
  EXPECT_THROW(fit_pca_sparse({{0, 1}, {5}}, 4, 1), AnalysisError);  // index outside [0, dim)
  EXPECT_THROW(fit_pca_sparse({{1, 0}, {2}}, 4, 1), AnalysisError);  // unsorted
  EXPECT_THROW(fit_pca_sparse({{0, 1}}, 4, 1), AnalysisError);       // one row
  EXPECT_THROW(fit_pca_sparse({{0}, {0}}, 4, 2), AnalysisError);     // one column ever one, k = 2
  const Pca p = fit_pca_sparse({{0}, {1}, {0, 1}, {}}, 3, 2);
  // Two independent fair 0/1 columns: covariance 0.25 I.
  EXPECT_NEAR(p.variance(0), 0.25, 1e-12);
  EXPECT_NEAR(p.variance(1), 0.25, 1e-12);
  EXPECT_NEAR(p.total_variance, 0.5, 1e-12);
  EXPECT_THROW(p.project_indices(std::vector<std::int32_t>{7}), AnalysisError);
}

}  // namespace
