#include "reports/report.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/core.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "envs/registry.h"
#include "experiments/config_file.h"
#include "experiments/experiment.h"
#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "io/file.h"
#include "io/lock.h"
#include "reports/analysis.h"
#include "reports/error.h"
#include "reports/paper_numbers_json.h"
#include "reports/plot.h"
#include "reports/power.h"

namespace reports {

namespace fs = std::filesystem;
namespace sp = selfplay;
using experiments::check_runs_inside;
using experiments::Experiment;
using experiments::ExperimentRun;
using experiments::Exploration;
using experiments::ExplorationPair;
using experiments::load_experiment_dir;
using experiments::read_exploration;
using experiments::read_run_log;
using experiments::run_config_mismatch;
using experiments::RunLog;
using experiments::SelfPlayEntry;

namespace {

// ---------------------------------------------------------------------------
// The paper's numbers
// ---------------------------------------------------------------------------

// Note [the paper's numbers]
// Every number the report attributes to the paper is in one committed data
// file, reports/paper-numbers.json, compiled in (reports/CMakeLists.txt) and
// read by the results pages too (docs/results/manifest.toml), and only there:
// Sodhani & Pahuja, "Memory Augmented Self-Play", arXiv 1805.11016 (2018),
// Table 2 (MazeBase: current episodic reward averaged over the last 10,000
// target episodes, 5 seeds), Table 3 (Acrobot: averaged over the last 2,000
// target episodes, 3 seeds), the Acrobot peak rewards of its section 5.2 text
// and the PCA start-to-end distances of the same section. An earlier report that
// came with the paper's code (docs/report.pdf of the reference repository)
// prints other tables (MazeBase 100K-300K -4.71/-4.18/-3.15 ...; Acrobot
// 5K-30K near -1000); they are not the paper's and the report does not use
// them.
struct PaperTable {
  std::string env;      ///< as the paper names it
  std::string table;    ///< "Table 2" / "Table 3"
  std::int64_t window;  ///< the paper's averaging window (target episodes)
  int seeds;            ///< seeds per setting the paper averages
  std::vector<std::int64_t> checkpoints;
  /// Per setting (no self-play, self-play, memory-augmented self-play), the
  /// value at each checkpoint, digits as printed.
  std::vector<std::pair<sp::Setting, std::vector<double>>> rows;
  int decimals;  ///< as printed in the paper
  /// The peak reward of each setting's curve, stated in the text (Acrobot only).
  std::vector<std::pair<sp::Setting, double>> peaks;
};

/// reports/paper-numbers.json, parsed once.
const nlohmann::json& paper_numbers() {
  static const nlohmann::json j = nlohmann::json::parse(kPaperNumbersJson);
  return j;
}

/// The paper's settings in its tables' order, with their names in paper-numbers.json.
constexpr std::pair<sp::Setting, const char*> kPaperSettings[] = {
    {sp::Setting::NoSelfPlay, "no-selfplay"}, {sp::Setting::SelfPlay, "selfplay"}, {sp::Setting::Memory, "memory"}};

PaperTable paper_table_from(const nlohmann::json& t) {
  PaperTable p;
  p.env = t.at("env").get<std::string>();
  p.table = t.at("table").get<std::string>();
  p.window = t.at("window").get<std::int64_t>();
  p.seeds = t.at("seeds").get<int>();
  p.checkpoints = t.at("checkpoints").get<std::vector<std::int64_t>>();
  for (const auto& [setting, name] : kPaperSettings) {
    p.rows.emplace_back(setting, t.at("rows").at(name).get<std::vector<double>>());
  }
  p.decimals = t.at("decimals").get<int>();
  if (t.contains("peaks")) {
    for (const auto& [setting, name] : kPaperSettings) p.peaks.emplace_back(setting, t["peaks"].at(name).get<double>());
  }
  return p;
}

const PaperTable* paper_table(const std::string& name) {
  // arXiv 1805.11016, Table 2 (MazeBase) and Table 3 with the peaks of its Acrobot paragraph (Acrobot).
  static const PaperTable mazebase = paper_table_from(paper_numbers().at("mazebase"));
  static const PaperTable acrobot = paper_table_from(paper_numbers().at("acrobot"));
  if (name == "mazebase") return &mazebase;
  if (name == "acrobot") return &acrobot;
  return nullptr;
}

/// The paper's value for `setting` at its `i`-th checkpoint.
std::optional<double> paper_value(const PaperTable& p, sp::Setting setting, std::size_t i) {
  for (const auto& [s, v] : p.rows) {
    if (s == setting) return v[i];
  }
  return std::nullopt;
}

/// The paper's name of a setting (its tables' column headers).
const char* paper_setting_name(sp::Setting s) {
  switch (s) {
    case sp::Setting::NoSelfPlay:
      return "no self-play";
    case sp::Setting::SelfPlay:
      return "self-play";
    case sp::Setting::Memory:
      return "memory-augmented self-play";
  }
  return "?";
}

/// The paper's mean start-to-end PCA distance on Acrobot (arXiv 1805.11016, section 5.2).
std::optional<double> paper_distance(sp::Setting s) {
  const nlohmann::json& d = paper_numbers().at("exploration").at("pca_distance");
  if (s == sp::Setting::SelfPlay) return d.at("selfplay").get<double>();
  if (s == sp::Setting::Memory) return d.at("memory").get<double>();
  return std::nullopt;
}

// ---------------------------------------------------------------------------
// Formatting
// ---------------------------------------------------------------------------

struct Format {
  int reward_decimals = 3;

  std::string reward(double v) const { return fmt::format("{:.{}f}", v, reward_decimals); }
  std::string reward_ms(const MeanStd& m, std::size_t of) const {
    std::string s = m.n > 1 ? fmt::format("{} ± {}", reward(m.mean), reward(m.std)) : reward(m.mean);
    if (m.n < of)
      s += fmt::format(" ({}/{} seeds)", m.n, of);
    else if (m.n == 1)
      s += " (1 seed)";
    return s;
  }
  std::string reward_ci(const Interval& ci) const { return fmt::format("[{}, {}]", reward(ci.lo), reward(ci.hi)); }
};

int decimals_for(double scale) { return scale >= 100.0 ? 1 : scale >= 10.0 ? 2 : 3; }

std::string fmt_p(double p) { return p < 0.001 ? "<0.001" : fmt::format("{:.3f}", p); }

/// Decimals that show `v` with 4 significant digits (at least 0).
int significant_decimals(double v) {
  if (!(std::fabs(v) > 0.0) || !std::isfinite(v)) return 3;
  return std::max(0, 3 - static_cast<int>(std::floor(std::log10(std::fabs(v)))));
}

std::string fixed(double v, int decimals) { return fmt::format("{:.{}f}", v, decimals); }

/// 5000 -> "5K", 2500 -> "2.5K", 1234 -> "1234", 2000000 -> "2M".
std::string short_count(std::int64_t n) {
  if (n >= 1000000 && n % 100000 == 0)
    return n % 1000000 == 0 ? fmt::format("{}M", n / 1000000) : fmt::format("{:.1f}M", n / 1e6);
  if (n >= 1000 && n % 100 == 0) return n % 1000 == 0 ? fmt::format("{}K", n / 1000) : fmt::format("{:.1f}K", n / 1e3);
  return std::to_string(n);
}

/// A GitHub-flavoured Markdown table; `align` holds 'l' or 'r' per column.
std::string md_table(const std::vector<std::string>& header, const std::string& align,
                     const std::vector<std::vector<std::string>>& rows) {
  std::string out = "|";
  for (const auto& h : header) out += " " + h + " |";
  out += "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) out += (i < align.size() && align[i] == 'r') ? "---:|" : "---|";
  out += "\n";
  for (const auto& r : rows) {
    out += "|";
    for (const auto& c : r) out += " " + c + " |";
    out += "\n";
  }
  return out;
}

// ---------------------------------------------------------------------------
// The data
// ---------------------------------------------------------------------------

struct RunData {
  const ExperimentRun* run = nullptr;
  bool finished = false;
  bool left_out = false;        ///< unfinished and left out (--finished-only): its log was not read
  std::int64_t left_out_n = 0;  ///< the target episodes it had logged when left out
  RunLog log;
  Exploration exploration;
  std::int64_t n() const { return static_cast<std::int64_t>(log.reward.size()); }
  /// Stopped by its environment-step budget before its target episodes (env_step_budget).
  bool stopped_by_step_budget() const {
    const std::int64_t budget = run->config.env_step_budget;
    return finished && budget > 0 && log.last_env_steps >= budget && n() < run->config.target_episodes;
  }
};

struct Group {
  std::string label;
  sp::Setting setting = sp::Setting::Memory;
  std::vector<RunData*> runs;  ///< every run of the setting, in seed order
  /// The runs with at least one target episode.
  std::vector<RunData*> started() const {
    std::vector<RunData*> out;
    for (RunData* r : runs) {
      if (r->n() > 0) out.push_back(r);
    }
    return out;
  }
};

// Colours per setting (ColorBrewer Dark2: distinguishable, print-safe).
const char* colour(std::size_t i) {
  static const char* kDark2[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a",
                                 "#66a61e", "#e6ab02", "#a6761d", "#666666"};
  return kDark2[i % 8];
}

envs::EnvOptions parse_env_options(const std::string& text) {
  envs::EnvOptions o;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    const auto eq = item.find('=');
    if (item.empty() || eq == std::string::npos || eq == 0) continue;
    o.set(item.substr(0, eq), item.substr(eq + 1));
  }
  return o;
}

// ---------------------------------------------------------------------------
// Comparisons between settings
// ---------------------------------------------------------------------------

struct Comparison {
  std::string label;  ///< "b − a"
  Interval diff;
  std::optional<WelchResult> welch;
  PermutationResult perm;
  std::optional<double> mde;  ///< smallest difference detectable at 80% power, alpha 0.05
};

/// stat(b) - stat(a): bootstrap CI, Welch (when both have >= 2 seeds), permutation test, and the minimum
/// detectable difference of a Welch test with these seed counts and spreads.
Comparison compare(const std::string& b_label, const std::vector<double>& b, const std::string& a_label,
                   const std::vector<double>& a, const BootstrapOptions& boot) {
  Comparison c;
  c.label = b_label + " − " + a_label;
  c.diff = bootstrap_difference_ci(b, a, Statistic::Mean, boot);
  if (a.size() >= 2 && b.size() >= 2) {
    c.welch = welch_t_test(b, a);
    c.mde = minimum_detectable_difference(mean_std(b).std, static_cast<std::int64_t>(b.size()), mean_std(a).std,
                                          static_cast<std::int64_t>(a.size()));
  }
  c.perm = permutation_test(b, a, PermutationOptions().seed(boot.seed()));
  return c;
}

std::string fmt_t(double t) { return std::isinf(t) ? (t > 0 ? "+inf" : "-inf") : fmt::format("{:.2f}", t); }

std::vector<std::string> comparison_row(const Comparison& c, const std::function<std::string(double)>& num) {
  std::vector<std::string> row{c.label, num(c.diff.estimate), fmt::format("[{}, {}]", num(c.diff.lo), num(c.diff.hi))};
  if (c.welch) {
    row.push_back(fmt_t(c.welch->t));
    row.push_back(fmt::format("{:.1f}", c.welch->df));
    row.push_back(fmt_p(c.welch->p));
  } else {
    row.insert(row.end(), {"n/a", "n/a", "n/a"});
  }
  row.push_back(fmt_p(c.perm.p) + (c.perm.exact ? fmt::format(" (min {})", fmt_p(c.perm.min_p)) : " (MC)"));
  row.push_back(c.mde ? num(*c.mde) : "n/a");
  return row;
}

const std::vector<std::string> kComparisonHeader{
    "comparison", "difference of means", "95% CI (bootstrap)", "Welch t",
    "df",         "p (Welch)",           "p (permutation)",    "smallest detectable (80% power)"};

using LabelledValues = std::vector<std::pair<std::string, std::vector<double>>>;
/// (b, a) label pairs: each comparison is b − a.
using Pairs = std::vector<std::pair<std::string, std::string>>;

/// The comparisons `pairs` selects among the labels of `values` that have
/// values; `made` grows by the number of rows (comparisons) printed.
/// Calls `f(b, b's values, a, a's values)` for each pair of `pairs` whose labels both have values in `values`.
template <typename F>
void for_each_pair(const LabelledValues& values, const Pairs& pairs, F&& f) {
  const auto find = [&](const std::string& label) -> const std::vector<double>* {
    for (const auto& [l, v] : values) {
      if (l == label && !v.empty()) return &v;
    }
    return nullptr;
  };
  for (const auto& [b, a] : pairs) {
    const auto* vb = find(b);
    const auto* va = find(a);
    if (vb != nullptr && va != nullptr) f(b, *vb, a, *va);
  }
}

std::string comparison_table(const LabelledValues& values, const Pairs& pairs, const BootstrapOptions& boot,
                             const std::function<std::string(double)>& num, std::size_t& made) {
  std::vector<std::vector<std::string>> rows;
  for_each_pair(
      values, pairs,
      [&](const std::string& b, const std::vector<double>& vb, const std::string& a, const std::vector<double>& va) {
        rows.push_back(comparison_row(compare(b, vb, a, va, boot), num));
      });
  made += rows.size();
  if (rows.empty()) return "";
  return md_table(kComparisonHeader, "lrrrrrrr", rows);
}

// ---------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------

struct Figure {
  std::string name;     ///< file stem in figures/
  std::string caption;  ///< alt text in report.md
  std::string about;    ///< the comment at the top of the script
  std::string setup;    ///< gnuplot commands before the plot
  std::string plot;     ///< the plot command
  std::string data;     ///< contents of NAME.dat
};

// The run folder's atomic writer (fsync'ed, a temporary of its own per call):
// a full disk is IoError, exit 4; two reports never share a temporary.
void write_text(const fs::path& p, const std::string& text) { io::write_text_atomically(p, text); }

void write_figure_files(const fs::path& figdir, const Figure& f) {
  write_text(figdir / (f.name + ".dat"), f.data);
  std::string gp;
  gp += "# " + f.about + "\n";
  gp += "# Written by `msp report`; data in " + f.name + ".dat. Restyle, then run: gnuplot " + f.name + ".gp\n";
  gp += "set encoding utf8\n";
  gp += f.setup;
  // One plot command, drawn twice: edit it once to restyle both files.
  gp += "set terminal pngcairo size 960,600 noenhanced font 'Sans,11'\n";
  gp += "set output " + gp_quote(f.name + ".png") + "\n";
  gp += f.plot + "\n";
  gp += "set terminal svg size 960,600 noenhanced font 'Sans,11' background rgb 'white'\n";
  gp += "set output " + gp_quote(f.name + ".svg") + "\n";
  gp += "replot\n";
  gp += "unset output\n";
  write_text(figdir / (f.name + ".gp"), gp);
}

// One block of a gnuplot data file (blocks are separated by two blank lines
// and addressed by `index`).
struct DataFile {
  std::string text;
  int blocks = 0;
  int add_block(const std::string& comment, const std::string& body) {
    if (blocks > 0) text += "\n\n";
    text += "# " + comment + "\n" + body;
    return blocks++;
  }
};

// ---------------------------------------------------------------------------
// Section 1a's data: beside the paper
// ---------------------------------------------------------------------------

/// Per seed of `g` that has reached target episode `c`, its mean target
/// reward over the `w` episodes ending there.
std::vector<double> values_at(const Group& g, std::int64_t c, std::int64_t w) {
  std::vector<double> v;
  for (const RunData* r : g.runs) {
    double m = 0.0;
    if (r->n() >= c && window_mean(r->log.reward, c, w, m)) v.push_back(m);
  }
  return v;
}

/// The `w`-episode running means of a setting's seeds that have a full
/// window, up to the shortest of them, and the peaks of their means.
struct SeedCurves {
  std::vector<std::vector<double>> curves;
  std::int64_t shortest = -1;
  /// Every (w / 100)-th episode from w to `shortest` (0-based), where the
  /// resampled curves are evaluated: the running mean moves little between
  /// grid points, and the cost stays resamples x seeds x grid points.
  std::vector<std::size_t> grid;

  /// The highest grid point of the mean of the curves `seeds` (repeats allowed).
  double peak_of(const std::vector<std::size_t>& seeds) const {
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t gpt : grid) {
      double sum = 0.0;  // at most a few dozen running means: double is exact enough, and fast
      for (std::size_t s : seeds) sum += curves[s][gpt];
      best = std::max(best, sum / static_cast<double>(seeds.size()));
    }
    return best;
  }

  /// The peaks of `resamples` mean curves of seeds drawn with replacement.
  std::vector<double> resampled_peaks(std::mt19937_64& rng, int resamples) const {
    const std::size_t n = curves.size();
    std::vector<double> boot;
    std::vector<std::size_t> pick(n);
    for (int b = 0; b < resamples; ++b) {
      for (auto& x : pick) x = static_cast<std::size_t>(rng() % n);
      boot.push_back(peak_of(pick));
    }
    return boot;
  }

  /// The peaks of `draws` mean curves of `k` seeds drawn without replacement.
  std::vector<double> subset_peaks(std::mt19937_64& rng, int draws, int k) const {
    const std::size_t n = curves.size();
    std::vector<double> sub;
    std::vector<std::size_t> idx(n);
    for (int b = 0; b < draws; ++b) {
      for (std::size_t i = 0; i < n; ++i) idx[i] = i;
      for (std::size_t i = 0; i < static_cast<std::size_t>(k); ++i) {
        std::swap(idx[i], idx[i + static_cast<std::size_t>(rng() % (n - i))]);
      }
      sub.push_back(peak_of(std::vector<std::size_t>(idx.begin(), idx.begin() + k)));
    }
    return sub;
  }
};

/// The curves of `g`'s seeds that have a full window of `w` target episodes.
SeedCurves seed_curves(const Group& g, std::int64_t w) {
  SeedCurves c;
  for (const RunData* r : g.runs) {
    if (r->n() < w) continue;
    c.curves.push_back(running_mean(r->log.reward, w));
    c.shortest = c.shortest < 0 ? r->n() : std::min(c.shortest, r->n());
  }
  const std::int64_t stride = std::max<std::int64_t>(1, w / 100);
  for (std::int64_t i = w; i <= c.shortest; i += stride) c.grid.push_back(static_cast<std::size_t>(i - 1));
  return c;
}

/// The peak of the full seed-mean curve (episodes w..shortest), and the
/// episode where it is first reached.
std::pair<double, std::int64_t> seed_mean_peak(const SeedCurves& c, std::int64_t w) {
  const std::size_t n = c.curves.size();
  double peak = -std::numeric_limits<double>::infinity();
  std::int64_t at = w;
  for (std::int64_t i = w; i <= c.shortest; ++i) {
    long double sum = 0;
    for (const auto& curve : c.curves) sum += curve[static_cast<std::size_t>(i - 1)];
    const double m = static_cast<double>(sum / static_cast<long double>(n));
    if (m > peak) peak = m, at = i;
  }
  return {peak, at};
}

