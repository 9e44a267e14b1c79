// Environment-dependent defaults on the command line: `--print-config` shows
// each environment's values with their origin, `--list-keys` lists them per
// environment, a run with no other key uses them, and the paper configs that
// dropped the keys now defaults resolve to the same runs, with the same log
// bytes, as the same configs before (test/data/configs-before-env-defaults/).
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli_util.h"

namespace {

using msp_cli_test::config_lines;
using msp_cli_test::config_values;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::write;
namespace fs = std::filesystem;

TEST(EnvDefaultsCli, PrintConfigShowsEachEnvironmentsDefaultsAndTheirOrigin) {
  struct Row {
    const char* env;
    const char *cap, *batch, *features, *t_max, *ratio, *threshold;
  };
  for (const Row& r : {Row{"mazebase-lightkey", "50", "256", "50", "80", "4", "0.1"},
                       Row{"acrobot", "1000", "1", "10", "2000", "100", "0.1"},
                       Row{"cartpole", "500", "1", "10", "1000", "100", "0.1"},
                       Row{"mountaincar", "200", "1", "10", "400", "100", "0.2"}}) {
    const auto p = run_msp(std::string("train --print-config --set env=") + r.env);
    ASSERT_EQ(p.code, 0) << p.err;
    const auto k = config_lines(p.out);
    const std::string env_origin = std::string("env default (") + r.env + ")";
    const std::pair<const char*, const char*> expect[] = {
        {"target_max_steps", r.cap},        {"batch_size", r.batch},
        {"network.features", r.features},   {"selfplay.t_max", r.t_max},
        {"schedule.target_ratio", r.ratio}, {"selfplay.success_threshold", r.threshold}};
    for (const auto& [key, value] : expect) {
      EXPECT_EQ(k.at(key).value, value) << r.env << " " << key;
      EXPECT_EQ(k.at(key).origin, env_origin) << r.env << " " << key;
    }
    EXPECT_EQ(k.at("env").origin, "--set") << r.env;
    EXPECT_EQ(k.at("loss.gamma").origin, "preset paper") << r.env;
    EXPECT_EQ(k.at("seed").origin, "default") << r.env;
  }
}

// An environment msp cannot make is refused before --print-config shows a configuration of it.
TEST(EnvDefaultsCli, PrintConfigRefusesAnUnknownEnvironment) {
  const auto p = run_msp("train --print-config --set env=chess");
  EXPECT_EQ(p.code, 2);
  EXPECT_NE(p.err.find("unknown environment 'chess' (known: acrobot, cartpole, mazebase-lightkey, mountaincar)"),
            std::string::npos)
      << p.err;
  EXPECT_TRUE(p.out.empty()) << p.out;
}

TEST(EnvDefaultsCli, OriginsFollowTheOverrideOrder) {
  ScratchDir d("env-order");
  const auto f = write(d.path() / "c.toml",
                       "env = \"acrobot\"\npreset = \"reference-code\"\nbatch_size = 4\n"
                       "[network]\nfeatures = 20\n");
  const auto p = run_msp("train --print-config --config " + q(f) + " --set network.features=30");
  ASSERT_EQ(p.code, 0) << p.err;
  const auto k = config_lines(p.out);
  const std::string file = "file " + f.string();
  EXPECT_EQ(k.at("network.features").value, "30");
  EXPECT_EQ(k.at("network.features").origin, "--set");
  EXPECT_EQ(k.at("batch_size").value, "4");
  EXPECT_EQ(k.at("batch_size").origin, file);
  EXPECT_EQ(k.at("loss.gamma").value, "0.1");
  EXPECT_EQ(k.at("loss.gamma").origin, "preset reference-code");
  EXPECT_EQ(k.at("target_max_steps").value, "1000");
  EXPECT_EQ(k.at("target_max_steps").origin, "env default (acrobot)");
  // Without the --set and the file's width: the preset's 128 over the env's 10.
  const auto g = write(d.path() / "g.toml", "env = \"acrobot\"\npreset = \"reference-code\"\n");
  const auto kg = config_lines(run_msp("train --print-config --config " + q(g)).out);
  EXPECT_EQ(kg.at("network.features").value, "128");
  EXPECT_EQ(kg.at("network.features").origin, "preset reference-code");
  // --preset is named as such.
  const auto kp = config_lines(run_msp("train --print-config --preset reference-code --set env=cartpole").out);
  EXPECT_EQ(kp.at("preset").origin, "--preset");
  EXPECT_EQ(kp.at("network.features").value, "10");
}

TEST(EnvDefaultsCli, ListKeysShowsThePerEnvironmentDefaults) {
  const auto r = run_msp("train --list-keys");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("target_max_steps = 50  # env default: acrobot 1000, cartpole 500, mazebase-lightkey 50, "
                       "mountaincar 200\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("batch_size = 256  # env default: acrobot 1, cartpole 1, mazebase-lightkey 256, "
                       "mountaincar 1\n"),
            std::string::npos);
  EXPECT_NE(r.out.find("selfplay.success_threshold = 0.1  # env default: acrobot 0.1, cartpole 0.1, "
                       "mazebase-lightkey 0.1, mountaincar 0.2\n"),
            std::string::npos);
  EXPECT_NE(r.out.find("\nloss.gamma = 0.99\n"), std::string::npos);
}

