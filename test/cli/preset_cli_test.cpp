// Presets on the command line: `msp train --preset`, `preset = "..."` in a
// config file and in an experiment's per-label tables; explicit keys override
// the preset; an unknown preset is exit code 2 with one line.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "cli/cli_util.h"

namespace {

using msp_cli_test::config_values;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
namespace fs = std::filesystem;

using msp_cli_test::q;
using msp_cli_test::slurp;
using msp_cli_test::write;

std::map<std::string, std::string> printed(const std::string& args) {
  const auto r = run_msp("train --print-config " + args);
  EXPECT_EQ(r.code, 0) << args << ": " << r.err;
  return config_values(r.out);
}

TEST(PresetCli, FlagResolvesToTheReferenceKeys) {
  auto k = printed("--preset reference-code --set env=acrobot");
  EXPECT_EQ(k["preset"], "reference-code");
  EXPECT_EQ(k["loss.return_normalization"], "episode");
  EXPECT_EQ(k["loss.actor_gamma_weight"], "true");
  EXPECT_EQ(k["loss.gamma"], "0.1");
  EXPECT_EQ(k["loss.critic_lambda"], "0.1");
  EXPECT_EQ(k["target.reward_alignment"], "reference");
  EXPECT_EQ(k["selfplay.dummy_terminal_step"], "true");
  EXPECT_EQ(k["network.features"], "128");
  EXPECT_EQ(k["network.activation"], "relu");
  EXPECT_EQ(k["network.duplicate_grid"], "false");
  EXPECT_EQ(k["memory.kind"], "last-k");
  EXPECT_EQ(k["memory.k"], "10");

  k = printed("--preset reference-code --set env=mazebase-lightkey");
  EXPECT_EQ(k["network.activation"], "relu-tanh");
  EXPECT_EQ(k["network.duplicate_grid"], "true");
  EXPECT_EQ(k["network.features"], "50");

  // The default is the paper preset, and naming it changes nothing.
  const auto paper = printed("");
  EXPECT_EQ(paper.at("preset"), "paper");
  EXPECT_EQ(paper.at("loss.gamma"), "0.99");
  EXPECT_EQ(paper.at("loss.return_normalization"), "none");
  EXPECT_EQ(paper.at("selfplay.dummy_terminal_step"), "false");
  EXPECT_EQ(printed("--preset paper"), paper);
}

TEST(PresetCli, FileKeyAndExplicitOverrides) {
  ScratchDir d("preset-file");
  // The preset line comes after the [loss] table's key in key order, and the
  // key still wins; env is read before the preset's env-specific values.
  const auto f = write(d.path() / "ref.toml",
                       "env = \"acrobot\"\n"
                       "preset = \"reference-code\"\n"
                       "[loss]\ngamma = 0.5\n"
                       "[selfplay]\ndummy_terminal_step = false\n");
  const auto k = printed("--config " + q(f));
  EXPECT_EQ(k.at("preset"), "reference-code");
  EXPECT_EQ(k.at("loss.gamma"), "0.5");
  EXPECT_EQ(k.at("selfplay.dummy_terminal_step"), "false");
  EXPECT_EQ(k.at("network.features"), "128");
  EXPECT_EQ(k.at("loss.actor_gamma_weight"), "true");
  // The same through the flags.
  EXPECT_EQ(printed("--preset reference-code --set env=acrobot --set loss.gamma=0.5 "
                    "--set selfplay.dummy_terminal_step=false"),
            k);
  // --set beats the file; --preset beats the file's preset.
  EXPECT_EQ(printed("--config " + q(f) + " --set loss.gamma=0.25").at("loss.gamma"), "0.25");
  const auto p = printed("--config " + q(f) + " --preset paper");
  EXPECT_EQ(p.at("preset"), "paper");
  EXPECT_EQ(p.at("loss.gamma"), "0.5");       // the file's explicit key, over paper
  EXPECT_EQ(p.at("network.features"), "10");  // Acrobot's own width: the paper preset leaves it

  // The printed configuration reads back to itself (every value; the
  // origins then all name the printed file).
  const auto r = run_msp("train --print-config --config " + q(f));
  const auto again = run_msp("train --print-config --config " + q(write(d.path() / "printed.toml", r.out)));
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(config_values(again.out), config_values(r.out));
}

TEST(PresetCli, UnknownPresetIsExitTwoWithOneLine) {
  ScratchDir d("preset-bad");
  auto one_line = [](const msp_cli_test::Result& r) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find("preset"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("reference-code"), std::string::npos) << "allowed names listed: " << r.err;
  };
  one_line(run_msp("train -q --preset tensorflow --out " + q(d.path() / "run")));
  one_line(run_msp("train -q --set preset=tensorflow --out " + q(d.path() / "run")));
  const auto f = write(d.path() / "bad.toml", "env = \"acrobot\"\npreset = \"tensorflow\"\n");
  const auto r = run_msp("train -q --config " + q(f) + " --out " + q(d.path() / "run"));
  one_line(r);
  EXPECT_NE(r.err.find("bad.toml:2"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.path() / "run"));
  // Booleans are true or false.
  EXPECT_EQ(run_msp("train -q --set loss.actor_gamma_weight=1").code, 2);
  const auto b = write(d.path() / "bool.toml", "[loss]\nactor_gamma_weight = \"yes\"\n");
  EXPECT_EQ(run_msp("train -q --config " + q(b)).code, 2);
  // --preset with --resume: the run folder decides.
  EXPECT_EQ(run_msp("train -q --resume " + q(d.path()) + " --preset reference-code").code, 2);
}

