#include "reports/analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

namespace reports {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void require_nonempty(std::span<const double> x, const char* fn, const char* arg) {
  if (x.empty()) throw AnalysisError(std::string(fn) + ": " + arg + " is empty");
}

void require_window(std::int64_t window, const char* fn) {
  if (window < 1) throw AnalysisError(std::string(fn) + ": window is " + std::to_string(window) + "; it must be >= 1");
}

double plain_mean(std::span<const double> x) {
  // Long double keeps 10^6-episode sums exact to well below a printed digit.
  long double s = 0;
  for (double v : x) s += v;
  return static_cast<double>(s / static_cast<long double>(x.size()));
}

// Note [portable resampling]
// std::uniform_int_distribution's algorithm is implementation-defined, so the
// same seed would give different bootstrap intervals under libstdc++ and libc++.
// mt19937_64's raw output is fixed by the standard; the index is drawn from it
// by rejection, which is exactly uniform and identical everywhere.
class IndexDraw {
 public:
  explicit IndexDraw(std::uint64_t seed) : gen_(seed) {}
  std::size_t operator()(std::size_t n) {
    const std::uint64_t un = n;
    const std::uint64_t limit =
        std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % un;
    std::uint64_t r = gen_();
    while (r >= limit) r = gen_();
    return static_cast<std::size_t>(r % un);
  }
  /// Uniform in [-1, 1).
  double symmetric_unit() { return static_cast<double>(gen_() >> 11) * 0x1.0p-52 - 1.0; }

 private:
  std::mt19937_64 gen_;
};

double statistic(std::vector<double>& x, Statistic stat) {
  if (stat == Statistic::Mean) return plain_mean(x);
  std::sort(x.begin(), x.end());
  const std::size_t cut = x.size() / 4;
  return plain_mean(std::span<const double>(x).subspan(cut, x.size() - 2 * cut));
}

void check_bootstrap_options(const BootstrapOptions& o, const char* fn) {
  if (o.resamples() < 1) throw AnalysisError(std::string(fn) + ": resamples must be >= 1");
  if (!(o.confidence() > 0.0 && o.confidence() < 1.0)) {
    throw AnalysisError(std::string(fn) + ": confidence must lie in (0, 1)");
  }
}

Interval interval_from_draws(double estimate, std::vector<double>& draws, double confidence) {
  Interval r = percentile_interval(std::move(draws), confidence);
  r.estimate = estimate;
  return r;
}

double sample_variance(std::span<const double> x, double mean) {
  long double s = 0;
  for (double v : x) s += static_cast<long double>(v - mean) * (v - mean);
  return static_cast<double>(s / static_cast<long double>(x.size() - 1));
}

// NR's betacf: the continued fraction for I_x(a, b), modified Lentz.
double beta_continued_fraction(double a, double b, double x) {
  constexpr int kMaxIter = 10000;
  constexpr double kEps = 1e-15;
  constexpr double kTiny = 1e-300;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxIter; ++m) {
    const int m2 = 2 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1.0) < kEps) return h;
  }
  throw AnalysisError("regularized_incomplete_beta: the continued fraction did not converge (a = " + std::to_string(a) +
                      ", b = " + std::to_string(b) + ", x = " + std::to_string(x) + ")");
}

// Largest-magnitude entry positive: the same data always gives the same picture.
void fix_signs(Eigen::MatrixXd& comps) {
  for (Eigen::Index j = 0; j < comps.cols(); ++j) {
    Eigen::Index arg = 0;
    comps.col(j).cwiseAbs().maxCoeff(&arg);
    if (comps(arg, j) < 0) comps.col(j) *= -1.0;
  }
}

void check_k(int k, Eigen::Index dim, const char* fn) {
  if (k < 1 || k > dim) {
    throw AnalysisError(std::string(fn) + ": k is " + std::to_string(k) + "; it must lie in [1, " +
                        std::to_string(dim) + "] (the dimension)");
  }
}

}  // namespace

// ---------------------------------------------------------------------------

MeanStd mean_std(std::span<const double> x) {
  require_nonempty(x, "mean_std", "the sample");
  MeanStd r;
  r.n = x.size();
  r.mean = plain_mean(x);
  r.std = x.size() > 1 ? std::sqrt(sample_variance(x, r.mean)) : 0.0;
  return r;
}

