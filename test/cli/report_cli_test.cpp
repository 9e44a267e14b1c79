// `msp report`: a hand-made experiment folder whose tables are computed by
// hand, the figures it links to, an unfinished experiment, and the errors.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli_util.h"
#include "io/sha256.h"

namespace {

namespace fs = std::filesystem;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  ASSERT_TRUE(out.good()) << p;
}

using msp_cli_test::q;

// Note [the hand-made experiment]
// Two settings x two seeds, 6 target episodes each, window k = 2. Rewards:
//   no-selfplay/seed-1  -3 -2 -2 -1 -1  0    windows ending at 2/4/6: -2.5 -1.5 -0.5
//   no-selfplay/seed-2  -4 -3 -3 -2 -2 -2                             -3.5 -2.5 -2.0
//   selfplay/seed-1     -2 -2 -1 -1  0  0                             -2.0 -1.0  0.0
//   selfplay/seed-2     -3 -2 -2 -1 -1 -1                             -2.5 -1.5 -1.0
// Threshold -1.6: the first full window >= -1.6 ends at episode 4 (ns-1),
// never (ns-2, censored at 6), 3 (sp-1), 4 (sp-2).
// Exploration (acrobot-shaped 6-D observations that differ only in the first
// entry, so the joint PCA's first axis is that entry): selfplay/seed-1 moves
// 1 and 3 (mean 2), selfplay/seed-2 moves 2 and 0 (mean 1).
struct HandRun {
  std::string setting;
  int seed;
  std::vector<double> rewards;
  int steps_per_episode;                         // env_steps grows by this per target episode
  std::vector<std::pair<double, double>> moves;  // (start x0, end x0)
};

const std::vector<HandRun> kRuns{
    {"no-selfplay", 1, {-3, -2, -2, -1, -1, 0}, 10, {}},
    {"no-selfplay", 2, {-4, -3, -3, -2, -2, -2}, 10, {}},
    {"selfplay", 1, {-2, -2, -1, -1, 0, 0}, 12, {{0, 1}, {0, 3}}},
    {"selfplay", 2, {-3, -2, -2, -1, -1, -1}, 12, {{0, 2}, {1, 1}}},
};

std::string number(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

fs::path run_dir(const fs::path& exp, const std::string& setting, int seed) {
  return exp / "runs" / setting / ("seed-" + std::to_string(seed));
}

/// Writes the experiment folder as `msp experiment` lays it out.
void make_experiment(const fs::path& dir) {
  write_file(dir / "experiment.toml",
             "env = \"acrobot\"\n"
             "target_episodes = 6\n"
             "target_max_steps = 20\n"
             "batch_size = 2\n"
             "\n[experiment]\n"
             "name = \"handmade\"\n"
             "settings = [\"no-selfplay\", \"selfplay\"]\n"
             "seeds = [1, 2]\n"
             "\n[report]\n"
             "window = 2\n"
             "checkpoints = [2, 4, 6, 8]\n"
             "threshold = -1.6\n"
             "paper = \"acrobot\"\n");
  std::string manifest = "{\n  \"name\": \"handmade\",\n  \"runs\": [\n";
  for (std::size_t i = 0; i < kRuns.size(); ++i) {
    const HandRun& r = kRuns[i];
    const std::string name = r.setting + "/seed-" + std::to_string(r.seed);
    manifest += "    {\"name\": \"" + name + "\", \"setting\": \"" + r.setting +
                "\", \"seed\": " + std::to_string(r.seed) + ", \"dir\": \"runs/" + name + "\"}" +
                (i + 1 < kRuns.size() ? ",\n" : "\n");
  }
  manifest += "  ]\n}\n";
  write_file(dir / "experiment.json", manifest);

  for (const HandRun& r : kRuns) {
    const fs::path rd = run_dir(dir, r.setting, r.seed);
    // config.toml exactly as msp writes it.
    const auto cfg = run_msp("train --print-config --set env=acrobot --set setting=" + r.setting +
                             " --set seed=" + std::to_string(r.seed) +
                             " --set target_episodes=6 --set target_max_steps=20 --set batch_size=2");
    ASSERT_EQ(cfg.code, 0) << cfg.err;
    write_file(rd / "config.toml", cfg.out);
    std::string log;
    std::int64_t steps = 0;
    int sp = 0;
    for (std::size_t e = 0; e < r.rewards.size(); ++e) {
      if (r.setting == "selfplay" && e % 3 == 0) {
        ++sp;
        log += "{\"kind\":\"selfplay\",\"episode\":" + std::to_string(sp) +
               ",\"tA\":1,\"tB\":1,\"rA\":0.0,\"rB\":-0.1,\"success\":true,\"alice_stopped\":true,\"env_steps\":" +
               std::to_string(steps) + "}\n";
      }
      steps += r.steps_per_episode;
      log += "{\"kind\":\"target\",\"episode\":" + std::to_string(e + 1) + ",\"reward\":" + number(r.rewards[e]) +
             ",\"steps\":" + std::to_string(r.steps_per_episode) +
             ",\"solved\":false,\"env_steps\":" + std::to_string(steps) + "}\n";
      if (e % 2 == 1) {
        log += "{\"kind\":\"update\",\"agent\":\"bob\",\"update\":" + std::to_string(e / 2 + 1) +
               ",\"target_episodes\":" + std::to_string(e + 1) +
               ",\"episodes\":2,\"steps\":20,\"loss\":0.5,\"actor_loss\":0.4,\"critic_loss\":1.0,\"entropy\":1.0,"
               "\"grad_norm\":0.3}\n";
      }
    }
    write_file(rd / "log.jsonl", log);
    write_file(rd / "timing.jsonl", "{\"kind\":\"finished\",\"elapsed_s\":0.01}\n");
    std::string ex;
    for (std::size_t k = 0; k < r.moves.size(); ++k) {
      ex += "{\"episode\":" + std::to_string(k + 1) + ",\"start\":[" + number(r.moves[k].first) +
            ",0.0,1.0,0.0,0.0,0.0],\"end\":[" + number(r.moves[k].second) + ",0.0,1.0,0.0,0.0,0.0]}\n";
    }
    write_file(rd / "exploration.jsonl", ex);
    write_file(rd / "summary.json",
               "{\n  \"target_episodes\": 6,\n  \"selfplay_episodes\": " + std::to_string(sp) +
                   ",\n  \"env_steps\": " + std::to_string(steps) +
                   ",\n  \"alice_updates\": 1,\n  \"bob_updates\": 3,\n  \"final_recent_reward\": -1.0\n}\n");
  }
}

bool valid_png(const std::string& b) {
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() < 33 || b.compare(0, 8, std::string(reinterpret_cast<const char*>(sig), 8)) != 0) return false;
  if (b.compare(12, 4, "IHDR") != 0) return false;
  const auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
           static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
  };
  return be32(8) == 13 && be32(16) > 0 && be32(20) > 0;
}

// The root element is <svg>: only an XML declaration, a doctype, comments and
// whitespace may come before it, and the document closes it.
bool valid_svg(const std::string& t) {
  std::size_t i = 0;
  for (;;) {
    while (i < t.size() && std::isspace(static_cast<unsigned char>(t[i]))) ++i;
    std::size_t end = std::string::npos;
    if (t.compare(i, 2, "<?") == 0) {
      end = t.find("?>", i);
      if (end != std::string::npos) end += 2;
    } else if (t.compare(i, 4, "<!--") == 0) {
      end = t.find("-->", i);
      if (end != std::string::npos) end += 3;
    } else if (t.compare(i, 2, "<!") == 0) {
      end = t.find('>', i);
      if (end != std::string::npos) end += 1;
    } else {
      break;
    }
    if (end == std::string::npos) return false;
    i = end;
  }
  return t.compare(i, 4, "<svg") == 0 && t.find("</svg>") != std::string::npos;
}

/// Every `(figures/...)` link of report.md.
std::vector<std::string> figure_links(const std::string& md) {
  std::vector<std::string> out;
  const std::regex link(R"(\]\((figures/[^)]+)\))");
  for (auto it = std::sregex_iterator(md.begin(), md.end(), link); it != std::sregex_iterator(); ++it) {
    out.push_back((*it)[1].str());
  }
  return out;
}