// ---------------------------------------------------------------------------
// Section 7's data: the self-play curriculum
// ---------------------------------------------------------------------------

/// "p10 / p50 / p90" of step counts (sorts `x`): whole numbers unless a
/// quantile falls between two.
std::string step_quantiles(std::vector<double>& x) {
  if (x.empty()) return "n/a";
  std::sort(x.begin(), x.end());
  const auto steps = [](double v) { return v == std::floor(v) ? fmt::format("{:.0f}", v) : fmt::format("{:.1f}", v); };
  return fmt::format("{} / {} / {}", steps(quantile_sorted(x, 0.1)), steps(quantile_sorted(x, 0.5)),
                     steps(quantile_sorted(x, 0.9)));
}

/// "mean ± std" over seeds of `scale` times the values, or the one value.
std::string scaled_ms(const std::vector<double>& v, int decimals, double scale) {
  if (v.empty()) return "n/a";
  const MeanStd m = mean_std(v);
  return m.n > 1 ? fmt::format("{} ± {}", fixed(scale * m.mean, decimals), fixed(scale * m.std, decimals))
                 : fixed(scale * m.mean, decimals);
}

// Note [thinned self-play lines]: with log.selfplay_every = N a run logs
// self-play episodes N, 2N, ... only. Fractions, means and percentiles are
// then over that systematic sample, and the episode counts are of logged
// lines; the section says so, per setting.
std::string thinned_note(const Group& g) {
  std::vector<std::string> parts;
  for (const RunData* r : g.runs) {
    const int every = r->run->config.log_selfplay_every;
    if (every > 1) parts.push_back(fmt::format("{} (every {})", r->run->name, every));
  }
  if (parts.empty()) return std::string();
  return fmt::format(
      "*Thinned logs:* {} of {} runs logged only every N-th self-play episode (log.selfplay_every): {}. Their "
      "rows rest on that sample, and \"self-play episodes\" counts its lines, not the episodes played.\n\n",
      parts.size(), g.runs.size(), fmt::join(parts, ", "));
}

/// One run's self-play episodes in a stretch of training.
struct SelfPlayCounts {
  std::int64_t n = 0;          ///< self-play episodes
  std::int64_t ok = 0;         ///< Bob succeeded
  std::int64_t ok0 = 0;        ///< Bob succeeded at tB = 0
  std::int64_t stopped = 0;    ///< Alice chose STOP
  long double sa = 0, sb = 0;  ///< sums of rA and rB
};

/// The self-play episodes of `r` run after `lo` and before `hi` target
/// episodes had finished (a self-play episode belongs to the bin of the
/// target episodes finished when it ran: (lo, hi] counts those run after lo
/// of them); their tA and tB are appended to `ta` and `tb` when given.
SelfPlayCounts count_selfplay(const RunData& r, std::int64_t lo, std::int64_t hi, std::vector<double>* ta = nullptr,
                              std::vector<double>* tb = nullptr) {
  SelfPlayCounts c;
  for (const SelfPlayEntry& e : r.log.selfplay) {
    if (e.target_before < lo || e.target_before >= hi) continue;
    ++c.n;
    c.ok += e.success ? 1 : 0;
    c.ok0 += e.success && e.tB == 0 ? 1 : 0;
    c.stopped += e.alice_stopped ? 1 : 0;
    c.sa += e.rA;
    c.sb += e.rB;
    if (ta != nullptr) ta->push_back(e.tA);
    if (tb != nullptr) tb->push_back(e.tB);
  }
  return c;
}

/// A label's self-play curriculum in one stretch of training, the target
/// episodes (lo, hi]: section 7's row and report-data.json's record (Note
/// [report data]) are both made from it, so the two agree.
struct CurriculumStretch {
  std::int64_t lo = 0, hi = 0;
  std::int64_t episodes = 0;                        ///< self-play episodes over all seeds
  std::vector<double> succ, trivial, stop, ra, rb;  ///< per seed with a self-play episode in the stretch
  std::vector<double> target;                       ///< per seed that reached hi: its mean target reward
  std::vector<double> ta_sorted, tb_sorted;         ///< tA and tB of every episode, pooled over seeds, sorted
};

CurriculumStretch curriculum_stretch(const std::vector<const RunData*>& runs, std::int64_t lo, std::int64_t hi) {
  CurriculumStretch s;
  s.lo = lo;
  s.hi = hi;
  for (const RunData* r : runs) {
    const SelfPlayCounts c = count_selfplay(*r, lo, hi, &s.ta_sorted, &s.tb_sorted);
    if (c.n > 0) {
      s.succ.push_back(static_cast<double>(c.ok) / static_cast<double>(c.n));
      s.trivial.push_back(static_cast<double>(c.ok0) / static_cast<double>(c.n));
      s.stop.push_back(static_cast<double>(c.stopped) / static_cast<double>(c.n));
      s.ra.push_back(static_cast<double>(c.sa / c.n));
      s.rb.push_back(static_cast<double>(c.sb / c.n));
      s.episodes += c.n;
    }
    double m = 0.0;
    if (r->n() >= hi && window_mean(r->log.reward, hi, hi - lo, m)) s.target.push_back(m);
  }
  std::sort(s.ta_sorted.begin(), s.ta_sorted.end());
  std::sort(s.tb_sorted.begin(), s.tb_sorted.end());
  return s;
}

/// The row of section 7's table for a stretch of a setting; `any` is set
/// when the stretch has a self-play episode.
std::vector<std::string> curriculum_row(CurriculumStretch s, int reward_decimals, bool& any) {
  any = any || s.episodes > 0;
  return {fmt::format("{}–{}", short_count(s.lo), short_count(s.hi)),
          std::to_string(s.episodes),
          scaled_ms(s.succ, 1, 100.0),
          scaled_ms(s.trivial, 1, 100.0),
          scaled_ms(s.stop, 1, 100.0),
          step_quantiles(s.ta_sorted),
          step_quantiles(s.tb_sorted),
          scaled_ms(s.ra, 3, 1.0),
          scaled_ms(s.rb, 3, 1.0),
          scaled_ms(s.target, reward_decimals, 1.0)};
}

/// report-data.json's record of a curriculum stretch: per-seed fractions and
/// mean rewards as mean, std and n over seeds, the pooled tA/tB quantiles.
nlohmann::json curriculum_json(const CurriculumStretch& s) {
  const auto ms = [](const std::vector<double>& v) {
    if (v.empty()) return nlohmann::json{{"n", 0}};
    const MeanStd m = mean_std(v);
    return nlohmann::json{{"n", v.size()}, {"mean", m.mean}, {"std", m.std}};
  };
  const auto q = [](const std::vector<double>& sorted) {
    if (sorted.empty()) return nlohmann::json();
    return nlohmann::json{{"p10", quantile_sorted(sorted, 0.1)},
                          {"p50", quantile_sorted(sorted, 0.5)},
                          {"p90", quantile_sorted(sorted, 0.9)}};
  };
  return {{"from", s.lo},
          {"to", s.hi},
          {"selfplay_episodes", s.episodes},
          {"bob_success", ms(s.succ)},
          {"bob_success_at_tb0", ms(s.trivial)},
          {"alice_stop", ms(s.stop)},
          {"tA", q(s.ta_sorted)},
          {"tB", q(s.tb_sorted)},
          {"rA", ms(s.ra)},
          {"rB", ms(s.rb)},
          {"target_reward", ms(s.target)}};
}

/// The data block of Bob's success rate over training for one setting: per
/// 1/`bins` of the horizon, the mean, std and bootstrap interval of the mean
/// (Note [curve bands]) over seeds of the success percentage and the mean of
/// the percentage at tB = 0 (empty: no stretch has a self-play episode).
std::string success_curve(const Group& g, std::int64_t horizon, int bins, const BootstrapOptions& band) {
  std::string body = "# target_episodes_end success_mean success_std ci95_lo ci95_hi trivial_mean seeds\n";
  bool drawn = false;
  for (int b = 0; b < bins; ++b) {
    const std::int64_t lo = horizon * b / bins, hi = horizon * (b + 1) / bins;
    if (hi <= lo) continue;
    std::vector<double> succ, trivial;
    for (const RunData* r : g.runs) {
      const SelfPlayCounts c = count_selfplay(*r, lo, hi);
      if (c.n > 0) {
        succ.push_back(static_cast<double>(c.ok) / static_cast<double>(c.n));
        trivial.push_back(static_cast<double>(c.ok0) / static_cast<double>(c.n));
      }
    }
    if (succ.empty()) continue;
    const MeanStd a = mean_std(succ), t = mean_std(trivial);
    const Interval ci = bootstrap_ci(succ, Statistic::Mean, band);
    body += fmt::format("{} {:.6g} {:.6g} {:.6g} {:.6g} {:.6g} {}\n", hi, 100.0 * a.mean, 100.0 * a.std, 100.0 * ci.lo,
                        100.0 * ci.hi, 100.0 * t.mean, a.n);
    drawn = true;
  }
  return drawn ? body : std::string();
}

// ---------------------------------------------------------------------------
// Section 2's figures: reward curves
// ---------------------------------------------------------------------------

/// The points of the env-step grid each seed's curve is interpolated onto.
constexpr int kCurveGrid = 500;

/// Section 2's two figures as they are built, one setting at a time.
struct CurveFigures {
  DataFile ep_data;                ///< reward_episodes.dat
  DataFile st_data;                ///< reward_env_steps.dat
  std::string ep_plot, st_plot;    ///< their plot commands
  std::vector<std::string> notes;  ///< what is not drawn (or only in part), and why
};

// Note [curve bands]: a band of ± one standard deviation is symmetric, so on
// bimodal outcomes (Acrobot: a seed solves the task or never does) it spills
// past what any seed reached, above 0 on a reward that cannot be positive.
// The bands are pointwise percentile-bootstrap 95% intervals of the mean
// over seeds instead (rliable's choice): inside the seeds' range, and
// asymmetric where the seeds are. Every point resamples with the same seed.

/// The data line of one curve point: "x mean std lo hi seeds", lo and hi the
/// bootstrap interval of the mean of `v` (the values of the seeds there).
std::string band_point(const std::string& x, const std::vector<double>& v, const BootstrapOptions& band) {
  const MeanStd ms = mean_std(v);
  const Interval ci = bootstrap_ci(v, Statistic::Mean, band);
  return fmt::format("{} {:.10g} {:.10g} {:.10g} {:.10g} {}\n", x, ms.mean, ms.std, ci.lo, ci.hi, ms.n);
}

/// The seeds' running means from episode `w` to `shortest`, every
/// `stride`-th (and the last): "episode mean std lo hi seeds" lines.
std::string seed_mean_curve(const std::vector<std::vector<double>>& rm, std::int64_t w, std::int64_t shortest,
                            std::int64_t stride, const BootstrapOptions& band) {
  std::string body = "# target_episodes mean std ci95_lo ci95_hi seeds\n";
  for (std::int64_t i = w;; i += stride) {
    if (i > shortest) i = shortest;
    std::vector<double> v;
    v.reserve(rm.size());
    for (const auto& c : rm) v.push_back(c[static_cast<std::size_t>(i - 1)]);
    body += band_point(std::to_string(i), v, band);
    if (i == shortest) break;
  }
  return body;
}

/// One seed's running mean `rm` on the points of seed_mean_curve.
std::string seed_curve(const std::vector<double>& rm, std::int64_t w, std::int64_t shortest, std::int64_t stride) {
  std::string sb = "# target_episodes running_mean\n";
  for (std::int64_t i = w;; i += stride) {
    if (i > shortest) i = shortest;
    sb += fmt::format("{} {:.10g}\n", i, rm[static_cast<std::size_t>(i - 1)]);
    if (i == shortest) break;
  }
  return sb;
}

/// The plot clause of a seed-mean line with its bootstrap band (Note [curve
/// bands]), data block `blk` of `file`, in colour `gi`.
std::string band_plot(const std::string& plot, const char* file, int blk, std::size_t gi, const std::string& title) {
  return fmt::format(
      "{}'{}' index {} using 1:4:5 with filledcurves lc rgb '{}' notitle, \\\n"
      "     '' index {} using 1:2 with lines lw 2 lc rgb '{}' title {}",
      plot.empty() ? "plot " : ", \\\n     ", file, blk, colour(gi), blk, colour(gi), gp_quote(title));
}