double interquartile_mean(std::span<const double> x) {
  require_nonempty(x, "interquartile_mean", "the sample");
  std::vector<double> v(x.begin(), x.end());
  return statistic(v, Statistic::InterquartileMean);
}

double quantile_sorted(std::span<const double> sorted, double q) {
  require_nonempty(sorted, "quantile_sorted", "the sample");
  if (!(q >= 0.0 && q <= 1.0)) throw AnalysisError("quantile_sorted: q must lie in [0, 1]");
  const double h = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

std::vector<double> running_mean(std::span<const double> x, std::int64_t window) {
  require_window(window, "running_mean");
  std::vector<double> out(x.size());
  std::vector<long double> prefix(x.size() + 1, 0.0L);
  for (std::size_t i = 0; i < x.size(); ++i) prefix[i + 1] = prefix[i] + x[i];
  const auto w = static_cast<std::size_t>(window);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t start = i + 1 >= w ? i + 1 - w : 0;
    out[i] = static_cast<double>((prefix[i + 1] - prefix[start]) / static_cast<long double>(i + 1 - start));
  }
  return out;
}

bool window_mean(std::span<const double> x, std::int64_t end, std::int64_t window, double& out) {
  require_window(window, "window_mean");
  if (end < 1 || end > static_cast<std::int64_t>(x.size())) return false;
  const std::int64_t start = std::max<std::int64_t>(0, end - window);
  out = plain_mean(x.subspan(static_cast<std::size_t>(start), static_cast<std::size_t>(end - start)));
  return true;
}

namespace {

/// Calls `f(e, mean)` for every full window of `window` values ending at the e-th value, e = window..`end`
/// (1-based), in order, until it returns false. The sliding sum is recomputed exactly every 4096 steps, so the
/// update cannot drift.
template <typename F>
void for_each_full_window(std::span<const double> x, std::int64_t window, std::int64_t end, F&& f) {
  long double sum = 0;
  for (std::int64_t i = 0; i < end; ++i) {
    sum += x[static_cast<std::size_t>(i)];
    if (i >= window) sum -= x[static_cast<std::size_t>(i - window)];
    if (i % 4096 == 4095) {
      sum = 0;
      for (std::int64_t j = std::max<std::int64_t>(0, i - window + 1); j <= i; ++j)
        sum += x[static_cast<std::size_t>(j)];
    }
    if (i + 1 >= window && !f(i + 1, static_cast<double>(sum / static_cast<long double>(window)))) return;
  }
}

}  // namespace

double best_window_mean(std::span<const double> x, std::int64_t end, std::int64_t window) {
  require_window(window, "best_window_mean");
  if (end < 1 || end > static_cast<std::int64_t>(x.size()))
    throw AnalysisError("best_window_mean: end " + std::to_string(end) + " outside the " + std::to_string(x.size()) +
                        " values");
  if (end <= window) return plain_mean(x.first(static_cast<std::size_t>(end)));
  double best = -std::numeric_limits<double>::infinity();
  for_each_full_window(x, window, end, [&](std::int64_t, double mean) {
    best = std::max(best, mean);
    return true;
  });
  return best;
}

Crossing first_crossing(std::span<const double> x, std::int64_t window, double threshold, std::int64_t horizon) {
  require_window(window, "first_crossing");
  const std::int64_t n = static_cast<std::int64_t>(x.size());
  const std::int64_t h = horizon < 0 ? n : std::min(horizon, n);
  Crossing c{false, h};
  for_each_full_window(x, window, h, [&](std::int64_t episode, double mean) {
    if (!(mean >= threshold)) return true;  // as before: a NaN window never crosses
    c = {true, episode};
    return false;
  });
  return c;
}