void expect_contains(const std::string& text, const std::string& needle) {
  EXPECT_NE(text.find(needle), std::string::npos) << "missing: " << needle;
}

TEST(ReportCli, HandMadeExperimentGivesTheHandComputedTables) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  const auto r = run_msp("report " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(exp / "report.md");
  ASSERT_FALSE(md.empty());

  expect_contains(md, "# Report: handmade");
  expect_contains(md, "| no-selfplay/seed-1 | finished | 6 / 6 | 0 | 60 | -0.500 |");
  expect_contains(md, "| selfplay/seed-2 | finished | 6 / 6 | 2 | 72 | -1.000 |");
  expect_contains(md, "All 4 runs finished.");

  // 1. Checkpoints (mean ± sample std over the two seeds; 8 is beyond the runs).
  expect_contains(md, "| setting | 2 | 4 | 6 | 8 |");
  expect_contains(md, "| no-selfplay (2 seeds) | -3.000 ± 0.707 | -2.000 ± 0.707 | -1.250 ± 1.061 | n/a |");
  expect_contains(md, "| selfplay (2 seeds) | -2.250 ± 0.354 | -1.250 ± 0.354 | -0.500 ± 0.707 | n/a |");
  // The paper's Table 3 at its own rows; runs this short have no values there.
  expect_contains(md, "| 10K | -826.31 | -778.74 | -678.14 | n/a | n/a |");
  expect_contains(md, "| 50K | -1000.00 | -1000.00 | -996.77 | n/a | n/a |");

  // 3. Episodes to threshold: ns {4, censored 6}, sp {3, 4}; env steps at the
  // crossing 40 (ns-1) and 36, 48 (sp). Bootstrap intervals of two values are
  // their range; the difference's interval runs from 3 - 6 to 4 - 4.
  expect_contains(md, "| no-selfplay | 1 / 2 | 1 | 5.0 ± 1.4 | [4.0, 6.0] | 4, >6 | 40 |");
  expect_contains(md, "| selfplay | 2 / 2 | 0 | 3.5 ± 0.7 | [3.0, 4.0] | 3, 4 | 42 |");
  // Welch: t = -1.5 / sqrt(0.25 + 1) = -1.34, df = 1.25^2 / (0.0625 + 1) = 1.47;
  // permutation over {3, 4, 4, 6}: 4 of 6 splits reach |1.5|.
  expect_contains(md, "| selfplay − no-selfplay | -1.5 | [-3.0, 0.0] | -1.34 | 1.5 |");
  expect_contains(md, "0.667 (min 0.667) |");

  // 3b. The same crossings in environment steps, censored at S = 60 (the
  // no-self-play runs' totals): ns {40, censored 60}, sp {36, 48}; the
  // difference's interval runs from 36 - 60 to 48 - 40.
  expect_contains(md, "step horizon S = 60 environment steps.");
  expect_contains(md, "| no-selfplay | 1 / 2 | 1 | 50 ± 14 | [40, 60] | 40, >60 |");
  expect_contains(md, "| selfplay | 2 / 2 | 0 | 42 ± 8 | [36, 48] | 36, 48 |");
  expect_contains(md, "| selfplay − no-selfplay | -8 | [-24, 8] |");

  // 4. Final performance: the window of episodes 5..6.
  expect_contains(md, "| no-selfplay | 2 | -1.250 ± 1.061 | [-2.000, -0.500] | -1.250 | -0.500, -2.000 |");
  expect_contains(md, "| selfplay | 2 | -0.500 ± 0.707 | [-1.000, 0.000] | -0.500 | 0.000, -1.000 |");
  // t = 0.75 / sqrt(0.25 + 0.5625) = 0.83, df = 0.8125^2 / (0.0625 + 0.31640625) = 1.74.
  expect_contains(md, "| selfplay − no-selfplay | 0.750 | [-0.500, 2.000] | 0.83 | 1.7 |");
  expect_contains(md, "0.667 (min 0.333) |");

  // 5. Exploration: per-run mean distances 2 and 1, the paper's 0.0192 beside.
  expect_contains(md, "| selfplay | 2 | 4 | 1.500 ± 0.707 | [1.000, 2.000] | 1.500 ± 0.707 | 0.0192 |");
  expect_contains(md, "explain 100.0% and 0.0%");

  // Every linked figure file exists and is what its extension says.
  const auto links = figure_links(md);
  std::set<std::string> kinds;
  int png = 0, svg = 0;
  for (const auto& l : links) {
    const fs::path p = exp / l;
    ASSERT_TRUE(fs::exists(p)) << l;
    const std::string bytes = slurp(p);
    ASSERT_FALSE(bytes.empty()) << l;
    if (p.extension() == ".png") {
      EXPECT_TRUE(valid_png(bytes)) << l;
      ++png;
    } else if (p.extension() == ".svg") {
      EXPECT_TRUE(valid_svg(bytes)) << l;
      ++svg;
    }
    kinds.insert(p.stem().string());
  }
  EXPECT_EQ(png, 4);
  EXPECT_EQ(svg, 4);
  EXPECT_EQ(kinds,
            (std::set<std::string>{"reward_episodes", "reward_env_steps", "exploration_pca", "selfplay_success"}));

  // The same folder gives the same report, byte for byte.
  ASSERT_EQ(run_msp("report -q " + q(exp)).code, 0);
  EXPECT_EQ(slurp(exp / "report.md"), md);
}

// Note [the synthetic paper experiment]
// The three settings x three seeds, 10,000 target episodes each (Table 3's
// first row), every target reward of a seed the same constant, so every
// window mean is that constant:
//   no-selfplay  -900 -800 -700   mean -800, std 100
//   selfplay     -850 -650 -600   mean -700, std sqrt(17500) = 132.29
//   memory       -600 -600 -600   mean -600, std 0
// Against Table 3's 10K row (-826.31 / -778.74 / -678.14): the one-sample t
// of no-selfplay is 26.31 / (100 / sqrt 3) = 0.46, p = 0.693 (df 2), and the
// smallest detectable shift (t(.975, 2) + t(.8, 2)) * 100 / sqrt 3 = 309.65
// (mpmath). A bootstrap mean of three values reaches its minimum and maximum
// in 1/27 > 2.5% of resamples, so its 95% interval is their range.
// Self-play and memory runs log a self-play episode before every 100th target
// episode (k = 0..99): tA = 1 or 9 (k even / odd), tB = 20, rA = 0.8, rB =
// -2, Bob succeeds when k % 4 == 0 (13 of the 50 in 1-5K, 12 of 50 in 5K-10K).
// solve_threshold -750 over 100 episodes: 1/3, 2/3 and 3/3 seeds solve.
// `level[s][i]` is the constant reward of setting s, seed i + 1; every
// setting has the same number of seeds, and each run `episodes` target episodes.
void make_constant_experiment(const fs::path& dir, const std::vector<std::string>& settings,
                              const std::vector<std::vector<int>>& level, int episodes) {
  const int seeds = static_cast<int>(level.front().size());
  std::string settings_list, seeds_list;
  for (const auto& st : settings) settings_list += (settings_list.empty() ? "\"" : ", \"") + st + "\"";
  for (int i = 1; i <= seeds; ++i) seeds_list += (i > 1 ? ", " : "") + std::to_string(i);
  write_file(dir / "experiment.toml",
             "env = \"acrobot\"\n"
             "target_episodes = " +
                 std::to_string(episodes) +
                 "\n"
                 "target_max_steps = 1000\n"
                 "batch_size = 1\n"
                 "\n[experiment]\n"
                 "name = \"synthetic-paper\"\n"
                 "settings = [" +
                 settings_list +
                 "]\n"
                 "seeds = [" +
                 seeds_list +
                 "]\n"
                 "\n[report]\n"
                 "window = 2000\n"
                 "checkpoints = [5000, 10000]\n"
                 "paper = \"acrobot\"\n"
                 "compare = \"baseline\"\n"
                 "solve_threshold = -750\n"
                 "solve_window = 100\n");
  std::string manifest = "{\n  \"name\": \"synthetic-paper\",\n  \"runs\": [\n";
  for (std::size_t s = 0; s < settings.size(); ++s) {
    for (int seed = 1; seed <= seeds; ++seed) {
      const std::string name = settings[s] + "/seed-" + std::to_string(seed);
      manifest += "    {\"name\": \"" + name + "\", \"setting\": \"" + settings[s] +
                  "\", \"seed\": " + std::to_string(seed) + ", \"dir\": \"runs/" + name + "\"}" +
                  (s + 1 < settings.size() || seed < seeds ? ",\n" : "\n");
    }
  }
  manifest += "  ]\n}\n";
  write_file(dir / "experiment.json", manifest);
  for (std::size_t s = 0; s < settings.size(); ++s) {
    for (int seed = 1; seed <= seeds; ++seed) {
      const fs::path rd = run_dir(dir, settings[s], seed);
      const auto cfg = run_msp("train --print-config --set env=acrobot --set setting=" + settings[s] + " --set seed=" +
                               std::to_string(seed) + " --set target_episodes=" + std::to_string(episodes) +
                               " --set target_max_steps=1000 --set batch_size=1");
      ASSERT_EQ(cfg.code, 0) << cfg.err;
      write_file(rd / "config.toml", cfg.out);
      std::string log;
      const std::string reward = std::to_string(level[s][static_cast<std::size_t>(seed - 1)]);
      std::int64_t steps = 0;
      for (int e = 0; e < episodes; ++e) {
        if (settings[s] != "no-selfplay" && e % 100 == 0) {
          const int k = e / 100;
          log += "{\"kind\":\"selfplay\",\"episode\":" + std::to_string(k + 1) +
                 ",\"tA\":" + std::to_string(k % 2 == 0 ? 1 : 9) +
                 ",\"tB\":20,\"rA\":0.8,\"rB\":-2,\"success\":" + (k % 4 == 0 ? "true" : "false") +
                 ",\"alice_stopped\":true,\"env_steps\":" + std::to_string(steps) + "}\n";
        }
        steps += 1000;
        log += "{\"kind\":\"target\",\"episode\":" + std::to_string(e + 1) + ",\"reward\":" + reward +
               ",\"steps\":1000,\"solved\":false,\"env_steps\":" + std::to_string(steps) + "}\n";
      }
      write_file(rd / "log.jsonl", log);
      write_file(rd / "summary.json", "{\"target_episodes\": " + std::to_string(episodes) + "}\n");
    }
  }
}