/// Adds the seeds' running means `rm` of `usable` against all environment
/// steps (each seed interpolated onto kCurveGrid points of the range every
/// seed covers) to `c`, or a note when their ranges do not overlap.
void add_env_step_curve(CurveFigures& c, std::size_t gi, const std::string& label,
                        const std::vector<const RunData*>& usable, const std::vector<std::vector<double>>& rm,
                        std::int64_t w, const std::string& title, const BootstrapOptions& band) {
  double lo = -1e300, hi = 1e300;
  std::vector<std::vector<double>> xs(usable.size()), ys(usable.size());
  for (std::size_t s = 0; s < usable.size(); ++s) {
    const RunData* r = usable[s];
    for (std::int64_t i = w; i <= r->n(); ++i) {
      xs[s].push_back(static_cast<double>(r->log.env_steps[static_cast<std::size_t>(i - 1)]));
      ys[s].push_back(rm[s][static_cast<std::size_t>(i - 1)]);
    }
    lo = std::max(lo, xs[s].front());
    hi = std::min(hi, xs[s].back());
  }
  if (!(lo < hi)) {
    c.notes.push_back(
        fmt::format("{}: the seeds' environment-step ranges do not overlap; not drawn against env steps.", label));
    return;
  }
  std::vector<double> grid(kCurveGrid);
  for (int i = 0; i < kCurveGrid; ++i) grid[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (kCurveGrid - 1);
  std::vector<std::vector<double>> at;
  for (std::size_t s = 0; s < usable.size(); ++s) at.push_back(interpolate_linear(xs[s], ys[s], grid));
  std::string sbody = "# env_steps mean std ci95_lo ci95_hi seeds\n";
  for (int i = 0; i < kCurveGrid; ++i) {
    std::vector<double> v;
    v.reserve(at.size());
    for (const auto& a : at) v.push_back(a[static_cast<std::size_t>(i)]);
    sbody += band_point(fmt::format("{:.10g}", grid[static_cast<std::size_t>(i)]), v, band);
  }
  const int sb = c.st_data.add_block(label, sbody);
  c.st_plot += band_plot(c.st_plot, "reward_env_steps.dat", sb, gi, title);
}

// ---------------------------------------------------------------------------
// Section 5's data: Alice's start and end states
// ---------------------------------------------------------------------------

/// A self-play or memory run with exploration pairs, and the index of its group.
struct ExRun {
  const RunData* run;
  std::size_t group;
};

/// The runs section 5 measures, the ones it leaves out (each with why), and
/// whether their observations are sparse 0/1 vectors.
struct ExplorationRuns {
  std::vector<ExRun> ex;
  std::vector<std::string> skipped;
  bool sparse = false;
};

/// The plane of one PCA fitted jointly over every start and end observation
/// of the runs section 5 measures.
struct ExplorationPlane {
  Pca pca;
  bool sparse = false;
  std::size_t points = 0;  ///< the observations the PCA was fitted on

  /// The pair's start (`end` false) or end state in the plane.
  Eigen::VectorXd project(const ExplorationPair& p, bool end) const {
    if (sparse) return pca.project_indices(end ? p.end_ones : p.start_ones);
    const auto& v = end ? p.end : p.start;
    return pca.project(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  }
};

/// The start-to-end distance of a pair in the observation space itself (for
/// 0/1 observations, the square root of the number of entries that differ).
double raw_distance(const ExplorationPair& p, bool sparse) {
  if (!sparse) {
    double s = 0.0;
    for (std::size_t i = 0; i < p.start.size(); ++i) s += (p.end[i] - p.start[i]) * (p.end[i] - p.start[i]);
    return std::sqrt(s);
  }
  // Symmetric difference of the two index sets.
  std::size_t common = 0, i = 0, j = 0;
  while (i < p.start_ones.size() && j < p.end_ones.size()) {
    if (p.start_ones[i] == p.end_ones[j]) {
      ++common, ++i, ++j;
    } else if (p.start_ones[i] < p.end_ones[j]) {
      ++i;
    } else {
      ++j;
    }
  }
  return std::sqrt(static_cast<double>(p.start_ones.size() + p.end_ones.size() - 2 * common));
}

/// The plane of sparse observations: their width is the environment's
/// observation size, or the largest index seen when the environment cannot
/// be made.
ExplorationPlane fit_sparse_plane(const std::vector<ExRun>& ex) {
  int dim = 0;
  try {
    const auto& c = ex.front().run->run->config;
    dim = envs::make(c.env, parse_env_options(c.env_options))->info().obs_dim;
  } catch (const std::exception&) {
    dim = 0;  // fall back to the largest index seen
  }
  std::vector<std::vector<std::int32_t>> rows;
  for (const ExRun& e : ex) {
    for (const auto& p : e.run->exploration.pairs) {
      rows.push_back(p.start_ones);
      rows.push_back(p.end_ones);
      for (std::int32_t i : p.start_ones) dim = std::max(dim, i + 1);
      for (std::int32_t i : p.end_ones) dim = std::max(dim, i + 1);
    }
  }
  ExplorationPlane plane;
  plane.sparse = true;
  plane.points = rows.size();
  plane.pca = fit_pca_sparse(rows, dim, 2);
  return plane;
}

/// The plane of dense observations; none when they have a single dimension.
/// A run whose observations have another size than the first run's is a
/// ReportInputError naming its file under `dir`.
std::optional<ExplorationPlane> fit_dense_plane(const std::vector<ExRun>& ex, const fs::path& dir) {
  const std::size_t dim = ex.front().run->exploration.pairs.front().start.size();
  std::size_t points = 0;
  for (const ExRun& e : ex) points += 2 * e.run->exploration.pairs.size();
  if (dim < 2) return std::nullopt;
  Eigen::MatrixXd x(static_cast<Eigen::Index>(points), static_cast<Eigen::Index>(dim));
  Eigen::Index row = 0;
  for (const ExRun& e : ex) {
    for (const auto& p : e.run->exploration.pairs) {
      if (p.start.size() != dim) {
        throw ReportInputError("report: " + (dir / e.run->run->dir / "exploration.jsonl").string() + " has " +
                               std::to_string(p.start.size()) + "-value observations where other runs have " +
                               std::to_string(dim));
      }
      x.row(row++) = Eigen::Map<const Eigen::VectorXd>(p.start.data(), static_cast<Eigen::Index>(dim)).transpose();
      x.row(row++) = Eigen::Map<const Eigen::VectorXd>(p.end.data(), static_cast<Eigen::Index>(dim)).transpose();
    }
  }
  ExplorationPlane plane;
  plane.points = points;
  plane.pca = fit_pca(x, 2);
  return plane;
}

/// Per group (indexed as the report's groups): each run's mean start-to-end
/// distance in the plane and in the observation space, the pairs counted,
/// and every pair (for the segment plot).
struct ExplorationDistances {
  std::vector<std::vector<double>> pca_d, raw_d;
  std::vector<std::size_t> pairs_in;
  std::vector<std::vector<const ExplorationPair*>> seg;
};

/// The distances of every pair of `ex` in `plane`, per group (`groups` of them).
ExplorationDistances exploration_distances(const std::vector<ExRun>& ex, const ExplorationPlane& plane,
                                           std::size_t groups) {
  ExplorationDistances d;
  d.pca_d.resize(groups);
  d.raw_d.resize(groups);
  d.pairs_in.assign(groups, 0);
  d.seg.resize(groups);
  for (const ExRun& e : ex) {
    long double sp_sum = 0, raw_sum = 0;
    for (const auto& p : e.run->exploration.pairs) {
      sp_sum += (plane.project(p, true) - plane.project(p, false)).norm();
      raw_sum += raw_distance(p, plane.sparse);
      d.seg[e.group].push_back(&p);
    }
    const auto n = static_cast<long double>(e.run->exploration.pairs.size());
    d.pca_d[e.group].push_back(static_cast<double>(sp_sum / n));
    d.raw_d[e.group].push_back(static_cast<double>(raw_sum / n));
    d.pairs_in[e.group] += e.run->exploration.pairs.size();
  }
  return d;
}

/// Section 5's table, its comparisons' values and its segment plot.
struct ExplorationTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  LabelledValues values;  ///< per label, the per-run mean PCA distances
  int decimals = 3;       ///< of a PCA distance: 4 significant digits of the largest mean
  DataFile data;          ///< exploration_pca.dat
  std::string plot;       ///< its plot command
};

/// "mean ± std" of distances, or the one run's value.
std::string distance_ms(const MeanStd& m, int d) {
  return m.n > 1 ? fmt::format("{} ± {}", fixed(m.mean, d), fixed(m.std, d)) : fixed(m.mean, d) + " (1 run)";
}

/// Adds group `gi`'s segments (start to end, at most 1000 of its pairs,
/// evenly spaced) to the segment plot of `t`.
void add_segments(ExplorationTable& t, const ExplorationPlane& plane, const std::vector<const ExplorationPair*>& all,
                  const std::string& label, std::size_t gi) {
  constexpr std::size_t kMaxSegments = 1000;
  const std::size_t stride = (all.size() + kMaxSegments - 1) / kMaxSegments;
  std::string body = "# start_pc1 start_pc2 delta_pc1 delta_pc2\n";
  std::size_t drawn = 0;
  for (std::size_t i = 0; i < all.size(); i += std::max<std::size_t>(1, stride)) {
    const Eigen::VectorXd s = plane.project(*all[i], false), e = plane.project(*all[i], true);
    body += fmt::format("{:.8g} {:.8g} {:.8g} {:.8g}\n", s(0), s(1), e(0) - s(0), e(1) - s(1));
    ++drawn;
  }
  const int blk = t.data.add_block(label, body);
  // Semi-transparent ('#AARRGGBB'), so settings that share start states stay visible.
  t.plot += fmt::format(
      "{}'exploration_pca.dat' index {} using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60{}' title {}, \\\n"
      "     '' index {} using 1:2 with points pt 7 ps 0.4 lc rgb '#60{}' notitle",
      t.plot.empty() ? "plot " : ", \\\n     ", blk, std::string(colour(gi)).substr(1),
      gp_quote(fmt::format("{} ({} of {} pairs)", label, drawn, all.size())), blk, std::string(colour(gi)).substr(1));
}

/// Section 5's closing paragraph.
std::string exploration_how_to(bool sparse, bool paper) {
  return std::string(
             "*How to read this:* the paper's section 5.2. Every (s0, sT) pair Alice produced (exploration.jsonl: a "
             "uniform reservoir sample over the whole run) is projected with one PCA fitted jointly over the start "
             "and end "
             "observations of all self-play and memory runs (centred covariance, top two eigenvectors), so distances "
             "of "
             "different settings are in the same units. Per run we average the Euclidean start-to-end distance in "
             "that "
             "plane, then give the mean ± std over seeds. Larger means Alice proposes goals farther from where she "
             "started. "
             "\"raw distance\" is the same in the original observation space (for 0/1 observations: the square root "
             "of the "
             "number of differing entries), which does not depend on the PCA. ") +
         (sparse ? "The observations are sparse 0/1 vectors (MazeBase); the PCA treats them as such (Note [sparse "
                   "PCA] in selfplay/analysis.cpp), and the paper reports no MazeBase distances. "
                 : "") +
         (paper ? fmt::format("The paper's numbers ({} without memory, {} with LSTM memory) come from an unspecified "
                              "PCA (which state vector, which runs and episodes are not stated), so compare "
                              "the ratio between settings rather than the values.",
                              *paper_distance(sp::Setting::SelfPlay), *paper_distance(sp::Setting::Memory))
                : "") +
         "\n\n";
}

// ---------------------------------------------------------------------------
// The report
// ---------------------------------------------------------------------------

struct ThresholdAxis;

/// One of section 1a's differences: our seeds at a row of the paper's table against its number.
struct PaperDifference {
  std::int64_t checkpoint = 0;
  std::string label;
  sp::Setting setting = sp::Setting::NoSelfPlay;
  double paper = 0.0;
  std::size_t n = 0;                  ///< seeds with a full window at the row
  double mean = 0.0;                  ///< our seeds' mean (n > 0)
  double ci_lo = 0.0, ci_hi = 0.0;    ///< the bootstrap interval of our mean, minus the paper's number (n > 0)
  std::optional<OneSampleTResult> t;  ///< against the paper's number (n >= 2)
  double mde = 0.0;                   ///< the smallest detectable shift (n >= 2)
};

class Reporter {
 public:
  explicit Reporter(const ReportOptions& o) : opt_(o) {}

  /// Loads the experiment, writes report.md and the figures' files, and
  /// runs gnuplot on them (a PlotError after report.md is written).
  ReportSummary run();

 private:
  void load();
  /// Reads run `i`'s folder into runs_[i] (Note [parallel load]); touches nothing else.
  void load_run(std::size_t i);
  /// The report's title and its one-paragraph summary of the experiment.
  void section_title(std::string& md);
  void section_runs(std::string& md);
  /// Section 1's checkpoints: report.checkpoints, or the quarters of the
  /// longest run (`defaulted` then set) when none are set.
  std::vector<std::int64_t> checkpoints(bool* defaulted = nullptr) const;
  void section_checkpoints(std::string& md);
  /// Section 1's second table: the differences of report.compare's pairs at
  /// every checkpoint (what scripts/checkpoint-differences.py printed).
  void checkpoint_differences(std::string& md, const std::vector<std::int64_t>& cps);
  /// Section 1b: the interquartile mean, the probability of improvement over
  /// the no-self-play label and performance profiles (Agarwal et al. 2021).
  void section_few_seeds(std::string& md);
  /// Section 1b's IQM table: per label and checkpoint, the IQM with its interval.
  std::string iqm_table(const std::vector<std::int64_t>& cps) const;
  /// Section 1b's table of P(label > base) per checkpoint (empty without a base).
  std::string improvement_table(const std::vector<std::int64_t>& cps, const Group& base);
  /// Section 1b's performance profiles of the final per-seed values (section 4's).
  std::string profile_table() const;
  /// The no-self-play label the probability of improvement is measured
  /// against: report.baseline if it is one, else the first; none without.
  const Group* no_selfplay_base() const;
  /// Records `n` comparisons made in `where`, for the count the method section prints.
  void note_comparisons(const std::string& where, std::size_t n);
  void section_paper(std::string& md);
  /// Section 1a's table: the paper's values and ours at its checkpoints.
  std::vector<std::vector<std::string>> paper_rows(const PaperTable& p) const;
  /// Section 1a's second table: ours minus the paper's, per checkpoint and label.
  /// Section 1a's differences from the paper's numbers, one per row and label the paper has.
  std::vector<PaperDifference> paper_differences(const PaperTable& p) const;
  /// Section 1a's difference table (paper_differences, formatted).
  std::vector<std::vector<std::string>> paper_difference_rows(const PaperTable& p) const;
  /// report-data.json's section 1a (null when the experiment names no paper table).
  nlohmann::json paper_data() const;
  void section_paper_peaks(std::string& md, const PaperTable& p);
  /// The row of the peaks table for setting `gi`.
  std::vector<std::string> peak_row(const PaperTable& p, std::size_t gi) const;
  void section_solve(std::string& md);
  /// Section 6's figure: per setting, the fraction of seeds that have solved
  /// the task by each target episode (none without a seed to draw).
  void solve_rate_figure(std::string& md);
  void section_curriculum(std::string& md);
  /// Section 7's stretches of training: 0, the report's checkpoints (the
  /// quarters of H when none are set) below H, and H.
  std::vector<std::int64_t> curriculum_edges() const;
  /// The figure of Bob's success rate over training (none without a
  /// self-play episode in the logs).
  void selfplay_success_figure(std::string& md);
  void section_curves(std::string& md);
  /// Adds setting `gi`'s curves (against target episodes, and against all
  /// environment steps) to `c`, or notes why they are not drawn.
  void add_curves(std::size_t gi, CurveFigures& c) const;
  /// Section 2's figures from `c`, and the report's references to them.
  std::string curve_figures(const CurveFigures& c);
  void section_threshold(std::string& md);
  /// Sections 3b and 3c: the crossings of section 3 on the environment-step and optimizer-update axes.
  void section_threshold_steps(std::string& md);
  /// The fewest of `axis` (environment steps, updates) any started run has reached: S and U of sections 3b, 3c.
  std::int64_t common_horizon(const std::vector<std::int64_t>& (*axis)(const RunLog&)) const;
  /// Sections 3, 3b and 3c's values of label `g` on one axis (Note [three axes]): per started run, where it
  /// first reaches the threshold, censored at the axis's horizon; `reached` counts the runs that did.
  struct AxisTimes {
    std::vector<double> values;  ///< per started run, in g.started()'s order
    std::vector<bool> hit;       ///< whether that run reached the threshold within the horizon
    std::size_t reached = 0;
    std::int64_t horizon = 0;
  };
  /// On "target_episodes", "env_steps" or "updates": the one computation behind sections 3, 3b, 3c and the data.
  AxisTimes threshold_times(const Group& g, const char* axis) const;
  /// The same on an axis of sections 3b and 3c, censored at `horizon`.
  AxisTimes threshold_times(const Group& g, const std::vector<std::int64_t>& (*axis)(const RunLog&),
                            std::int64_t horizon) const;
  /// report-data.json's record of AxisTimes: reached, of, horizon, the restricted mean with its interval.
  nlohmann::json threshold_times_json(const AxisTimes& t) const;
  /// One of them (ThresholdAxis), or nothing when no run counts on that axis.
  void threshold_on_axis(std::string& md, const ThresholdAxis& axis);
  void section_final(std::string& md);
  void section_exploration(std::string& md);
  /// The self-play and memory runs with exploration pairs, and the others
  /// (with why); a ReportInputError when sparse and dense runs mix.
  ExplorationRuns exploration_runs() const;
  /// Section 5's table rows and segment plot, one row per setting measured.
  ExplorationTable exploration_table(const ExplorationDistances& d, const ExplorationPlane& plane, bool paper) const;
  /// The ratio of each memory label's mean PCA distance to the self-play
  /// label's, beside the paper's (empty without exactly one self-play label).
  std::string paper_distance_ratios(const ExplorationDistances& d) const;
  /// The hyper-parameters every label runs with, beside the two presets'.
  void section_hyperparameters(std::string& md);
  /// The closing section: the statistics every table uses, with references.
  void section_method(std::string& md);
  /// The data of record (Note [report data]): what report-data.json holds.
  nlohmann::json report_data() const;
  /// report-data.json's record of run `r` (counts, checkpoints, crossings).
  nlohmann::json run_data(const RunData& r) const;
  /// report-data.json's record of label `g` (per checkpoint, final, solved).
  nlohmann::json label_data(const Group& g) const;
  /// report-data.json's curriculum of `runs` (one run or a label's): section 7's stretches.
  nlohmann::json curriculum_data(const std::vector<const RunData*>& runs) const;
  /// report-data.json's threshold crossings of label `g` (section 3, and 3b/3c's restricted means).
  nlohmann::json threshold_data(const Group& g) const;
  /// report-data.json's solved count of label `g` with its Wilson interval, on the three horizons.
  nlohmann::json solved_data(const Group& g) const;
  /// report-data.json's comparisons of report.compare's pairs (checkpoints, final, the threshold's three axes,
  /// the solved fraction, the PCA distance).
  nlohmann::json comparisons_data() const;
  /// report.compare's pairs over `values` (as comparison_table picks them), each as report-data.json's record.
  nlohmann::json labelled_comparisons(const std::string& where, const LabelledValues& values) const;
  /// Section 6's crossings of the solve threshold, per started run of `g` (within the horizon).
  std::vector<Crossing> solve_crossings(const Group& g) const;
  /// The method section's count of the comparisons made (Note [counting comparisons]).
  std::string comparisons_paragraph() const;
  /// The bootstrap of the curve bands: the report's seed, at most 1000 resamples per point.
  BootstrapOptions band_options() const;
  std::string figure_markdown(const Figure& f) const;
  /// Removes the figure files an earlier report wrote in `figdir`.
  static void remove_old_figures(const fs::path& figdir);
  /// Runs gnuplot on every figure's script, adding the PNG and SVG files to
  /// `summary`; a PlotError when gnuplot is missing, fails, or writes nothing.
  void draw_figures(const fs::path& figdir, ReportSummary& summary) const;
  /// After a PlotError: every figure of `md` becomes links to its data and
  /// script, and the report says, under its title, why none was drawn.
  void link_scripts_instead(std::string& md, const PlotError& error);

  ReportOptions opt_;
  Experiment exp_;
  std::vector<RunData> runs_;
  std::vector<Group> groups_;
  Format fmt_;
  std::int64_t horizon_ = 0;  ///< the fewest target episodes any started run has reached
  std::vector<Figure> figures_;
  BootstrapOptions boot_;
  Pairs pairs_;  ///< the comparisons every comparison table prints (report.compare)
  /// Per table that compares, the comparisons it makes (Note [counting comparisons]).
  std::vector<std::pair<std::string, std::size_t>> comparisons_;
  std::vector<std::string> warnings_;
  /// Section 5's joint PCA and per-label distances for report-data.json (null when not computed).
  nlohmann::json exploration_data_;
  /// Section 5's per-run mean PCA distances per label, for the data of record's comparisons.
  LabelledValues exploration_values_;
};

// Note [parallel load]: reading the runs' logs is most of a report's time (a
// JSON parse per line; a MountainCar folder at batch 1 holds tens of GB). Each
// run is read on its own into its own slot, by up to ReportOptions::jobs
// threads; the first error by run order is the one thrown and the warnings
// keep run order, so the report is the same whatever the number of threads
// (ReportCli tests it).
void Reporter::load_run(std::size_t i) {
  RunData& r = runs_[i];
  r.run = &exp_.runs[i];
  const fs::path dir = opt_.dir / r.run->dir;
  // A run folder counts under its label only if it is that label's run
  // (a folder copied in from another setting is refused, not counted).
  std::error_code ec;
  if (fs::exists(fs::symlink_status(dir, ec))) {
    const std::string why = run_config_mismatch(dir, r.run->config);
    if (!why.empty() && (why != "it has no config.toml" || fs::exists(experiments::run_log_path(dir)))) {
      throw ReportInputError("run " + r.run->name + " (" + dir.string() + ") is not a run of label " + r.run->setting +
                             ": " + why +
                             "; msp report counts no run under a label whose configuration it does not have");
    }
  }
  r.finished = experiments::run_finished(dir);
  r.log = read_run_log(experiments::run_log_path(dir), !r.finished);
  if (opt_.finished_only && !r.finished) {
    // Counted for the runs table only: none of its episodes enter a table or figure.
    r.left_out = r.log.exists;
    r.left_out_n = r.n();
    r.log = RunLog{};
    return;
  }
  if (r.run->config.selfplay_enabled()) r.exploration = read_exploration(experiments::run_exploration_path(dir));
}

void Reporter::load() {
  exp_ = load_experiment_dir(opt_.dir);
  check_runs_inside(exp_, opt_.dir);
  runs_.resize(exp_.runs.size());
  const std::size_t n = exp_.runs.size();
  const std::size_t jobs = std::min<std::size_t>(
      n, opt_.jobs > 0 ? static_cast<std::size_t>(opt_.jobs) : std::max(1U, std::thread::hardware_concurrency()));
  std::vector<std::exception_ptr> failed(n);
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      try {
        load_run(i);
      } catch (...) {
        failed[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < jobs; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
  for (const RunData& r : runs_) {
    if (r.finished && r.n() != r.run->config.target_episodes && !r.stopped_by_step_budget()) {
      warnings_.push_back(fmt::format("{} is marked finished (summary.json) but its log has {} of {} target episodes.",
                                      r.run->name, r.n(), r.run->config.target_episodes));
    }
  }
  std::map<std::string, std::size_t> index;
  for (RunData& r : runs_) {
    auto it = index.find(r.run->setting);
    if (it == index.end()) {
      it = index.emplace(r.run->setting, groups_.size()).first;
      Group g;
      g.label = r.run->setting;
      g.setting = r.run->config.setting;
      groups_.push_back(std::move(g));
    }
    groups_[it->second].runs.push_back(&r);
  }
  horizon_ = -1;
  double scale = 0.0;
  for (const RunData& r : runs_) {
    if (r.n() == 0) continue;
    horizon_ = horizon_ < 0 ? r.n() : std::min(horizon_, r.n());
    double m = 0.0;
    window_mean(r.log.reward, r.n(), exp_.report.window, m);
    scale = std::max(scale, std::fabs(m));
  }
  if (horizon_ < 0) {
    if (opt_.finished_only) {
      throw ReportInputError("report: no run in " + opt_.dir.string() +
                             " has finished (no summary.json) and --finished-only leaves the others out; "
                             "report without --finished-only, or finish runs with `msp experiment`");
    }
    throw ReportInputError("report: no run in " + opt_.dir.string() +
                           " has finished a target episode yet (every log.jsonl is missing or has no \"target\" line); "
                           "start or resume the experiment with `msp experiment`");
  }
  fmt_.reward_decimals = decimals_for(scale);
  boot_ = BootstrapOptions().resamples(opt_.resamples).seed(opt_.seed);
  if (exp_.report.compare == "pairs") {
    pairs_ = exp_.report.pairs;
  } else if (exp_.report.compare == "baseline") {
    const std::string base = exp_.report.baseline.empty() ? groups_.front().label : exp_.report.baseline;
    for (const Group& g : groups_) {
      if (g.label != base) pairs_.emplace_back(g.label, base);
    }
  } else {
    for (std::size_t j = 0; j < groups_.size(); ++j) {
      for (std::size_t i = 0; i < j; ++i) pairs_.emplace_back(groups_[j].label, groups_[i].label);
    }
  }
}

void Reporter::section_runs(std::string& md) {
  md += "## Runs\n\n";
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> unfinished;
  for (const RunData& r : runs_) {
    const std::int64_t total = r.run->config.target_episodes;
    std::string status;
    if (r.finished) {
      status = r.stopped_by_step_budget() ? "finished (step budget)" : "finished";
    } else if (r.left_out) {
      status = fmt::format("incomplete ({:.0f}%), left out",
                           100.0 * static_cast<double>(r.left_out_n) / static_cast<double>(total));
      unfinished.push_back(fmt::format("{} ({} of {} target episodes, left out)", r.run->name, r.left_out_n, total));
    } else if (!r.log.exists) {
      status = "not started";
      unfinished.push_back(r.run->name + " (not started)");
    } else {
      status = fmt::format("incomplete ({:.0f}%)", 100.0 * static_cast<double>(r.n()) / static_cast<double>(total));
      unfinished.push_back(fmt::format("{} ({} of {} target episodes)", r.run->name, r.n(), total));
    }
    double last = 0.0;
    const bool has_last = window_mean(r.log.reward, r.n(), exp_.report.window, last);
    const std::int64_t budget = r.run->config.env_step_budget;
    rows.push_back({r.run->name, status, fmt::format("{} / {}", r.left_out ? r.left_out_n : r.n(), total),
                    r.left_out ? "n/a" : std::to_string(r.log.selfplay_episodes),
                    std::to_string(r.log.last_env_steps) + (budget > 0 ? " / " + std::to_string(budget) : ""),
                    has_last ? fmt_.reward(last) : "n/a"});
  }
  md += md_table({"run", "status", "target episodes", "self-play episodes", "env steps", "last-window mean"}, "llrrrr",
                 rows);
  md += "\n";
  if (unfinished.empty()) {
    md += fmt::format("All {} runs finished.\n\n", runs_.size());
  } else {
    md += fmt::format("**Incomplete experiment: {} of {} runs have not finished:** ", unfinished.size(), runs_.size());
    for (std::size_t i = 0; i < unfinished.size(); ++i) md += (i ? ", " : "") + unfinished[i];
    md += opt_.finished_only
              ? ". With --finished-only every table and figure uses the finished runs alone: an unfinished run "
                "counts as not started. Resume with `msp experiment` on the same file and folder, then run "
                "`msp report` again.\n\n"
              : ". Every table uses what each run has logged so far; a value a run has not reached is n/a. "
                "Resume with `msp experiment` on the same file and folder, then run `msp report` again "
                "(or `msp report --finished-only` to leave the unfinished runs out).\n\n";
  }
  for (const RunData& r : runs_) {
    if (r.log.partial_tail) {
      md += fmt::format("- {}: the last line of log.jsonl is still being written and was skipped.\n", r.run->name);
    }
  }
  for (const auto& w : warnings_) md += "- Warning: " + w + "\n";
  if (!warnings_.empty() ||
      std::any_of(runs_.begin(), runs_.end(), [](const RunData& r) { return r.log.partial_tail; })) {
    md += "\n";
  }
  md += fmt::format(
      "*How to read this:* one row per run (setting × seed). \"last-window mean\" is the mean target reward over "
      "the last k = {} target episodes the run has logged. \"env steps\" counts every environment step, self-play "
      "included. The comparisons in sections 3 and 4 use the first H = {} target episodes of every run (the fewest "
      "any started run has reached{}), so every setting is judged on the same target-episode budget.\n\n",
      exp_.report.window, horizon_, unfinished.empty() ? "; every run's full length" : "");
}

std::vector<std::int64_t> Reporter::checkpoints(bool* defaulted) const {
  std::vector<std::int64_t> cps = exp_.report.checkpoints;
  if (defaulted != nullptr) *defaulted = cps.empty();
  if (cps.empty()) {
    std::int64_t t = 0;
    for (const RunData& r : runs_) t = std::max(t, r.run->config.target_episodes);
    std::set<std::int64_t> s;
    for (int q = 1; q <= 4; ++q) s.insert(std::max<std::int64_t>(1, t * q / 4));
    cps.assign(s.begin(), s.end());
  }
  return cps;
}

void Reporter::section_checkpoints(std::string& md) {
  const std::int64_t w = exp_.report.window;
  bool defaulted = false;
  const std::vector<std::int64_t> cps = checkpoints(&defaulted);
  md += "## 1. Target reward at checkpoints\n\n";
  std::vector<std::string> header{"setting"};
  bool any_short = false;
  for (std::int64_t c : cps) {
    header.push_back(short_count(c) + (c < w ? "*" : ""));
    any_short = any_short || c < w;
  }
  std::vector<std::vector<std::string>> rows;
  for (const Group& g : groups_) {
    std::vector<std::string> row{fmt::format("{} ({} seeds)", g.label, g.runs.size())};
    for (std::int64_t c : cps) {
      std::vector<double> vals;
      for (const RunData* r : g.runs) {
        double v = 0.0;
        if (window_mean(r->log.reward, c, w, v)) vals.push_back(v);
      }
      row.push_back(vals.empty() ? "n/a" : fmt_.reward_ms(mean_std(vals), g.runs.size()));
    }
    rows.push_back(std::move(row));
  }
  md += "Ours: mean target reward over the k = " + std::to_string(w) +
        " target episodes ending at each checkpoint; mean ± standard deviation over seeds.\n\n";
  md += md_table(header, std::string("l") + std::string(cps.size(), 'r'), rows);
  md += "\n";
  if (defaulted) md += "(report.checkpoints is not set: the columns are quarters of the run length.)\n";
  if (any_short) md += "\\* This checkpoint is below k: the mean is over all target episodes up to it.\n";
  if (defaulted || any_short) md += "\n";

  md += fmt::format(
      "*How to read this:* each cell averages the target reward over a window of k = {} target episodes ending at "
      "the column's checkpoint (x-axis: target episodes only; self-play episodes are not counted, as in the paper), "
      "then gives the mean and the sample standard deviation (n − 1) of those per-seed values. \"n/a\" means no seed "
      "of the setting has reached the checkpoint (nothing is extrapolated); \"(2/3 seeds)\" means only some have. "
      "Higher is better.\n\n",
      w);
  checkpoint_differences(md, cps);
}

void Reporter::checkpoint_differences(std::string& md, const std::vector<std::int64_t>& cps) {
  const std::int64_t w = exp_.report.window;
  const auto find = [this](const std::string& label) -> const Group* {
    for (const Group& g : groups_) {
      if (g.label == label) return &g;
    }
    return nullptr;
  };
  const auto num = [this](double v) { return fmt_.reward(v); };
  std::vector<std::vector<std::string>> rows;
  for (const auto& [b, a] : pairs_) {
    const Group* gb = find(b);
    const Group* ga = find(a);
    if (gb == nullptr || ga == nullptr) continue;
    for (std::int64_t c : cps) {
      const std::vector<double> vb = values_at(*gb, c, w), va = values_at(*ga, c, w);
      if (vb.empty() || va.empty()) continue;
      std::vector<std::string> row{short_count(c)};
      const std::vector<std::string> cells = comparison_row(compare(b, vb, a, va, boot_), num);
      row.insert(row.end(), cells.begin(), cells.end());
      row.push_back(fmt::format("{} / {}", vb.size(), va.size()));
      rows.push_back(std::move(row));
    }
  }
  note_comparisons("section 1, differences at the checkpoints", rows.size());
  if (rows.empty()) return;
  std::vector<std::string> header{"checkpoint"};
  header.insert(header.end(), kComparisonHeader.begin(), kComparisonHeader.end());
  header.emplace_back("seeds");
  md += "Differences between settings at each checkpoint (positive: the first setting is higher):\n\n";
  md += md_table(header, "llrrrrrrrr", rows);
  md += fmt::format(
      "\n*How to read this:* per pair of report.compare and checkpoint, the mean of the first setting's per-seed "
      "window means (the values of the table above) minus the second's, with a percentile-bootstrap 95% interval "
      "(seeds resampled within each setting, {} resamples, seeded) and the tests of section 3. \"seeds\" counts "
      "the seeds of each setting that have reached the checkpoint. Every row is one comparison; the method "
      "section counts them.\n\n",
      opt_.resamples);
}

const Group* Reporter::no_selfplay_base() const {
  const Group* first = nullptr;
  for (const Group& g : groups_) {
    if (g.setting != sp::Setting::NoSelfPlay) continue;
    if (g.label == exp_.report.baseline) return &g;
    if (first == nullptr) first = &g;
  }
  return first;
}

void Reporter::note_comparisons(const std::string& where, std::size_t n) {
  if (n > 0) comparisons_.emplace_back(where, n);
}

/// "estimate [lo, hi]" of an interval, each number by `num`.
std::string interval_cell(const Interval& ci, const std::function<std::string(double)>& num) {
  return fmt::format("{} [{}, {}]", num(ci.estimate), num(ci.lo), num(ci.hi));
}

std::string Reporter::iqm_table(const std::vector<std::int64_t>& cps) const {
  const std::int64_t w = exp_.report.window;
  std::vector<std::string> header{"setting"};
  for (std::int64_t c : cps) header.push_back(short_count(c));
  std::vector<std::vector<std::string>> rows;
  for (const Group& g : groups_) {
    std::vector<std::string> row{fmt::format("{} ({} seeds)", g.label, g.runs.size())};
    for (std::int64_t c : cps) {
      const std::vector<double> v = values_at(g, c, w);
      if (v.empty()) {
        row.emplace_back("n/a");
        continue;
      }
      const Interval ci = stratified_bootstrap_ci(TaskScores{v}, aggregate_iqm, boot_);
      std::string cell = interval_cell(ci, [this](double x) { return fmt_.reward(x); });
      if (v.size() < g.runs.size()) cell += fmt::format(" ({}/{} seeds)", v.size(), g.runs.size());
      row.push_back(std::move(cell));
    }
    rows.push_back(std::move(row));
  }
  return fmt::format(
             "Interquartile mean (IQM) over seeds of the k = {} window means at each checkpoint (section 1's values), "
             "with its stratified-bootstrap 95% interval:\n\n",
             w) +
         md_table(header, std::string("l") + std::string(cps.size(), 'r'), rows) + "\n";
}

std::string Reporter::improvement_table(const std::vector<std::int64_t>& cps, const Group& base) {
  const std::int64_t w = exp_.report.window;
  std::vector<std::string> header{"P(setting > " + base.label + ")"};
  for (std::int64_t c : cps) header.push_back(short_count(c));
  std::vector<std::vector<std::string>> rows;
  std::size_t made = 0;
  for (const Group& g : groups_) {
    if (&g == &base) continue;
    std::vector<std::string> row{g.label};
    for (std::int64_t c : cps) {
      const std::vector<double> v = values_at(g, c, w), vb = values_at(base, c, w);
      if (v.empty() || vb.empty()) {
        row.emplace_back("n/a");
        continue;
      }
      const Interval ci = probability_of_improvement_ci(TaskScores{v}, TaskScores{vb}, boot_);
      row.push_back(interval_cell(ci, [](double x) { return fmt::format("{:.2f}", x); }));
      ++made;
    }
    rows.push_back(std::move(row));
  }
  note_comparisons("section 1b, probabilities of improvement", made);
  if (rows.empty()) return "";
  return fmt::format(
             "Probability of improvement over {} at each checkpoint: the probability that a seed of the row's "
             "setting ends the window higher than a seed of {} (ties count a half), with its bootstrap 95% "
             "interval:\n\n",
             base.label, base.label) +
         md_table(header, std::string("l") + std::string(cps.size(), 'r'), rows) + "\n";
}

std::string Reporter::profile_table() const {
  const std::int64_t w = exp_.report.window;
  LabelledValues values;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Group& g : groups_) {
    std::vector<double> v;
    for (const RunData* r : g.started()) {
      double m = 0.0;
      window_mean(r->log.reward, horizon_, w, m);
      v.push_back(m);
      lo = std::min(lo, m);
      hi = std::max(hi, m);
    }
    if (!v.empty()) values.emplace_back(g.label, std::move(v));
  }
  if (values.empty()) return "";
  // Five thresholds from the lowest final value up, evenly spaced below the highest.
  std::vector<double> taus{lo};
  for (int k = 1; k < 5 && hi > lo; ++k) taus.push_back(lo + (hi - lo) * k / 5.0);
  std::vector<std::string> header{"setting", "seeds"};
  for (double t : taus) header.push_back("τ = " + fmt_.reward(t));
  std::vector<std::vector<std::string>> rows;
  for (const auto& [label, v] : values) {
    std::vector<std::string> row{label, std::to_string(v.size())};
    for (const Interval& ci : performance_profile_ci(TaskScores{v}, taus, boot_)) {
      row.push_back(interval_cell(ci, [](double x) { return fmt::format("{:.2f}", x); }));
    }
    rows.push_back(std::move(row));
  }
  return fmt::format(
             "Performance profile of the final values (section 4's: each seed's mean over its last k = {} target "
             "episodes up to H = {}): the fraction of seeds scoring strictly above τ, with its bootstrap 95% "
             "interval, at five values of τ from the lowest seed's value towards the highest:\n\n",
             w, horizon_) +
         md_table(header, std::string("lr") + std::string(taus.size(), 'r'), rows) + "\n";
}

void Reporter::section_few_seeds(std::string& md) {
  const std::vector<std::int64_t> cps = checkpoints();
  md += "## 1b. Statistics for few seeds\n\n";
  md += iqm_table(cps);
  const Group* base = no_selfplay_base();
  md += base != nullptr ? improvement_table(cps, *base)
                        : "No label has setting no-selfplay, so no probability of improvement is computed.\n\n";
  md += profile_table();
  md += fmt::format(
      "*How to read this:* the aggregates Agarwal et al. recommend for few runs (\"Deep Reinforcement Learning at "
      "the Edge of the Statistical Precipice\", NeurIPS 2021, arXiv 2108.13264; the rliable library). The IQM "
      "drops the lowest and highest quarter of the seeds (floor(n/4) at each end; it is the mean below 4 seeds) "
      "and averages the rest: robust to one outlying seed, less noisy than the median. Its interval is a "
      "percentile bootstrap stratified by task ({} resamples, seeded); the experiment has one task (its "
      "environment), so the seeds of a label are resampled among themselves. The probability of improvement is "
      "P(X > Y) + P(X = Y)/2 for a seed X of the row and a seed Y of the no-self-play label (the Mann-Whitney "
      "statistic over the pairs of seeds): 0.5 is no difference, and an interval above 0.5 a setting that "
      "improves on it; the bootstrap resamples both labels' seeds independently. A performance profile shows "
      "the whole distribution of the seeds' scores rather than one aggregate: a setting whose row is higher at "
      "every τ dominates.\n\n",
      opt_.resamples);
}

void Reporter::section_paper(std::string& md) {
  const PaperTable* p = paper_table(exp_.report.paper);
  if (p == nullptr) return;
  const std::int64_t w = p->window;
  md += fmt::format("## 1a. Beside the paper: its {} ({})\n\n", p->table, p->env);
  std::vector<std::string> header{"target episodes"};
  for (const auto& [setting, vals] : p->rows) header.push_back(std::string("paper: ") + paper_setting_name(setting));
  for (const Group& g : groups_) header.push_back("ours: " + g.label);
  md += fmt::format(
      "The paper's {} (arXiv 1805.11016; mean target reward over the last {} target episodes before each row, the "
      "mean of {} seeds, no spread published) and ours at the same rows with the same window (mean ± std over "
      "seeds).\n\n",
      p->table, w, p->seeds);
  md += md_table(header, std::string("l") + std::string(header.size() - 1, 'r'), paper_rows(*p));
  md += "\n";
  md += "Ours minus the paper's, per row and setting:\n\n";
  const std::vector<std::vector<std::string>> diffs = paper_difference_rows(*p);
  note_comparisons("section 1a, ours against the paper's numbers",
                   static_cast<std::size_t>(
                       std::count_if(diffs.begin(), diffs.end(), [](const auto& row) { return row[3] != "n/a"; })));
  md += md_table({"target episodes", "setting", "paper", "ours (mean)", "ours − paper", "95% CI (bootstrap)",
                  "t (one-sample)", "p (one-sample t)", "smallest detectable (80% power)", "seeds"},
                 "llrrrrrrrr", diffs);
  md += "\n";
  if (exp_.report.window != w) {
    md += fmt::format(
        "Note: report.window is {} but this section uses the paper's window of {} target episodes, so "
        "its values differ from section 1's.\n\n",
        exp_.report.window, w);
  }
  md += fmt::format(
      "*How to read this:* a label is compared with the paper's column of its setting (a label of setting `memory` "
      "with the paper's memory-augmented self-play, whatever its memory options). \"ours − paper\" is the mean of our "
      "seeds' {}-episode window means minus the paper's number; its 95% interval is the percentile bootstrap of our "
      "mean ({} resamples, seeded) shifted by the paper's number, so it covers our seed-to-seed spread only: the paper "
      "published no spread for its {} seeds. The test is the one-sample t-test of our per-seed values against the "
      "paper's number (two-sided); \"smallest detectable\" is the difference from the paper's number that this "
      "test would detect with 80% power at alpha 0.05, given our seeds' standard deviation: "
      "(t(0.975, n−1) + t(0.8, n−1)) · s / √n. A difference smaller than that is one these seeds cannot "
      "distinguish from none.\n\n",
      w, opt_.resamples, p->seeds);
  if (!p->peaks.empty()) section_paper_peaks(md, *p);
}

std::vector<std::vector<std::string>> Reporter::paper_rows(const PaperTable& p) const {
  const auto num = [d = p.decimals](double v) { return fixed(v, d); };
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < p.checkpoints.size(); ++i) {
    const std::int64_t c = p.checkpoints[i];
    std::vector<std::string> row{short_count(c)};
    for (const auto& [setting, vals] : p.rows) row.push_back(num(vals[i]));
    for (const Group& g : groups_) {
      const auto v = values_at(g, c, p.window);
      if (v.empty()) {
        row.emplace_back("n/a");
        continue;
      }
      const MeanStd ms = mean_std(v);
      std::string cell = ms.n > 1 ? fmt::format("{} ± {}", num(ms.mean), num(ms.std)) : num(ms.mean);
      if (ms.n < g.runs.size()) cell += fmt::format(" ({}/{} seeds)", ms.n, g.runs.size());
      row.push_back(cell);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<PaperDifference> Reporter::paper_differences(const PaperTable& p) const {
  std::vector<PaperDifference> diffs;
  for (std::size_t i = 0; i < p.checkpoints.size(); ++i) {
    const std::int64_t c = p.checkpoints[i];
    for (const Group& g : groups_) {
      const auto pv = paper_value(p, g.setting, i);
      if (!pv) continue;
      PaperDifference d;
      d.checkpoint = c;
      d.label = g.label;
      d.setting = g.setting;
      d.paper = *pv;
      const auto v = values_at(g, c, p.window);
      d.n = v.size();
      if (!v.empty()) {
        d.mean = mean_std(v).mean;
        const Interval ci = bootstrap_ci(v, Statistic::Mean, boot_);
        d.ci_lo = ci.lo - *pv;
        d.ci_hi = ci.hi - *pv;
      }
      if (v.size() >= 2) {
        d.t = one_sample_t_test(v, *pv);
        d.mde = minimum_detectable_shift(mean_std(v).std, static_cast<std::int64_t>(v.size()));
      }
      diffs.push_back(std::move(d));
    }
  }
  return diffs;
}

std::vector<std::vector<std::string>> Reporter::paper_difference_rows(const PaperTable& p) const {
  const auto num = [d = p.decimals](double v) { return fixed(v, d); };
  std::vector<std::vector<std::string>> rows;
  for (const PaperDifference& d : paper_differences(p)) {
    std::vector<std::string> row{short_count(d.checkpoint), d.label, num(d.paper)};
    if (d.n == 0) {
      row.insert(row.end(), {"n/a", "n/a", "n/a", "n/a", "n/a", "n/a", "0"});
      rows.push_back(std::move(row));
      continue;
    }
    row.push_back(num(d.mean));
    row.push_back(num(d.mean - d.paper));
    row.push_back(fmt::format("[{}, {}]", num(d.ci_lo), num(d.ci_hi)));
    if (d.t) {
      row.push_back(fmt_t(d.t->t));
      row.push_back(fmt_p(d.t->p));
      row.push_back(num(d.mde));
    } else {
      row.insert(row.end(), {"n/a", "n/a", "n/a"});
    }
    row.push_back(std::to_string(d.n));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json Reporter::paper_data() const {
  const PaperTable* p = paper_table(exp_.report.paper);
  if (p == nullptr) return nlohmann::json();
  nlohmann::json j{{"table", p->table}, {"env", p->env}, {"window", p->window}, {"seeds", p->seeds}};
  nlohmann::json diffs = nlohmann::json::array();
  for (const PaperDifference& d : paper_differences(*p)) {
    nlohmann::json dj{{"checkpoint", d.checkpoint},
                      {"label", d.label},
                      {"setting", sp::to_string(d.setting)},
                      {"paper", d.paper},
                      {"n", d.n}};
    if (d.n > 0) {
      dj["mean"] = d.mean;
      dj["diff"] = d.mean - d.paper;
      dj["ci_lo"] = d.ci_lo;
      dj["ci_hi"] = d.ci_hi;
      dj["positive"] = d.mean > d.paper;  // ours above the paper's
      dj["interval_excludes_zero"] = d.ci_lo > 0 || d.ci_hi < 0;
    }
    if (d.t) {
      dj["t"] = d.t->t;
      dj["p"] = d.t->p;
      dj["mde"] = d.mde;
    }
    diffs.push_back(std::move(dj));
  }
  j["differences"] = std::move(diffs);
  return j;
}

void Reporter::section_paper_peaks(std::string& md, const PaperTable& p) {
  const std::int64_t w = p.window;
  md += fmt::format("### Peak of the seed-mean curve ({}, window {})\n\n", p.env, w);
  std::vector<std::vector<std::string>> rows;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) rows.push_back(peak_row(p, gi));
  md += md_table({"setting", "paper's peak", "ours: peak", "at episode", "95% CI (bootstrap)", "ours − paper [95% CI]",
                  fmt::format("peak of a {}-seed mean [95% of subsets]", p.seeds), "seeds"},
                 "lrrrrrrr", rows);
  md += fmt::format(
      "\n*How to read this:* the paper states the highest value of each setting's {}-episode running-mean curve "
      "(averaged over its {} seeds). Ours is the maximum of the seed-mean of our seeds' running means over every "
      "target episode from {} to the shortest seed's end, and the episode where it occurs. Its 95% interval "
      "resamples our seeds with replacement ({} resamples, seeded) and takes the peak of each resampled mean curve "
      "on one episode in {}. The peak of a mean of few curves is biased upwards by their noise, so the last "
      "column shows what a mean of the paper's {} seeds would peak at: the mean and the 2.5-97.5% range over random "
      "{}-seed subsets of ours (without replacement); compare the paper's peak with that column.\n\n",
      w, p.seeds, w, opt_.resamples, std::max<std::int64_t>(1, w / 100), p.seeds, p.seeds);
}

std::vector<std::string> Reporter::peak_row(const PaperTable& p, std::size_t gi) const {
  const std::int64_t w = p.window;
  const auto num = [d = p.decimals](double v) { return fixed(v, d); };
  const Group& g = groups_[gi];
  double paper_peak = 0.0;
  bool has_paper = false;
  for (const auto& [s, v] : p.peaks) {
    if (s == g.setting) paper_peak = v, has_paper = true;
  }
  const SeedCurves curves = seed_curves(g, w);
  if (curves.curves.empty()) {
    return {g.label, has_paper ? num(paper_peak) : "n/a", "n/a", "n/a", "n/a", "n/a", "n/a", "0"};
  }
  const std::size_t n = curves.curves.size();
  const auto [peak, at] = seed_mean_peak(curves, w);
  std::mt19937_64 rng(opt_.seed + gi);
  std::vector<double> boot = curves.resampled_peaks(rng, opt_.resamples);
  std::sort(boot.begin(), boot.end());
  const double lo = quantile_sorted(boot, 0.025), hi = quantile_sorted(boot, 0.975);
  // What a curve of the paper's seed count would peak at: random subsets of
  // p.seeds of our seeds, without replacement.
  std::string subset = "n/a";
  if (n > static_cast<std::size_t>(p.seeds)) {
    std::vector<double> sub = curves.subset_peaks(rng, std::min(opt_.resamples, 2000), p.seeds);
    std::sort(sub.begin(), sub.end());
    subset = fmt::format("{} [{}, {}]", num(mean_std(sub).mean), num(quantile_sorted(sub, 0.025)),
                         num(quantile_sorted(sub, 0.975)));
  }
  return {g.label,
          has_paper ? num(paper_peak) : "n/a",
          num(peak),
          short_count(at),
          fmt::format("[{}, {}]", num(lo), num(hi)),
          has_paper ? fmt::format("{} [{}, {}]", num(peak - paper_peak), num(lo - paper_peak), num(hi - paper_peak))
                    : "n/a",
          subset,
          std::to_string(n)};
}

void Reporter::section_solve(std::string& md) {
  if (!exp_.report.has_solve_threshold) return;
  const std::int64_t w = exp_.report.solve_window;
  const double thr = exp_.report.solve_threshold;
  md += "## 6. Fraction of seeds that solve the task\n\n";
  std::vector<std::vector<std::string>> rows;
  LabelledValues values;
  for (const Group& g : groups_) {
    std::vector<double> v;
    std::string per_seed;
    int solved = 0;
    for (const Crossing& c : solve_crossings(g)) {
      v.push_back(c.reached ? 1.0 : 0.0);
      solved += c.reached ? 1 : 0;
      per_seed += (per_seed.empty() ? "" : ", ") + (c.reached ? std::to_string(c.episode) : std::string("—"));
    }
    values.emplace_back(g.label, v);
    if (v.empty()) {
      rows.push_back({g.label, "0 / 0", "n/a", "n/a", ""});
      continue;
    }
    const Interval ci = wilson_interval(solved, static_cast<std::int64_t>(v.size()));
    rows.push_back({g.label, fmt::format("{} / {}", solved, v.size()), fmt::format("{:.0f}%", 100.0 * ci.estimate),
                    fmt::format("[{:.0f}%, {:.0f}%]", 100.0 * ci.lo, 100.0 * ci.hi), per_seed});
  }
  md += fmt::format(
      "A seed solves the task when the mean target reward of some {} consecutive target episodes "
      "(every full window up to H = {}) reaches {} (report.solve_threshold, report.solve_window).\n\n",
      w, horizon_, fmt_.reward(thr));
  md += md_table({"setting", "seeds that solve", "fraction", "95% CI (Wilson)", "first episode solved, per seed"},
                 "lrrrl", rows);
  md += "\n";
  std::size_t made = 0;
  const std::string cmp = comparison_table(
      values, pairs_, boot_, [](double v) { return fmt::format("{:.2f}", v); }, made);
  note_comparisons("section 6, differences of the solved fraction", made);
  if (!cmp.empty()) md += "Differences of the solved fraction:\n\n" + cmp + "\n";
  solve_rate_figure(md);
  md +=
      "*How to read this:* each seed is solved (1) or not (0). The fraction's interval is the Wilson score "
      "interval (95%), which stays inside [0, 1] and is not a point at 0 or all seeds. The differences use the "
      "same bootstrap and tests as the other sections on the 0/1 values (the permutation test of a difference of "
      "proportions is Fisher's exact test up to its two-sided rule); with outcomes this bimodal, the fraction is "
      "the statistic to compare, not the mean reward. \"—\" means the seed never solved within H. The figure "
      "is the solve-rate curve: the fraction of each setting's seeds that have solved by each target episode "
      "(the data file has its Wilson interval), which shows when seeds solve where a mean-reward curve "
      "averages solved and unsolved seeds into a level none of them has.\n\n";
}

/// The solve-rate curve of seeds whose first solving episodes are
/// `solved_at` (sorted) out of `n`, from episode `from` to `to`:
/// "episode fraction wilson_lo wilson_hi seeds" lines, one per change.
std::string solve_rate_curve(const std::vector<std::int64_t>& solved_at, std::size_t n, std::int64_t from,
                             std::int64_t to) {
  std::string body = "# target_episodes solved_fraction wilson95_lo wilson95_hi seeds\n";
  const auto line = [&](std::int64_t e) {
    const auto k =
        static_cast<std::int64_t>(std::upper_bound(solved_at.begin(), solved_at.end(), e) - solved_at.begin());
    const Interval ci = wilson_interval(k, static_cast<std::int64_t>(n));
    body += fmt::format("{} {:.6g} {:.6g} {:.6g} {}\n", e, ci.estimate, ci.lo, ci.hi, n);
  };
  line(from);
  for (std::size_t i = 0; i < solved_at.size(); ++i) {
    const std::int64_t e = solved_at[i];
    if (e > from && e < to && (i + 1 == solved_at.size() || solved_at[i + 1] != e)) line(e);
  }
  line(to);
  return body;
}

void Reporter::solve_rate_figure(std::string& md) {
  const std::int64_t w = exp_.report.solve_window;
  DataFile data;
  std::string plot;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const std::vector<RunData*> runs = groups_[gi].started();
    if (runs.empty() || horizon_ < w) continue;
    std::vector<std::int64_t> solved_at;
    for (const RunData* r : runs) {
      const Crossing c = first_crossing(r->log.reward, w, exp_.report.solve_threshold, horizon_);
      if (c.reached) solved_at.push_back(c.episode);
    }
    std::sort(solved_at.begin(), solved_at.end());
    const int blk = data.add_block(groups_[gi].label, solve_rate_curve(solved_at, runs.size(), w, horizon_));
    plot += fmt::format("{}'solve_rate.dat' index {} using 1:2 with steps lw 2 lc rgb '{}' title {}",
                        plot.empty() ? "plot " : ", \\\n     ", blk, colour(gi),
                        gp_quote(fmt::format("{} ({} seeds)", groups_[gi].label, runs.size())));
  }
  if (data.blocks == 0) return;
  Figure f;
  f.name = "solve_rate";
  f.caption = "fraction of seeds that have solved the task";
  f.about = fmt::format(
      "{}: fraction of each setting's seeds whose mean target reward over {} consecutive target episodes has "
      "reached {}, against target episodes.",
      exp_.name, w, fmt_.reward(exp_.report.solve_threshold));
  f.setup = std::string(groups_.size() > 4 ? "set key below maxrows 3 font ',9'\n" : "set key bottom right\n") +
            "set grid\nset yrange [-0.02:1.02]\nset xlabel 'target episodes'\nset ylabel 'fraction of seeds solved'\n"
            "set title " +
            gp_quote(exp_.name + ": solve rate") + "\n";
  f.plot = plot;
  f.data = data.text;
  md += figure_markdown(f);
  figures_.push_back(std::move(f));
}

void Reporter::section_curriculum(std::string& md) {
  std::vector<const Group*> sp_groups;
  for (const Group& g : groups_) {
    if (g.setting != sp::Setting::NoSelfPlay) sp_groups.push_back(&g);
  }
  if (sp_groups.empty()) return;
  md += "## 7. The self-play curriculum\n\n";
  const std::vector<std::int64_t> edges = curriculum_edges();
  for (const Group* g : sp_groups) {
    md += fmt::format("### {}\n\n", g->label);
    md += thinned_note(*g);
    std::vector<std::vector<std::string>> rows;
    bool any = false;
    for (std::size_t b = 1; b < edges.size(); ++b) {
      rows.push_back(curriculum_row(curriculum_stretch({g->runs.begin(), g->runs.end()}, edges[b - 1], edges[b]),
                                    fmt_.reward_decimals, any));
    }
    if (!any) {
      md +=
          "No self-play episode with tA, tB, rA, rB and success in the logs (written by msp since the self-play "
          "records carried them; an older log only counts its self-play lines).\n\n";
      continue;
    }
    md += md_table({"target episodes", "self-play episodes", "Bob success %", "of which at tB = 0 %", "Alice STOP %",
                    "tA p10 / p50 / p90", "tB p10 / p50 / p90", "rA (mean)", "rB (mean)", "target reward (mean)"},
                   "lrrrrrrrrr", rows);
    md += "\n";
  }
  selfplay_success_figure(md);
  md +=
      "*How to read this:* one row per stretch of training, cut at the report's checkpoints and measured in "
      "target episodes (a self-play episode belongs to the stretch during which it ran). \"Bob success %\" is "
      "the fraction of self-play episodes in which Bob reached Alice's end state (the environment's success test), "
      "\"of which at tB = 0 %\" the fraction (of all self-play episodes) in which Bob succeeded before acting: "
      "Alice's end state already passes the success test against her start state (she stopped at once, or came "
      "back), a task that teaches Bob nothing. "
      "\"Alice STOP %\" the fraction in which Alice chose STOP rather than running out of steps; both are per-seed "
      "fractions, then mean ± std over seeds. tA (Alice's steps, STOP included) and tB (Bob's steps) are the "
      "10th, 50th and 90th percentiles of all the stretch's self-play episodes pooled over seeds. rA and rB are "
      "the mean self-play rewards per episode (per seed, then mean ± std over seeds), beside the mean target "
      "reward per target episode of the same stretch: the scale the two kinds of reward train the shared "
      "policy with. When Bob almost never succeeds, tB = t_max − tA and Alice's reward is c · (t_max − 2 tA): she "
      "is paid for stopping early whatever the task, and self-play sets no curriculum.\n\n";
}

std::vector<std::int64_t> Reporter::curriculum_edges() const {
  std::vector<std::int64_t> edges{0};
  std::vector<std::int64_t> cps = exp_.report.checkpoints;
  if (cps.empty()) {
    for (int q = 1; q <= 4; ++q) cps.push_back(std::max<std::int64_t>(1, horizon_ * q / 4));
  }
  for (std::int64_t c : cps) {
    if (c > edges.back() && c < horizon_) edges.push_back(c);
  }
  if (edges.back() < horizon_) edges.push_back(horizon_);
  return edges;
}

void Reporter::selfplay_success_figure(std::string& md) {
  // Bob's success rate over training on a finer grid (40 equal stretches of
  // the horizon), mean over seeds with a bootstrap band (Note [curve bands]).
  constexpr int kBins = 40;
  DataFile data;
  std::string plot;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    if (g.setting == sp::Setting::NoSelfPlay) continue;
    const std::string body = success_curve(g, horizon_, kBins, band_options());
    if (body.empty()) continue;
    const int blk = data.add_block(g.label, body);
    plot += fmt::format(
        "{}'selfplay_success.dat' index {} using 1:4:5 with filledcurves lc rgb '{}' notitle, \\\n"
        "     '' index {} using 1:2 with linespoints pt 7 ps 0.5 lw 2 lc rgb '{}' title {}, \\\n"
        "     '' index {} using 1:6 with lines dt 2 lw 1.5 lc rgb '{}' title {}",
        plot.empty() ? "plot " : ", \\\n     ", blk, colour(gi), blk, colour(gi), gp_quote(g.label + ": Bob succeeds"),
        blk, colour(gi), gp_quote(g.label + ": at tB = 0"));
  }
  if (data.blocks == 0) return;
  Figure f;
  f.name = "selfplay_success";
  f.caption = "Bob's self-play success rate over training";
  f.about = exp_.name +
            ": percentage of self-play episodes in which Bob reached Alice's end state (solid, band = "
            "bootstrap 95% interval of the mean over seeds) and in which he did so at tB = 0 (dashed), per 1/40 of "
            "the horizon.";
  f.setup = std::string(groups_.size() > 4 ? "set key below maxrows 3 font ',9'\n" : "set key outside right\n") +
            "set grid\nset style fill transparent solid 0.2 noborder\nset yrange [0:100]\n"
            "set xlabel 'target episodes'\nset ylabel 'self-play episodes (%)'\nset title " +
            gp_quote(exp_.name + ": Bob's self-play success (mean over seeds, 95% bootstrap band)") + "\n";
  f.plot = plot;
  f.data = data.text;
  md += figure_markdown(f);
  figures_.push_back(std::move(f));
}

void Reporter::section_curves(std::string& md) {
  const std::int64_t w = exp_.report.window;
  md += "## 2. Reward curves\n\n";
  CurveFigures c;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) add_curves(gi, c);
  const std::string links = curve_figures(c);
  md += links.empty() ? "No curve could be drawn.\n\n" : links;
  for (const auto& n : c.notes) md += "- " + n + "\n";
  if (!c.notes.empty()) md += "\n";
  md += fmt::format(
      "*How to read this:* each line is the running mean of the target reward over the last k = {} target "
      "episodes, averaged over seeds; the band is the pointwise percentile-bootstrap 95% interval of that mean "
      "({} resamples of the seeds, the same at every point), which stays inside the seeds' range where a ± std "
      "band would spill past it on bimodal outcomes. A curve starts at the first "
      "full window (episode k). In the first figure the x-axis counts target episodes only (the paper's axis). In the "
      "second it counts every environment step, self-play included, so the price of self-play in interaction is "
      "visible: each seed's curve is interpolated linearly onto {} evenly spaced step counts spanning the range every "
      "seed of the setting covers (never extrapolated), and the mean and its interval are taken at each. The "
      "data files keep the standard deviation beside the interval.\n\n",
      w, band_options().resamples(), kCurveGrid);
}

void Reporter::add_curves(std::size_t gi, CurveFigures& c) const {
  const std::int64_t w = exp_.report.window;
  const Group& g = groups_[gi];
  std::vector<const RunData*> usable;
  for (const RunData* r : g.runs) {
    if (r->n() >= w) usable.push_back(r);
  }
  if (usable.empty()) {
    c.notes.push_back(fmt::format("{}: no run has a full window of {} target episodes yet; not drawn.", g.label, w));
    return;
  }
  if (usable.size() < g.runs.size()) {
    c.notes.push_back(
        fmt::format("{}: {} of {} seeds have a full window and are drawn.", g.label, usable.size(), g.runs.size()));
  }
  std::vector<std::vector<double>> rm;
  std::int64_t shortest = usable.front()->n(), longest = 0;
  for (const RunData* r : usable) {
    rm.push_back(running_mean(r->log.reward, w));
    shortest = std::min(shortest, r->n());
    longest = std::max(longest, r->n());
  }
  if (shortest < longest) {
    c.notes.push_back(fmt::format("{}: seeds differ in length; the curve is cut to the shortest ({} target episodes).",
                                  g.label, shortest));
  }
  // x = target episodes: every seed has every point up to the shortest.
  const std::int64_t span = shortest - w + 1;
  const std::int64_t stride = std::max<std::int64_t>(1, (span + 999) / 1000);
  const int b = c.ep_data.add_block(g.label, seed_mean_curve(rm, w, shortest, stride, band_options()));
  const std::string title = fmt::format("{} ({} seed{})", g.label, usable.size(), usable.size() == 1 ? "" : "s");
  if (opt_.per_seed) {
    // One thin line per seed under the mean: bimodal outcomes (a seed
    // solves or never does) show as two bundles that a band would hide.
    for (std::size_t s = 0; s < usable.size(); ++s) {
      const int blk = c.ep_data.add_block(usable[s]->run->name, seed_curve(rm[s], w, shortest, stride));
      c.ep_plot += fmt::format("{}'reward_episodes.dat' index {} using 1:2 with lines lw 0.6 lc rgb '#80{}' notitle",
                               c.ep_plot.empty() ? "plot " : ", \\\n     ", blk, std::string(colour(gi)).substr(1));
    }
  }
  c.ep_plot += band_plot(c.ep_plot, "reward_episodes.dat", b, gi, title);
  // x = all environment steps.
  add_env_step_curve(c, gi, g.label, usable, rm, w, title, band_options());
}

std::string Reporter::curve_figures(const CurveFigures& c) {
  const std::int64_t w = exp_.report.window;
  // Note [legend placement]: inside the plot a key of more than four
  // settings covers the curves; below it, in columns, it does not.
  const std::string key = groups_.size() > 4 ? "set key below maxrows 3 font ',9'\n" : "set key bottom right\n";
  const std::string common =
      key + "set grid\nset style fill transparent solid 0.2 noborder\nset ylabel 'target reward (running mean)'\n";
  std::string links;
  if (c.ep_data.blocks > 0) {
    Figure f;
    f.name = "reward_episodes";
    f.caption = "target reward against target episodes";
    f.about = fmt::format(
        "{}: running mean (k = {}) of the target reward against target episodes; line = mean over "
        "seeds, band = bootstrap 95% interval of the mean.",
        exp_.name, w);
    f.setup = common + "set xlabel 'target episodes'\nset title " +
              gp_quote(fmt::format("{}: target reward, running mean over {} episodes (mean over seeds, 95% band)",
                                   exp_.name, w)) +
              "\n";
    f.plot = c.ep_plot;
    f.data = c.ep_data.text;
    links += figure_markdown(f);
    figures_.push_back(std::move(f));
  }
  if (c.st_data.blocks > 0) {
    Figure f;
    f.name = "reward_env_steps";
    f.caption = "target reward against all environment steps";
    f.about = fmt::format(
        "{}: running mean (k = {}) of the target reward against all environment steps (self-play "
        "included); each seed interpolated linearly onto a common {}-point grid.",
        exp_.name, w, kCurveGrid);
    f.setup = common + "set xlabel 'environment steps (self-play included)'\nset format x '%.1s%c'\nset title " +
              gp_quote(fmt::format("{}: target reward against all environment steps (mean over seeds, 95% band)",
                                   exp_.name)) +
              "\n";
    f.plot = c.st_plot;
    f.data = c.st_data.text;
    links += figure_markdown(f);
    figures_.push_back(std::move(f));
  }
  return links;
}

void Reporter::section_threshold(std::string& md) {
  md += "## 3. Target episodes to reach the reward threshold\n\n";
  if (!exp_.report.has_threshold) {
    md += "Not computed: the experiment's [report] table sets no `threshold`.\n\n";
    return;
  }
  const std::int64_t w = exp_.report.window;
  const double thr = exp_.report.threshold;
  if (horizon_ < w) {
    md +=
        fmt::format("Not computed: the common horizon H = {} target episodes is shorter than one window (k = {}).\n\n",
                    horizon_, w);
    return;
  }
  // Means of episode counts: one decimal for short runs (a mean of 3 and 4 is
  // 3.5, not "4"), whole episodes for long ones.
  const int decimals = horizon_ >= 1000 ? 0 : 1;
  const auto fmt_episodes = [decimals](double v) { return fixed(v, decimals); };
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::vector<double>>> values;
  for (const Group& g : groups_) {
    const AxisTimes t = threshold_times(g, "target_episodes");
    const std::vector<double>& v = t.values;
    const std::size_t reached = t.reached;
    std::vector<std::string> per_seed;
    std::vector<double> steps_at;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const auto episode = static_cast<std::int64_t>(v[i]);
      per_seed.push_back(t.hit[i] ? std::to_string(episode) : ">" + std::to_string(episode));
      if (t.hit[i]) {
        const RunLog& log = g.started()[i]->log;
        steps_at.push_back(static_cast<double>(log.env_steps[static_cast<std::size_t>(episode - 1)]));
      }
    }
    values.emplace_back(g.label, v);
    if (v.empty()) {
      rows.push_back({g.label, "0 / 0", "0", "n/a", "n/a", "n/a", "n/a"});
      continue;
    }
    const MeanStd ms = mean_std(v);
    const Interval ci = bootstrap_ci(v, Statistic::Mean, boot_);
    std::string seeds;
    for (std::size_t i = 0; i < per_seed.size(); ++i) seeds += (i ? ", " : "") + per_seed[i];
    rows.push_back(
        {g.label, fmt::format("{} / {}", reached, v.size()), std::to_string(v.size() - reached),
         ms.n > 1 ? fmt::format("{} ± {}", fmt_episodes(ms.mean), fmt_episodes(ms.std)) : fmt_episodes(ms.mean),
         fmt::format("[{}, {}]", fmt_episodes(ci.lo), fmt_episodes(ci.hi)), seeds,
         steps_at.empty() ? "n/a" : fmt::format("{:.0f}", mean_std(steps_at).mean)});
  }
  md += fmt::format("Threshold {} (report.threshold), window k = {}, horizon H = {} target episodes.\n\n",
                    fmt_.reward(thr), w, horizon_);
  md += md_table({"setting", "reached by H", "censored", "restricted mean episodes ± std", "95% CI (bootstrap)",
                  "per seed", "env steps at crossing (mean of reached)"},
                 "lrrrrlr", rows);
  md += "\n";
  std::size_t made = 0;
  const std::string cmp = comparison_table(values, pairs_, boot_, fmt_episodes, made);
  note_comparisons("section 3, differences of episodes to the threshold", made);
  if (!cmp.empty()) md += "Differences (negative: the first setting reaches the threshold sooner):\n\n" + cmp + "\n";
  md += fmt::format(
      "*How to read this:* a run reaches the threshold at the first target episode where the mean of the last "
      "k = {} target rewards (a full window) is at least {}. A run that has not reached it within the horizon "
      "H = {} is **censored**: its time is only known to exceed H (shown as \">H\"). Censored runs enter the "
      "statistic at H, so the mean is the *restricted mean* time to threshold, E[min(T, H)] (as in survival "
      "analysis): well defined with censoring, and a lower bound on the true mean whenever a run is censored. The "
      "95% interval is a percentile bootstrap over seeds ({} resamples, seeded). Differences use a stratified "
      "bootstrap (seeds resampled within each setting), Welch's t-test, and an exact permutation test of the "
      "difference of means; \"min\" is the smallest p-value the permutation test can produce with these seed counts "
      "(0.1 for 3 vs 3 seeds), so with few seeds read the interval, not a p < 0.05 verdict. \"Smallest "
      "detectable\" is the difference a two-sided Welch test at alpha 0.05 would detect with 80% power given these "
      "seed counts and the observed spreads, (t(0.975, ν) + t(0.8, ν)) · √(s₁²/n₁ + s₂²/n₂): an observed "
      "difference well below it is one this design could not have told from zero. Which pairs are compared is "
      "report.compare (\"all\", \"baseline\" or a list of pairs).\n\n",
      w, fmt_.reward(thr), horizon_, opt_.resamples);
}

// A run's position on an axis at the reward threshold (sections 3b and 3c):
// the axis value at its first crossing in target episodes if that is within
// `horizon`, else censored at `horizon`.
struct StepsToThreshold {
  double steps = 0;
  bool reached = false;
};

/// Where a run's first threshold crossing falls on `axis` (its env_steps or
/// updates per target episode), censored at `horizon` on that axis.
StepsToThreshold axis_to_threshold(const RunLog& log, const std::vector<std::int64_t>& axis, std::int64_t window,
                                   double threshold, std::int64_t horizon) {
  const Crossing c = first_crossing(log.reward, window, threshold);
  if (c.reached) {
    const std::int64_t at = axis[static_cast<std::size_t>(c.episode - 1)];
    if (at <= horizon) return {static_cast<double>(at), true};
  }
  return {static_cast<double>(horizon), false};
}

// Note [three axes]: a comparison matched on target episodes (the paper's
// x-axis, section 3) hides what a setting spends to get there. Self-play takes
// more environment steps (Alice's and Bob's episodes) and more optimizer
// updates per target episode, so the same crossings are also measured in
// environment steps (section 3b) and in optimizer updates (3c), each censored
// at its own common horizon, and report-data.json gives all three at every
// checkpoint and crossing. A setting that wins on target episodes only wins by
// spending more.

/// One axis of sections 3b and 3c: what it counts and how the section says it.
struct ThresholdAxis {
  const char* title;     ///< the section heading
  const char* unit;      ///< "environment steps", "optimizer updates"
  const char* symbol;    ///< the horizon's letter
  const char* measured;  ///< section 3b's column of restricted means
  const char* counted;   ///< the comparisons' note
  const char* negative;  ///< the differences' lead
  const std::vector<std::int64_t>& (*axis)(const RunLog&);
  std::string how_to_read;  ///< with {} for the horizon
};

const std::vector<std::int64_t>& env_steps_axis(const RunLog& log) { return log.env_steps; }
const std::vector<std::int64_t>& updates_axis(const RunLog& log) { return log.updates; }

void Reporter::section_threshold_steps(std::string& md) {
  if (!exp_.report.has_threshold || horizon_ < exp_.report.window) return;
  const ThresholdAxis steps{
      "## 3b. Environment steps to reach the reward threshold\n\n",
      "environment steps",
      "S",
      "restricted mean env steps ± std",
      "section 3b, differences of environment steps to the threshold",
      "Differences (negative: the first setting reaches the threshold in fewer steps):\n\n",
      env_steps_axis,
      "*How to read this:* the crossings of section 3, measured in environment steps (every step, self-play "
      "included) instead of target episodes: a run reaches the threshold at the environment steps of its first "
      "target episode whose last k target rewards average at least the threshold, if that is within the common "
      "step horizon S = {} (the fewest environment steps any started run has reached); otherwise it is censored at "
      "S, and the mean is the restricted mean E[min(T, S)]. A setting that wins in section 3 but not here wins by "
      "spending more experience, not by using it better.\n\n"};
  threshold_on_axis(md, steps);
  const ThresholdAxis updates{
      "## 3c. Optimizer updates to reach the reward threshold\n\n",
      "optimizer updates",
      "U",
      "restricted mean updates ± std",
      "section 3c, differences of optimizer updates to the threshold",
      "Differences (negative: the first setting reaches the threshold in fewer updates):\n\n",
      updates_axis,
      "*How to read this:* the crossings of section 3 again, measured in optimizer updates of both agents (Alice's "
      "and Bob's: one per batch each) logged before the crossing's target episode, censored at the common update "
      "horizon U = {} (the fewest updates any started run has logged); the mean is the restricted mean "
      "E[min(T, U)]. Self-play takes several updates per batch of target episodes, so a setting that wins in "
      "section 3 but not here wins by taking more gradient steps. A log that thins its update lines "
      "(log.update_every = N) undercounts by at most N - 1 per agent.\n\n"};
  threshold_on_axis(md, updates);
}

std::int64_t Reporter::common_horizon(const std::vector<std::int64_t>& (*axis)(const RunLog&)) const {
  std::int64_t horizon = -1;
  for (const RunData& r : runs_) {
    if (r.n() == 0) continue;
    const std::int64_t s = axis(r.log).back();
    horizon = horizon < 0 ? s : std::min(horizon, s);
  }
  return horizon;
}

void Reporter::threshold_on_axis(std::string& md, const ThresholdAxis& ax) {
  const std::int64_t horizon = common_horizon(ax.axis);
  if (horizon <= 0) return;  // an axis no run counts (no update lines): nothing to measure on it
  md += ax.title;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::vector<double>>> values;
  const auto fmt_steps = [](double v) { return fmt::format("{:.0f}", v); };
  for (const Group& g : groups_) {
    const AxisTimes t = threshold_times(g, ax.axis, horizon);
    const std::vector<double>& v = t.values;
    std::string seeds;
    for (std::size_t i = 0; i < v.size(); ++i)
      seeds += (seeds.empty() ? "" : ", ") + (t.hit[i] ? fmt_steps(v[i]) : ">" + fmt_steps(v[i]));
    values.emplace_back(g.label, v);
    if (v.empty()) continue;
    const MeanStd ms = mean_std(v);
    const Interval ci = bootstrap_ci(v, Statistic::Mean, boot_);
    rows.push_back({g.label, fmt::format("{} / {}", t.reached, v.size()), std::to_string(v.size() - t.reached),
                    ms.n > 1 ? fmt_steps(ms.mean) + " ± " + fmt_steps(ms.std) : fmt_steps(ms.mean),
                    "[" + fmt_steps(ci.lo) + ", " + fmt_steps(ci.hi) + "]", seeds});
  }
  md += fmt::format("Threshold {}, window k = {} target episodes, {} horizon {} = {} {}.\n\n",
                    fmt_.reward(exp_.report.threshold), exp_.report.window,
                    std::string(ax.unit) == "environment steps" ? "step" : "update", ax.symbol, horizon, ax.unit);
  md += md_table(
      {"setting", std::string("reached by ") + ax.symbol, "censored", ax.measured, "95% CI (bootstrap)", "per seed"},
      "lrrrrl", rows);
  md += "\n";
  std::size_t made = 0;
  const std::string cmp = comparison_table(values, pairs_, boot_, fmt_steps, made);
  note_comparisons(ax.counted, made);
  if (!cmp.empty()) md += ax.negative + cmp + "\n";
  md += fmt::format(fmt::runtime(ax.how_to_read), horizon);
}

void Reporter::section_final(std::string& md) {
  const std::int64_t w = exp_.report.window;
  md += "## 4. Final performance\n\n";
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::vector<double>>> values;
  for (const Group& g : groups_) {
    std::vector<double> v;
    std::string per_seed;
    for (const RunData* r : g.started()) {
      double m = 0.0;
      window_mean(r->log.reward, horizon_, w, m);
      v.push_back(m);
      per_seed += (per_seed.empty() ? "" : ", ") + fmt_.reward(m);
    }
    values.emplace_back(g.label, v);
    if (v.empty()) {
      rows.push_back({g.label, "0", "n/a", "n/a", "n/a", "n/a"});
      continue;
    }
    const MeanStd ms = mean_std(v);
    const Interval ci = bootstrap_ci(v, Statistic::Mean, boot_);
    rows.push_back({g.label, std::to_string(v.size()), fmt_.reward_ms(ms, v.size()), fmt_.reward_ci(ci),
                    fmt_.reward(interquartile_mean(v)), per_seed});
  }
  md += fmt::format("Mean target reward over target episodes {}..{} (the last window before the horizon H = {}).\n\n",
                    std::max<std::int64_t>(1, horizon_ - w + 1), horizon_, horizon_);
  md += md_table({"setting", "seeds", "mean ± std", "95% CI (bootstrap)", "IQM", "per seed"}, "lrrrrl", rows);
  md += "\n";
  std::size_t made = 0;
  const std::string cmp = comparison_table(
      values, pairs_, boot_, [this](double v) { return fmt_.reward(v); }, made);
  note_comparisons("section 4, differences of the final reward", made);
  if (!cmp.empty()) md += "Differences (positive: the first setting ends higher):\n\n" + cmp + "\n";
  md += fmt::format(
      "*How to read this:* one value per seed, the mean target reward of its last k = {} target episodes up to H; "
      "then the mean over seeds with a percentile-bootstrap 95% interval ({} resamples) and the interquartile mean "
      "(IQM, rliable's recommended aggregate; it equals the mean below 4 seeds). A difference whose interval excludes "
      "0 is a difference these seeds support; the tests are the same as in section 3.\n\n",
      w, opt_.resamples);
}

void Reporter::section_exploration(std::string& md) {
  md += "## 5. Exploration: Alice's start and end states\n\n";
  const ExplorationRuns runs = exploration_runs();
  if (runs.ex.empty()) {
    md += "Not computed: no self-play or memory run has exploration data yet.\n";
    for (const auto& s : runs.skipped) md += "- " + s + "\n";
    md += "\n";
    return;
  }
  // Every start and end observation of every run, for one joint PCA.
  const std::optional<ExplorationPlane> plane =
      runs.sparse ? fit_sparse_plane(runs.ex) : fit_dense_plane(runs.ex, opt_.dir);
  if (!plane) {
    md += "Not computed: the observations have a single dimension.\n\n";
    return;
  }
  const Pca& pca = plane->pca;
  const ExplorationDistances d = exploration_distances(runs.ex, *plane, groups_.size());
  const bool paper = exp_.report.paper == "acrobot";
  const ExplorationTable t = exploration_table(d, *plane, paper);
  md += fmt::format(
      "One PCA, fitted jointly over the {} start and end observations of {} run{} ({} observations), projects "
      "every state to 2-D; PC1 and PC2 explain {:.1f}% and {:.1f}% of their variance{}.\n\n",
      plane->points, runs.ex.size(), runs.ex.size() == 1 ? "" : "s",
      runs.sparse ? fmt::format("sparse 0/1 {}-wide", pca.mean.size()) : fmt::format("dense {}-D", pca.mean.size()),
      100.0 * pca.explained(0), 100.0 * pca.explained(1),
      pca.converged ? "" : " (the iterative PCA hit its iteration cap; components approximate)");
  md += md_table(t.header, paper ? "lrrrrrr" : "lrrrrr", t.rows);
  md += "\n";
  if (paper) md += paper_distance_ratios(d);
  // The data of record's exploration (Note [report data]): the table's per-run means, per label.
  exploration_data_ = {{"pc1_explained", pca.explained(0)},
                       {"pc2_explained", pca.explained(1)},
                       {"points", plane->points},
                       {"runs", runs.ex.size()},
                       {"sparse", runs.sparse},
                       {"labels", nlohmann::json::object()}};
  for (const auto& [label, v] : t.values) {
    if (v.empty()) continue;
    const MeanStd m = mean_std(v);
    exploration_data_["labels"][label] = {{"n", v.size()}, {"mean", m.mean}, {"std", m.std}};
  }
  exploration_values_ = t.values;
  if (paper) {
    exploration_data_["paper_ratio"] =
        *paper_distance(sp::Setting::Memory) / *paper_distance(sp::Setting::SelfPlay);  // the paper's claim
  }
  // The paper's claim as a ratio: a memory label's mean over the self-play label's of the same preset (the
  // ablation has one per preset), when there is exactly one.
  const auto preset_of = [this](std::size_t gi) { return groups_[gi].runs.front()->run->config.preset; };
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (groups_[gi].setting != sp::Setting::Memory || d.pca_d[gi].empty()) continue;
    std::vector<double> sp_means;
    for (std::size_t s = 0; s < groups_.size(); ++s) {
      if (groups_[s].setting == sp::Setting::SelfPlay && !d.pca_d[s].empty() && preset_of(s) == preset_of(gi))
        sp_means.push_back(mean_std(d.pca_d[s]).mean);
    }
    if (sp_means.size() != 1 || !(sp_means.front() > 0.0)) continue;
    exploration_data_["labels"][groups_[gi].label]["ratio_to_selfplay"] = mean_std(d.pca_d[gi]).mean / sp_means.front();
  }
  const int dp = t.decimals;
  std::size_t made = 0;
  const std::string cmp = comparison_table(
      t.values, pairs_, boot_, [dp](double v) { return fixed(v, dp); }, made);
  note_comparisons("section 5, differences of the PCA distance", made);
  if (!cmp.empty()) md += "Differences of the per-run mean PCA distance:\n\n" + cmp + "\n";
  for (const auto& s : runs.skipped) md += "- Not included: " + s + "\n";
  if (!runs.skipped.empty()) md += "\n";
  Figure f;
  f.name = "exploration_pca";
  f.caption = "Alice's start-to-end segments in the joint PCA plane";
  f.about = exp_.name +
            ": Alice's (s0, sT) pairs projected by one joint 2-D PCA; a segment from start (dot) to end per pair.";
  f.setup = "set key below\nset grid\nset size ratio -1\nset xlabel 'PC1'\nset ylabel 'PC2'\nset title " +
            gp_quote(exp_.name + ": Alice's start -> end states (joint PCA)") + "\n";
  f.plot = t.plot;
  f.data = t.data.text;
  md += figure_markdown(f);
  figures_.push_back(std::move(f));
  md += exploration_how_to(runs.sparse, paper);
}