std::vector<double> interpolate_linear(std::span<const double> xs, std::span<const double> ys,
                                       std::span<const double> grid) {
  if (xs.size() != ys.size()) {
    throw AnalysisError("interpolate_linear: xs has " + std::to_string(xs.size()) + " values but ys has " +
                        std::to_string(ys.size()));
  }
  require_nonempty(xs, "interpolate_linear", "xs");
  for (std::size_t i = 1; i < xs.size(); ++i) {
    if (xs[i] < xs[i - 1]) {
      throw AnalysisError("interpolate_linear: xs decreases at index " + std::to_string(i));
    }
  }
  std::vector<double> out;
  out.reserve(grid.size());
  for (double g : grid) {
    if (!(g >= xs.front() && g <= xs.back())) {
      out.push_back(kNaN);
      continue;
    }
    const auto j = static_cast<std::size_t>(std::upper_bound(xs.begin(), xs.end(), g) - xs.begin());
    if (j == xs.size() || xs[j - 1] == g) {
      out.push_back(ys[j - 1]);
      continue;
    }
    const double t = (g - xs[j - 1]) / (xs[j] - xs[j - 1]);
    out.push_back(ys[j - 1] + t * (ys[j] - ys[j - 1]));
  }
  return out;
}

// ---------------------------------------------------------------------------

Interval bootstrap_ci(std::span<const double> x, Statistic stat, const BootstrapOptions& options) {
  require_nonempty(x, "bootstrap_ci", "the sample");
  check_bootstrap_options(options, "bootstrap_ci");
  std::vector<double> v(x.begin(), x.end());
  const double estimate = statistic(v, stat);
  IndexDraw draw(options.seed());
  std::vector<double> draws(static_cast<std::size_t>(options.resamples()));
  for (double& d : draws) {
    for (double& e : v) e = x[draw(x.size())];
    d = statistic(v, stat);
  }
  return interval_from_draws(estimate, draws, options.confidence());
}

Interval bootstrap_difference_ci(std::span<const double> a, std::span<const double> b, Statistic stat,
                                 const BootstrapOptions& options) {
  require_nonempty(a, "bootstrap_difference_ci", "a");
  require_nonempty(b, "bootstrap_difference_ci", "b");
  check_bootstrap_options(options, "bootstrap_difference_ci");
  std::vector<double> va(a.begin(), a.end()), vb(b.begin(), b.end());
  const double estimate = statistic(va, stat) - statistic(vb, stat);
  IndexDraw draw(options.seed());
  std::vector<double> draws(static_cast<std::size_t>(options.resamples()));
  for (double& d : draws) {
    for (double& e : va) e = a[draw(a.size())];
    for (double& e : vb) e = b[draw(b.size())];
    d = statistic(va, stat) - statistic(vb, stat);
  }
  return interval_from_draws(estimate, draws, options.confidence());
}

Interval percentile_interval(std::vector<double> draws, double confidence) {
  require_nonempty(draws, "percentile_interval", "draws");
  if (!(confidence > 0.0 && confidence < 1.0))
    throw AnalysisError("percentile_interval: confidence must lie in (0, 1)");
  std::sort(draws.begin(), draws.end());
  Interval r;
  r.lo = quantile_sorted(draws, (1.0 - confidence) / 2.0);
  r.hi = quantile_sorted(draws, (1.0 + confidence) / 2.0);
  return r;
}

// ---------------------------------------------------------------------------

namespace {

void check_task_scores(const TaskScores& scores, const char* fn, const char* arg) {
  if (scores.empty()) throw AnalysisError(std::string(fn) + ": " + arg + " has no task");
  for (std::size_t t = 0; t < scores.size(); ++t) {
    if (scores[t].empty()) {
      throw AnalysisError(std::string(fn) + ": task " + std::to_string(t) + " of " + arg + " has no run");
    }
  }
}

/// Overwrites `out` (shaped as `scores`) with one stratified resample:
/// every task's runs drawn with replacement from that task alone.
void stratified_resample(const TaskScores& scores, IndexDraw& draw, TaskScores& out) {
  for (std::size_t t = 0; t < scores.size(); ++t) {
    for (double& e : out[t]) e = scores[t][draw(scores[t].size())];
  }
}

}  // namespace

double aggregate_iqm(const TaskScores& scores) {
  check_task_scores(scores, "aggregate_iqm", "scores");
  std::vector<double> all;
  for (const auto& task : scores) all.insert(all.end(), task.begin(), task.end());
  return statistic(all, Statistic::InterquartileMean);
}