void make_paper_experiment(const fs::path& dir) {
  make_constant_experiment(dir, {"no-selfplay", "selfplay", "memory"},
                           {{-900, -800, -700}, {-850, -650, -600}, {-600, -600, -600}}, 10000);
}

TEST(ReportCli, PaperTablesDifferencesSolveRatesAndCurriculum) {
  ScratchDir scratch("report-paper");
  const fs::path exp = scratch.path() / "exp";
  make_paper_experiment(exp);
  const auto r = run_msp("report --no-figures " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(exp / "report.md");

  // Table 3 (arXiv 1805.11016), all five rows, beside ours at the same rows.
  expect_contains(md, "## 1a. Beside the paper: its Table 3 (Acrobot)");
  expect_contains(md, "| 10K | -826.31 | -778.74 | -678.14 | -800.00 ± 100.00 | -700.00 ± 132.29 | -600.00 ± 0.00 |");
  expect_contains(md, "| 20K | -986.14 | -712.65 | -778.31 | n/a | n/a | n/a |");
  expect_contains(md, "| 30K | -999.24 | -949.59 | -924.37 |");
  expect_contains(md, "| 40K | -999.98 | -999.79 | -992.29 |");
  expect_contains(md, "| 50K | -1000.00 | -1000.00 | -996.77 |");
  // The earlier report's values are nowhere.
  EXPECT_EQ(md.find("-920.9"), std::string::npos);
  EXPECT_EQ(md.find("-998.6"), std::string::npos);
  // Differences from the paper: interval = range of the three seeds minus the paper's number.
  expect_contains(md,
                  "| 10K | no-selfplay | -826.31 | -800.00 | 26.31 | [-73.69, 126.31] | 0.46 | 0.693 | 309.65 | 3 |");
  expect_contains(md, "| 10K | selfplay | -778.74 | -700.00 | 78.74 | [-71.26, 178.74] | 1.03 | 0.411 | 409.63 | 3 |");
  expect_contains(md, "| 10K | memory | -678.14 | -600.00 | 78.14 | [78.14, 78.14] | +inf | <0.001 | 0.00 | 3 |");
  expect_contains(md, "| 20K | memory | -778.31 | n/a |");
  // Peaks: the seed-mean curve is flat at the seeds' mean from episode 2000 on.
  expect_contains(md,
                  "| no-selfplay | -798.21 | -800.00 | 2K | [-900.00, -700.00] | -1.79 [-101.79, 98.21] | n/a | 3 |");
  expect_contains(md, "| memory | -568.80 | -600.00 | 2K | [-600.00, -600.00] | -31.20 [-31.20, -31.20] | n/a | 3 |");

  // compare = "baseline": each label minus the first, and no selfplay − memory pair.
  expect_contains(md, "| selfplay − no-selfplay |");
  expect_contains(md, "| memory − no-selfplay |");
  EXPECT_EQ(md.find("| memory − selfplay |"), std::string::npos);

  // 6. Solve rates with Wilson intervals: 1/3 [6%, 79%], 2/3 [21%, 94%], 3/3 [44%, 100%].
  expect_contains(md, "| no-selfplay | 1 / 3 | 33% | [6%, 79%] | —, —, 100 |");
  expect_contains(md, "| selfplay | 2 / 3 | 67% | [21%, 94%] | —, 100, 100 |");
  expect_contains(md, "| memory | 3 / 3 | 100% | [44%, 100%] | 100, 100, 100 |");

  // 7. The curriculum: 50 self-play episodes per seed and stretch.
  expect_contains(md, "## 7. The self-play curriculum");
  expect_contains(md,
                  "| 0–5K | 150 | 26.0 ± 0.0 | 0.0 ± 0.0 | 100.0 ± 0.0 | 1 / 5 / 9 | 20 / 20 / 20 | 0.800 ± 0.000 | "
                  "-2.000 ± 0.000 | "
                  "-700.0 ± 132.3 |");
  expect_contains(md, "| 5K–10K | 150 | 24.0 ± 0.0 |");
  // The same stretches in the data of record (Note [report data]), per label and per run.
  const auto data = nlohmann::json::parse(slurp(exp / "report-data.json"));
  const auto& cur = data["labels"]["selfplay"]["curriculum"];
  ASSERT_EQ(cur.size(), 2U) << cur.dump();
  EXPECT_EQ(cur[0]["from"], 0);
  EXPECT_EQ(cur[0]["to"], 5000);
  EXPECT_EQ(cur[0]["selfplay_episodes"], 150);
  EXPECT_DOUBLE_EQ(cur[0]["bob_success"]["mean"].get<double>(), 13.0 / 50.0);
  EXPECT_EQ(cur[0]["bob_success"]["n"], 3);
  EXPECT_DOUBLE_EQ(cur[1]["bob_success"]["mean"].get<double>(), 12.0 / 50.0);
  EXPECT_DOUBLE_EQ(cur[0]["alice_stop"]["mean"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(cur[0]["bob_success_at_tb0"]["mean"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(cur[0]["tA"]["p10"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(cur[0]["tA"]["p50"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(cur[0]["tA"]["p90"].get<double>(), 9.0);
  EXPECT_DOUBLE_EQ(cur[0]["tB"]["p50"].get<double>(), 20.0);
  EXPECT_NEAR(cur[0]["rA"]["mean"].get<double>(), 0.8, 1e-7);
  EXPECT_DOUBLE_EQ(cur[0]["rB"]["mean"].get<double>(), -2.0);
  EXPECT_DOUBLE_EQ(cur[0]["target_reward"]["mean"].get<double>(), -700.0);
  EXPECT_FALSE(data["labels"]["no-selfplay"].contains("curriculum"));
  // Section 1a in the data of record: selfplay at 10K against Table 3's -778.74.
  EXPECT_EQ(data["paper"]["table"], "Table 3");
  bool paper_row = false;
  for (const auto& row : data["paper"]["differences"]) {
    if (row["checkpoint"] != 10000 || row["label"] != "selfplay") continue;
    paper_row = true;
    EXPECT_DOUBLE_EQ(row["paper"].get<double>(), -778.74);
    EXPECT_NEAR(row["diff"].get<double>(), 78.74, 1e-9);
    EXPECT_NEAR(row["ci_lo"].get<double>(), -71.26, 1e-9);
    EXPECT_NEAR(row["ci_hi"].get<double>(), 178.74, 1e-9);
    EXPECT_EQ(row["positive"], true);                 // ours above the paper's
    EXPECT_EQ(row["interval_excludes_zero"], false);  // [-71.26, 178.74]
    EXPECT_NEAR(row["p"].get<double>(), 0.411, 5e-4);
    EXPECT_NEAR(row["mde"].get<double>(), 409.63, 5e-3);
    EXPECT_EQ(row["n"], 3);
  }
  EXPECT_TRUE(paper_row) << data["paper"].dump();
  // Section 6's differences of the solved fraction (1/3, 2/3, 3/3) in the data of record, with the smallest
  // detectable difference; section 5's only between labels that have exploration data (none is no-selfplay's).
  int solved_rows = 0, exploration_rows = 0;
  for (const auto& c : data["comparisons"]) {
    if (c["where"] == "exploration") ++exploration_rows;
    if (c["where"] != "solved") continue;
    ++solved_rows;
    EXPECT_EQ(c["b"], "no-selfplay");
    EXPECT_NEAR(c["diff"].get<double>(), c["a"] == "selfplay" ? 1.0 / 3 : 2.0 / 3, 1e-12) << c.dump();
    EXPECT_TRUE(c["mde"].is_number()) << c.dump();
    // Fisher's exact test of the counts: 2 of 3 against 1 of 3 gives 1, 3 of 3 against 1 of 3 gives 0.4.
    EXPECT_NEAR(c["p_fisher"].get<double>(), c["a"] == "selfplay" ? 1.0 : 0.4, 1e-12) << c.dump();
  }
  EXPECT_EQ(solved_rows, 2);
  EXPECT_EQ(exploration_rows, 0);  // no run of this experiment has exploration data
  // Every seed's reward is constant: its best window is its last.
  for (const auto& run : data["runs"]) {
    EXPECT_DOUBLE_EQ(run["best_window_mean"].get<double>(), run["last_window_mean"].get<double>()) << run["name"];
    EXPECT_DOUBLE_EQ(run["drop_from_best"].get<double>(), 0.0) << run["name"];
  }
  int memory_runs_seen = 0;
  for (const auto& run : data["runs"]) {
    if (run["name"] != "memory/seed-2") continue;
    ++memory_runs_seen;
    ASSERT_EQ(run["curriculum"].size(), 2U);
    EXPECT_EQ(run["curriculum"][1]["selfplay_episodes"], 50);
    EXPECT_EQ(run["curriculum"][1]["bob_success"]["n"], 1);
    EXPECT_DOUBLE_EQ(run["curriculum"][1]["bob_success"]["mean"].get<double>(), 12.0 / 50.0);
  }
  EXPECT_EQ(memory_runs_seen, 1);

  // Curve bands are bootstrap intervals of the mean (Note [curve bands]):
  // selfplay's seeds sit at -850, -650 and -600, so a resampled mean runs
  // from -850 to -600 (each with probability 1/27, above 2.5%), where a
  // ± std band would be [-832.3, -567.7], above every seed.
  const std::string curves = slurp(exp / "figures" / "reward_episodes.dat");
  expect_contains(curves, "# target_episodes mean std ci95_lo ci95_hi seeds\n2000 -700 132.2875656 -850 -600 3\n");
  expect_contains(curves, "2000 -600 0 -600 -600 3\n");
  // The solve-rate curve: the seeds that solve do so at episode 100, the first full window.
  const std::string solve = slurp(exp / "figures" / "solve_rate.dat");
  expect_contains(solve, "# selfplay\n# target_episodes solved_fraction wilson95_lo wilson95_hi seeds\n100 0.666667 ");
  expect_contains(solve, "# memory\n# target_episodes solved_fraction wilson95_lo wilson95_hi seeds\n100 1 ");
  // 1b: the IQM of three seeds is their mean, its interval the resampled means' range (as the band's);
  // selfplay's -850 beats one no-selfplay seed (-900), -650 and -600 beat all three: P = 7/9.
  expect_contains(md, "## 1b. Statistics for few seeds");
  expect_contains(md, "| selfplay (3 seeds) | -700.0 [-850.0, -600.0] | -700.0 [-850.0, -600.0] |");
  expect_contains(md, "| selfplay | 0.78 [0.33, 1.00] | 0.78 [0.33, 1.00] |");
  expect_contains(md, "| memory | 1.00 [1.00, 1.00] | 1.00 [1.00, 1.00] |");
  // The profile at the lowest final value (-900, no-selfplay's seed 1): 2 of its 3 seeds are strictly above.
  expect_contains(md, "| no-selfplay | 3 | 0.67 [0.00, 1.00] |");
  expect_contains(md, "**Comparisons:** this report makes ");
}

// Note [the retired checkpoint-differences script]: section 1's differences
// at each checkpoint replace scripts/checkpoint-differences.py (as of
// 1001fda). Its output on the two fixtures' target rewards (the same log
// lines, written by a few lines of Python), kept here:
//   scripts/checkpoint-differences.py EXP 2 2,4,6 selfplay-vs-no-selfplay          (make_experiment)
//   scripts/checkpoint-differences.py EXP 2000 5000,10000
//       selfplay-vs-no-selfplay,memory-vs-no-selfplay                              (make_paper_experiment)
// The differences must agree to the printed digit. The intervals are
// bootstraps drawn from another generator (Python's random.choices): with
// 2 + 2 seeds each end is the extreme of the resampled differences, which
// both find exactly; with 3 + 3 they agree within one atom of the discrete
// bootstrap distribution (a third of a seed's spread, 50/3 here).
const char* const kScriptOnHandMade =
    "selfplay - no-selfplay @ 2: +0.750 [+0.000, +1.500]  n=2/2\n"
    "selfplay - no-selfplay @ 4: +0.750 [+0.000, +1.500]  n=2/2\n"
    "selfplay - no-selfplay @ 6: +0.750 [-0.500, +2.000]  n=2/2\n";
const char* const kScriptOnPaper =
    "selfplay - no-selfplay @ 5000: +100.000 [-50.000, +250.000]  n=3/3\n"
    "selfplay - no-selfplay @ 10000: +100.000 [-50.000, +233.333]  n=3/3\n"
    "memory - no-selfplay @ 5000: +200.000 [+100.000, +300.000]  n=3/3\n"
    "memory - no-selfplay @ 10000: +200.000 [+100.000, +300.000]  n=3/3\n";

/// One difference at one checkpoint: "b - a @ checkpoint".
struct CheckpointDifference {
  double diff = 0, lo = 0, hi = 0;
  std::string seeds;  ///< "nb/na"
};

/// The script's lines, keyed "b - a @ checkpoint".
std::map<std::string, CheckpointDifference> script_differences(const std::string& text) {
  std::map<std::string, CheckpointDifference> out;
  const std::regex line(R"((\S+) - (\S+) @ (\d+): ([-+0-9.]+) \[([-+0-9.]+), ([-+0-9.]+)\]  n=(\d+/\d+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    out[m[1].str() + " - " + m[2].str() + " @ " + m[3].str()] = {std::stod(m[4].str()), std::stod(m[5].str()),
                                                                 std::stod(m[6].str()), m[7].str()};
  }
  return out;
}

/// Section 1's table of differences at the checkpoints in report.md, keyed as the script's lines.
std::map<std::string, CheckpointDifference> report_differences(const std::string& md,
                                                               const std::map<std::string, std::int64_t>& checkpoint) {
  std::map<std::string, CheckpointDifference> out;
  const auto from = md.find("Differences between settings at each checkpoint");
  const auto to = md.find("\n## ", from);
  if (from == std::string::npos) return out;
  const std::string table = md.substr(from, to - from);
  const std::regex row(
      R"(\| (\S+) \| (\S+) − (\S+) \| ([-0-9.]+) \| \[([-0-9.]+), ([-0-9.]+)\] \|[^\n]*\| (\d+) / (\d+) \|)");
  for (auto it = std::sregex_iterator(table.begin(), table.end(), row); it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    const std::string key = m[2].str() + " - " + m[3].str() + " @ " + std::to_string(checkpoint.at(m[1].str()));
    out[key] = {std::stod(m[4].str()), std::stod(m[5].str()), std::stod(m[6].str()), m[7].str() + "/" + m[8].str()};
  }
  return out;
}

void expect_script_differences(const std::string& md, const char* script,
                               const std::map<std::string, std::int64_t>& checkpoint, double decimals_tol,
                               double interval_tol) {
  const auto want = script_differences(script);
  const auto got = report_differences(md, checkpoint);
  ASSERT_FALSE(want.empty());
  EXPECT_EQ(got.size(), want.size()) << md;
  for (const auto& [key, w] : want) {
    const auto it = got.find(key);
    ASSERT_NE(it, got.end()) << "no row for " << key;
    EXPECT_NEAR(it->second.diff, w.diff, decimals_tol) << key;
    EXPECT_NEAR(it->second.lo, w.lo, interval_tol) << key;
    EXPECT_NEAR(it->second.hi, w.hi, interval_tol) << key;
    EXPECT_EQ(it->second.seeds, w.seeds) << key;
  }
}

TEST(ReportCli, CheckpointDifferencesMatchTheRetiredScript) {
  ScratchDir scratch("report-checkpoint-differences");
  const fs::path hand = scratch.path() / "hand";
  make_experiment(hand);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(hand)).code, 0);
  const std::string md = slurp(hand / "report.md");
  // Checkpoint 8 is beyond every run: no row (the script would have averaged an empty window).
  expect_script_differences(md, kScriptOnHandMade, {{"2", 2}, {"4", 4}, {"6", 6}}, 5e-4, 5e-4);
  expect_contains(md, "| 6 | selfplay − no-selfplay | 0.750 | [-0.500, 2.000] |");

  const fs::path paper = scratch.path() / "paper";
  make_paper_experiment(paper);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(paper)).code, 0);
  const std::string mp = slurp(paper / "report.md");
  expect_script_differences(mp, kScriptOnPaper, {{"5K", 5000}, {"10K", 10000}}, 0.05, 50.0 / 3.0 + 0.05);
  // 3 vs 3 constant seeds: the differences of means exactly, and the interval of memory (no spread) exactly.
  expect_contains(mp, "| 10K | memory − no-selfplay | 200.0 | [100.0, 300.0] |");
}

TEST(ReportCli, PeakOfAThreeSeedMeanFromMoreSeeds) {
  // Four memory seeds at -900, -800, -700, -600: a random 3-seed subset drops
  // one of them with probability 1/4 each, so its mean curve peaks at -800,
  // -766.67, -733.33 or -700 and the 2.5-97.5% range is [-800, -700]; the
  // mean over 2000 subsets is near -750. Solved (-750 over 100): 2 of 4.
  ScratchDir scratch("report-peak");
  const fs::path exp = scratch.path() / "exp";
  make_constant_experiment(exp, {"memory"}, {{-900, -800, -700, -600}}, 2000);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  const std::string md = slurp(exp / "report.md");
  const std::regex row(
      R"(\| memory \| -568\.80 \| -750\.00 \| 2K \| \[-[0-9.]+, -[0-9.]+\] \| -181\.20 \[[-0-9., ]+\] \| )"
      R"(-7([45][0-9])\.[0-9]{2} \[-800\.00, -700\.00\] \| 4 \|)");
  EXPECT_TRUE(std::regex_search(md, row)) << md.substr(md.find("### Peak"), 900);
  expect_contains(md, "| memory | 2 / 4 | 50% |");
}

TEST(ReportCli, CompareListsOnlyTheChosenPairs) {
  ScratchDir scratch("report-compare");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  // Two labels: "all" prints the one pair; a pair list may reverse it.
  std::string toml = slurp(exp / "experiment.toml");
  write_file(exp / "experiment.toml", toml + "compare = [[\"no-selfplay\", \"selfplay\"]]\n");
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  const std::string md = slurp(exp / "report.md");
  expect_contains(md, "| no-selfplay − selfplay | 1.5 |");
  EXPECT_EQ(md.find("| selfplay − no-selfplay |"), std::string::npos);
  // paper = "mazebase": Table 2, all seven rows, and no Acrobot peaks.
  std::string maze = toml;
  const std::string acro = "paper = \"acrobot\"";
  maze.replace(maze.find(acro), acro.size(), "paper = \"mazebase\"");
  write_file(exp / "experiment.toml", maze);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  const std::string mz = slurp(exp / "report.md");
  expect_contains(mz, "## 1a. Beside the paper: its Table 2 (MazeBase)");
  expect_contains(mz, "| 100K | -4.841 | -4.650 | -4.580 | n/a | n/a |");
  expect_contains(mz, "| 200K | -4.419 | -4.253 | -3.899 |");
  expect_contains(mz, "| 300K | -3.861 | -3.686 | -3.130 |");
  expect_contains(mz, "| 400K | -3.357 | -3.265 | -2.758 |");
  expect_contains(mz, "| 500K | -3.076 | -2.942 | -2.541 |");
  expect_contains(mz, "| 600K | -2.782 | -2.802 | -2.528 |");
  expect_contains(mz, "| 700K | -2.669 | -2.564 | -2.516 | n/a | n/a |");
  expect_contains(mz, "mean target reward over the last 10000 target episodes");
  EXPECT_EQ(mz.find("### Peak"), std::string::npos);
  EXPECT_EQ(mz.find("-4.71"), std::string::npos);
  // An unknown label is a clear error (exit 2) naming the key.
  write_file(exp / "experiment.toml", toml + "compare = [[\"no-selfplay\", \"memroy\"]]\n");
  const auto bad = run_msp("report " + q(exp));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("report.compare names 'memroy'"), std::string::npos) << bad.err;
}

TEST(ReportCli, OldSelfPlayLinesAndPerSeedCurves) {
  ScratchDir scratch("report-old");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  // A log from before the self-play lines carried tA, tB, rA, rB, success:
  // the report still reads it, counts the lines, and says the diagnostics
  // have no data.
  for (int seed : {1, 2}) {
    const fs::path log = run_dir(exp, "selfplay", seed) / "log.jsonl";
    std::string text = slurp(log), out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      if (line.find("\"selfplay\"") != std::string::npos) {
        line = line.substr(0, line.find(",\"tA\"")) + line.substr(line.find(",\"env_steps\""));
      }
      out += line + "\n";
    }
    write_file(log, out);
  }
  ASSERT_EQ(run_msp("report -q --no-figures --per-seed " + q(exp)).code, 0);
  const std::string md = slurp(exp / "report.md");
  expect_contains(md, "| selfplay/seed-2 | finished | 6 / 6 | 2 | 72 | -1.000 |");
  expect_contains(md, "No self-play episode with tA, tB, rA, rB and success in the logs");
  // --per-seed: one data block per seed beside each setting's mean.
  const std::string dat = slurp(exp / "figures" / "reward_episodes.dat");
  expect_contains(dat, "# no-selfplay/seed-1\n");
  expect_contains(dat, "# selfplay/seed-2\n");
  EXPECT_FALSE(fs::exists(exp / "figures" / "selfplay_success.dat"));
}

TEST(ReportCli, SvgAndPngChecksRejectOtherFiles) {
  EXPECT_FALSE(valid_png("not a png at all, just some text that is long enough"));
  EXPECT_FALSE(valid_svg("<html><svg></svg></html>"));
  EXPECT_TRUE(valid_svg("<?xml version=\"1.0\"?>\n<!DOCTYPE svg>\n<!-- c -->\n<svg width=\"1\"></svg>\n"));
}

TEST(ReportCli, UnfinishedExperimentSaysHowFarRunsGot) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  // no-selfplay/seed-2 never started; selfplay/seed-2 stopped after 3 target
  // episodes while writing a line.
  fs::remove_all(run_dir(exp, "no-selfplay", 2));
  const fs::path sp2 = run_dir(exp, "selfplay", 2);
  fs::remove(sp2 / "summary.json");
  fs::remove(sp2 / "exploration.jsonl");
  std::string log = slurp(sp2 / "log.jsonl");
  std::size_t pos = 0;
  for (int seen = 0; seen < 3; ++seen) pos = log.find("\"kind\":\"target\"", pos) + 1;
  log = log.substr(0, log.find('\n', pos) + 1) + "{\"kind\":\"target\",\"epis";
  write_file(sp2 / "log.jsonl", log);

  const auto r = run_msp("report " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(exp / "report.md");
  expect_contains(md, "| selfplay/seed-2 | incomplete (50%) | 3 / 6 |");
  expect_contains(md, "| no-selfplay/seed-2 | not started | 0 / 6 |");
  expect_contains(md, "**Incomplete experiment: 2 of 4 runs have not finished:**");
  expect_contains(md, "selfplay/seed-2 (3 of 6 target episodes)");
  expect_contains(md, "selfplay/seed-2: the last line of log.jsonl is still being written and was skipped.");
  // Checkpoints from the seeds that reached them, marked as such.
  expect_contains(md, "| no-selfplay (2 seeds) | -2.500 (1/2 seeds) | -1.500 (1/2 seeds) | -0.500 (1/2 seeds) | n/a |");
  expect_contains(md, "| selfplay (2 seeds) | -2.250 ± 0.354 | -1.000 (1/2 seeds) | 0.000 (1/2 seeds) | n/a |");
  // Comparisons use the common horizon H = 3: final window = episodes 2..3.
  expect_contains(md, "horizon H = 3 target episodes");
  expect_contains(md, "| selfplay | 2 | -1.750 ± 0.354 |");
  expect_contains(md, "Not included: selfplay/seed-2 (no exploration.jsonl");
  EXPECT_NE(r.err.find("2 of 4 runs unfinished"), std::string::npos) << r.err;
}

// --finished-only: a stopped seed is listed and left out, so the comparisons
// keep the finished runs' full length; every table after the runs table is
// the report of the same folder without that run.
TEST(ReportCli, FinishedOnlyLeavesAnUnfinishedRunOut) {
  ScratchDir scratch("report");
  const fs::path a = scratch.path() / "a", b = scratch.path() / "b";
  make_experiment(a);
  make_experiment(b);
  const fs::path sp2 = run_dir(a, "selfplay", 2);
  fs::remove(sp2 / "summary.json");
  std::string log = slurp(sp2 / "log.jsonl");
  std::size_t pos = 0;
  for (int seen = 0; seen < 3; ++seen) pos = log.find("\"kind\":\"target\"", pos) + 1;
  write_file(sp2 / "log.jsonl", log.substr(0, log.find('\n', pos) + 1) + "{\"kind\":\"target\",\"epis");
  fs::remove_all(run_dir(b, "selfplay", 2));

  const auto ra = run_msp("report --no-figures --finished-only " + q(a));
  ASSERT_EQ(ra.code, 0) << ra.err;
  const auto rb = run_msp("report --no-figures " + q(b));
  ASSERT_EQ(rb.code, 0) << rb.err;
  const std::string ma = slurp(a / "report.md"), mb = slurp(b / "report.md");
  expect_contains(ma, "| selfplay/seed-2 | incomplete (50%), left out | 3 / 6 | n/a |");
  expect_contains(ma, "selfplay/seed-2 (3 of 6 target episodes, left out)");
  expect_contains(ma, "With --finished-only every table and figure uses the finished runs alone");
  expect_contains(ma, "horizon H = 6 target episodes");
  EXPECT_EQ(ma.find("still being written"), std::string::npos) << ma;
  const std::size_t ta = ma.find("## 1."), tb = mb.find("## 1.");
  ASSERT_NE(ta, std::string::npos);
  ASSERT_NE(tb, std::string::npos);
  EXPECT_EQ(ma.substr(ta), mb.substr(tb));
  // Without the flag the stopped seed cuts every comparison to its 3 episodes.
  ASSERT_EQ(run_msp("report --no-figures " + q(a)).code, 0);
  expect_contains(slurp(a / "report.md"), "horizon H = 3 target episodes");
  // Nothing finished: a clear error, not an empty report.
  for (const auto& run : {run_dir(a, "no-selfplay", 1), run_dir(a, "no-selfplay", 2), run_dir(a, "selfplay", 1)}) {
    fs::remove(run / "summary.json");
  }
  const auto none = run_msp("report --no-figures --finished-only " + q(a));
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("--finished-only leaves the others out"), std::string::npos) << none.err;
}

TEST(ReportCli, NoFiguresWritesScriptsOnly) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  const auto r = run_msp("report --no-figures " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(exp / "figures" / "reward_episodes.gp"));
  EXPECT_TRUE(fs::exists(exp / "figures" / "reward_episodes.dat"));
  EXPECT_FALSE(fs::exists(exp / "figures" / "reward_episodes.png"));
  for (const auto& l : figure_links(slurp(exp / "report.md"))) EXPECT_TRUE(fs::exists(exp / l)) << l;
}