ExplorationRuns Reporter::exploration_runs() const {
  ExplorationRuns out;
  bool kind_known = false;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    if (g.setting == sp::Setting::NoSelfPlay) continue;
    for (const RunData* r : g.runs) {
      if (!r->exploration.exists) {
        out.skipped.push_back(r->run->name + " (no exploration.jsonl: it is written when a run finishes)");
        continue;
      }
      if (r->exploration.pairs.empty()) {
        out.skipped.push_back(r->run->name + " (exploration.jsonl is empty)");
        continue;
      }
      if (kind_known && r->exploration.sparse != out.sparse) {
        throw ReportInputError("report: " + (opt_.dir / r->run->dir / "exploration.jsonl").string() +
                               " mixes sparse and dense observations with other runs of the experiment");
      }
      out.sparse = r->exploration.sparse;
      kind_known = true;
      out.ex.push_back({r, gi});
    }
  }
  return out;
}

ExplorationTable Reporter::exploration_table(const ExplorationDistances& d, const ExplorationPlane& plane,
                                             bool paper) const {
  ExplorationTable t;
  t.header = {"setting", "runs", "pairs", "mean PCA distance ± std", "95% CI (bootstrap)", "mean raw distance ± std"};
  if (paper) t.header.emplace_back("paper (Acrobot)");
  // Distances are shown with 4 significant digits of the largest mean.
  double largest_pca = 0.0, largest_raw = 0.0;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (d.pca_d[gi].empty()) continue;
    largest_pca = std::max(largest_pca, std::fabs(mean_std(d.pca_d[gi]).mean));
    largest_raw = std::max(largest_raw, std::fabs(mean_std(d.raw_d[gi]).mean));
  }
  const int dp = significant_decimals(largest_pca), dr = significant_decimals(largest_raw);
  t.decimals = dp;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (d.pca_d[gi].empty()) continue;
    const Group& g = groups_[gi];
    const Interval ci = bootstrap_ci(d.pca_d[gi], Statistic::Mean, boot_);
    std::vector<std::string> row{g.label,
                                 std::to_string(d.pca_d[gi].size()),
                                 std::to_string(d.pairs_in[gi]),
                                 distance_ms(mean_std(d.pca_d[gi]), dp),
                                 fmt::format("[{}, {}]", fixed(ci.lo, dp), fixed(ci.hi, dp)),
                                 distance_ms(mean_std(d.raw_d[gi]), dr)};
    if (paper) {
      const auto pd = paper_distance(g.setting);
      row.push_back(pd ? fmt::format("{:.4f}", *pd) : "n/a");
    }
    t.rows.push_back(std::move(row));
    t.values.emplace_back(g.label, d.pca_d[gi]);
    add_segments(t, plane, d.seg[gi], g.label, gi);
  }
  return t;
}

