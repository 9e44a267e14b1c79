#pragma once
/// The statistics behind `msp report` (docs/selfplay.md, What is logged; Exploration analysis): running means of the
/// target reward, checkpoint means, mean and spread over seeds, episodes to a
/// reward threshold with censoring, seeded bootstrap confidence intervals, a
/// Welch t-test and an exact permutation test for comparing settings with few
/// seeds, rliable's aggregates (the interquartile mean over runs and tasks,
/// stratified bootstrap intervals, the probability of improvement,
/// performance profiles), linear interpolation onto a common grid, and the PCA of the
/// exploration analysis (dense observations, and sparse 0/1 observations such
/// as MazeBase's).
///
/// Everything here is a pure function of its inputs: the same data and the
/// same seed give the same numbers on every platform (the bootstrap draws its
/// indices from std::mt19937_64's raw output, never from a std::*_distribution,
/// whose algorithms the standard leaves to the library).
///
/// Errors are AnalysisError naming the function and the argument.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "reports/error.h"

namespace reports {

/// An argument a statistic cannot be computed from (empty sample, window < 1, ...).
class AnalysisError : public Error {
 public:
  using Error::Error;
};

// ---------------------------------------------------------------------------
// Descriptive statistics
// ---------------------------------------------------------------------------

/// The mean and the sample standard deviation (denominator n - 1) of a sample.
struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  ///< 0 for a single value (the spread of one seed is unknown, not zero; callers say so)
  std::size_t n = 0;
};

/// Mean and sample standard deviation; AnalysisError for an empty sample.
MeanStd mean_std(std::span<const double> x);

/// The interquartile mean as rliable computes it (scipy.stats.trim_mean with
/// proportiontocut = 0.25): drop floor(n/4) values at each end of the sorted
/// sample, average the rest. Equals the mean for n < 4. AnalysisError if empty.
double interquartile_mean(std::span<const double> x);

/// The q-quantile (0 <= q <= 1) of an ascending-sorted sample, linearly
/// interpolated between order statistics (R's type 7, numpy's default).
double quantile_sorted(std::span<const double> sorted, double q);

// ---------------------------------------------------------------------------
// Reward curves
// ---------------------------------------------------------------------------

/// The running mean of `x` over the last `window` values: element i (0-based)
/// is the mean of x[max(0, i - window + 1) .. i], so the first window - 1
/// values average a shorter, growing prefix. AnalysisError if window < 1.
std::vector<double> running_mean(std::span<const double> x, std::int64_t window);

/// The mean of the `window` values ending at the `end`-th value (1-based;
/// x[end - window .. end - 1]), truncated at the start when end < window.
/// Returns false (and leaves `out` alone) when end < 1 or end > x.size(): a
/// checkpoint a run has not reached has no value. AnalysisError if window < 1.
bool window_mean(std::span<const double> x, std::int64_t end, std::int64_t window, double& out);

/// The largest mean of `window` consecutive values among the first `end`
/// (every full window ending at or before `end`; the whole prefix when
/// end < window). AnalysisError if window < 1 or end is not in [1, x.size()].
double best_window_mean(std::span<const double> x, std::int64_t end, std::int64_t window);

/// When a run first reaches a reward threshold.
struct Crossing {
  bool reached = false;
  /// reached: the 1-based index of the first value at which the mean of the
  /// last `window` values (a full window) is >= the threshold. Not reached:
  /// the censoring time, the number of values searched.
  std::int64_t episode = 0;
};

/// The first full window of `x[0 .. horizon - 1]` whose mean reaches
/// `threshold` (higher rewards are better). Only full windows count, so a lucky
/// first episode cannot "reach" the threshold. `horizon` < 0 means x.size();
/// a larger horizon is clamped to x.size(). AnalysisError if window < 1.
Crossing first_crossing(std::span<const double> x, std::int64_t window, double threshold, std::int64_t horizon = -1);

/// Piecewise-linear interpolation of the curve (xs, ys) at each point of
/// `grid`. xs must be non-decreasing (for equal xs the last y wins); a grid
/// point outside [xs.front(), xs.back()] gives NaN (never extrapolated).
/// AnalysisError if the sizes differ, xs is empty or decreasing.
std::vector<double> interpolate_linear(std::span<const double> xs, std::span<const double> ys,
                                       std::span<const double> grid);