TEST(ReportCli, NotAnExperimentFolder) {
  ScratchDir scratch("report");
  const auto r = run_msp("report " + q(scratch.path()));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not an experiment folder"), std::string::npos) << r.err;
}

TEST(ReportCli, MalformedLogLineNamesFileAndLine) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  const fs::path log = run_dir(exp, "selfplay", 1) / "log.jsonl";
  std::istringstream in(slurp(log));
  std::string out, line;
  for (int n = 1; std::getline(in, line); ++n)
    out += (n == 3 ? std::string("{\"kind\":\"target\",\"episode\":") : line) + "\n";
  write_file(log, out);
  const auto r = run_msp("report " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find((fs::path("runs") / "selfplay" / "seed-1" / "log.jsonl").string() + ":3:"), std::string::npos)
      << r.err;

  // A finished run's unterminated, broken last line is an error too.
  make_experiment(exp);
  const std::string good = slurp(log);
  write_file(log, good + "{\"kind\":\"tar");
  const auto t = run_msp("report " + q(exp));
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.err.find("log.jsonl:"), std::string::npos) << t.err;

  // A target episode out of order.
  write_file(log,
             good + "{\"kind\":\"target\",\"episode\":9,\"reward\":0,\"steps\":1,\"solved\":false,\"env_steps\":99}\n");
  const auto o = run_msp("report " + q(exp));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("target episode 9 where episode 7 was expected"), std::string::npos) << o.err;
}