TEST(PresetCli, ListKeysShowsEverySwitch) {
  const auto r = run_msp("train --list-keys");
  ASSERT_EQ(r.code, 0);
  for (const char* key : {"preset = paper", "loss.return_normalization = none", "loss.actor_gamma_weight = false",
                          "target.reward_alignment = aligned", "selfplay.dummy_terminal_step = false",
                          "network.duplicate_grid = false"}) {
    EXPECT_NE(r.out.find(std::string(key) + "\n"), std::string::npos) << key;
  }
}

// An experiment whose labels differ in preset: each run's resolved config,
// explicit keys of the file over the label's preset, and a report grouped by
// label.
TEST(PresetCli, ExperimentLabelsCarryPresets) {
  ScratchDir d("preset-exp");
  const auto f = write(d.path() / "e.toml",
                       "env = \"mazebase-lightkey\"\n"
                       "target_episodes = 8\n"
                       "batch_size = 4\n"
                       "[schedule]\ntarget_ratio = 1\n"
                       "[loss]\ncritic_lambda = 0.3\n"
                       "[experiment]\n"
                       "name = \"presets\"\n"
                       "settings = [\"selfplay\", \"selfplay-ref\", \"memory-ref\"]\n"
                       "seeds = [1]\n"
                       "[experiment.set.selfplay-ref]\nsetting = \"selfplay\"\npreset = \"reference-code\"\n"
                       "[experiment.set.memory-ref]\nsetting = \"memory\"\npreset = \"reference-code\"\n"
                       "\"network.features\" = 6\n"
                       "[report]\nwindow = 4\n");
  const auto out = d.path() / "x";
  const auto r = run_msp("experiment -q -j 1 " + q(f) + " --out " + q(out));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto paper = config_values(slurp(out / "runs" / "selfplay" / "seed-1" / "config.toml"));
  const auto ref = config_values(slurp(out / "runs" / "selfplay-ref" / "seed-1" / "config.toml"));
  const auto mem = config_values(slurp(out / "runs" / "memory-ref" / "seed-1" / "config.toml"));
  EXPECT_EQ(paper.at("preset"), "paper");
  EXPECT_EQ(paper.at("loss.gamma"), "0.99");
  EXPECT_EQ(ref.at("preset"), "reference-code");
  EXPECT_EQ(ref.at("setting"), "selfplay");
  EXPECT_EQ(ref.at("loss.gamma"), "0.1");
  EXPECT_EQ(ref.at("network.duplicate_grid"), "true");
  EXPECT_EQ(ref.at("loss.critic_lambda"), "0.3");  // the file's key beats the label's preset
  EXPECT_EQ(mem.at("setting"), "memory");
  EXPECT_EQ(mem.at("memory.kind"), "last-k");
  EXPECT_EQ(mem.at("network.features"), "6");

  const auto rep = run_msp("report -q --no-figures --resamples 200 " + q(out));
  ASSERT_EQ(rep.code, 0) << rep.err;
  const std::string md = slurp(out / "report.md");
  for (const char* label : {"selfplay-ref", "memory-ref"}) {
    EXPECT_NE(md.find(label), std::string::npos) << label;
  }

  // A label naming an unknown preset is a configuration error naming the file.
  const auto bad = write(d.path() / "bad.toml",
                         "[experiment]\nsettings = [\"x\"]\nseeds = [1]\n"
                         "[experiment.set.x]\nsetting = \"selfplay\"\npreset = \"tensorflow\"\n");
  const auto b = run_msp("experiment -q " + q(bad) + " --out " + q(d.path() / "o"));
  EXPECT_EQ(b.code, 2) << b.err;
  EXPECT_NE(b.err.find("bad.toml"), std::string::npos) << b.err;
  EXPECT_NE(b.err.find("preset"), std::string::npos) << b.err;
}