Interval stratified_bootstrap_ci(const TaskScores& scores, const Aggregate& aggregate,
                                 const BootstrapOptions& options) {
  check_task_scores(scores, "stratified_bootstrap_ci", "scores");
  check_bootstrap_options(options, "stratified_bootstrap_ci");
  IndexDraw draw(options.seed());
  TaskScores resample = scores;
  std::vector<double> draws(static_cast<std::size_t>(options.resamples()));
  for (double& d : draws) {
    stratified_resample(scores, draw, resample);
    d = aggregate(resample);
  }
  return interval_from_draws(aggregate(scores), draws, options.confidence());
}

double probability_of_improvement_on_task(std::span<const double> x, std::span<const double> y) {
  require_nonempty(x, "probability_of_improvement_on_task", "x");
  require_nonempty(y, "probability_of_improvement_on_task", "y");
  // Twice the count, so that ties (a half each) stay integers.
  std::int64_t twice = 0;
  for (double a : x) {
    for (double b : y) twice += a > b ? 2 : a == b ? 1 : 0;
  }
  return static_cast<double>(twice) / (2.0 * static_cast<double>(x.size()) * static_cast<double>(y.size()));
}

double probability_of_improvement(const TaskScores& x, const TaskScores& y) {
  check_task_scores(x, "probability_of_improvement", "x");
  check_task_scores(y, "probability_of_improvement", "y");
  if (x.size() != y.size()) {
    throw AnalysisError("probability_of_improvement: x has " + std::to_string(x.size()) + " tasks but y has " +
                        std::to_string(y.size()));
  }
  double sum = 0.0;
  for (std::size_t t = 0; t < x.size(); ++t) sum += probability_of_improvement_on_task(x[t], y[t]);
  return sum / static_cast<double>(x.size());
}

Interval probability_of_improvement_ci(const TaskScores& x, const TaskScores& y, const BootstrapOptions& options) {
  const double estimate = probability_of_improvement(x, y);
  check_bootstrap_options(options, "probability_of_improvement_ci");
  IndexDraw draw(options.seed());
  TaskScores rx = x, ry = y;
  std::vector<double> draws(static_cast<std::size_t>(options.resamples()));
  for (double& d : draws) {
    stratified_resample(x, draw, rx);
    stratified_resample(y, draw, ry);
    d = probability_of_improvement(rx, ry);
  }
  return interval_from_draws(estimate, draws, options.confidence());
}

std::vector<double> performance_profile(const TaskScores& scores, std::span<const double> taus) {
  check_task_scores(scores, "performance_profile", "scores");
  std::vector<double> out;
  out.reserve(taus.size());
  for (double tau : taus) {
    double sum = 0.0;
    for (const auto& task : scores) {
      const auto above = std::count_if(task.begin(), task.end(), [tau](double v) { return v > tau; });
      sum += static_cast<double>(above) / static_cast<double>(task.size());
    }
    out.push_back(sum / static_cast<double>(scores.size()));
  }
  return out;
}

std::vector<Interval> performance_profile_ci(const TaskScores& scores, std::span<const double> taus,
                                             const BootstrapOptions& options) {
  const std::vector<double> estimate = performance_profile(scores, taus);
  check_bootstrap_options(options, "performance_profile_ci");
  IndexDraw draw(options.seed());
  TaskScores resample = scores;
  // draws[i][b]: the profile at taus[i] of resample b.
  std::vector<std::vector<double>> draws(taus.size(),
                                         std::vector<double>(static_cast<std::size_t>(options.resamples())));
  for (std::size_t b = 0; b < static_cast<std::size_t>(options.resamples()); ++b) {
    stratified_resample(scores, draw, resample);
    const std::vector<double> p = performance_profile(resample, taus);
    for (std::size_t i = 0; i < taus.size(); ++i) draws[i][b] = p[i];
  }
  std::vector<Interval> out;
  for (std::size_t i = 0; i < taus.size(); ++i)
    out.push_back(interval_from_draws(estimate[i], draws[i], options.confidence()));
  return out;
}