// Note [parallel load] in reports/report.cpp: the logs are read by several threads, and the report and its
// data of record are the same byte for byte whatever their number; of two broken logs the first in run
// order is the one named, however the threads finish.
TEST(ReportCli, TheReportIsTheSameForAnyNumberOfReadingThreads) {
  ScratchDir scratch("report-jobs");
  const fs::path exp = scratch.path() / "exp";
  make_paper_experiment(exp);
  ASSERT_EQ(run_msp("report --no-figures -j 1 " + q(exp)).code, 0);
  const std::string md1 = slurp(exp / "report.md"), data1 = slurp(exp / "report-data.json");
  for (const char* jobs : {"2", "5", "0"}) {
    const auto r = run_msp(std::string("report --no-figures -j ") + jobs + " " + q(exp));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(slurp(exp / "report.md"), md1) << "-j " << jobs;
    EXPECT_EQ(slurp(exp / "report-data.json"), data1) << "-j " << jobs;
  }
  make_experiment(exp);
  for (const char* label : {"selfplay", "no-selfplay"}) {
    const fs::path log = run_dir(exp, label, 1) / "log.jsonl";
    write_file(log, slurp(log) + "{\"kind\":\"tar\n");
  }
  for (const char* jobs : {"1", "4"}) {
    const auto r = run_msp(std::string("report -j ") + jobs + " " + q(exp));
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find((fs::path("runs") / "no-selfplay" / "seed-1" / "log.jsonl").string()), std::string::npos)
        << "-j " << jobs << ": " << r.err;
  }
  EXPECT_NE(run_msp("report -j -1 " + q(exp)).code, 0);
}