std::string Reporter::paper_distance_ratios(const ExplorationDistances& d) const {
  // The paper's claim is the ratio (memory / self-play, about 5.6x); ours per label
  // of setting memory over the self-play labels' mean.
  std::vector<double> sp_means;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (!d.pca_d[gi].empty() && groups_[gi].setting == sp::Setting::SelfPlay)
      sp_means.push_back(mean_std(d.pca_d[gi]).mean);
  }
  if (sp_means.size() != 1 || !(sp_means.front() > 0.0)) return "";
  std::string out;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (d.pca_d[gi].empty() || groups_[gi].setting != sp::Setting::Memory) continue;
    out += fmt::format(
        "- Ratio of mean PCA distances, {} / self-play: ours {:.2f}, the paper's {:.2f} "
        "({} / {}).\n",
        groups_[gi].label, mean_std(d.pca_d[gi]).mean / sp_means.front(),
        *paper_distance(sp::Setting::Memory) / *paper_distance(sp::Setting::SelfPlay),
        *paper_distance(sp::Setting::Memory), *paper_distance(sp::Setting::SelfPlay));
  }
  return out + "\n";
}

std::string Reporter::figure_markdown(const Figure& f) const {
  if (!opt_.figures) {
    return fmt::format(
        "Figure ({}): not drawn (`--no-figures`); data [figures/{}.dat](figures/{}.dat), script "
        "[figures/{}.gp](figures/{}.gp) (run `gnuplot {}.gp` in figures/).\n\n",
        f.caption, f.name, f.name, f.name, f.name, f.name);
  }
  return fmt::format(
      "![{}](figures/{}.png)\n\n[SVG](figures/{}.svg) · [data](figures/{}.dat) · [gnuplot script](figures/{}.gp)\n\n",
      f.caption, f.name, f.name, f.name, f.name);
}