WelchResult welch_t_test(std::span<const double> a, std::span<const double> b) {
  if (a.size() < 2 || b.size() < 2) {
    throw AnalysisError("welch_t_test: needs at least 2 values per sample (a has " + std::to_string(a.size()) +
                        ", b has " + std::to_string(b.size()) + ")");
  }
  const double ma = plain_mean(a), mb = plain_mean(b);
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  const double qa = sample_variance(a, ma) / na, qb = sample_variance(b, mb) / nb;
  const double se2 = qa + qb;
  WelchResult r;
  if (se2 == 0.0) {
    if (ma == mb) return {0.0, na + nb - 2.0, 1.0};
    const double inf = std::numeric_limits<double>::infinity();
    return {ma > mb ? inf : -inf, na + nb - 2.0, 0.0};
  }
  r.t = (ma - mb) / std::sqrt(se2);
  r.df = se2 * se2 / (qa * qa / (na - 1.0) + qb * qb / (nb - 1.0));
  r.p = student_t_two_sided_p(r.t, r.df);
  return r;
}

namespace {

/// The two samples of a permutation test pooled, and the statistic of a
/// relabelling: the absolute difference of the means of its two groups.
struct PooledSamples {
  std::vector<double> pooled;  ///< a's values, then b's
  std::size_t na = 0;          ///< the first group's size
  std::size_t n = 0;           ///< both groups'
  long double total = 0;
  double scale = 1.0;  ///< the largest magnitude, at least 1

  PooledSamples(std::span<const double> a, std::span<const double> b) : pooled(a.begin(), a.end()) {
    pooled.insert(pooled.end(), b.begin(), b.end());
    na = a.size();
    n = pooled.size();
    for (double v : pooled) {
      total += v;
      scale = std::max(scale, std::fabs(v));
    }
  }

  /// |mean(a) - mean(b)| of the relabelling whose first group sums to `sum_a`.
  double diff_of(long double sum_a) const {
    return std::fabs(
        static_cast<double>(sum_a / static_cast<long double>(na) - (total - sum_a) / static_cast<long double>(n - na)));
  }
};

/// Whether C(n, na) is at most `limit` (computed only until it exceeds it).
bool splits_at_most(std::size_t n, std::size_t na, std::int64_t limit) {
  std::int64_t splits = 1;
  for (std::size_t i = 1; i <= na; ++i) {
    splits = splits * static_cast<std::int64_t>(n - na + i) / static_cast<std::int64_t>(i);
    if (splits > limit) return false;
  }
  return true;
}

/// The exact test: every relabelling, the first group's indices walked in
/// lexicographic order; relabellings within `tol` of the observed difference
/// count as ties.
PermutationResult exact_permutation_test(const PooledSamples& ps, double observed, double tol) {
  const std::size_t na = ps.na, n = ps.n;
  std::vector<std::size_t> idx(na);
  std::iota(idx.begin(), idx.end(), 0);
  std::int64_t count = 0, at_max = 0, seen = 0;
  double max_diff = -1.0;
  for (;;) {
    long double s = 0;
    for (std::size_t i : idx) s += ps.pooled[i];
    const double d = ps.diff_of(s);
    ++seen;
    if (d >= observed - tol) ++count;
    if (d > max_diff + tol) {
      max_diff = d;
      at_max = 1;
    } else if (d >= max_diff - tol) {
      ++at_max;
    }
    // Next combination in lexicographic order.
    std::size_t i = na;
    while (i > 0 && idx[i - 1] == n - na + (i - 1)) --i;
    if (i == 0) break;
    ++idx[i - 1];
    for (std::size_t j = i; j < na; ++j) idx[j] = idx[j - 1] + 1;
  }
  PermutationResult r;
  r.exact = true;
  r.splits = seen;
  r.p = static_cast<double>(count) / static_cast<double>(seen);
  r.min_p = static_cast<double>(at_max) / static_cast<double>(seen);
  return r;
}

/// The Monte Carlo test: options.resamples() seeded random relabellings.
PermutationResult random_permutation_test(const PooledSamples& ps, double observed, double tol,
                                          const PermutationOptions& options) {
  if (options.resamples() < 1) throw AnalysisError("permutation_test: resamples must be >= 1");
  const std::size_t na = ps.na, n = ps.n;
  IndexDraw draw(options.seed());
  std::int64_t count = 0;
  std::vector<double> v = ps.pooled;
  for (int rep = 0; rep < options.resamples(); ++rep) {
    // Partial Fisher-Yates: the first na slots are a uniform random subset.
    long double s = 0;
    for (std::size_t i = 0; i < na; ++i) {
      const std::size_t j = i + draw(n - i);
      std::swap(v[i], v[j]);
      s += v[i];
    }
    if (ps.diff_of(s) >= observed - tol) ++count;
  }
  PermutationResult r;
  r.exact = false;
  r.splits = options.resamples();
  r.p = static_cast<double>(count + 1) / static_cast<double>(options.resamples() + 1);
  r.min_p = 1.0 / static_cast<double>(options.resamples() + 1);
  return r;
}

}  // namespace