// ---------------------------------------------------------------------------
// Inference over seeds
// ---------------------------------------------------------------------------

/// The statistic a bootstrap interval is computed for.
enum class Statistic { Mean, InterquartileMean };

/// Options of the percentile bootstrap (chained setters).
class BootstrapOptions {
 public:
  /// Number of bootstrap resamples (default 10 000, rliable's default is 2 000-50 000).
  BootstrapOptions& resamples(int v) {
    resamples_ = v;
    return *this;
  }
  /// Two-sided coverage, e.g. 0.95.
  BootstrapOptions& confidence(double v) {
    confidence_ = v;
    return *this;
  }
  /// Seed of the resampling stream.
  BootstrapOptions& seed(std::uint64_t v) {
    seed_ = v;
    return *this;
  }
  int resamples() const { return resamples_; }
  double confidence() const { return confidence_; }
  std::uint64_t seed() const { return seed_; }

 private:
  int resamples_ = 10000;
  double confidence_ = 0.95;
  std::uint64_t seed_ = 20180611;
};

/// A point estimate with a confidence interval [lo, hi].
struct Interval {
  double estimate = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

/// The statistic of `x` (e.g. one setting's per-seed values) with its
/// percentile-bootstrap interval: resample the seeds with replacement
/// `resamples` times, take the (1-c)/2 and (1+c)/2 quantiles of the resampled
/// statistic. A constant sample gives a point interval. AnalysisError if x is
/// empty or the options are out of range (resamples < 1, confidence not in (0, 1)).
Interval bootstrap_ci(std::span<const double> x, Statistic stat, const BootstrapOptions& options = {});

/// stat(a) - stat(b) with a stratified percentile-bootstrap interval: each
/// resample draws a's seeds from a and b's seeds from b independently (the
/// two settings are the strata, as in rliable). AnalysisError as bootstrap_ci.
Interval bootstrap_difference_ci(std::span<const double> a, std::span<const double> b, Statistic stat,
                                 const BootstrapOptions& options = {});

/// The percentile interval of `draws` (reordered): its (1 - c)/2 and
/// (1 + c)/2 quantiles, linearly interpolated between order statistics
/// (quantile_sorted); `estimate` is left 0 for the caller. The 95% interval
/// of the values 1..100 is [3.475, 97.525]. AnalysisError if draws is empty
/// or confidence is not in (0, 1).
Interval percentile_interval(std::vector<double> draws, double confidence);

// ---------------------------------------------------------------------------
// Aggregates over runs and tasks (Agarwal et al. 2021, arXiv 2108.13264, the rliable library)
// ---------------------------------------------------------------------------

/// The scores of runs on one or more tasks: scores[t] holds the score of
/// every run (seed) on task t, and tasks may have different numbers of
/// runs. rliable keeps the same data as a [runs x tasks] matrix; scores[t]
/// is its column t.
using TaskScores = std::vector<std::vector<double>>;

/// An aggregate of the scores of every task (aggregate_iqm, a profile value, ...).
using Aggregate = std::function<double(const TaskScores&)>;

/// The interquartile mean of every run of every task pooled, as rliable's
/// aggregate_iqm computes it (scipy.stats.trim_mean(scores, 0.25) over all
/// values, no interpolation): sort the n values, drop floor(n/4) at each
/// end, average the rest. The IQM of [[1,2],[2,2],[1,1],[2,1]] is 1.5.
/// AnalysisError if there is no task or a task has no run.
double aggregate_iqm(const TaskScores& scores);

/// aggregate(scores) with a stratified percentile-bootstrap interval: each
/// resample draws, for every task separately, as many runs as the task has,
/// with replacement from that task's runs (rliable's StratifiedBootstrap),
/// so every resample keeps every task's share of the runs. The draws go task
/// by task, run by run, from the seeded stream of Note [portable
/// resampling]: with one task and the mean, the draws of bootstrap_ci.
/// AnalysisError as aggregate_iqm, or if the options are out of range.
Interval stratified_bootstrap_ci(const TaskScores& scores, const Aggregate& aggregate,
                                 const BootstrapOptions& options = {});

/// P(X > Y) + P(X = Y) / 2 for a run X drawn from x and a run Y drawn from y
/// on one task (the Mann-Whitney U statistic over nx · ny; ties count a
/// half). That [0.1, 0.5, 0.9, 0.9] improves on [0.2, 0.9, 0.3]: 7/12.
/// AnalysisError if x or y is empty.
double probability_of_improvement_on_task(std::span<const double> x, std::span<const double> y);

/// The probability that x improves on y, averaged over tasks (rliable's
/// probability_of_improvement): the mean of probability_of_improvement_on_task
/// over the tasks. AnalysisError if x and y have different numbers of tasks,
/// none, or a task without runs.
double probability_of_improvement(const TaskScores& x, const TaskScores& y);

/// probability_of_improvement(x, y) with a percentile-bootstrap interval:
/// each resample draws x's runs and then y's runs, each within every task
/// (rliable's StratifiedIndependentBootstrap). AnalysisError as
/// probability_of_improvement or for options out of range.
Interval probability_of_improvement_ci(const TaskScores& x, const TaskScores& y, const BootstrapOptions& options = {});

/// The performance profile at each tau: per task the fraction of its runs
/// scoring strictly above tau, averaged over tasks (rliable's run-score
/// distribution; the fraction of all runs when tasks have equal run
/// counts). Non-increasing in tau. AnalysisError as aggregate_iqm.
std::vector<double> performance_profile(const TaskScores& scores, std::span<const double> taus);

/// performance_profile with a stratified percentile-bootstrap interval at
/// each tau; every tau is evaluated on the same resamples (one resampled
/// profile per resample, as rliable draws them). AnalysisError as
/// stratified_bootstrap_ci.
std::vector<Interval> performance_profile_ci(const TaskScores& scores, std::span<const double> taus,
                                             const BootstrapOptions& options = {});

// ---------------------------------------------------------------------------
// Tests between settings
// ---------------------------------------------------------------------------

/// Welch's unequal-variance t-test of mean(a) = mean(b), two-sided.
struct WelchResult {
  double t = 0.0;   ///< (mean(a) - mean(b)) / sqrt(var(a)/na + var(b)/nb)
  double df = 0.0;  ///< Welch-Satterthwaite degrees of freedom
  double p = 1.0;   ///< two-sided p-value
};

/// Welch's t-test. When both samples have zero variance the test degenerates:
/// equal means give t = 0, p = 1; different means give t = +-inf, p = 0.
/// AnalysisError unless both samples have at least 2 values.
WelchResult welch_t_test(std::span<const double> a, std::span<const double> b);

/// Options of the permutation test (chained setters).
class PermutationOptions {
 public:
  /// Enumerate every split of the pooled sample when there are at most this many.
  PermutationOptions& max_exact(std::int64_t v) {
    max_exact_ = v;
    return *this;
  }
  /// Random splits drawn when the exact test would be larger.
  PermutationOptions& resamples(int v) {
    resamples_ = v;
    return *this;
  }
  PermutationOptions& seed(std::uint64_t v) {
    seed_ = v;
    return *this;
  }
  std::int64_t max_exact() const { return max_exact_; }
  int resamples() const { return resamples_; }
  std::uint64_t seed() const { return seed_; }

