#include "bin/report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/core.h>

#include "bin/experiment.h"
#include "bin/plot.h"
#include "bin/report_data.h"
#include "envs/registry.h"
#include "selfplay/analysis.h"

namespace msp_cli {

namespace fs = std::filesystem;
namespace sp = selfplay;

namespace {

// ---------------------------------------------------------------------------
// The paper's numbers, from the report the paper's code came with
// (docs/reference-code.md, "The paper's results"; "Exploration analysis" for
// the exploration distances).
// ---------------------------------------------------------------------------

struct PaperTable {
  std::string env;
  std::vector<std::int64_t> checkpoints;
  std::vector<std::pair<std::string, std::vector<double>>> rows;  // setting -> value per checkpoint
  int seeds;  // docs/selfplay.md, What is logged
};

const PaperTable* paper_table(const std::string& name) {
  static const PaperTable mazebase{"Mazebase",
                                   {100000, 200000, 300000},
                                   {{"no-selfplay", {-4.71, -4.18, -3.15}},
                                    {"selfplay", {-4.65, -4.10, -3.08}},
                                    {"memory", {-4.54, -3.65, -2.74}}},
                                   5};
  static const PaperTable acrobot{"Acrobot",
                                  {5000, 10000, 20000, 30000},
                                  {{"no-selfplay", {-998.6, -995.3, -1000.0, -994.5}},
                                   {"selfplay", {-999.9, -1000.0, -1000.0, -1000.0}},
                                   {"memory", {-920.9, -997.5, -897.1, -970.0}}},
                                  3};
  if (name == "mazebase") return &mazebase;
  if (name == "acrobot") return &acrobot;
  return nullptr;
}

/// The paper's mean start-to-end PCA distance on Acrobot (report §5.1).
std::optional<double> paper_distance(sp::Setting s) {
  if (s == sp::Setting::SelfPlay) return 0.0192;
  if (s == sp::Setting::Memory) return 0.1079;
  return std::nullopt;
}

// ---------------------------------------------------------------------------
// Formatting
// ---------------------------------------------------------------------------

struct Format {
  int reward_decimals = 3;

  std::string reward(double v) const { return fmt::format("{:.{}f}", v, reward_decimals); }
  std::string reward_ms(const sp::MeanStd& m, std::size_t of) const {
    std::string s = m.n > 1 ? fmt::format("{} ± {}", reward(m.mean), reward(m.std)) : reward(m.mean);
    if (m.n < of) s += fmt::format(" ({}/{} seeds)", m.n, of);
    else if (m.n == 1) s += " (1 seed)";
    return s;
  }
  std::string reward_ci(const sp::Interval& ci) const { return fmt::format("[{}, {}]", reward(ci.lo), reward(ci.hi)); }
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
  if (n >= 1000000 && n % 100000 == 0) return n % 1000000 == 0 ? fmt::format("{}M", n / 1000000) : fmt::format("{:.1f}M", n / 1e6);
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
  RunLog log;
  Exploration exploration;
  std::int64_t n() const { return static_cast<std::int64_t>(log.reward.size()); }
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
  static const char* kDark2[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666"};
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
  sp::Interval diff;
  std::optional<sp::WelchResult> welch;
  sp::PermutationResult perm;
};

/// stat(b) - stat(a): bootstrap CI, Welch (when both have >= 2 seeds), permutation test.
Comparison compare(const std::string& b_label, const std::vector<double>& b, const std::string& a_label,
                   const std::vector<double>& a, const sp::BootstrapOptions& boot) {
  Comparison c;
  c.label = b_label + " − " + a_label;
  c.diff = sp::bootstrap_difference_ci(b, a, sp::Statistic::Mean, boot);
  if (a.size() >= 2 && b.size() >= 2) c.welch = sp::welch_t_test(b, a);
  c.perm = sp::permutation_test(b, a, sp::PermutationOptions().seed(boot.seed()));
  return c;
}

std::vector<std::string> comparison_row(const Comparison& c, const std::function<std::string(double)>& num) {
  std::vector<std::string> row{c.label, num(c.diff.estimate), fmt::format("[{}, {}]", num(c.diff.lo), num(c.diff.hi))};
  if (c.welch) {
    row.push_back(std::isinf(c.welch->t) ? (c.welch->t > 0 ? "+inf" : "-inf") : fmt::format("{:.2f}", c.welch->t));
    row.push_back(fmt::format("{:.1f}", c.welch->df));
    row.push_back(fmt_p(c.welch->p));
  } else {
    row.insert(row.end(), {"n/a", "n/a", "n/a"});
  }
  row.push_back(fmt_p(c.perm.p) + (c.perm.exact ? fmt::format(" (min {})", fmt_p(c.perm.min_p)) : " (MC)"));
  return row;
}

const std::vector<std::string> kComparisonHeader{"comparison", "difference of means", "95% CI (bootstrap)",
                                                 "Welch t", "df", "p (Welch)", "p (permutation)"};

/// Every pair (later setting − earlier setting) of the groups that have values.
std::string comparison_table(const std::vector<std::pair<std::string, std::vector<double>>>& values,
                             const sp::BootstrapOptions& boot, const std::function<std::string(double)>& num) {
  std::vector<std::vector<std::string>> rows;
  for (std::size_t j = 0; j < values.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      if (values[i].second.empty() || values[j].second.empty()) continue;
      rows.push_back(comparison_row(compare(values[j].first, values[j].second, values[i].first, values[i].second, boot), num));
    }
  }
  if (rows.empty()) return "";
  return md_table(kComparisonHeader, "lrrrrrr", rows);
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

void write_text(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw ReportInputError("cannot write " + tmp.string());
  }
  fs::rename(tmp, p);
}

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
// The report
// ---------------------------------------------------------------------------

class Reporter {
 public:
  explicit Reporter(const ReportOptions& o) : opt_(o) {}

