#include "reports/power.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace reports {

namespace {

// Up to this N, Fisher's test counts its tables in 64-bit integers (Note
// [Fisher's test in integers]): C(67, 33) < 2^64 < C(68, 34).
constexpr std::int64_t kExactFisherMaxN = 67;

// Rows 0..n of Pascal's triangle, by additions only (exact below 2^64).
std::vector<std::vector<std::uint64_t>> pascal_rows(std::int64_t n) {
  std::vector<std::vector<std::uint64_t>> rows(static_cast<std::size_t>(n) + 1);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    rows[r].assign(r + 1, 1);
    for (std::size_t k = 1; k < r; ++k) rows[r][k] = rows[r - 1][k - 1] + rows[r - 1][k];
  }
  return rows;
}

void require_probability(double q, const char* fn, const char* arg) {
  if (!(q > 0.0 && q < 1.0)) {
    throw AnalysisError(std::string(fn) + ": " + arg + " must be in (0, 1), got " + std::to_string(q));
  }
}

// Bisection for the x in [lo, hi] where the increasing function f crosses
// `target`; 200 halvings reach the spacing of doubles from any bracket.
template <class F>
double bisect_increasing(F f, double target, double lo, double hi) {
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if (f(mid) < target) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double normal_quantile(double q) {
  require_probability(q, "normal_quantile", "q");
  if (q == 0.5) return 0.0;
  // Phi(z) = erfc(-z / sqrt 2) / 2, increasing in z; |z| < 40 for any double q.
  const auto cdf = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  return bisect_increasing(cdf, q, -40.0, 40.0);
}

double student_t_quantile(double q, double df) {
  require_probability(q, "student_t_quantile", "q");
  if (!(df > 0.0)) throw AnalysisError("student_t_quantile: df must be > 0");
  if (q == 0.5) return 0.0;
  // Symmetric: solve for |t| with P(T > |t|) = min(q, 1 - q), from the
  // two-sided tail 2 P(T > |t|), which decreases in |t|.
  const double tail = q < 0.5 ? q : 1.0 - q;
  const auto neg_two_sided = [df](double t) { return -student_t_two_sided_p(t, df); };
  double hi = 1.0;
  while (student_t_two_sided_p(hi, df) > 2.0 * tail && hi < 1e300) hi *= 2.0;
  const double t = bisect_increasing(neg_two_sided, -2.0 * tail, 0.0, hi);
  return q < 0.5 ? -t : t;
}

OneSampleTResult one_sample_t_test(std::span<const double> x, double mu) {
  if (x.size() < 2) throw AnalysisError("one_sample_t_test: x needs at least 2 values");
  const MeanStd m = mean_std(x);
  OneSampleTResult r;
  r.df = static_cast<double>(x.size() - 1);
  const double diff = m.mean - mu;
  if (m.std == 0.0) {
    r.t = diff == 0.0 ? 0.0 : std::copysign(std::numeric_limits<double>::infinity(), diff);
    r.p = diff == 0.0 ? 1.0 : 0.0;
    return r;
  }
  r.t = diff / (m.std / std::sqrt(static_cast<double>(x.size())));
  r.p = student_t_two_sided_p(r.t, r.df);
  return r;
}

Interval wilson_interval(std::int64_t successes, std::int64_t n, double confidence) {
  if (n < 1) throw AnalysisError("wilson_interval: n must be >= 1");
  if (successes < 0 || successes > n) {
    throw AnalysisError("wilson_interval: successes must be in [0, n], got " + std::to_string(successes) + " of " +
                        std::to_string(n));
  }
  require_probability(confidence, "wilson_interval", "confidence");
  const double z = normal_quantile(0.5 + confidence / 2.0);
  const double nn = static_cast<double>(n), p = static_cast<double>(successes) / nn;
  const double z2 = z * z, denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  Interval r;
  r.estimate = p;
  // Exact at the ends: 0 successes give lo = 0 and n successes hi = 1.
  r.lo = successes == 0 ? 0.0 : std::max(0.0, centre - half);
  r.hi = successes == n ? 1.0 : std::min(1.0, centre + half);
  return r;
}

double fisher_exact_two_sided(std::int64_t successes_a, std::int64_t n_a, std::int64_t successes_b, std::int64_t n_b) {
  if (n_a < 1 || n_b < 1) throw AnalysisError("fisher_exact_two_sided: n_a and n_b must be >= 1");
  if (successes_a < 0 || successes_a > n_a || successes_b < 0 || successes_b > n_b) {
    throw AnalysisError("fisher_exact_two_sided: successes must be in [0, n], got " + std::to_string(successes_a) +
                        " of " + std::to_string(n_a) + " and " + std::to_string(successes_b) + " of " +
                        std::to_string(n_b));
  }
  const std::int64_t K = successes_a + successes_b, N = n_a + n_b;
  const std::int64_t lo = std::max<std::int64_t>(0, K - n_b), hi = std::min(n_a, K);
  if (N <= kExactFisherMaxN) {
    // Note [Fisher's test in integers]: with N <= 67 every binomial coefficient
    // C(n, k), n <= N, is below 2^64, and so is each table's count
    // C(n_a, x) C(n_b, K - x) (at most C(N, K), Vandermonde's identity) and
    // their sum; a long double (64-bit mantissa on x86-64) holds each exactly.
    // The p-value is then one division, and a table as likely as every other
    // gives exactly 1 (the lgamma sums below gave 0.999999999999991 for 19
    // of 20 against 20 of 20).
    const auto rows = pascal_rows(N);
    const auto count = [&](std::int64_t x) {
      return rows[static_cast<std::size_t>(n_a)][static_cast<std::size_t>(x)] *
             rows[static_cast<std::size_t>(n_b)][static_cast<std::size_t>(K - x)];
    };
    const long double observed = static_cast<long double>(count(successes_a)) * (1.0L + 1e-7L);
    std::uint64_t sum = 0;
    for (std::int64_t x = lo; x <= hi; ++x) {
      if (static_cast<long double>(count(x)) <= observed) sum += count(x);
    }
    const std::uint64_t total = rows[static_cast<std::size_t>(N)][static_cast<std::size_t>(K)];
    return std::min(1.0, static_cast<double>(static_cast<long double>(sum) / static_cast<long double>(total)));
  }
  const auto lchoose = [](std::int64_t n, std::int64_t k) {
    return std::lgamma(static_cast<double>(n) + 1.0) - std::lgamma(static_cast<double>(k) + 1.0) -
           std::lgamma(static_cast<double>(n - k) + 1.0);
  };
  // The tables with the observed margins: x successes in row a, K - x in row b.
  const double denom = lchoose(N, K);
  const auto log_p = [&](std::int64_t x) { return lchoose(n_a, x) + lchoose(n_b, K - x) - denom; };
  const double observed = log_p(successes_a) + std::log1p(1e-7);
  double p = 0.0;
  for (std::int64_t x = lo; x <= hi; ++x) {
    const double lp = log_p(x);
    if (lp <= observed) p += std::exp(lp);
  }
  return std::min(1.0, p);
}

double minimum_detectable_difference(double sa, std::int64_t na, double sb, std::int64_t nb,
                                     const PowerOptions& options) {
  if (na < 2 || nb < 2) throw AnalysisError("minimum_detectable_difference: na and nb must be >= 2");
  if (!(sa >= 0.0) || !(sb >= 0.0)) throw AnalysisError("minimum_detectable_difference: sa and sb must be >= 0");
  require_probability(options.alpha(), "minimum_detectable_difference", "alpha");
  require_probability(options.power(), "minimum_detectable_difference", "power");
  const double va = sa * sa / static_cast<double>(na), vb = sb * sb / static_cast<double>(nb);
  const double se2 = va + vb;
  if (se2 == 0.0) return 0.0;
  const double df = se2 * se2 / (va * va / static_cast<double>(na - 1) + vb * vb / static_cast<double>(nb - 1));
  return (student_t_quantile(1.0 - options.alpha() / 2.0, df) + student_t_quantile(options.power(), df)) *
         std::sqrt(se2);
}

double minimum_detectable_shift(double s, std::int64_t n, const PowerOptions& options) {
  if (n < 2) throw AnalysisError("minimum_detectable_shift: n must be >= 2");
  if (!(s >= 0.0)) throw AnalysisError("minimum_detectable_shift: s must be >= 0");
  require_probability(options.alpha(), "minimum_detectable_shift", "alpha");
  require_probability(options.power(), "minimum_detectable_shift", "power");
  const double df = static_cast<double>(n - 1);
  return (student_t_quantile(1.0 - options.alpha() / 2.0, df) + student_t_quantile(options.power(), df)) * s /
         std::sqrt(static_cast<double>(n));
}

}  // namespace reports