PermutationResult permutation_test(std::span<const double> a, std::span<const double> b,
                                   const PermutationOptions& options) {
  require_nonempty(a, "permutation_test", "a");
  require_nonempty(b, "permutation_test", "b");
  const PooledSamples ps(a, b);
  long double sum_a0 = 0;
  for (double v : a) sum_a0 += v;
  const double observed = ps.diff_of(sum_a0);
  // Relabellings tie with the observed split up to rounding of the sums.
  const double tol = 1e-12 * ps.scale;
  if (splits_at_most(ps.n, ps.na, options.max_exact())) return exact_permutation_test(ps, observed, tol);
  return random_permutation_test(ps, observed, tol, options);
}

double regularized_incomplete_beta(double a, double b, double x) {
  if (!(a > 0.0) || !(b > 0.0)) throw AnalysisError("regularized_incomplete_beta: a and b must be > 0");
  if (!(x >= 0.0 && x <= 1.0)) throw AnalysisError("regularized_incomplete_beta: x must lie in [0, 1]");
  if (x == 0.0 || x == 1.0) return x;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

double student_t_two_sided_p(double t, double df) {
  if (!(df > 0.0)) throw AnalysisError("student_t_two_sided_p: df must be > 0");
  if (std::isnan(t)) throw AnalysisError("student_t_two_sided_p: t is NaN");
  if (std::isinf(t)) return 0.0;
  return regularized_incomplete_beta(df / 2.0, 0.5, df / (df + t * t));
}

// ---------------------------------------------------------------------------

Eigen::VectorXd Pca::project(const Eigen::VectorXd& x) const {
  if (x.size() != mean.size()) {
    throw AnalysisError("Pca::project: the point has " + std::to_string(x.size()) +
                        " entries but the PCA was fitted on " + std::to_string(mean.size()));
  }
  return components.transpose() * x - mean_coordinates;
}

Eigen::VectorXd Pca::project_indices(std::span<const std::int32_t> ones) const {
  Eigen::VectorXd out = -mean_coordinates;
  for (std::int32_t i : ones) {
    if (i < 0 || i >= mean.size()) {
      throw AnalysisError("Pca::project_indices: index " + std::to_string(i) + " is outside [0, " +
                          std::to_string(mean.size()) + ")");
    }
    out += components.row(i).transpose();
  }
  return out;
}

Pca fit_pca(const Eigen::MatrixXd& x, int k) {
  if (x.rows() < 2) throw AnalysisError("fit_pca: needs at least 2 points, got " + std::to_string(x.rows()));
  check_k(k, x.cols(), "fit_pca");
  Pca p;
  p.samples = static_cast<std::size_t>(x.rows());
  p.mean = x.colwise().mean().transpose();
  const Eigen::MatrixXd centred = x.rowwise() - p.mean.transpose();
  const Eigen::MatrixXd cov = centred.transpose() * centred / static_cast<double>(x.rows());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  if (es.info() != Eigen::Success) throw AnalysisError("fit_pca: the eigen solver failed");
  const Eigen::Index d = x.cols();
  p.components.resize(d, k);
  p.variance.resize(k);
  for (int j = 0; j < k; ++j) {  // eigenvalues come ascending
    p.components.col(j) = es.eigenvectors().col(d - 1 - j);
    p.variance(j) = std::max(0.0, es.eigenvalues()(d - 1 - j));
  }
  fix_signs(p.components);
  p.total_variance = cov.trace();
  p.mean_coordinates = p.components.transpose() * p.mean;
  return p;
}

// Note [sparse PCA]
namespace {

/// The columns of sparse 0/1 rows that are ever one, ascending, with the
/// rows in their local numbers (0..m-1) and each column's mean.
struct ActiveColumns {
  std::vector<std::int32_t> active;
  std::vector<std::vector<int>> rows;
  Eigen::VectorXd mu;
  int m() const { return static_cast<int>(active.size()); }
};

/// The active columns of `rows`; an AnalysisError for an index outside
/// [0, dim) or a row whose indices are not sorted and distinct.
ActiveColumns active_columns(const std::vector<std::vector<std::int32_t>>& rows, int dim) {
  ActiveColumns c;
  std::vector<int> local(static_cast<std::size_t>(dim), -1);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t j = 0; j < rows[r].size(); ++j) {
      const std::int32_t i = rows[r][j];
      if (i < 0 || i >= dim) {
        throw AnalysisError("fit_pca_sparse: row " + std::to_string(r) + " has index " + std::to_string(i) +
                            " outside [0, " + std::to_string(dim) + ")");
      }
      if (j > 0 && i <= rows[r][j - 1]) {
        throw AnalysisError("fit_pca_sparse: row " + std::to_string(r) + "'s indices are not sorted and distinct");
      }
      if (local[static_cast<std::size_t>(i)] < 0) {
        local[static_cast<std::size_t>(i)] = 0;
        c.active.push_back(i);
      }
    }
  }
  std::sort(c.active.begin(), c.active.end());
  const int m = c.m();
  for (int j = 0; j < m; ++j) local[static_cast<std::size_t>(c.active[static_cast<std::size_t>(j)])] = j;
  c.rows.resize(rows.size());
  c.mu = Eigen::VectorXd::Zero(m);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    c.rows[r].reserve(rows[r].size());
    for (std::int32_t i : rows[r]) {
      const int j = local[static_cast<std::size_t>(i)];
      c.rows[r].push_back(j);
      c.mu(j) += 1.0;
    }
  }
  c.mu /= static_cast<double>(rows.size());
  return c;
}

