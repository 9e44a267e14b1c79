// `msp train` and `msp experiment`: configuration errors, run folders,
// kill -9 and resume, the experiment lock.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "cli/cli_util.h"
#include "support/reference_data.h"

namespace {

using msp_cli_test::msp_binary;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
namespace fs = std::filesystem;

using msp_cli_test::q;
using msp_cli_test::write;

TEST(TrainCli, ConfigErrorsNameFileKeyAndExitTwo) {
  ScratchDir d("cfg");
  struct Case {
    std::string toml, expect;
  };
  const std::vector<Case> cases = {
      {"[loss]\ngammma = 0.9\n", "loss.gammma"},
      {"batch_size = \"big\"\n", "batch_size"},
      {"[loss]\ngamma = 2.0\n", "loss.gamma"},
      {"[memory]\nkind = \"gru\"\n", "last-k"},
      {"env = 3\n", "env"},
      {"[network\nfeatures = 3\n", "bad.toml:1"},
  };
  for (const auto& c : cases) {
    const auto f = write(d.path() / "bad.toml", c.toml);
    const auto r = run_msp("train -q --config " + q(f) + " --out " + q(d.path() / "run"));
    EXPECT_EQ(r.code, 2) << c.toml;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.toml << " -> " << r.err;
    EXPECT_NE(r.err.find("bad.toml"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  }
  EXPECT_EQ(run_msp("train -q --set batch_size=0").code, 2);
  EXPECT_EQ(run_msp("train -q --set nosuchkey=1").code, 2);
  EXPECT_EQ(run_msp("train --bogus-flag").code, 2);
}

// `msp --version` is the project's version (it said 0.1.0 after the package became 0.2.0).
TEST(TrainCli, VersionIsTheProjectsVersion) {
  const auto r = run_msp("--version");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, std::string("msp ") + MSP_PROJECT_VERSION + "\n");
}

// A run with env_step_budget shows its steps against the budget, and its
// last progress line is the one at the budget.
TEST(TrainCli, ProgressOfAStepBudgetRunShowsItsSteps) {
  ScratchDir d("budget_progress");
  const auto r = run_msp(
      "train --set env=mazebase-lightkey --set target_episodes=100000 --set env_step_budget=2000 "
      "--set batch_size=16 --set network.features=8 --out " +
      q(d.path() / "run"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto last = r.err.rfind("target episodes, ");
  ASSERT_NE(last, std::string::npos) << r.err;
  const std::string line = r.err.substr(last, r.err.find('\n', last) - last);
  EXPECT_NE(line.find("/2000 env steps"), std::string::npos) << line;
  const auto steps = std::stol(line.substr(line.find(", ") + 2));
  EXPECT_GE(steps, 2000) << line;
}

TEST(TrainCli, ResolvedConfigRoundTrips) {
  ScratchDir d("resolved");
  const auto r = run_msp("train --print-config --set loss.gamma=0.95 --set env=acrobot");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("gamma = 0.95"), std::string::npos) << r.out;
  const auto f = write(d.path() / "resolved.toml", r.out);
  const auto again = run_msp("train --print-config --config " + q(f));
  // The same values; each origin comment now names the file.
  auto values = [](const std::string& toml) {
    std::istringstream in(toml);
    std::string out, line;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '#') continue;
      out += line.substr(0, line.find("  # ")) + "\n";
    }
    return out;
  };
  EXPECT_EQ(values(again.out), values(r.out));
  EXPECT_NE(again.out.find("gamma = 0.95  # file " + f.string() + "\n"), std::string::npos) << again.out;
  EXPECT_NE(r.out.find("gamma = 0.95  # --set\n"), std::string::npos) << r.out;
}

const char* kTiny =
    "env = \"mazebase-lightkey\"\n"
    "target_episodes = 1200\n"
    "batch_size = 16\n"
    "checkpoint_every = 3\n"
    "[network]\nfeatures = 8\n";

TEST(TrainCli, RunFolderHasEverything) {
  ScratchDir d("run");
  const auto cfg = write(d.path() / "tiny.toml", kTiny);
  const auto r = run_msp("train -q --config " + q(cfg) + " --out " + q(d.path() / "run"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The log and Alice's pairs compressed by default (log.format = "jsonl.zst").
  for (const char* f : {"config.toml", "log.jsonl.zst", "timing.jsonl", "summary.json", "exploration.jsonl.zst"}) {
    EXPECT_TRUE(fs::exists(d.path() / "run" / f)) << f;
  }
  EXPECT_FALSE(fs::is_empty(d.path() / "run" / "checkpoints"));
  // A second train into the same finished folder does nothing and says so.
  const auto again = run_msp("train -q --config " + q(cfg) + " --out " + q(d.path() / "run"));
  EXPECT_EQ(again.code, 0);
  EXPECT_NE(again.err.find("already finished"), std::string::npos);
  // Another configuration into the same folder is refused.
  const auto other = run_msp("train -q --config " + q(cfg) + " --set seed=5 --out " + q(d.path() / "run"));
  EXPECT_EQ(other.code, 2);
}

// A run folder written before the reference-code switches existed has no
// lines for them; it means the same run (every such key at its default), so
// msp must keep accepting it, and still refuse a real difference.
TEST(TrainCli, FolderFromAnOlderMspWithoutNewerKeysIsTheSameRun) {
  ScratchDir d("older");
  const auto cfg = write(d.path() / "tiny.toml", kTiny);
  const fs::path run = d.path() / "run";
  ASSERT_EQ(run_msp("train -q --config " + q(cfg) + " --out " + q(run)).code, 0);
  std::istringstream in(msp_test::read_file(run / "config.toml"));
  std::string older, line;
  int dropped = 0;
  for (const char* key : {"preset", "reward_alignment", "duplicate_grid", "dummy_terminal_step", "return_normalization",
                          "actor_gamma_weight"}) {
    ASSERT_NE(msp_test::read_file(run / "config.toml").find(std::string("\n") + key + " = "), std::string::npos) << key;
  }
  // The whole [target] table is newer (reward_alignment, env_options).
  std::string table;
  while (std::getline(in, line)) {
    const std::string key = line.substr(0, line.find(" = "));
    if (!line.empty() && line[0] == '[') table = line;
    if (table == "[target]" || key == "preset" || key == "duplicate_grid" || key == "dummy_terminal_step" ||
        key == "return_normalization" || key == "actor_gamma_weight") {
      if (!line.empty()) ++dropped;
      continue;
    }
    older += line + "\n";
  }
  ASSERT_EQ(dropped, 8);
  write(run / "config.toml", older);
  const auto again = run_msp("train -q --config " + q(cfg) + " --out " + q(run));
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find("already finished"), std::string::npos) << again.err;
  EXPECT_EQ(run_msp("train -q --resume " + q(run)).code, 0);
  // A key that changes the run is still refused.
  const auto other = run_msp("train -q --config " + q(cfg) + " --set loss.actor_gamma_weight=true --out " + q(run));
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("different configuration"), std::string::npos) << other.err;
}

// Starts msp in the background, kills it with SIGKILL after `ms`.
void run_and_kill(const std::string& args, int ms) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", (std::string("exec '") + msp_binary() + "' " + args + " >/dev/null 2>&1").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

TEST(TrainCli, KilledAndResumedRunsWriteIdenticalLogs) {
  ScratchDir d("kill");
  const auto cfg = write(d.path() / "tiny.toml", kTiny);
  ASSERT_EQ(run_msp("train -q --config " + q(cfg) + " --out " + q(d.path() / "whole")).code, 0);
  // The compressed bytes themselves (Note [compressed logs]).
  const std::string whole = msp_test::read_file(d.path() / "whole" / "log.jsonl.zst");
  ASSERT_FALSE(whole.empty());
  std::mt19937 rng(5);
  const std::string args = "train -q --config " + q(cfg) + " --out " + q(d.path() / "killed");
  for (int k = 0; k < 5; ++k) run_and_kill(args, 50 + static_cast<int>(rng() % 300));
  // Under a sanitizer build start-up is slow enough for every kill to land
  // before config.toml exists; then there is nothing to --resume, and the
  // same command (which resumes a folder that has one) starts the run.
  const bool started = fs::exists(d.path() / "killed" / "config.toml");
  const auto r = run_msp(started ? "train -q --resume " + q(d.path() / "killed") : args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(msp_test::read_file(d.path() / "killed" / "log.jsonl.zst"), whole);
  EXPECT_EQ(msp_cli_test::exploration_text(d.path() / "killed"), msp_cli_test::exploration_text(d.path() / "whole"));
}

// log.update_every = N keeps updates N, 2N, ... of each agent and changes
// nothing else: the log is the every-update log without the other update
// lines, and a killed and resumed run writes it byte for byte.
TEST(TrainCli, LogUpdateEveryThinsOnlyTheUpdateLines) {
  ScratchDir d("thin");
  const auto all_cfg = write(d.path() / "all.toml", kTiny);
  const auto thin_cfg = write(d.path() / "thin.toml", std::string(kTiny) + "[log]\nupdate_every = 3\n");
  ASSERT_EQ(run_msp("train -q --config " + q(all_cfg) + " --out " + q(d.path() / "all")).code, 0);
  ASSERT_EQ(run_msp("train -q --config " + q(thin_cfg) + " --out " + q(d.path() / "thin")).code, 0);
  std::istringstream all(msp_cli_test::log_text(d.path() / "all"));
  std::string expected, line;
  int dropped = 0, kept = 0;
  while (std::getline(all, line)) {
    if (line.find("\"kind\":\"update\"") != std::string::npos) {
      const auto at = line.find("\"update\":");
      ASSERT_NE(at, std::string::npos) << line;
      if (std::stoll(line.substr(at + 9)) % 3 != 0) {
        ++dropped;
        continue;
      }
      ++kept;
    }
    expected += line + "\n";
  }
  EXPECT_GT(kept, 0);
  EXPECT_GT(dropped, kept);
  EXPECT_EQ(msp_cli_test::log_text(d.path() / "thin"), expected);
  EXPECT_EQ(msp_test::read_file(d.path() / "thin" / "summary.json"),
            msp_test::read_file(d.path() / "all" / "summary.json"));
  EXPECT_NE(msp_test::read_file(d.path() / "thin" / "config.toml").find("update_every = 3"), std::string::npos);

  const std::string args = "train -q --config " + q(thin_cfg) + " --out " + q(d.path() / "killed");
  std::mt19937 rng(7);
  for (int k = 0; k < 4; ++k) run_and_kill(args, 50 + static_cast<int>(rng() % 300));
  const bool started = fs::exists(d.path() / "killed" / "config.toml");
  const auto r = run_msp(started ? "train -q --resume " + q(d.path() / "killed") : args);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(msp_cli_test::log_text(d.path() / "killed"), expected);

  EXPECT_EQ(run_msp("train -q --config " + q(all_cfg) + " --set log.update_every=0 --out " + q(d.path() / "zero")).code,
            2);
}

const char* kTinyExperiment =
    "env = \"mazebase-lightkey\"\n"
    "target_episodes = 600\n"
    "batch_size = 16\n"
    "checkpoint_every = 2\n"
    "[network]\nfeatures = 8\n"
    "[experiment]\nname = \"tiny\"\nsettings = [\"no-selfplay\", \"memory\"]\nseeds = [1, 2]\n";

TEST(ExperimentCli, RunsTheGridAndResumesAfterAKill) {
  ScratchDir d("exp");
  const auto cfg = write(d.path() / "exp.toml", kTinyExperiment);
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(d.path() / "a")).code, 0);
  run_and_kill("experiment -q " + q(cfg) + " --out " + q(d.path() / "b") + " -j 2", 400);
  const auto r = run_msp("experiment -q " + q(cfg) + " --out " + q(d.path() / "b"));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* run : {"no-selfplay/seed-1", "no-selfplay/seed-2", "memory/seed-1", "memory/seed-2"}) {
    const auto la = msp_test::read_file(d.path() / "a" / "runs" / run / "log.jsonl.zst");
    const auto lb = msp_test::read_file(d.path() / "b" / "runs" / run / "log.jsonl.zst");
    EXPECT_FALSE(la.empty());
    EXPECT_EQ(la, lb) << run;
  }
  // Everything finished: a third start skips every run.
  const auto again = run_msp("experiment " + q(cfg) + " --out " + q(d.path() / "b"));
  EXPECT_EQ(again.code, 0);
  EXPECT_NE(again.err.find("4 already done"), std::string::npos) << again.err;
}