// The shipped ablation configs, each cut to a tiny budget and one seed: every
// label runs, and resolves to its setting, preset and memory as documented.
TEST(PresetCli, AblationConfigsResolveEveryLabel) {
  struct Expect {
    std::string label, setting, preset, memory, grad;
  };
  const std::vector<Expect> labels = {
      {"no-selfplay", "no-selfplay", "paper", "lstm", "detach"},
      {"selfplay", "selfplay", "paper", "lstm", "detach"},
      {"memory", "memory", "paper", "lstm", "detach"},
      {"memory-last", "memory", "paper", "last", "detach"},
      {"memory-last-k", "memory", "paper", "last-k", "detach"},
      {"memory-lstm-bptt", "memory", "paper", "lstm", "bptt"},
      {"no-selfplay-ref", "no-selfplay", "reference-code", "last-k", "detach"},
      {"selfplay-ref", "selfplay", "reference-code", "last-k", "detach"},
      {"memory-ref", "memory", "reference-code", "last-k", "detach"},
  };
  for (const std::string env : {"mazebase", "acrobot"}) {
    ScratchDir d("ablation-" + env);
    std::string text = slurp(msp_cli_test::source_dir() / "configs" / ("ablation-" + env + ".toml"));
    ASSERT_FALSE(text.empty()) << env;
    auto replace_line = [&](const std::string& key, const std::string& line) {
      const auto at = text.find("\n" + key + " = ");
      ASSERT_NE(at, std::string::npos) << env << " " << key;
      text.replace(at + 1, text.find('\n', at + 1) - at - 1, line);
    };
    replace_line("target_episodes", "target_episodes = 2");
    replace_line("seeds", "seeds = [1]");
    // Shorter episodes than the environment defaults, for speed.
    replace_line("target_episodes", "target_episodes = 2\ntarget_max_steps = 20");
    text += "\n[selfplay]\nt_max = 20\n";
    const auto f = write(d.path() / "ablation.toml", text);
    const auto r = run_msp("experiment -q -j 2 " + q(f) + " --out " + q(d.path() / "x"));
    ASSERT_EQ(r.code, 0) << env << ": " << r.err;
    for (const auto& e : labels) {
      const auto k = config_values(slurp(d.path() / "x" / "runs" / e.label / "seed-1" / "config.toml"));
      ASSERT_FALSE(k.empty()) << env << " " << e.label;
      EXPECT_EQ(k.at("setting"), e.setting) << env << " " << e.label;
      EXPECT_EQ(k.at("preset"), e.preset) << env << " " << e.label;
      EXPECT_EQ(k.at("memory.kind"), e.memory) << env << " " << e.label;
      EXPECT_EQ(k.at("memory.grad"), e.grad) << env << " " << e.label;
      const bool ref = e.preset == "reference-code";
      EXPECT_EQ(k.at("loss.gamma"), ref ? "0.1" : "0.99") << env << " " << e.label;
      EXPECT_EQ(k.at("network.features"), env == "acrobot" ? (ref ? "128" : "10") : "50") << env << " " << e.label;
      EXPECT_EQ(k.at("network.duplicate_grid"), ref && env == "mazebase" ? "true" : "false") << env << " " << e.label;
      EXPECT_EQ(k.at("batch_size"), env == "acrobot" ? "1" : "256") << env << " " << e.label;
    }
  }
}

}  // namespace