 private:
  std::int64_t max_exact_ = 200000;
  int resamples_ = 20000;
  std::uint64_t seed_ = 20180611;
};

struct PermutationResult {
  double p = 1.0;           ///< two-sided p-value of |mean(a) - mean(b)|
  bool exact = true;        ///< every split was enumerated
  std::int64_t splits = 0;  ///< splits evaluated
  double min_p = 0.0;       ///< the smallest p-value this test can give (exact: 1/splits)
};

/// The two-sample permutation test of |mean(a) - mean(b)|: the fraction of
/// the C(na + nb, na) relabellings of the pooled values whose |difference| is
/// at least the observed one (the observed split included). Exact when the
/// number of splits is at most max_exact, otherwise Monte Carlo with the
/// (count + 1) / (resamples + 1) estimate. AnalysisError if a or b is empty.
PermutationResult permutation_test(std::span<const double> a, std::span<const double> b,
                                   const PermutationOptions& options = {});

/// The regularized incomplete beta function I_x(a, b) (a, b > 0, 0 <= x <= 1),
/// by the continued fraction of Numerical Recipes §6.4 (modified Lentz).
double regularized_incomplete_beta(double a, double b, double x);

/// P(|T| >= |t|) for Student's t with `df` > 0 degrees of freedom.
double student_t_two_sided_p(double t, double df);

// ---------------------------------------------------------------------------
// PCA (exploration analysis, docs/selfplay.md, Exploration analysis)
// ---------------------------------------------------------------------------

/// A fitted principal component analysis.
struct Pca {
  Eigen::VectorXd mean;              ///< [dim] the centre
  Eigen::MatrixXd components;        ///< [dim x k] orthonormal columns, by decreasing variance
  Eigen::VectorXd variance;          ///< [k] variance along each component (population covariance, / n)
  double total_variance = 0.0;       ///< trace of the covariance
  Eigen::VectorXd mean_coordinates;  ///< [k] components^T mean (what project() subtracts)
  std::size_t samples = 0;           ///< points fitted
  bool converged = true;             ///< false if an iterative fit hit its iteration cap