TEST(ExperimentCli, SecondProcessOnTheSameFolderIsRefused) {
  ScratchDir d("lock");
  std::string slow = kTinyExperiment;
  slow.replace(slow.find("600"), 3, "200000");
  const auto cfg = write(d.path() / "exp.toml", slow);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(msp_binary(), msp_binary(), "experiment", "-q", cfg.c_str(), "--out", (d.path() / "x").c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait until the first process holds the lock.
  for (int i = 0; i < 100 && !fs::exists(d.path() / "x" / "experiment.json"); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto r = run_msp("experiment -q " + q(cfg) + " --out " + q(d.path() / "x"));
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("in use"), std::string::npos) << r.err;
}

TEST(ExperimentCli, BadExperimentFilesExitTwo) {
  ScratchDir d("badexp");
  for (const std::string& t :
       {std::string("env = \"acrobot\"\n"), std::string("[experiment]\nsettings = []\nseeds = [1]\n"),
        std::string("[experiment]\nsettings = [\"magic\"]\nseeds = [1]\n"),
        std::string("[experiment]\nsettings = [\"memory\"]\nseeds = [1, 1]\n"),
        std::string("[experiment]\nsettings = [\"memory\"]\nseeds = [1]\ncolour = 2\n")}) {
    const auto f = write(d.path() / "e.toml", t);
    const auto r = run_msp("experiment -q " + q(f) + " --out " + q(d.path() / "o"));
    EXPECT_EQ(r.code, 2) << t << r.err;
    EXPECT_NE(r.err.find("e.toml"), std::string::npos) << r.err;
  }
}

}  // namespace