ReportSummary Reporter::run() {
  load();
  std::string md;
  section_title(md);
  section_runs(md);
  section_checkpoints(md);
  section_paper(md);
  section_few_seeds(md);
  section_curves(md);
  section_threshold(md);
  section_threshold_steps(md);
  section_final(md);
  section_exploration(md);
  section_solve(md);
  section_curriculum(md);
  section_hyperparameters(md);
  section_method(md);

  const fs::path figdir = opt_.dir / "figures";
  fs::create_directories(figdir);
  ReportSummary summary;
  summary.runs = static_cast<int>(runs_.size());
  for (const RunData& r : runs_) summary.unfinished_runs += r.finished ? 0 : 1;
  remove_old_figures(figdir);
  for (const Figure& f : figures_) write_figure_files(figdir, f);
  std::optional<PlotError> plot_error;
  if (opt_.figures) {
    try {
      draw_figures(figdir, summary);
    } catch (const PlotError& e) {
      plot_error = e;
    }
  }
  if (plot_error) link_scripts_instead(md, *plot_error);
  summary.report = opt_.dir / "report.md";
  write_text(opt_.dir / "report-data.json", report_data().dump(1) + "\n");
  write_text(summary.report, md);
  if (plot_error) throw *plot_error;
  return summary;
}