// The trap: a MountainCar run with no other key used to be capped at
// MazeBase's 50 steps. Now every target episode of a random policy lasts
// gym's 200.
TEST(EnvDefaultsCli, MountainCarRunWithNoOtherKeyHasGymsCap) {
  ScratchDir d("mcar");
  const auto run = d.path() / "run";
  const auto r =
      run_msp("train -q --set env=mountaincar --set setting=no-selfplay --set target_episodes=3 --out " + q(run));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(config_values(slurp(run / "config.toml")).at("target_max_steps"), "200");
  std::istringstream log(msp_cli_test::log_text(run));
  std::string line;
  int targets = 0;
  while (std::getline(log, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j["kind"] != "target") continue;
    ++targets;
    EXPECT_EQ(j["steps"], 200) << line;
    EXPECT_EQ(j["reward"], -200.0) << line;
  }
  EXPECT_EQ(targets, 3);
}

// The lines of a config file that configure runs: neither comments nor blank
// lines nor the [report] table (which only chooses what `msp report` prints).
std::string run_lines(const std::string& toml) {
  std::istringstream in(toml);
  std::string line, out;
  bool report = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') report = line == "[report]";
    if (report || line.empty() || line[0] == '#') continue;
    out += line + "\n";
  }
  return out;
}

// `key = N` on its own line of `text` becomes `key = value`.
void replace_line(std::string& text, const std::string& key, const std::string& value) {
  const std::regex re("(^|\n)" + key + " = [^\n]*");
  ASSERT_TRUE(std::regex_search(text, re)) << key;
  text = std::regex_replace(text, re, "$1" + key + " = " + value);
}

// Every config that lost keys to the environment defaults runs the same
// experiment as before, byte for byte, at a tiny budget (1 seed, a few target
// episodes; everything else as written). The "before" copies are the files
// as they were up to the change.
TEST(EnvDefaultsCli, ConfigsWithoutTheDefaultKeysGiveTheSameLogsAsBefore) {
  const fs::path before_dir = msp_cli_test::source_dir() / "test" / "data" / "configs-before-env-defaults";
  ASSERT_TRUE(fs::exists(before_dir));
  int compared = 0;
  for (const auto& entry : fs::directory_iterator(before_dir)) {
    const std::string name = entry.path().filename().string();
    std::string before = slurp(entry.path());
    std::string after = slurp(msp_cli_test::source_dir() / "configs" / name);
    ASSERT_FALSE(after.empty()) << name;
    if (name.rfind("paper-", 0) == 0) {
      EXPECT_LT(run_lines(after).size(), run_lines(before).size()) << name << " is not shorter";
    }
    ScratchDir d("before-after");
    for (std::string* t : {&before, &after}) {
      replace_line(*t, "target_episodes", "3");
      replace_line(*t, "seeds", "[1]");
    }
    const auto fb = write(d.path() / "before.toml", before);
    const auto fa = write(d.path() / "after.toml", after);
    const auto rb = run_msp("experiment -q -j 2 " + q(fb) + " --out " + q(d.path() / "b"));
    ASSERT_EQ(rb.code, 0) << name << ": " << rb.err;
    const auto ra = run_msp("experiment -q -j 2 " + q(fa) + " --out " + q(d.path() / "a"));
    ASSERT_EQ(ra.code, 0) << name << ": " << ra.err;
    const auto manifest = nlohmann::json::parse(slurp(d.path() / "a" / "experiment.json"));
    ASSERT_FALSE(manifest["runs"].empty()) << name;
    for (const auto& run : manifest["runs"]) {
      const fs::path rel = run["dir"].get<std::string>();
      const std::string log_a = msp_cli_test::log_text(d.path() / "a" / rel);
      EXPECT_FALSE(log_a.empty()) << name << " " << rel;
      EXPECT_EQ(log_a, msp_cli_test::log_text(d.path() / "b" / rel)) << name << " " << rel;
      EXPECT_EQ(config_values(slurp(d.path() / "a" / rel / "config.toml")),
                config_values(slurp(d.path() / "b" / rel / "config.toml")))
          << name << " " << rel;
      ++compared;
    }
    // The folder the old file ran in resumes under the new file (resolved,
    // not textual, comparison): its runs are all done.
    const auto resumed = run_msp("experiment -j 2 " + q(fa) + " --out " + q(d.path() / "b"));
    EXPECT_EQ(resumed.code, 0) << name << ": " << resumed.err;
    EXPECT_NE(resumed.err.find("already done"), std::string::npos) << resumed.err;
  }
  EXPECT_GE(compared, 20);
}