  ReportSummary run();

 private:
  void load();
  void section_runs(std::string& md);
  void section_checkpoints(std::string& md);
  void section_curves(std::string& md);
  void section_threshold(std::string& md);
  void section_final(std::string& md);
  void section_exploration(std::string& md);
  std::string figure_markdown(const Figure& f) const;

  ReportOptions opt_;
  Experiment exp_;
  std::vector<RunData> runs_;
  std::vector<Group> groups_;
  Format fmt_;
  std::int64_t horizon_ = 0;  ///< the fewest target episodes any started run has reached
  std::vector<Figure> figures_;
  sp::BootstrapOptions boot_;
  std::vector<std::string> warnings_;
};

void Reporter::load() {
  exp_ = load_experiment_dir(opt_.dir);
  runs_.resize(exp_.runs.size());
  for (std::size_t i = 0; i < exp_.runs.size(); ++i) {
    RunData& r = runs_[i];
    r.run = &exp_.runs[i];
    const fs::path dir = opt_.dir / r.run->dir;
    r.finished = fs::exists(dir / "summary.json");
    r.log = read_run_log(dir / "log.jsonl", !r.finished);
    if (r.run->config.selfplay_enabled()) r.exploration = read_exploration(dir / "exploration.jsonl");
    if (r.finished && r.n() != r.run->config.target_episodes) {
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
    sp::window_mean(r.log.reward, r.n(), exp_.report.window, m);
    scale = std::max(scale, std::fabs(m));
  }
  if (horizon_ < 0) {
    throw ReportInputError("report: no run in " + opt_.dir.string() +
                           " has finished a target episode yet (every log.jsonl is missing or has no \"target\" line); "
                           "start or resume the experiment with `msp experiment`");
  }
  fmt_.reward_decimals = decimals_for(scale);
  boot_ = sp::BootstrapOptions().resamples(opt_.resamples).seed(opt_.seed);
}

void Reporter::section_runs(std::string& md) {
  md += "## Runs\n\n";
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> unfinished;
  for (const RunData& r : runs_) {
    const std::int64_t total = r.run->config.target_episodes;
    std::string status;
    if (r.finished) {
      status = "finished";
    } else if (!r.log.exists) {
      status = "not started";
      unfinished.push_back(r.run->name + " (not started)");
    } else {
      status = fmt::format("incomplete ({:.0f}%)", 100.0 * static_cast<double>(r.n()) / static_cast<double>(total));
      unfinished.push_back(fmt::format("{} ({} of {} target episodes)", r.run->name, r.n(), total));
    }
    double last = 0.0;
    const bool has_last = sp::window_mean(r.log.reward, r.n(), exp_.report.window, last);
    rows.push_back({r.run->name, status, fmt::format("{} / {}", r.n(), total), std::to_string(r.log.selfplay_episodes),
                    std::to_string(r.log.last_env_steps), has_last ? fmt_.reward(last) : "n/a"});
  }
  md += md_table({"run", "status", "target episodes", "self-play episodes", "env steps", "last-window mean"}, "llrrrr",
                 rows);
  md += "\n";
  if (unfinished.empty()) {
    md += fmt::format("All {} runs finished.\n\n", runs_.size());
  } else {
    md += fmt::format("**Incomplete experiment: {} of {} runs have not finished:** ", unfinished.size(), runs_.size());
    for (std::size_t i = 0; i < unfinished.size(); ++i) md += (i ? ", " : "") + unfinished[i];
    md += ". Every table uses what each run has logged so far; a value a run has not reached is n/a. "
          "Resume with `msp experiment` on the same file and folder, then run `msp report` again.\n\n";
  }
  for (const RunData& r : runs_) {
    if (r.log.partial_tail) {
      md += fmt::format("- {}: the last line of log.jsonl is still being written and was skipped.\n", r.run->name);
    }
  }
  for (const auto& w : warnings_) md += "- Warning: " + w + "\n";
  if (!warnings_.empty() || std::any_of(runs_.begin(), runs_.end(), [](const RunData& r) { return r.log.partial_tail; })) {
    md += "\n";
  }
  md += fmt::format(
      "*How to read this:* one row per run (setting × seed). \"last-window mean\" is the mean target reward over "
      "the last k = {} target episodes the run has logged. \"env steps\" counts every environment step, self-play "
      "included. The comparisons in sections 3 and 4 use the first H = {} target episodes of every run (the fewest "
      "any started run has reached{}), so every setting is judged on the same target-episode budget.\n\n",
      exp_.report.window, horizon_, unfinished.empty() ? "; every run's full length" : "");
}

void Reporter::section_checkpoints(std::string& md) {
  const std::int64_t w = exp_.report.window;
  std::vector<std::int64_t> cps = exp_.report.checkpoints;
  bool defaulted = false;
  if (cps.empty()) {
    std::int64_t t = 0;
    for (const RunData& r : runs_) t = std::max(t, r.run->config.target_episodes);
    std::set<std::int64_t> s;
    for (int q = 1; q <= 4; ++q) s.insert(std::max<std::int64_t>(1, t * q / 4));
    cps.assign(s.begin(), s.end());
    defaulted = true;
  }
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
        if (sp::window_mean(r->log.reward, c, w, v)) vals.push_back(v);
      }
      row.push_back(vals.empty() ? "n/a" : fmt_.reward_ms(sp::mean_std(vals), g.runs.size()));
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

  if (const PaperTable* p = paper_table(exp_.report.paper)) {
    md += fmt::format("### The paper's numbers ({}; its own checkpoints)\n\n", p->env);
    std::vector<std::string> ph{"setting"};
    for (std::int64_t c : p->checkpoints) ph.push_back(short_count(c));
    std::vector<std::vector<std::string>> prs;
    const int pd = p->env == "Acrobot" ? 1 : 2;  // as printed in the paper
    for (const auto& [label, vals] : p->rows) {
      std::vector<std::string> row{label};
      for (double v : vals) row.push_back(fmt::format("{:.{}f}", v, pd));
      prs.push_back(std::move(row));
    }
    md += md_table(ph, std::string("l") + std::string(p->checkpoints.size(), 'r'), prs);
    md += fmt::format(
        "\nAs reported by Sodhani & Pahuja (2018), \"Memory Augmented Self-Play\" (the report that came with the "
        "paper's code; docs/reference-code.md, The paper's results): average target reward after that many "
        "target episodes, {} seeds per setting (docs/selfplay.md, What is logged); the averaging window is not "
        "stated. These are the paper's "
        "checkpoints, not ours: the two tables are shown side by side, not aligned cell by cell",
        p->seeds);
    bool same = cps == p->checkpoints;
    md += same ? ". Here our checkpoints happen to be the paper's, so the columns do correspond.\n\n"
               : ". Where our budget is smaller, compare the ordering of the settings and the trend, not the values.\n\n";
  }
  md += fmt::format(
      "*How to read this:* each cell averages the target reward over a window of k = {} target episodes ending at "
      "the column's checkpoint (x-axis: target episodes only; self-play episodes are not counted, as in the paper), "
      "then gives the mean and the sample standard deviation (n − 1) of those per-seed values. \"n/a\" means no seed "
      "of the setting has reached the checkpoint (nothing is extrapolated); \"(2/3 seeds)\" means only some have. "
      "Higher is better.\n\n",
      w);
}

void Reporter::section_curves(std::string& md) {
  const std::int64_t w = exp_.report.window;
  md += "## 2. Reward curves\n\n";
  DataFile ep_data, st_data;
  std::string ep_plot, st_plot;
  std::vector<std::string> notes;
  constexpr int kGrid = 500;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    std::vector<const RunData*> usable;
    for (const RunData* r : g.runs) {
      if (r->n() >= w) usable.push_back(r);
    }
    if (usable.empty()) {
      notes.push_back(fmt::format("{}: no run has a full window of {} target episodes yet; not drawn.", g.label, w));
      continue;
    }
    if (usable.size() < g.runs.size()) {
      notes.push_back(fmt::format("{}: {} of {} seeds have a full window and are drawn.", g.label, usable.size(),
                                  g.runs.size()));
    }
    std::vector<std::vector<double>> rm;
    std::int64_t shortest = usable.front()->n(), longest = 0;
    for (const RunData* r : usable) {
      rm.push_back(sp::running_mean(r->log.reward, w));
      shortest = std::min(shortest, r->n());
      longest = std::max(longest, r->n());
    }
    if (shortest < longest) {
      notes.push_back(fmt::format("{}: seeds differ in length; the curve is cut to the shortest ({} target episodes).",
                                  g.label, shortest));
    }
    // x = target episodes: every seed has every point up to the shortest.
    const std::int64_t span = shortest - w + 1;
    const std::int64_t stride = std::max<std::int64_t>(1, (span + 999) / 1000);
    std::string body = "# target_episodes mean std seeds\n";
    for (std::int64_t i = w;; i += stride) {
      if (i > shortest) i = shortest;
      std::vector<double> v;
      for (const auto& c : rm) v.push_back(c[static_cast<std::size_t>(i - 1)]);
      const sp::MeanStd ms = sp::mean_std(v);
      body += fmt::format("{} {:.10g} {:.10g} {}\n", i, ms.mean, ms.std, ms.n);
      if (i == shortest) break;
    }
    const int b = ep_data.add_block(g.label, body);
    const std::string title = fmt::format("{} ({} seed{})", g.label, usable.size(), usable.size() == 1 ? "" : "s");
    ep_plot += fmt::format("{}'reward_episodes.dat' index {} using 1:($2-$3):($2+$3) with filledcurves lc rgb '{}' notitle, \\\n"
                           "     '' index {} using 1:2 with lines lw 2 lc rgb '{}' title {}",
                           ep_plot.empty() ? "plot " : ", \\\n     ", b, colour(gi), b, colour(gi), gp_quote(title));

    // x = all environment steps: interpolate every seed onto one grid over
    // the range all seeds cover.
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
      notes.push_back(fmt::format("{}: the seeds' environment-step ranges do not overlap; not drawn against env steps.",
                                  g.label));
      continue;
    }
    std::vector<double> grid(kGrid);
    for (int i = 0; i < kGrid; ++i) grid[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (kGrid - 1);
    std::vector<std::vector<double>> at;
    for (std::size_t s = 0; s < usable.size(); ++s) at.push_back(sp::interpolate_linear(xs[s], ys[s], grid));
    std::string sbody = "# env_steps mean std seeds\n";
    for (int i = 0; i < kGrid; ++i) {
      std::vector<double> v;
      for (const auto& a : at) v.push_back(a[static_cast<std::size_t>(i)]);
      const sp::MeanStd ms = sp::mean_std(v);
      sbody += fmt::format("{:.10g} {:.10g} {:.10g} {}\n", grid[static_cast<std::size_t>(i)], ms.mean, ms.std, ms.n);
    }
    const int sb = st_data.add_block(g.label, sbody);
    st_plot += fmt::format("{}'reward_env_steps.dat' index {} using 1:($2-$3):($2+$3) with filledcurves lc rgb '{}' notitle, \\\n"
                           "     '' index {} using 1:2 with lines lw 2 lc rgb '{}' title {}",
                           st_plot.empty() ? "plot " : ", \\\n     ", sb, colour(gi), sb, colour(gi), gp_quote(title));
  }
  const std::string common =
      "set key bottom right\nset grid\nset style fill transparent solid 0.2 noborder\nset ylabel 'target reward (running mean)'\n";
  std::string links;
  if (ep_data.blocks > 0) {
    Figure f;
    f.name = "reward_episodes";
    f.caption = "target reward against target episodes";
    f.about = fmt::format("{}: running mean (k = {}) of the target reward against target episodes; line = mean over "
                          "seeds, band = +-1 standard deviation.",
                          exp_.name, w);
    f.setup = common + "set xlabel 'target episodes'\nset title " +
              gp_quote(fmt::format("{}: target reward, running mean over {} episodes (mean ± std over seeds)", exp_.name, w)) +
              "\n";
    f.plot = ep_plot;
    f.data = ep_data.text;
    links += figure_markdown(f);
    figures_.push_back(std::move(f));
  }
  if (st_data.blocks > 0) {
    Figure f;
    f.name = "reward_env_steps";
    f.caption = "target reward against all environment steps";
    f.about = fmt::format("{}: running mean (k = {}) of the target reward against all environment steps (self-play "
                          "included); each seed interpolated linearly onto a common {}-point grid.",
                          exp_.name, w, kGrid);
    f.setup = common + "set xlabel 'environment steps (self-play included)'\nset format x '%.1s%c'\nset title " +
              gp_quote(fmt::format("{}: target reward against all environment steps (mean ± std over seeds)", exp_.name)) +
              "\n";
    f.plot = st_plot;
    f.data = st_data.text;
    links += figure_markdown(f);
    figures_.push_back(std::move(f));
  }
  md += links.empty() ? "No curve could be drawn.\n\n" : links;
  for (const auto& n : notes) md += "- " + n + "\n";
  if (!notes.empty()) md += "\n";
  md += fmt::format(
      "*How to read this:* each line is the running mean of the target reward over the last k = {} target "
      "episodes, averaged over seeds; the band is ± one standard deviation over seeds. A curve starts at the first "
      "full window (episode k). In the first figure the x-axis counts target episodes only (the paper's axis). In the "
      "second it counts every environment step, self-play included, so the price of self-play in interaction is "
      "visible: each seed's curve is interpolated linearly onto {} evenly spaced step counts spanning the range every "
      "seed of the setting covers (never extrapolated), and the mean and standard deviation are taken at each.\n\n",
      w, kGrid);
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
    md += fmt::format("Not computed: the common horizon H = {} target episodes is shorter than one window (k = {}).\n\n",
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
    std::vector<double> v;
    std::vector<std::string> per_seed;
    int reached = 0;
    std::vector<double> steps_at;
    for (const RunData* r : g.started()) {
      const sp::Crossing c = sp::first_crossing(r->log.reward, w, thr, horizon_);
      v.push_back(static_cast<double>(c.episode));
      if (c.reached) {
        ++reached;
        per_seed.push_back(std::to_string(c.episode));
        steps_at.push_back(static_cast<double>(r->log.env_steps[static_cast<std::size_t>(c.episode - 1)]));
      } else {
        per_seed.push_back(">" + std::to_string(c.episode));
      }
    }
    values.emplace_back(g.label, v);
    if (v.empty()) {
      rows.push_back({g.label, "0 / 0", "0", "n/a", "n/a", "n/a", "n/a"});
      continue;
    }
    const sp::MeanStd ms = sp::mean_std(v);
    const sp::Interval ci = sp::bootstrap_ci(v, sp::Statistic::Mean, boot_);
    std::string seeds;
    for (std::size_t i = 0; i < per_seed.size(); ++i) seeds += (i ? ", " : "") + per_seed[i];
    rows.push_back({g.label, fmt::format("{} / {}", reached, v.size()), std::to_string(v.size() - static_cast<std::size_t>(reached)),
                    ms.n > 1 ? fmt::format("{} ± {}", fmt_episodes(ms.mean), fmt_episodes(ms.std)) : fmt_episodes(ms.mean),
                    fmt::format("[{}, {}]", fmt_episodes(ci.lo), fmt_episodes(ci.hi)), seeds,
                    steps_at.empty() ? "n/a" : fmt::format("{:.0f}", sp::mean_std(steps_at).mean)});
  }
  md += fmt::format("Threshold {} (report.threshold), window k = {}, horizon H = {} target episodes.\n\n",
                    fmt_.reward(thr), w, horizon_);
  md += md_table({"setting", "reached by H", "censored", "restricted mean episodes ± std", "95% CI (bootstrap)",
                  "per seed", "env steps at crossing (mean of reached)"},
                 "lrrrrlr", rows);
  md += "\n";
  const std::string cmp = comparison_table(values, boot_, fmt_episodes);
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
      "(0.1 for 3 vs 3 seeds), so with few seeds read the interval, not a p < 0.05 verdict.\n\n",
      w, fmt_.reward(thr), horizon_, opt_.resamples);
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
      sp::window_mean(r->log.reward, horizon_, w, m);
      v.push_back(m);
      per_seed += (per_seed.empty() ? "" : ", ") + fmt_.reward(m);
    }
    values.emplace_back(g.label, v);
    if (v.empty()) {
      rows.push_back({g.label, "0", "n/a", "n/a", "n/a", "n/a"});
      continue;
    }
    const sp::MeanStd ms = sp::mean_std(v);
    const sp::Interval ci = sp::bootstrap_ci(v, sp::Statistic::Mean, boot_);
    rows.push_back({g.label, std::to_string(v.size()), fmt_.reward_ms(ms, v.size()), fmt_.reward_ci(ci),
                    fmt_.reward(sp::interquartile_mean(v)), per_seed});
  }
  md += fmt::format("Mean target reward over target episodes {}..{} (the last window before the horizon H = {}).\n\n",
                    std::max<std::int64_t>(1, horizon_ - w + 1), horizon_, horizon_);
  md += md_table({"setting", "seeds", "mean ± std", "95% CI (bootstrap)", "IQM", "per seed"}, "lrrrrl", rows);
  md += "\n";
  const std::string cmp = comparison_table(values, boot_, [this](double v) { return fmt_.reward(v); });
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
  struct ExRun {
    const RunData* run;
    std::size_t group;
  };
  std::vector<ExRun> ex;
  std::vector<std::string> skipped;
  bool sparse = false, kind_known = false;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    const Group& g = groups_[gi];
    if (g.setting == sp::Setting::NoSelfPlay) continue;
    for (const RunData* r : g.runs) {
      if (!r->exploration.exists) {
        skipped.push_back(r->run->name + " (no exploration.jsonl: it is written when a run finishes)");
        continue;
      }
      if (r->exploration.pairs.empty()) {
        skipped.push_back(r->run->name + " (exploration.jsonl is empty)");
        continue;
      }
      if (kind_known && r->exploration.sparse != sparse) {
        throw ReportInputError("report: " + (opt_.dir / r->run->dir / "exploration.jsonl").string() +
                               " mixes sparse and dense observations with other runs of the experiment");
      }
      sparse = r->exploration.sparse;
      kind_known = true;
      ex.push_back({r, gi});
    }
  }
  if (ex.empty()) {
    md += "Not computed: no self-play or memory run has exploration data yet.\n";
    for (const auto& s : skipped) md += "- " + s + "\n";
    md += "\n";
    return;
  }
  // Every start and end observation of every run, for one joint PCA.
  sp::Pca pca;
  std::size_t points = 0;
  if (sparse) {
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
    points = rows.size();
    pca = sp::fit_pca_sparse(rows, dim, 2);
  } else {
    const std::size_t dim = ex.front().run->exploration.pairs.front().start.size();
    for (const ExRun& e : ex) points += 2 * e.run->exploration.pairs.size();
    if (dim < 2) {
      md += "Not computed: the observations have a single dimension.\n\n";
      return;
    }
    Eigen::MatrixXd x(static_cast<Eigen::Index>(points), static_cast<Eigen::Index>(dim));
    Eigen::Index row = 0;
    for (const ExRun& e : ex) {
      for (const auto& p : e.run->exploration.pairs) {
        if (p.start.size() != dim) {
          throw ReportInputError("report: " + (opt_.dir / e.run->run->dir / "exploration.jsonl").string() + " has " +
                                 std::to_string(p.start.size()) + "-value observations where other runs have " +
                                 std::to_string(dim));
        }
        x.row(row++) = Eigen::Map<const Eigen::VectorXd>(p.start.data(), static_cast<Eigen::Index>(dim)).transpose();
        x.row(row++) = Eigen::Map<const Eigen::VectorXd>(p.end.data(), static_cast<Eigen::Index>(dim)).transpose();
      }
    }
    pca = sp::fit_pca(x, 2);
  }
  const auto project = [&](const ExplorationPair& p, bool end) -> Eigen::VectorXd {
    if (sparse) return pca.project_indices(end ? p.end_ones : p.start_ones);
    const auto& v = end ? p.end : p.start;
    return pca.project(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  const auto raw_distance = [&](const ExplorationPair& p) {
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
  };

  std::vector<std::vector<double>> pca_d(groups_.size()), raw_d(groups_.size());
  std::vector<std::size_t> pairs_in(groups_.size(), 0);
  std::vector<std::vector<const ExplorationPair*>> seg(groups_.size());
  for (const ExRun& e : ex) {
    long double sp_sum = 0, raw_sum = 0;
    for (const auto& p : e.run->exploration.pairs) {
      sp_sum += (project(p, true) - project(p, false)).norm();
      raw_sum += raw_distance(p);
      seg[e.group].push_back(&p);
    }
    const auto n = static_cast<long double>(e.run->exploration.pairs.size());
    pca_d[e.group].push_back(static_cast<double>(sp_sum / n));
    raw_d[e.group].push_back(static_cast<double>(raw_sum / n));
    pairs_in[e.group] += e.run->exploration.pairs.size();
  }

  const bool paper = exp_.report.paper == "acrobot";
  std::vector<std::string> header{"setting", "runs", "pairs", "mean PCA distance ± std", "95% CI (bootstrap)",
                                  "mean raw distance ± std"};
  if (paper) header.push_back("paper (Acrobot)");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::vector<double>>> values;
  DataFile data;
  std::string plot;
  constexpr std::size_t kMaxSegments = 1000;
  // Distances are shown with 4 significant digits of the largest mean.
  double largest_pca = 0.0, largest_raw = 0.0;
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (pca_d[gi].empty()) continue;
    largest_pca = std::max(largest_pca, std::fabs(sp::mean_std(pca_d[gi]).mean));
    largest_raw = std::max(largest_raw, std::fabs(sp::mean_std(raw_d[gi]).mean));
  }
  const int dp = significant_decimals(largest_pca), dr = significant_decimals(largest_raw);
  const auto fmt_dist = [dp](double v) { return fixed(v, dp); };
  for (std::size_t gi = 0; gi < groups_.size(); ++gi) {
    if (pca_d[gi].empty()) continue;
    const Group& g = groups_[gi];
    const sp::MeanStd a = sp::mean_std(pca_d[gi]), b = sp::mean_std(raw_d[gi]);
    const sp::Interval ci = sp::bootstrap_ci(pca_d[gi], sp::Statistic::Mean, boot_);
    const auto ms = [](const sp::MeanStd& m, int d) {
      return m.n > 1 ? fmt::format("{} ± {}", fixed(m.mean, d), fixed(m.std, d)) : fixed(m.mean, d) + " (1 run)";
    };
    std::vector<std::string> row{g.label, std::to_string(pca_d[gi].size()), std::to_string(pairs_in[gi]), ms(a, dp),
                                 fmt::format("[{}, {}]", fmt_dist(ci.lo), fmt_dist(ci.hi)), ms(b, dr)};
    if (paper) {
      const auto pd = paper_distance(g.setting);
      row.push_back(pd ? fmt::format("{:.4f}", *pd) : "n/a");
    }
    rows.push_back(std::move(row));
    values.emplace_back(g.label, pca_d[gi]);
    // The segment plot: at most kMaxSegments pairs per setting, evenly spaced.
    const auto& all = seg[gi];
    const std::size_t stride = (all.size() + kMaxSegments - 1) / kMaxSegments;
    std::string body = "# start_pc1 start_pc2 delta_pc1 delta_pc2\n";
    std::size_t drawn = 0;
    for (std::size_t i = 0; i < all.size(); i += std::max<std::size_t>(1, stride)) {
      const Eigen::VectorXd s = project(*all[i], false), e = project(*all[i], true);
      body += fmt::format("{:.8g} {:.8g} {:.8g} {:.8g}\n", s(0), s(1), e(0) - s(0), e(1) - s(1));
      ++drawn;
    }
    const int blk = data.add_block(g.label, body);
    // Semi-transparent ('#AARRGGBB'), so settings that share start states stay visible.
    plot += fmt::format("{}'exploration_pca.dat' index {} using 1:2:3:4 with vectors nohead lw 1.5 lc rgb '#60{}' title {}, \\\n"
                        "     '' index {} using 1:2 with points pt 7 ps 0.4 lc rgb '#60{}' notitle",
                        plot.empty() ? "plot " : ", \\\n     ", blk, std::string(colour(gi)).substr(1),
                        gp_quote(fmt::format("{} ({} of {} pairs)", g.label, drawn, all.size())), blk, std::string(colour(gi)).substr(1));
  }
  md += fmt::format(
      "One PCA, fitted jointly over the {} start and end observations of {} run{} ({} observations), projects "
      "every state to 2-D; PC1 and PC2 explain {:.1f}% and {:.1f}% of their variance{}.\n\n",
      points, ex.size(), ex.size() == 1 ? "" : "s",
      sparse ? fmt::format("sparse 0/1 {}-wide", pca.mean.size()) : fmt::format("dense {}-D", pca.mean.size()),
      100.0 * pca.explained(0), 100.0 * pca.explained(1), pca.converged ? "" : " (the iterative PCA hit its iteration cap; components approximate)");
  md += md_table(header, paper ? "lrrrrrr" : "lrrrrr", rows);
  md += "\n";
  const std::string cmp = comparison_table(values, boot_, fmt_dist);
  if (!cmp.empty()) md += "Differences of the per-run mean PCA distance:\n\n" + cmp + "\n";
  for (const auto& s : skipped) md += "- Not included: " + s + "\n";
  if (!skipped.empty()) md += "\n";
  Figure f;
  f.name = "exploration_pca";
  f.caption = "Alice's start-to-end segments in the joint PCA plane";
  f.about = exp_.name + ": Alice's (s0, sT) pairs projected by one joint 2-D PCA; a segment from start (dot) to end per pair.";
  f.setup = "set key below\nset grid\nset size ratio -1\nset xlabel 'PC1'\nset ylabel 'PC2'\nset title " +
            gp_quote(exp_.name + ": Alice's start -> end states (joint PCA)") + "\n";
  f.plot = plot;
  f.data = data.text;
  md += figure_markdown(f);
  figures_.push_back(std::move(f));
  md += std::string(
      "*How to read this:* docs/selfplay.md, Exploration analysis (the paper's §5.1). "
      "Every (s0, sT) pair Alice produced (exploration.jsonl: a "
      "uniform reservoir sample over the whole run) is projected with one PCA fitted jointly over the start and end "
      "observations of all self-play and memory runs (centred covariance, top two eigenvectors), so distances of "
      "different settings are in the same units. Per run we average the Euclidean start-to-end distance in that "
      "plane, then give the mean ± std over seeds. Larger means Alice proposes goals farther from where she started. "
      "\"raw distance\" is the same in the original observation space (for 0/1 observations: the square root of the "
      "number of differing entries), which does not depend on the PCA. ") +
        (sparse ? "The observations are sparse 0/1 vectors (MazeBase); the PCA treats them as such (Note [sparse PCA] "
                  "in selfplay/analysis.cpp), and the paper reports no MazeBase distances. "
                : "") +
        (paper ? "The paper's numbers (0.0192 without memory, 0.1079 with LSTM memory) come from an unspecified PCA "
                 "(which state vector, which runs and episodes are not stated; docs/reference-code.md, Exploration "
                 "analysis), so compare the ratio between settings rather than the values."
               : "") +
        "\n\n";
}