void Reporter::section_title(std::string& md) {
  md += "# Report: " + exp_.name + "\n\n";
  std::vector<std::string> settings;
  for (const Group& g : groups_) settings.push_back(g.label);
  std::set<std::uint64_t> seeds;
  for (const RunData& r : runs_) seeds.insert(r.run->seed);
  std::string s, sd;
  for (const auto& x : settings) s += (s.empty() ? "" : ", ") + x;
  for (auto x : seeds) sd += (sd.empty() ? "" : ", ") + std::to_string(x);
  md += fmt::format(
      "Experiment `{}` in `{}`: environment `{}`, settings {} × seeds {} ({} runs), window k = {} "
      "target episodes. Written by `msp report`; run it again to refresh (the output depends only on "
      "the folder's contents). docs/report.md explains every section.\n\n",
      exp_.name, opt_.dir.string(), exp_.runs.front().config.env, s, sd, runs_.size(), exp_.report.window);
}

/// The resolved configuration of environment `env` under `preset` (no other key set).
std::map<std::string, std::string> preset_values(const std::string& env, const std::string& preset) {
  std::vector<experiments::Assignment> a{{"env", env, ""}};
  if (!preset.empty()) a.push_back({"preset", preset, ""});
  const selfplay::Config c = experiments::resolve(a, "the " + preset + " preset");
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : c.to_key_values()) out[k] = v;
  return out;
}

// Note [hyper-parameter table]: what every replication states, rendered per
// experiment: each key on which some label differs from another label or from
// the `paper` preset (msp's reading of the paper's text, docs/deviations.md),
// with the `reference-code` preset's value beside it. The seed and the keys
// that are no part of a run's identity (log.*, checkpoint.keep) are left out.
void Reporter::section_hyperparameters(std::string& md) {
  const std::string env = exp_.runs.front().config.env;
  const std::map<std::string, std::string> paper = preset_values(env, "paper");
  const std::map<std::string, std::string> ref = preset_values(env, "reference-code");
  std::vector<std::map<std::string, std::string>> labels;
  for (const Group& g : groups_) {
    std::map<std::string, std::string> m;
    for (const auto& [k, v] : g.runs.front()->run->config.identity_key_values()) m[k] = v;
    labels.push_back(std::move(m));
  }
  std::vector<std::vector<std::string>> rows;
  for (const std::string& key : selfplay::Config::keys()) {
    if (key == "seed" || key == "preset" || !selfplay::Config::is_identity_key(key)) continue;
    const auto at = [&](const std::map<std::string, std::string>& m) {
      const auto it = m.find(key);
      return it == m.end() ? std::string("—") : it->second.empty() ? std::string("(none)") : it->second;
    };
    bool differs = false;
    for (const auto& m : labels) differs = differs || at(m) != at(paper) || at(m) != at(labels.front());
    if (!differs) continue;
    std::vector<std::string> row{"`" + key + "`", at(paper), at(ref)};
    for (const auto& m : labels) row.push_back(at(m));
    rows.push_back(std::move(row));
  }
  md += "## Hyper-parameters\n\n";
  if (rows.empty()) {
    md += fmt::format("Every label runs the `paper` preset's values for `{}` (msp's defaults), but for its seed.\n\n",
                      env);
    return;
  }
  std::vector<std::string> header{"key", "`paper` preset", "`reference-code` preset"};
  for (const Group& g : groups_) header.push_back(g.label);
  md += md_table(header, "l" + std::string(header.size() - 1, 'r'), rows);
  md += fmt::format(
      "\n*How to read this:* every configuration key on which some label differs from another or from the `paper` "
      "preset for `{}` (msp's defaults: its reading of the paper's text; each departure from the text or the "
      "reference code is a line of docs/deviations.md), beside the `reference-code` preset (every quirk of the "
      "paper's code). A label's value is its first run's resolved configuration (config.toml); every other key "
      "has the `paper` preset's value in every label.\n\n",
      env);
}

void Reporter::section_method(std::string& md) {
  md += fmt::format(
      "## Method\n\n"
      "Statistics follow Agarwal et al., \"Deep Reinforcement Learning at the Edge of the Statistical Precipice\" "
      "(NeurIPS 2021, the rliable library): with a handful of seeds, report interval estimates rather than point "
      "estimates. Intervals are percentile bootstraps over seeds with {} resamples and seed {} (stratified by setting "
      "for differences); tests between settings are Welch's t-test and the permutation test of the difference of "
      "means (exact when the relabellings number at most 200,000, else 20,000 seeded random ones, marked MC); "
      "tests against the paper's numbers are one-sample t-tests; fractions of seeds have Wilson score intervals. "
      "\"Smallest detectable\" is the difference a two-sided t-test at alpha 0.05 detects with 80% power given "
      "the observed seed spreads, (t(0.975, ν) + t(0.8, ν)) · SE (Welch's ν and SE for two settings). The standard "
      "deviation is the sample one (n − 1). The interquartile mean, the probability of improvement and the "
      "performance profiles of section 1b are rliable's (arXiv 2108.13264). Curve bands are pointwise "
      "percentile-bootstrap 95% intervals of the mean over seeds ({} resamples). See docs/report.md.\n\n",
      opt_.resamples, opt_.seed, band_options().resamples());
  md += comparisons_paragraph();
}

// Note [counting comparisons]: every table row that sets two settings side
// by side (a difference with its interval and tests, a probability of
// improvement) or ours beside a paper's number is one comparison. At alpha
// 0.05 one in twenty of them would look significant with no true
// difference, so the report says how many it made and the Bonferroni level
// a verdict resting on one of them must meet.
BootstrapOptions Reporter::band_options() const {
  return BootstrapOptions().resamples(std::min(opt_.resamples, 1000)).seed(opt_.seed);
}

std::string Reporter::comparisons_paragraph() const {
  std::size_t total = 0;
  std::vector<std::string> parts;
  for (const auto& [where, n] : comparisons_) {
    total += n;
    parts.push_back(fmt::format("{} in {}", n, where));
  }
  if (total == 0) return "**Comparisons:** this report makes no comparison between settings.\n";
  return fmt::format(
      "**Comparisons:** this report makes {} comparisons ({}). With no true difference anywhere, about {:.1f} of "
      "them would give p < 0.05 by chance; a verdict that rests on one comparison chosen among them should hold "
      "at the Bonferroni level 0.05 / {} = {:.2g} (or by Holm's step-down procedure), not at 0.05.\n",
      total, fmt::join(parts, "; "), 0.05 * static_cast<double>(total), total, 0.05 / static_cast<double>(total));
}

void Reporter::remove_old_figures(const fs::path& figdir) {
  // This command's own figure files from an earlier report go, so a figure
  // that is no longer drawn does not linger.
  for (const char* stem :
       {"reward_episodes", "reward_env_steps", "exploration_pca", "selfplay_success", "solve_rate"}) {
    for (const char* ext : {".png", ".svg", ".dat", ".gp"}) {
      std::error_code ec;
      fs::remove(figdir / (std::string(stem) + ext), ec);
    }
  }
}

void Reporter::draw_figures(const fs::path& figdir, ReportSummary& summary) const {
  const fs::path gp = find_gnuplot(opt_.gnuplot);
  for (const Figure& f : figures_) {
    run_gnuplot(gp, figdir, f.name + ".gp");
    for (const char* ext : {".png", ".svg"}) {
      const fs::path out = figdir / (f.name + ext);
      std::error_code ec;
      if (!fs::exists(out, ec) || fs::file_size(out, ec) == 0) {
        throw PlotError("gnuplot ran " + (figdir / (f.name + ".gp")).string() + " but wrote no " + out.string());
      }
      summary.figures.push_back(out);
    }
  }
}

void Reporter::link_scripts_instead(std::string& md, const PlotError& error) {
  // Keep the tables: rewrite the figure references as links to the scripts.
  opt_.figures = false;
  for (const Figure& f : figures_) {
    std::string drawn = fmt::format(
        "![{}](figures/{}.png)\n\n[SVG](figures/{}.svg) · [data](figures/{}.dat) · "
        "[gnuplot script](figures/{}.gp)\n\n",
        f.caption, f.name, f.name, f.name, f.name);
    const std::string instead = figure_markdown(f);
    const auto pos = md.find(drawn);
    if (pos != std::string::npos) md.replace(pos, drawn.size(), instead);
  }
  md.insert(md.find("\n\n") + 2, "**Figures were not drawn:** " + std::string(error.what()) + "\n\n");
}

// ---------------------------------------------------------------------------
// The data of record
// ---------------------------------------------------------------------------

// Note [report data]: report-data.json is what a results page is rendered
// from (`msp reproduce`, reports/render.h): every number a page states about
// an experiment is a value here, written only by `msp report`, never by hand.
// It holds, per run, the counts (target and self-play episodes, environment
// steps, updates, wall time), the windowed mean and the environment steps at
// each checkpoint, the target episodes that reached the environment's goal
// (a line's "solved") and the threshold crossings, and the self-play
// curriculum (section 7's stretches: Bob's success, tA and tB, rA and rB);
// per label, the seeds' mean and spread at each checkpoint and at the
// horizon, the solved count with its interval, and the same curriculum over
// its seeds; the comparisons of report.compare's pairs; and the SHA-256 of
// each decompressed log it read (hashed while it is read: LogLines::sha256),
// so that a page names the exact data behind it. The values are computed by
// the same functions, with the same seeded bootstrap, as the tables of
// report.md, so the two agree. Kept small: no
// per-episode series (a few kB per run).