/// The top k eigenvectors (columns, by decreasing eigenvalue) and
/// eigenvalues (clamped at 0) of the centred covariance of the active columns.
struct TopEigen {
  Eigen::MatrixXd vectors;
  Eigen::VectorXd values;
  bool converged = true;
};

/// TopEigen from the m x m covariance, exactly.
TopEigen dense_top_eigen(const ActiveColumns& c, int k) {
  const int m = c.m();
  const double n = static_cast<double>(c.rows.size());
  TopEigen out{Eigen::MatrixXd(m, k), Eigen::VectorXd(k)};
  Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(m, m);
  for (const auto& r : c.rows) {
    for (int i : r) {
      for (int j : r) cov(i, j) += 1.0;
    }
  }
  cov = cov / n - c.mu * c.mu.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(cov);
  if (es.info() != Eigen::Success) throw AnalysisError("fit_pca_sparse: the eigen solver failed");
  for (int j = 0; j < k; ++j) {
    out.vectors.col(j) = es.eigenvectors().col(m - 1 - j);
    out.values(j) = std::max(0.0, es.eigenvalues()(m - 1 - j));
  }
  return out;
}

/// TopEigen by block subspace iteration on the implicit covariance
/// C v = X^T (X v) / n - mu (mu . v), with a Rayleigh-Ritz step each round,
/// until ||C u - lambda u|| <= tolerance * lambda_1 or the iteration cap
/// (then `converged` is false).
TopEigen subspace_top_eigen(const ActiveColumns& c, int k, const SparsePcaOptions& options) {
  const int m = c.m();
  const double n = static_cast<double>(c.rows.size());
  TopEigen out{Eigen::MatrixXd(m, k), Eigen::VectorXd(k), false};
  const int p = std::min(m, k + std::max(0, options.oversampling()));
  const auto apply = [&](const Eigen::MatrixXd& q) {
    Eigen::MatrixXd z = Eigen::MatrixXd::Zero(m, q.cols());
    Eigen::RowVectorXd s(q.cols());
    for (const auto& r : c.rows) {
      s.setZero();
      for (int i : r) s += q.row(i);
      for (int i : r) z.row(i) += s;
    }
    z /= n;
    z -= c.mu * (c.mu.transpose() * q);
    return z;
  };
  IndexDraw rng(options.seed());
  Eigen::MatrixXd q(m, p);
  for (Eigen::Index j = 0; j < q.cols(); ++j) {
    for (Eigen::Index i = 0; i < q.rows(); ++i) q(i, j) = rng.symmetric_unit();
  }
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(m, p);
  q = Eigen::HouseholderQR<Eigen::MatrixXd>(q).householderQ() * eye;
  for (int it = 0; it < options.max_iterations(); ++it) {
    const Eigen::MatrixXd z = apply(q);
    Eigen::MatrixXd t = q.transpose() * z;
    t = (t + t.transpose()).eval() / 2.0;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(t);
    if (es.info() != Eigen::Success) throw AnalysisError("fit_pca_sparse: the Ritz eigen solver failed");
    // Ritz pairs by decreasing value.
    const Eigen::MatrixXd v = es.eigenvectors().rowwise().reverse();
    const Eigen::VectorXd theta = es.eigenvalues().reverse();
    const Eigen::MatrixXd u = q * v, cu = z * v;
    double worst = 0.0;
    for (int j = 0; j < k; ++j) worst = std::max(worst, (cu.col(j) - theta(j) * u.col(j)).norm());
    out.vectors = u.leftCols(k);
    for (int j = 0; j < k; ++j) out.values(j) = std::max(0.0, theta(j));
    if (theta(0) <= 0.0 || worst <= options.tolerance() * theta(0)) {
      out.converged = true;
      break;
    }
    q = Eigen::HouseholderQR<Eigen::MatrixXd>(cu).householderQ() * eye;
  }
  return out;
}

}  // namespace