  /// Coordinates of a dense point: components^T (x - mean), [k].
  Eigen::VectorXd project(const Eigen::VectorXd& x) const;
  /// Coordinates of a 0/1 point given by the indices of its ones.
  Eigen::VectorXd project_indices(std::span<const std::int32_t> ones) const;
  /// Fraction of the total variance along component i.
  double explained(int i) const { return total_variance > 0 ? variance(i) / total_variance : 0.0; }
};

/// PCA of the rows of `x` ([n x dim], n >= 2): the top `k` eigenvectors of the
/// centred covariance by Eigen's SelfAdjointEigenSolver. Each component's sign
/// is fixed so that its entry of largest magnitude is positive.
/// AnalysisError if n < 2, k < 1 or k > dim.
Pca fit_pca(const Eigen::MatrixXd& x, int k);

/// Options of fit_pca_sparse (chained setters).
class SparsePcaOptions {
 public:
  /// Solve the covariance of the columns that are ever one directly (Eigen's
  /// SelfAdjointEigenSolver) when there are at most this many; otherwise use
  /// subspace iteration on the implicit centred covariance.
  SparsePcaOptions& max_dense(int v) {
    max_dense_ = v;
    return *this;
  }
  /// Extra vectors iterated beside the k wanted (more: fewer, costlier rounds).
  SparsePcaOptions& oversampling(int v) {
    oversampling_ = v;
    return *this;
  }
  SparsePcaOptions& max_iterations(int v) {
    max_iterations_ = v;
    return *this;
  }
  /// Stop when every component's residual ||C u - lambda u|| <= tol * lambda_1.
  SparsePcaOptions& tolerance(double v) {
    tolerance_ = v;
    return *this;
  }
  SparsePcaOptions& seed(std::uint64_t v) {
    seed_ = v;
    return *this;
  }
  int max_dense() const { return max_dense_; }
  int oversampling() const { return oversampling_; }
  int max_iterations() const { return max_iterations_; }
  double tolerance() const { return tolerance_; }
  std::uint64_t seed() const { return seed_; }

 private:
  int max_dense_ = 600;
  int oversampling_ = 20;
  int max_iterations_ = 2000;
  double tolerance_ = 1e-9;
  std::uint64_t seed_ = 20180611;
};

/// PCA of 0/1 vectors of length `dim`, each given by the sorted, distinct
/// indices of its ones (MazeBase's observations), without ever forming a
/// [dim x dim] matrix. Columns that are never one have zero variance and get
/// zero loadings. The same components (up to the iteration's tolerance) and
/// sign convention as fit_pca on the dense rows. AnalysisError if there are
/// fewer than 2 rows, an index is outside [0, dim), or k < 1 or k > dim.
Pca fit_pca_sparse(const std::vector<std::vector<std::int32_t>>& rows, int dim, int k,
                   const SparsePcaOptions& options = {});

}  // namespace reports