/// What a run's timing.jsonl says of its processes: the wall time summed
/// over them (each process's elapsed_s counts from its own start; a "start"
/// line, or an elapsed_s below the previous one, begins the next: Note [run
/// host]) and the last process's host line.
struct RunTiming {
  std::optional<double> wall_s;
  std::optional<nlohmann::json> host;  ///< the last "start" line's cpu, hardware_threads, compiler, zstd
  int processes = 0;
};

RunTiming read_run_timing(const fs::path& dir) {
  std::ifstream in(dir / "timing.jsonl");
  RunTiming t;
  double done = 0.0, current = 0.0;
  bool any = false, in_process = false, process_timed = false;
  std::string line;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object()) continue;
    if (j.value("kind", "") == "start") {
      done += current;
      current = 0.0;
      ++t.processes;
      in_process = true;
      process_timed = false;
      j.erase("kind");
      t.host = std::move(j);
      continue;
    }
    if (!j.contains("elapsed_s") || !j["elapsed_s"].is_number()) continue;
    const double e = j["elapsed_s"].get<double>();
    if (!in_process) {
      ++t.processes;
      in_process = true;
    } else if (process_timed && e < current) {  // a process of an older msp, without a start line
      done += current;
      ++t.processes;
    }
    current = e;
    process_timed = true;
    any = true;
  }
  if (any) t.wall_s = done + current;
  return t;
}

nlohmann::json json_or_null(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }

nlohmann::json comparison_json(const std::string& where, std::optional<std::int64_t> checkpoint, const Comparison& c,
                               const std::string& b, const std::string& a, std::size_t nb, std::size_t na) {
  nlohmann::json j{{"where", where},
                   {"a", b},
                   {"b", a},
                   {"diff", c.diff.estimate},
                   {"ci_lo", c.diff.lo},
                   {"ci_hi", c.diff.hi},
                   {"p_permutation", c.perm.p},
                   {"p_permutation_exact", c.perm.exact},
                   {"p_permutation_min", c.perm.min_p},
                   {"n_a", nb},
                   {"n_b", na}};
  if (checkpoint) j["checkpoint"] = *checkpoint;
  j["p_welch"] = c.welch ? nlohmann::json(c.welch->p) : nlohmann::json();
  j["mde"] = c.mde ? nlohmann::json(*c.mde) : nlohmann::json();
  // Signs a page can count with a filter (`comparisons[*where=checkpoint,a=x,b=y,positive=true] | len`).
  j["positive"] = c.diff.estimate > 0;
  j["interval_excludes_zero"] = c.diff.lo > 0 || c.diff.hi < 0;
  return j;
}

nlohmann::json Reporter::run_data(const RunData& r) const {
  const fs::path dir = opt_.dir / r.run->dir;
  const std::int64_t w = exp_.report.window;
  nlohmann::json j{{"name", r.run->name},
                   {"label", r.run->setting},
                   {"seed", r.run->seed},
                   {"finished", r.finished},
                   {"stopped_by_step_budget", r.stopped_by_step_budget()},
                   {"target_episodes", r.n()},
                   {"target_episodes_planned", r.run->config.target_episodes},
                   {"selfplay_episodes", r.log.selfplay_episodes},
                   {"target_episodes_solved", r.log.target_solved},
                   {"env_steps", r.log.last_env_steps},
                   {"env_step_budget", r.run->config.env_step_budget},
                   {"target_max_steps", r.run->config.target_max_steps}};
  const auto alice = experiments::summary_counter(dir, "alice_updates");
  const auto bob = experiments::summary_counter(dir, "bob_updates");
  j["updates"] = alice && bob ? nlohmann::json(*alice + *bob) : nlohmann::json();
  const RunTiming timing = read_run_timing(dir);
  j["wall_s"] = json_or_null(timing.wall_s);
  j["processes"] = timing.processes;
  j["host"] = timing.host ? *timing.host : nlohmann::json();
  double last = 0.0;
  const bool has_last = window_mean(r.log.reward, r.n(), w, last);
  j["last_window_mean"] = has_last ? nlohmann::json(last) : nlohmann::json();
  if (has_last) {
    // The best full window of the run and how far the last one is below it (Acrobot's collapse: a run that
    // unlearns ends far below its best).
    const double best = std::max(last, best_window_mean(r.log.reward, r.n(), w));
    j["best_window_mean"] = best;
    j["drop_from_best"] = best - last;
  }
  nlohmann::json cps = nlohmann::json::array();
  for (std::int64_t c : checkpoints()) {
    double v = 0.0;
    if (!window_mean(r.log.reward, c, w, v)) continue;
    const auto at = static_cast<std::size_t>(c - 1);
    cps.push_back({{"episode", c}, {"mean", v}, {"env_steps", r.log.env_steps[at]}, {"updates", r.log.updates[at]}});
  }
  j["checkpoints"] = std::move(cps);
  const auto crossing = [&](double thr, std::int64_t win) {
    const Crossing c = first_crossing(r.log.reward, win, thr, horizon_);
    const auto at = static_cast<std::size_t>(c.episode - 1);
    return c.reached ? nlohmann::json{{"episode", c.episode},
                                      {"env_steps", r.log.env_steps[at]},
                                      {"updates", r.log.updates[at]}}
                     : nlohmann::json();
  };
  if (r.n() > 0 && exp_.report.has_threshold) j["threshold_reached"] = crossing(exp_.report.threshold, w);
  if (r.n() > 0 && exp_.report.has_solve_threshold) {
    j["solved"] = crossing(exp_.report.solve_threshold, exp_.report.solve_window);
  }
  if (!r.log.selfplay.empty()) j["curriculum"] = curriculum_data({&r});
  j["log_sha256"] = r.log.exists ? nlohmann::json(r.log.sha256) : nlohmann::json();
  return j;
}

nlohmann::json Reporter::label_data(const Group& g) const {
  const std::int64_t w = exp_.report.window;
  nlohmann::json j{{"setting", sp::to_string(g.setting)}, {"seeds", g.runs.size()}};
  // The label's resolved configuration (its first run's identity keys; Note [hyper-parameter table]), nested
  // by the keys' dots so that a page can cite `labels.L.config.selfplay.success_threshold`.
  nlohmann::json config = nlohmann::json::object();
  for (const auto& [key, value] : g.runs.front()->run->config.identity_key_values()) {
    if (key == "seed") continue;
    config[nlohmann::json::json_pointer("/" + std::regex_replace(key, std::regex("\\."), "/"))] = value;
  }
  j["config"] = std::move(config);
  std::size_t finished = 0;
  for (const RunData* r : g.runs) finished += r->finished ? 1 : 0;
  j["finished"] = finished;
  const auto ms_json = [](const std::vector<double>& v) {
    if (v.empty()) return nlohmann::json{{"n", 0}};
    const MeanStd ms = mean_std(v);
    return nlohmann::json{{"n", v.size()},
                          {"mean", ms.mean},
                          {"std", ms.std},
                          {"min", *std::min_element(v.begin(), v.end())},
                          {"max", *std::max_element(v.begin(), v.end())},
                          {"iqm", interquartile_mean(v)}};
  };
  nlohmann::json cps = nlohmann::json::array();
  for (std::int64_t c : checkpoints()) {
    nlohmann::json cj = ms_json(values_at(g, c, w));
    cj["episode"] = c;
    cps.push_back(std::move(cj));
  }
  j["checkpoints"] = std::move(cps);
  std::vector<double> fin;
  std::vector<double> steps;
  for (const RunData* r : g.started()) {
    double m = 0.0;
    window_mean(r->log.reward, horizon_, w, m);
    fin.push_back(m);
    steps.push_back(static_cast<double>(r->log.last_env_steps));
  }
  nlohmann::json fj = ms_json(fin);
  if (!fin.empty()) {
    const Interval ci = bootstrap_ci(fin, Statistic::Mean, boot_);
    fj["ci_lo"] = ci.lo;
    fj["ci_hi"] = ci.hi;
  }
  j["final"] = std::move(fj);
  j["env_steps"] = ms_json(steps);
  if (exp_.report.has_threshold && !g.started().empty()) j["threshold_reached"] = threshold_data(g);
  if (g.setting != sp::Setting::NoSelfPlay) j["curriculum"] = curriculum_data({g.runs.begin(), g.runs.end()});
  if (exp_.report.has_solve_threshold && !g.started().empty()) j["solved"] = solved_data(g);
  return j;
}

Reporter::AxisTimes Reporter::threshold_times(const Group& g, const char* axis) const {
  AxisTimes t;
  const std::int64_t w = exp_.report.window;
  const double thr = exp_.report.threshold;
  const std::string name = axis;
  if (name == "target_episodes") {
    t.horizon = horizon_;
    for (const RunData* r : g.started()) {
      const Crossing c = first_crossing(r->log.reward, w, thr, horizon_);
      t.values.push_back(static_cast<double>(c.episode));
      t.hit.push_back(c.reached);
      t.reached += c.reached ? 1 : 0;
    }
    return t;
  }
  const auto ax = name == "env_steps" ? env_steps_axis : updates_axis;
  return threshold_times(g, ax, common_horizon(ax));
}

Reporter::AxisTimes Reporter::threshold_times(const Group& g, const std::vector<std::int64_t>& (*axis)(const RunLog&),
                                              std::int64_t horizon) const {
  AxisTimes t;
  t.horizon = horizon;
  if (horizon <= 0) return t;
  for (const RunData* r : g.started()) {
    const StepsToThreshold s =
        axis_to_threshold(r->log, axis(r->log), exp_.report.window, exp_.report.threshold, horizon);
    t.values.push_back(s.steps);
    t.hit.push_back(s.reached);
    t.reached += s.reached ? 1 : 0;
  }
  return t;
}

nlohmann::json Reporter::threshold_times_json(const AxisTimes& t) const {
  nlohmann::json j{{"reached", t.reached}, {"of", t.values.size()}, {"horizon", t.horizon}};
  if (t.values.empty()) return j;
  const MeanStd ms = mean_std(t.values);
  const Interval ci = bootstrap_ci(t.values, Statistic::Mean, boot_);
  j["restricted_mean"] = ms.mean;
  j["std"] = ms.std;
  j["ci_lo"] = ci.lo;
  j["ci_hi"] = ci.hi;
  return j;
}

nlohmann::json Reporter::curriculum_data(const std::vector<const RunData*>& runs) const {
  const std::vector<std::int64_t> edges = curriculum_edges();
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t b = 1; b < edges.size(); ++b)
    out.push_back(curriculum_json(curriculum_stretch(runs, edges[b - 1], edges[b])));
  return out;
}

nlohmann::json Reporter::threshold_data(const Group& g) const {
  const std::int64_t w = exp_.report.window;
  // Section 3's crossings of `threshold` within the horizon, on the target-episode axis.
  const AxisTimes episodes = threshold_times(g, "target_episodes");
  std::vector<std::int64_t> at;
  for (std::size_t i = 0; i < episodes.values.size(); ++i)
    if (episodes.hit[i]) at.push_back(static_cast<std::int64_t>(episodes.values[i]));
  std::sort(at.begin(), at.end());
  nlohmann::json j{{"count", at.size()}, {"of", g.started().size()}, {"episodes", at}};
  if (horizon_ >= w) {
    // Sections 3, 3b and 3c's restricted means on the three axes (Note [three axes]).
    for (const char* axis : {"target_episodes", "env_steps", "updates"}) {
      const AxisTimes t = threshold_times(g, axis);
      if (t.horizon > 0) j["by_" + std::string(axis)] = threshold_times_json(t);
    }
  }
  return j;
}

nlohmann::json Reporter::solved_data(const Group& g) const {
  std::int64_t solved = 0;
  for (const Crossing& c : solve_crossings(g)) solved += c.reached ? 1 : 0;
  const auto n = static_cast<std::int64_t>(g.started().size());
  const Interval ci = wilson_interval(solved, n);
  nlohmann::json j{{"count", solved}, {"of", n}, {"wilson_lo", ci.lo}, {"wilson_hi", ci.hi}};
  // The same on the other two axes (Note [three axes]): solved within the common step and update horizons.
  const auto solved_within = [&](const std::vector<std::int64_t>& (*axis)(const RunLog&), std::int64_t horizon) {
    std::int64_t k = 0;
    for (const RunData* r : g.started()) {
      const Crossing c = first_crossing(r->log.reward, exp_.report.solve_window, exp_.report.solve_threshold);
      k += c.reached && axis(r->log)[static_cast<std::size_t>(c.episode - 1)] <= horizon ? 1 : 0;
    }
    return k;
  };
  j["count_by_step_horizon"] = solved_within(env_steps_axis, common_horizon(env_steps_axis));
  j["count_by_update_horizon"] = solved_within(updates_axis, common_horizon(updates_axis));
  return j;
}

nlohmann::json Reporter::comparisons_data() const {
  const std::int64_t w = exp_.report.window;
  const auto find = [this](const std::string& label) -> const Group* {
    for (const Group& g : groups_) {
      if (g.label == label) return &g;
    }
    return nullptr;
  };
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [b, a] : pairs_) {
    const Group* gb = find(b);
    const Group* ga = find(a);
    if (gb == nullptr || ga == nullptr) continue;
    for (std::int64_t c : checkpoints()) {
      const std::vector<double> vb = values_at(*gb, c, w), va = values_at(*ga, c, w);
      if (vb.empty() || va.empty()) continue;
      out.push_back(comparison_json("checkpoint", c, compare(b, vb, a, va, boot_), b, a, vb.size(), va.size()));
    }
    const auto final_values = [&](const Group& g) {
      std::vector<double> v;
      for (const RunData* r : g.started()) {
        double m = 0.0;
        window_mean(r->log.reward, horizon_, w, m);
        v.push_back(m);
      }
      return v;
    };
    const std::vector<double> fb = final_values(*gb), fa = final_values(*ga);
    if (!fb.empty() && !fa.empty()) {
      out.push_back(comparison_json("final", std::nullopt, compare(b, fb, a, fa, boot_), b, a, fb.size(), fa.size()));
    }
    // The differences of sections 3, 3b and 3c: where = "threshold_target_episodes", "..._env_steps", "..._updates".
    if (exp_.report.has_threshold && horizon_ >= w) {
      for (const char* axis : {"target_episodes", "env_steps", "updates"}) {
        const AxisTimes tb = threshold_times(*gb, axis), ta = threshold_times(*ga, axis);
        if (tb.horizon <= 0 || tb.values.empty() || ta.values.empty()) continue;
        out.push_back(comparison_json(std::string("threshold_") + axis, std::nullopt,
                                      compare(b, tb.values, a, ta.values, boot_), b, a, tb.values.size(),
                                      ta.values.size()));
      }
    }
  }
  // Sections 6 and 5: the solved fraction (0/1 per seed) and the per-run mean PCA distance.
  if (exp_.report.has_solve_threshold) {
    LabelledValues solved;
    for (const Group& g : groups_) {
      std::vector<double> v;
      for (const Crossing& c : solve_crossings(g)) v.push_back(c.reached ? 1.0 : 0.0);
      solved.emplace_back(g.label, std::move(v));
    }
    for (auto& c : labelled_comparisons("solved", solved)) out.push_back(std::move(c));
  }
  for (auto& c : labelled_comparisons("exploration", exploration_values_)) out.push_back(std::move(c));
  return out;
}

nlohmann::json Reporter::labelled_comparisons(const std::string& where, const LabelledValues& values) const {
  nlohmann::json out = nlohmann::json::array();
  for_each_pair(
      values, pairs_,
      [&](const std::string& b, const std::vector<double>& vb, const std::string& a, const std::vector<double>& va) {
        out.push_back(comparison_json(where, std::nullopt, compare(b, vb, a, va, boot_), b, a, vb.size(), va.size()));
        // The solved fraction's exact test: the permutation p cannot go below its resolution
        // (p_permutation_min), where 10 of 10 against 0 of 10 has p = 2 / C(20, 10).
        if (where == "solved" && !va.empty() && !vb.empty()) {
          const auto ones = [](const std::vector<double>& v) {
            return static_cast<std::int64_t>(std::count(v.begin(), v.end(), 1.0));
          };
          out.back()["p_fisher"] = fisher_exact_two_sided(ones(va), static_cast<std::int64_t>(va.size()), ones(vb),
                                                          static_cast<std::int64_t>(vb.size()));
        }
      });
  return out;
}

std::vector<Crossing> Reporter::solve_crossings(const Group& g) const {
  std::vector<Crossing> out;
  for (const RunData* r : g.started()) {
    out.push_back(first_crossing(r->log.reward, exp_.report.solve_window, exp_.report.solve_threshold, horizon_));
  }
  return out;
}

nlohmann::json Reporter::report_data() const {
  nlohmann::json j{{"schema", "msp-report-data/1"}, {"experiment", exp_.name}, {"env", exp_.runs.front().config.env}};
  j["report"] = {{"window", exp_.report.window},
                 {"checkpoints", checkpoints()},
                 {"resamples", opt_.resamples},
                 {"seed", opt_.seed},
                 {"finished_only", opt_.finished_only}};
  if (exp_.report.has_threshold) j["report"]["threshold"] = exp_.report.threshold;
  if (exp_.report.has_solve_threshold) {
    j["report"]["solve_threshold"] = exp_.report.solve_threshold;
    j["report"]["solve_window"] = exp_.report.solve_window;
  }
  j["horizon"] = horizon_;
  j["step_horizon"] = common_horizon(env_steps_axis);
  j["update_horizon"] = common_horizon(updates_axis);
  j["runs"] = nlohmann::json::array();
  std::vector<std::uint64_t> seeds;
  for (const RunData& r : runs_) {
    j["runs"].push_back(run_data(r));
    if (std::find(seeds.begin(), seeds.end(), r.run->seed) == seeds.end()) seeds.push_back(r.run->seed);
  }
  std::sort(seeds.begin(), seeds.end());
  j["seeds"] = seeds;
  j["labels"] = nlohmann::json::object();
  for (const Group& g : groups_) j["labels"][g.label] = label_data(g);
  j["comparisons"] = comparisons_data();
  j["exploration"] = exploration_data_;
  j["paper"] = paper_data();
  return j;
}

}  // namespace

ReportSummary write_report(const ReportOptions& options) {
  // Two reports of one folder at once take turns (gnuplot writes each figure
  // under its own name); every file is written through its own temporary.
  std::optional<io::FileLock> lock;
  if (fs::exists(options.dir / "experiment.toml")) lock.emplace(options.dir / ".report.lock", true);
  Reporter r(options);
  return r.run();
}

}  // namespace reports