TEST(ReportCli, NoTargetEpisodesAtAll) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  for (const HandRun& h : kRuns) {
    const fs::path d = run_dir(exp, h.setting, h.seed);
    fs::remove(d / "summary.json");
    write_file(d / "log.jsonl", "");
  }
  const auto r = run_msp("report " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("has finished a target episode yet"), std::string::npos) << r.err;
}

TEST(ReportCli, MissingGnuplotIsAClearError) {
  ScratchDir scratch("report");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  const auto r = run_msp("report --gnuplot /nonexistent/gnuplot " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent/gnuplot"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--no-figures"), std::string::npos) << r.err;
  // The tables are still written, pointing at the scripts instead of images.
  const std::string md = slurp(exp / "report.md");
  expect_contains(md, "**Figures were not drawn:**");
  expect_contains(md, "| selfplay (2 seeds) | -2.250 ± 0.354 |");
  for (const auto& l : figure_links(md)) EXPECT_TRUE(fs::exists(exp / l)) << l;

  // A gnuplot that runs but fails: its exit status is checked.
  const auto f = run_msp("report --gnuplot /bin/false " + q(exp));
  EXPECT_EQ(f.code, 2);
  EXPECT_NE(f.err.find("gnuplot failed"), std::string::npos) << f.err;
}