// MazeBase observations are 0/1 vectors of length 7 800 with ~40 ones, so the
// dense covariance would be 7 800 x 7 800 (490 MB). Only the m columns that
// are ever one can vary; every other column has zero variance and a zero
// loading. For small m we form the m x m covariance and solve it exactly; for
// larger m we run block subspace iteration on the implicit centred covariance
// C v = X^T (X v) / n - mu (mu . v), which touches only the ones, with a
// Rayleigh-Ritz step each round and a residual test ||C u - lambda u|| as the
// stopping rule.
Pca fit_pca_sparse(const std::vector<std::vector<std::int32_t>>& rows, int dim, int k,
                   const SparsePcaOptions& options) {
  if (rows.size() < 2)
    throw AnalysisError("fit_pca_sparse: needs at least 2 points, got " + std::to_string(rows.size()));
  check_k(k, dim, "fit_pca_sparse");
  const ActiveColumns c = active_columns(rows, dim);
  const int m = c.m();
  if (m < k) {
    throw AnalysisError("fit_pca_sparse: only " + std::to_string(m) + " of the " + std::to_string(dim) +
                        " columns are ever one; k = " + std::to_string(k) + " components need at least that many");
  }
  const TopEigen top = m <= options.max_dense() ? dense_top_eigen(c, k) : subspace_top_eigen(c, k, options);
  Pca out;
  out.samples = rows.size();
  out.converged = top.converged;
  out.mean = Eigen::VectorXd::Zero(dim);
  out.components = Eigen::MatrixXd::Zero(dim, k);
  for (int j = 0; j < m; ++j) {
    const auto i = c.active[static_cast<std::size_t>(j)];
    out.mean(i) = c.mu(j);
    out.components.row(i) = top.vectors.row(j);
  }
  fix_signs(out.components);
  out.variance = top.values;
  // A 0/1 column with mean p has variance p (1 - p).
  out.total_variance = (c.mu.array() * (1.0 - c.mu.array())).sum();
  out.mean_coordinates = out.components.transpose() * out.mean;
  return out;
}

}  // namespace reports