TEST(EnvDefaultsCli, AnExperimentFolderStillRefusesAnotherConfiguration) {
  ScratchDir d("exp-other");
  const std::string text =
      "env = \"mountaincar\"\ntarget_episodes = 2\n[experiment]\nname = \"x\"\n"
      "settings = [\"no-selfplay\"]\nseeds = [1]\n";
  const auto f = write(d.path() / "e.toml", text);
  ASSERT_EQ(run_msp("experiment -q " + q(f) + " --out " + q(d.path() / "x")).code, 0);
  // Same runs, other text (a comment, an explicit default): accepted.
  const auto same = write(d.path() / "same.toml", "# a comment\ntarget_max_steps = 200\n" + text);
  EXPECT_EQ(run_msp("experiment -q " + q(same) + " --out " + q(d.path() / "x")).code, 0);
  // Other runs: refused with one line.
  const auto other = write(d.path() / "other.toml", "target_max_steps = 50\n" + text);
  const auto r = run_msp("experiment -q " + q(other) + " --out " + q(d.path() / "x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("configures otherwise"), std::string::npos) << r.err;
}

// The positive-control experiments run as written (a tiny budget, one seed)
// and resolve to what their comments say: the target task's own options,
// the original's settings on the unsuffixed labels, the paper preset's on
// the -paper ones.
TEST(ControlConfigs, RunAtATinyBudgetWithTheirSettings) {
  for (const std::string name : {"control-mountaincar", "control-lightkey"}) {
    ScratchDir d(name);
    std::string text = slurp(msp_cli_test::source_dir() / "configs" / (name + ".toml"));
    ASSERT_FALSE(text.empty()) << name;
    replace_line(text, "target_episodes", "2");
    replace_line(text, "seeds", "[1]");
    const auto f = write(d.path() / "c.toml", text);
    const auto r = run_msp("experiment -q -j 2 " + q(f) + " --out " + q(d.path() / "x"));
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    // ... and report, with their [report] tables (comparisons, thresholds).
    const auto rep = run_msp("report -q --no-figures --resamples 200 " + q(d.path() / "x"));
    ASSERT_EQ(rep.code, 0) << name << ": " << rep.err;
    EXPECT_NE(slurp(d.path() / "x" / "report.md").find("selfplay-repeat − no-selfplay"), std::string::npos) << name;
    const bool mc = name == "control-mountaincar";
    for (const std::string label : {"no-selfplay", "selfplay-repeat", "selfplay-reverse", "no-selfplay-paper",
                                    "selfplay-repeat-paper", "selfplay-reverse-paper"}) {
      const auto k = config_values(slurp(d.path() / "x" / "runs" / label / "seed-1" / "config.toml"));
      ASSERT_FALSE(k.empty()) << name << " " << label;
      EXPECT_EQ(k.at("target.env_options"), mc ? "reward=sparse" : "goal_side=far") << label;
      EXPECT_EQ(k.at("env_options"), "") << label;
      EXPECT_EQ(k.at("target_max_steps"), mc ? "500" : "50") << label;
      const bool paper = label.size() > 6 && label.substr(label.size() - 6) == "-paper";
      EXPECT_EQ(k.at("schedule.kind"), paper ? "alternate" : "mixed") << label;
      EXPECT_EQ(k.at("alice.optim.kind"), paper ? "adam" : "rmsprop") << label;
      EXPECT_EQ(k.at("bob.optim.lr"), paper ? "0.001" : "0.003") << label;
      EXPECT_EQ(k.at("loss.gamma"), paper ? "0.99" : "1.0") << label;
      EXPECT_EQ(k.at("loss.entropy_beta"), paper ? "0.0" : "0.003") << label;
      if (!paper) {
        EXPECT_EQ(k.at("schedule.mixed_target_prob"), mc ? "0.1" : "0.2") << label;
        EXPECT_EQ(k.at("selfplay.reward_scale"), mc ? "0.01" : "0.1") << label;
      }
      if (label.find("reverse") != std::string::npos) {
        EXPECT_EQ(k.at("selfplay.mode"), "reverse") << label;
      }
      if (label.find("repeat") != std::string::npos) {
        EXPECT_EQ(k.at("selfplay.mode"), "repeat") << label;
      }
    }
    const auto m = config_values(
        slurp(d.path() / "x" / "runs" / (mc ? "memory-reverse" : "memory-repeat") / "seed-1" / "config.toml"));
    EXPECT_EQ(m.at("setting"), "memory") << name;
    EXPECT_EQ(m.at("selfplay.success_threshold"), mc ? "0.2" : "0.1") << name;
    if (!mc) continue;
    // MountainCar's variants of Bob's success test, on the original's settings.
    for (const std::string label :
         {"selfplay-repeat-aftertest", "selfplay-reverse-aftertest", "selfplay-repeat-norm", "selfplay-reverse-norm"}) {
      const auto k = config_values(slurp(d.path() / "x" / "runs" / label / "seed-1" / "config.toml"));
      ASSERT_FALSE(k.empty()) << label;
      const bool norm = label.find("-norm") != std::string::npos;
      EXPECT_EQ(k.at("selfplay.mode"), label.find("repeat") != std::string::npos ? "repeat" : "reverse") << label;
      EXPECT_EQ(k.at("schedule.kind"), "mixed") << label;
      EXPECT_EQ(k.at("selfplay.reward_scale"), "0.01") << label;
      EXPECT_EQ(k.at("selfplay.success_at_start"), "false") << label;
      EXPECT_EQ(k.at("selfplay.success_test"), norm ? "normalized" : "all") << label;
      EXPECT_EQ(k.at("selfplay.success_threshold"), norm ? "0.087" : "0.2") << label;
    }
    const auto def = config_values(slurp(d.path() / "x" / "runs" / "selfplay-repeat" / "seed-1" / "config.toml"));
    EXPECT_EQ(def.at("selfplay.success_at_start"), "true");
    // The repeat-mode variants of the normalised test: one cause each.
    struct Variant {
      const char* label;
      const char* key;
      const char* value;
    };
    for (const Variant& v : {Variant{"selfplay-repeat-norm-c10x", "selfplay.reward_scale", "0.1"},
                             Variant{"selfplay-repeat-norm-c100x", "selfplay.reward_scale", "1.0"},
                             Variant{"selfplay-repeat-norm-tmax100", "selfplay.t_max", "100"},
                             Variant{"selfplay-repeat-norm-alternate", "schedule.kind", "alternate"},
                             Variant{"selfplay-repeat-tight", "selfplay.success_threshold", "0.02"},
                             Variant{"selfplay-reverse-tight", "selfplay.success_threshold", "0.02"},
                             Variant{"memory-repeat-tight", "memory.grad", "detach"},
                             Variant{"memory-learned-repeat-tight", "memory.grad", "window"}}) {
      const auto k = config_values(slurp(d.path() / "x" / "runs" / v.label / "seed-1" / "config.toml"));
      ASSERT_FALSE(k.empty()) << v.label;
      EXPECT_EQ(k.at(v.key), v.value) << v.label;
      EXPECT_EQ(k.at("selfplay.success_test"), "normalized") << v.label;
      EXPECT_EQ(k.at("selfplay.success_at_start"), "false") << v.label;
      EXPECT_EQ(k.at("selfplay.mode"), std::string(v.label).find("reverse") != std::string::npos ? "reverse" : "repeat")
          << v.label;
    }
  }
}

// The Light Key -small labels play the original README's map; the two
// memory-question files and the threshold sweep run exactly
// control-mountaincar's and control-lightkey's runs of their shared labels
// (those runs can be copied in).
TEST(ControlConfigs, SmallLightKeyAndTheMemoryFilesResolveAsTheirCommentsSay) {
  ScratchDir d("control-extra");
  for (const std::string name : {"control-lightkey", "control-lightkey-small", "control-mountaincar",
                                 "control-mountaincar-memory", "control-mountaincar-threshold"}) {
    std::string text = slurp(msp_cli_test::source_dir() / "configs" / (name + ".toml"));
    ASSERT_FALSE(text.empty()) << name;
    replace_line(text, "target_episodes", "2");
    replace_line(text, "seeds", "[1]");
    const auto f = write(d.path() / (name + ".toml"), text);
    const std::string only =
        name == "control-lightkey" ? " --only no-selfplay-small --only selfplay-reverse-small"
        : name == "control-lightkey-small"
            ? " --only no-selfplay-small --only selfplay-reverse-small --only memory-repeat-small"
              " --only memory-learned-repeat-small"
        : name == "control-mountaincar-threshold" ? " --only no-selfplay --only selfplay-repeat-tight"
        : name == "control-mountaincar-memory"
            ? " --only selfplay-repeat-tight --only memory-repeat-tight --only memory-learned-repeat-tight"
            : " --only no-selfplay --only selfplay-repeat-tight --only memory-repeat-tight"
              " --only memory-learned-repeat-tight";
    const auto r = run_msp("experiment -q -j 2 " + q(f) + " --out " + q(d.path() / name) + only);
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    const auto rep = run_msp("report -q --no-figures --resamples 200 " + q(d.path() / name));
    ASSERT_EQ(rep.code, 0) << name << ": " << rep.err;
  }
  for (const std::string label : {"no-selfplay-small", "selfplay-reverse-small"}) {
    const auto k = config_values(slurp(d.path() / "control-lightkey" / "runs" / label / "seed-1" / "config.toml"));
    ASSERT_FALSE(k.empty()) << label;
    EXPECT_EQ(k.at("env_options"), "width=6;height=6;block_pct=0;water_pct=0") << label;
    EXPECT_EQ(k.at("target.env_options"), "goal_side=far") << label;
    EXPECT_EQ(k.at("target_max_steps"), "40") << label;
    EXPECT_EQ(k.at("selfplay.t_max"), "40") << label;
    EXPECT_EQ(config_values(slurp(d.path() / "control-lightkey-small" / "runs" / label / "seed-1" / "config.toml")), k)
        << label;
    EXPECT_EQ(msp_cli_test::log_text(d.path() / "control-lightkey" / "runs" / label / "seed-1"),
              msp_cli_test::log_text(d.path() / "control-lightkey-small" / "runs" / label / "seed-1"))
        << label;
  }
  // The 6x6 file's own threshold, above that map's floor of -4.0.
  EXPECT_NE(slurp(d.path() / "control-lightkey-small" / "report.md").find("reaches -2.000 (report.solve_threshold"),
            std::string::npos);
  for (const std::string label : {"memory-repeat-small", "memory-learned-repeat-small"}) {
    const auto k =
        config_values(slurp(d.path() / "control-lightkey-small" / "runs" / label / "seed-1" / "config.toml"));
    ASSERT_FALSE(k.empty()) << label;
    EXPECT_EQ(k.at("setting"), "memory") << label;
    EXPECT_EQ(k.at("selfplay.mode"), "repeat") << label;
    EXPECT_EQ(k.at("memory.grad"), label == "memory-repeat-small" ? "detach" : "window") << label;
    EXPECT_EQ(k.at("env_options"), "width=6;height=6;block_pct=0;water_pct=0") << label;
    EXPECT_EQ(k.at("target.env_options"), "goal_side=far") << label;
    EXPECT_EQ(k.at("target_max_steps"), "40") << label;
    EXPECT_EQ(k.at("selfplay.t_max"), "40") << label;
    EXPECT_EQ(k.at("alice.optim.kind"), "rmsprop") << label;
    EXPECT_EQ(k.at("schedule.mixed_target_prob"), "0.2") << label;
  }
  // Run `label` of control-mountaincar and of the file `other`: the same configuration, the same log.
  const auto same_run = [&](const std::string& other, const std::string& label) {
    const fs::path mine = d.path() / "control-mountaincar" / "runs" / label / "seed-1";
    const fs::path theirs = d.path() / other / "runs" / label / "seed-1";
    const auto a = config_values(slurp(mine / "config.toml"));
    ASSERT_FALSE(a.empty()) << label;
    EXPECT_EQ(a, config_values(slurp(theirs / "config.toml"))) << other << " " << label;
    EXPECT_EQ(msp_cli_test::log_text(mine), msp_cli_test::log_text(theirs)) << other << " " << label;
  };
  for (const std::string label : {"selfplay-repeat-tight", "memory-repeat-tight", "memory-learned-repeat-tight"}) {
    same_run("control-mountaincar-memory", label);
  }
  // The sweep's 0.02 label is control-mountaincar's tight test, and both share the baseline.
  for (const std::string label : {"no-selfplay", "selfplay-repeat-tight"})
    same_run("control-mountaincar-threshold", label);
}

TEST(ControlConfigs, EnvListShowsTheNewOptions) {
  const auto r = run_msp("env list");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("reward=gym|sparse"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("goal_side=any|far"), std::string::npos) << r.out;
}

}  // namespace