TEST(ReportCli, HelpHasAnExample) {
  const auto r = run_msp("report --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("msp report runs/demo"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--no-figures"), std::string::npos);
}

}  // namespace

namespace {

// report-data.json (Note [report data]): the hand-made experiment's values as
// the tables give them, wall time summed over a run's processes, the log's
// digest; and the hyper-parameter table (Note [hyper-parameter table]).
// Section 5's differences and the paper's ratio in the data of record: the hand-made experiment with a
// memory label whose tasks are twice as far (moves 2 and 6, 4 and 0: per-run means 4 and 2, mean 3, against
// selfplay's 1.5; the joint PCA's first axis is the first entry, so these are the PCA distances).
TEST(ReportCli, TheDataOfRecordComparesTheExplorationOfTwoLabels) {
  ScratchDir scratch("report-data-memory");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  std::string toml = slurp(exp / "experiment.toml");
  toml.replace(toml.find("\"selfplay\"]"), 11, "\"selfplay\", \"memory\"]");
  write_file(exp / "experiment.toml",
             toml + "compare = [[\"memory\", \"selfplay\"], [\"selfplay\", \"no-selfplay\"]]\n");
  std::string manifest = slurp(exp / "experiment.json");
  const std::string last = "\"dir\": \"runs/selfplay/seed-2\"}";
  manifest.replace(manifest.find(last), last.size(),
                   last +
                       ",\n    {\"name\": \"memory/seed-1\", \"setting\": \"memory\", \"seed\": 1, \"dir\": "
                       "\"runs/memory/seed-1\"},\n    {\"name\": \"memory/seed-2\", \"setting\": \"memory\", "
                       "\"seed\": 2, \"dir\": \"runs/memory/seed-2\"}");
  write_file(exp / "experiment.json", manifest);
  const std::vector<std::vector<std::pair<int, int>>> moves{{{0, 2}, {0, 6}}, {{0, 4}, {2, 2}}};
  for (int seed = 1; seed <= 2; ++seed) {
    const fs::path from = run_dir(exp, "selfplay", seed), to = run_dir(exp, "memory", seed);
    fs::create_directories(to);
    for (const char* f : {"log.jsonl", "timing.jsonl", "summary.json"}) fs::copy_file(from / f, to / f);
    const auto cfg =
        run_msp("train --print-config --set env=acrobot --set setting=memory --set seed=" + std::to_string(seed) +
                " --set target_episodes=6 --set target_max_steps=20 --set batch_size=2");
    ASSERT_EQ(cfg.code, 0) << cfg.err;
    write_file(to / "config.toml", cfg.out);
    std::string ex;
    for (std::size_t k = 0; k < 2; ++k) {
      const auto [a, b] = moves[static_cast<std::size_t>(seed - 1)][k];
      ex += "{\"episode\":" + std::to_string(k + 1) + ",\"start\":[" + std::to_string(a) +
            ",0.0,1.0,0.0,0.0,0.0],\"end\":[" + std::to_string(b) + ",0.0,1.0,0.0,0.0,0.0]}\n";
    }
    write_file(to / "exploration.jsonl", ex);
  }
  const auto r = run_msp("report --no-figures " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto d = nlohmann::json::parse(slurp(exp / "report-data.json"));
  const auto& ex = d.at("exploration").at("labels");
  EXPECT_NEAR(ex.at("selfplay").at("mean").get<double>(), 1.5, 1e-9);
  EXPECT_NEAR(ex.at("memory").at("mean").get<double>(), 3.0, 1e-9);
  EXPECT_NEAR(ex.at("memory").at("ratio_to_selfplay").get<double>(), 2.0, 1e-9);
  EXPECT_FALSE(ex.at("selfplay").contains("ratio_to_selfplay"));
  EXPECT_NEAR(d.at("exploration").at("paper_ratio").get<double>(), 0.1079 / 0.0192, 1e-12);  // paper = "acrobot"
  int rows = 0;
  for (const auto& c : d.at("comparisons")) {
    if (c.at("where") != "exploration") continue;
    ++rows;  // only memory − selfplay: no-selfplay has no exploration data
    EXPECT_EQ(c.at("a"), "memory");
    EXPECT_EQ(c.at("b"), "selfplay");
    EXPECT_NEAR(c.at("diff").get<double>(), 1.5, 1e-9);
    EXPECT_EQ(c.at("positive"), true);
  }
  EXPECT_EQ(rows, 1);
  // The ratio is to the self-play label of the same preset: with the memory runs under `reference-code` and
  // no self-play label of that preset, there is none.
  write_file(exp / "experiment.toml",
             slurp(exp / "experiment.toml") +
                 "\n[experiment.set.memory]\nsetting = \"memory\"\npreset = \"reference-code\"\n");
  for (int seed = 1; seed <= 2; ++seed) {
    const auto cfg = run_msp(
        "train --print-config --set env=acrobot --set setting=memory --set preset=reference-code "
        "--set seed=" +
        std::to_string(seed) + " --set target_episodes=6 --set target_max_steps=20 --set batch_size=2");
    ASSERT_EQ(cfg.code, 0) << cfg.err;
    write_file(run_dir(exp, "memory", seed) / "config.toml", cfg.out);
  }
  const auto r2 = run_msp("report --no-figures " + q(exp));
  ASSERT_EQ(r2.code, 0) << r2.err;
  const auto d2 = nlohmann::json::parse(slurp(exp / "report-data.json"));
  EXPECT_FALSE(d2.at("exploration").at("labels").at("memory").contains("ratio_to_selfplay")) << d2["exploration"];
}

TEST(ReportCli, TheDataOfRecordHoldsWhatTheTablesSay) {
  ScratchDir scratch("report-data");
  const fs::path exp = scratch.path() / "exp";
  make_experiment(exp);
  { std::ofstream(exp / "experiment.toml", std::ios::app) << "solve_threshold = -1.0\nsolve_window = 2\n"; }
  // Two processes: the first ran 2.0 s, the second (resumed) 3.0 s.
  write_file(
      run_dir(exp, "selfplay", 1) / "timing.jsonl",
      "{\"kind\":\"start\",\"cpu\":\"Test CPU\",\"hardware_threads\":2,\"compiler\":\"GCC 12.2.0\",\"zstd\":\"1\"}\n"
      "{\"kind\":\"checkpoint\",\"elapsed_s\":2.0}\n"
      "{\"kind\":\"start\",\"cpu\":\"Other CPU\",\"hardware_threads\":4,\"compiler\":\"GCC 12.2.0\",\"zstd\":\"1\"}\n"
      "{\"kind\":\"checkpoint\",\"elapsed_s\":1.5}\n{\"kind\":\"finished\",\"elapsed_s\":3.0}\n");
  // An older msp's timing without start lines: elapsed_s falling begins a process.
  write_file(run_dir(exp, "selfplay", 2) / "timing.jsonl",
             "{\"kind\":\"checkpoint\",\"elapsed_s\":4.0}\n{\"kind\":\"checkpoint\",\"elapsed_s\":0.5}\n"
             "{\"kind\":\"finished\",\"elapsed_s\":1.0}\n");
  const auto r = run_msp("report " + q(exp) + " --no-figures -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto d = nlohmann::json::parse(slurp(exp / "report-data.json"));
  EXPECT_EQ(d["schema"], "msp-report-data/1");
  EXPECT_EQ(d["horizon"], 6);
  EXPECT_EQ(d["seeds"], nlohmann::json::array({1, 2}));
  // Section 1's cells: no-selfplay at 4 is -2.000 ± 0.707 (two seeds).
  const auto& ns = d["labels"]["no-selfplay"];
  EXPECT_EQ(ns["checkpoints"][1]["episode"], 4);
  EXPECT_DOUBLE_EQ(ns["checkpoints"][1]["mean"].get<double>(), -2.0);
  EXPECT_NEAR(ns["checkpoints"][1]["std"].get<double>(), 0.7071067811865476, 1e-12);
  EXPECT_EQ(ns["checkpoints"][1]["n"], 2);
  const auto find_run = [&](const std::string& name) {
    for (const auto& run : d["runs"]) {
      if (run["name"] == name) return run;
    }
    return nlohmann::json();
  };
  const auto s1 = find_run("selfplay/seed-1"), s2 = find_run("selfplay/seed-2"), n1 = find_run("no-selfplay/seed-1");
  ASSERT_TRUE(s1.is_object() && s2.is_object() && n1.is_object());
  EXPECT_DOUBLE_EQ(s1["wall_s"].get<double>(), 5.0);
  EXPECT_EQ(s1["processes"], 2);
  EXPECT_EQ(s1["host"]["cpu"], "Other CPU");
  EXPECT_DOUBLE_EQ(s2["wall_s"].get<double>(), 5.0);
  EXPECT_EQ(s2["processes"], 2);
  EXPECT_TRUE(s2["host"].is_null());
  EXPECT_EQ(n1["updates"], 4);  // alice 1 + bob 3 (summary.json)
  EXPECT_EQ(n1["env_steps"], 60);
  EXPECT_EQ(n1["target_episodes_solved"], 0);
  // Bob's update lines follow target episodes 2, 4 and 6: one update is logged before episode 4's line.
  EXPECT_EQ(n1["checkpoints"][1]["updates"], 1);
  EXPECT_EQ(n1["log_sha256"], io::sha256_hex(slurp(run_dir(exp, "no-selfplay", 1) / "log.jsonl")));
  // Solved (a 2-episode mean of -1.0): no-selfplay seed 1 at episode 5 (50 steps, 2 updates before it),
  // seed 2 never; selfplay seed 1 at 4 (48 steps, 1 update), seed 2 at 5 (60 steps, 2 updates). The
  // common horizons are the shortest run's 60 steps and the 2 updates logged before every run's last episode.
  // Each label's resolved configuration, nested by the keys' dots.
  EXPECT_EQ(d["labels"]["selfplay"]["config"]["setting"], "selfplay");
  EXPECT_EQ(d["labels"]["selfplay"]["config"]["batch_size"], "2");
  EXPECT_TRUE(d["labels"]["selfplay"]["config"]["loss"]["gamma"].is_string());
  EXPECT_FALSE(d["labels"]["selfplay"]["config"].contains("seed"));
  EXPECT_EQ(d["step_horizon"], 60);
  EXPECT_EQ(d["update_horizon"], 2);
  EXPECT_EQ(ns["solved"]["count"], 1);
  EXPECT_EQ(ns["solved"]["count_by_step_horizon"], 1);
  EXPECT_EQ(d["labels"]["selfplay"]["solved"]["count"], 2);
  EXPECT_EQ(d["labels"]["selfplay"]["solved"]["count_by_step_horizon"], 2);
  EXPECT_EQ(d["labels"]["selfplay"]["solved"]["count_by_update_horizon"], 2);
  // Section 3's crossings of -1.6 (window 2): no-selfplay {4, censored}, selfplay {3, 4}.
  EXPECT_EQ(ns["threshold_reached"]["count"], 1);
  EXPECT_EQ(ns["threshold_reached"]["of"], 2);
  EXPECT_EQ(ns["threshold_reached"]["episodes"], nlohmann::json({4}));
  EXPECT_EQ(d["labels"]["selfplay"]["threshold_reached"]["episodes"], nlohmann::json({3, 4}));
  // The same on the three axes (sections 3 and 3b): ns {4, censored 6} episodes, {40, censored 60} steps;
  // sp {3, 4} episodes, {36, 48} steps; selfplay - no-selfplay in steps -8 [-24, 8].
  const auto& by_steps = ns["threshold_reached"]["by_env_steps"];
  EXPECT_EQ(by_steps["reached"], 1);
  EXPECT_EQ(by_steps["horizon"], 60);
  EXPECT_DOUBLE_EQ(by_steps["restricted_mean"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(ns["threshold_reached"]["by_target_episodes"]["restricted_mean"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(d["labels"]["selfplay"]["threshold_reached"]["by_env_steps"]["restricted_mean"].get<double>(), 42.0);
  EXPECT_TRUE(ns["threshold_reached"].contains("by_updates"));
  bool steps_cmp = false;
  for (const auto& c : d["comparisons"]) {
    if (c["where"] != "threshold_env_steps" || c["a"] != "selfplay") continue;
    steps_cmp = true;
    EXPECT_DOUBLE_EQ(c["diff"].get<double>(), -8.0);
    EXPECT_DOUBLE_EQ(c["ci_lo"].get<double>(), -24.0);
    EXPECT_DOUBLE_EQ(c["ci_hi"].get<double>(), 8.0);
    EXPECT_EQ(c["positive"], false);
    EXPECT_EQ(c["interval_excludes_zero"], false);
  }
  EXPECT_TRUE(steps_cmp) << d["comparisons"].dump();
  // Section 5's table: per-run mean PCA distances 2 and 1, one axis explaining all.
  EXPECT_EQ(d["exploration"]["labels"]["selfplay"]["n"], 2);
  EXPECT_NEAR(d["exploration"]["labels"]["selfplay"]["mean"].get<double>(), 1.5, 1e-9);
  EXPECT_NEAR(d["exploration"]["labels"]["selfplay"]["std"].get<double>(), 0.7071067811865476, 1e-9);
  EXPECT_NEAR(d["exploration"]["pc1_explained"].get<double>(), 1.0, 1e-9);
  EXPECT_FALSE(d["exploration"]["labels"].contains("no-selfplay"));
  EXPECT_EQ(s1["solved"]["env_steps"], 48);
  EXPECT_EQ(s1["solved"]["updates"], 1);
  // The comparison at the horizon: selfplay - no-selfplay of the final windows.
  bool found = false;
  for (const auto& c : d["comparisons"]) {
    if (c["where"] == "final" && c["a"] == "selfplay" && c["b"] == "no-selfplay") {
      found = true;
      EXPECT_EQ(c["n_a"], 2);
      EXPECT_TRUE(c["p_permutation"].is_number());
    }
  }
  EXPECT_TRUE(found) << d["comparisons"].dump();

  const std::string md = slurp(exp / "report.md");
  expect_contains(md, "## 3c. Optimizer updates to reach the reward threshold");
  expect_contains(md, "update horizon U = 2 optimizer updates");
  expect_contains(md, "## Hyper-parameters");
  expect_contains(md, "| `setting` | memory | memory | no-selfplay | selfplay |");
  expect_contains(md, "| `target_episodes` | 10000 | 10000 | 6 | 6 |");
}

}  // namespace
