// `msp archive`: an experiment packed with a SHA-256 manifest that
// `sha256sum -c` checks after `tar -xf`, no checkpoint unless asked, and
// unfinished runs refused (issue 28).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "cli/cli_util.h"

namespace {

namespace fs = std::filesystem;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::source_dir;

int shell(const std::string& command) {
  const int rc = std::system(command.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string experiment_args(const fs::path& out, const std::string& extra = "") {
  return "experiment " + q(source_dir() / "configs/reproduce-smoke.toml") + " --out " + q(out) + " -q -j 2" + extra;
}

TEST(ArchiveCli, TheManifestChecksWithSha256sumAfterExtraction) {
  ScratchDir dir("archive");
  const fs::path exp = dir.path() / "smoke";
  ASSERT_EQ(run_msp(experiment_args(exp)).code, 0);
  const auto r = run_msp("archive " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path tar = dir.path() / "smoke.tar";
  ASSERT_TRUE(fs::exists(tar));
  EXPECT_NE(r.err.find("sha256 "), std::string::npos) << r.err;
  // The archive's digest beside it is sha256sum's.
  EXPECT_EQ(shell("cd " + q(dir.path()) + " && sha256sum -c --quiet smoke.tar.sha256"), 0);
  const fs::path x = dir.path() / "x";
  fs::create_directories(x);
  ASSERT_EQ(shell("tar -xf " + q(tar) + " -C " + q(x)), 0);
  EXPECT_EQ(shell("cd " + q(x / "smoke") + " && sha256sum -c --quiet MANIFEST.sha256"), 0);
  const std::string manifest = slurp(x / "smoke/MANIFEST.sha256");
  for (const char* f : {"experiment.toml", "runs/no-selfplay/seed-1/config.toml", "runs/selfplay/seed-2/summary.json",
                        "runs/selfplay/seed-2/timing.jsonl"}) {
    EXPECT_NE(manifest.find(std::string("  ") + f + "\n"), std::string::npos) << f << "\n" << manifest;
  }
  EXPECT_NE(manifest.find("runs/selfplay/seed-1/log.jsonl"), std::string::npos) << manifest;
  EXPECT_EQ(manifest.find("checkpoints/"), std::string::npos) << manifest;
  EXPECT_FALSE(fs::exists(x / "smoke/runs/selfplay/seed-1/checkpoints"));
  // A changed byte after extraction is found.
  { std::ofstream(x / "smoke/runs/selfplay/seed-1/config.toml", std::ios::app) << "\n"; }
  EXPECT_NE(shell("cd " + q(x / "smoke") + " && sha256sum -c --quiet MANIFEST.sha256 2>/dev/null >/dev/null"), 0);
  // An existing archive is not replaced without --force; checkpoints only when asked.
  EXPECT_EQ(run_msp("archive " + q(exp) + " -q").code, 2);
  ASSERT_EQ(run_msp("archive " + q(exp) + " -q --force --with-checkpoints").code, 0);
  fs::remove_all(x);
  fs::create_directories(x);
  ASSERT_EQ(shell("tar -xf " + q(tar) + " -C " + q(x)), 0);
  EXPECT_NE(slurp(x / "smoke/MANIFEST.sha256").find("checkpoints/"), std::string::npos);
  EXPECT_EQ(shell("cd " + q(x / "smoke") + " && sha256sum -c --quiet MANIFEST.sha256"), 0);
}

TEST(ArchiveCli, UnfinishedRunsAreRefusedUnlessAllowed) {
  ScratchDir dir("archive-unfinished");
  const fs::path exp = dir.path() / "smoke";
  ASSERT_EQ(run_msp(experiment_args(exp, " --only no-selfplay")).code, 0);
  const auto r = run_msp("archive " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("run selfplay/seed-1 is unstarted, not done"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "smoke.tar"));
  EXPECT_EQ(run_msp("archive " + q(exp) + " -q --allow-unfinished").code, 0);
  EXPECT_EQ(run_msp("archive " + q(dir.path() / "nothing-here")).code, 2);
}

}  // namespace