std::string Reporter::figure_markdown(const Figure& f) const {
  if (!opt_.figures) {
    return fmt::format("Figure ({}): not drawn (`--no-figures`); data [figures/{}.dat](figures/{}.dat), script "
                       "[figures/{}.gp](figures/{}.gp) (run `gnuplot {}.gp` in figures/).\n\n",
                       f.caption, f.name, f.name, f.name, f.name, f.name);
  }
  return fmt::format("![{}](figures/{}.png)\n\n[SVG](figures/{}.svg) · [data](figures/{}.dat) · [gnuplot script](figures/{}.gp)\n\n",
                     f.caption, f.name, f.name, f.name, f.name);
}

ReportSummary Reporter::run() {
  load();
  std::string md;
  md += "# Report: " + exp_.name + "\n\n";
  {
    std::vector<std::string> settings;
    for (const Group& g : groups_) settings.push_back(g.label);
    std::set<std::uint64_t> seeds;
    for (const RunData& r : runs_) seeds.insert(r.run->seed);
    std::string s, sd;
    for (const auto& x : settings) s += (s.empty() ? "" : ", ") + x;
    for (auto x : seeds) sd += (sd.empty() ? "" : ", ") + std::to_string(x);
    md += fmt::format("Experiment `{}` in `{}`: environment `{}`, settings {} × seeds {} ({} runs), window k = {} "
                      "target episodes. Written by `msp report`; run it again to refresh (the output depends only on "
                      "the folder's contents). docs/report.md explains every section.\n\n",
                      exp_.name, opt_.dir.string(), exp_.runs.front().config.env, s, sd, runs_.size(),
                      exp_.report.window);
  }
  section_runs(md);
  section_checkpoints(md);
  section_curves(md);
  section_threshold(md);
  section_final(md);
  section_exploration(md);
  md += fmt::format(
      "## Method\n\n"
      "Statistics follow Agarwal et al., \"Deep Reinforcement Learning at the Edge of the Statistical Precipice\" "
      "(NeurIPS 2021, the rliable library): with a handful of seeds, report interval estimates rather than point "
      "estimates. Intervals are percentile bootstraps over seeds with {} resamples and seed {} (stratified by setting "
      "for differences); tests are Welch's t-test and the exact permutation test of the difference of means. The "
      "standard deviation is the sample one (n − 1). See docs/report.md.\n",
      opt_.resamples, opt_.seed);

  const fs::path figdir = opt_.dir / "figures";
  fs::create_directories(figdir);
  ReportSummary summary;
  summary.runs = static_cast<int>(runs_.size());
  for (const RunData& r : runs_) summary.unfinished_runs += r.finished ? 0 : 1;
  // Remove this command's own figure files from an earlier report, so a
  // figure that is no longer drawn does not linger.
  for (const char* stem : {"reward_episodes", "reward_env_steps", "exploration_pca"}) {
    for (const char* ext : {".png", ".svg", ".dat", ".gp"}) {
      std::error_code ec;
      fs::remove(figdir / (std::string(stem) + ext), ec);
    }
  }
  for (const Figure& f : figures_) write_figure_files(figdir, f);
  std::optional<PlotError> plot_error;
  if (opt_.figures) {
    try {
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
    } catch (const PlotError& e) {
      plot_error = e;
    }
  }
  if (plot_error) {
    // Keep the tables: rewrite the figure references as links to the scripts.
    opt_.figures = false;
    for (const Figure& f : figures_) {
      std::string drawn = fmt::format("![{}](figures/{}.png)\n\n[SVG](figures/{}.svg) · [data](figures/{}.dat) · "
                                      "[gnuplot script](figures/{}.gp)\n\n",
                                      f.caption, f.name, f.name, f.name, f.name);
      const std::string instead = figure_markdown(f);
      const auto pos = md.find(drawn);
      if (pos != std::string::npos) md.replace(pos, drawn.size(), instead);
    }
    md.insert(md.find("\n\n") + 2, "**Figures were not drawn:** " + std::string(plot_error->what()) + "\n\n");
  }
  summary.report = opt_.dir / "report.md";
  write_text(summary.report, md);
  if (plot_error) throw *plot_error;
  return summary;
}

}  // namespace

ReportSummary write_report(const ReportOptions& options) {
  Reporter r(options);
  return r.run();
}

}  // namespace msp_cli
