// `msp env list | replay | play`, run as a user would.
#include <gtest/gtest.h>

#include <fstream>

#include "cli/cli_util.h"
#include "support/reference_data.h"

namespace {

using msp_cli_test::run_msp;

using msp_cli_test::q;

TEST(EnvCli, ListShowsEveryEnvironmentWithActions) {
  const auto r = run_msp("env list");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"acrobot", "cartpole", "mountaincar", "mazebase-lightkey"}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
  }
  EXPECT_NE(r.out.find("toggle_switch"), std::string::npos);
}

TEST(EnvCli, ReplayBothGoldenTraceFilesExitsZero) {
  for (const char* f : {"classic_control_traces.json", "mazebase_lightkey_traces.json"}) {
    const auto r = run_msp("env replay " + q(msp_test::reference_dir() / f));
    EXPECT_EQ(r.code, 0) << f << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("worst deviation"), std::string::npos) << r.out;
  }
}

TEST(EnvCli, ReplayMismatchExitsOneNamingEpisodeAndStep) {
  msp_cli_test::ScratchDir d("replay");
  std::string text = msp_test::read_file(msp_test::reference_dir() / "mazebase_lightkey_traces.json");
  // Change the first step's reward of the first episode: "reward":-0.1 -> -0.2.
  const auto pos = text.find("\"reward\":-0.1");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 13, "\"reward\":-0.2");
  const auto f = d.path() / "bad.json";
  std::ofstream(f) << text;
  const auto r = run_msp("env replay " + q(f));
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_NE((r.out + r.err).find("episode"), std::string::npos);
  EXPECT_NE((r.out + r.err).find("step"), std::string::npos);
}

TEST(EnvCli, ReplayUnreadableFileExitsTwo) {
  msp_cli_test::ScratchDir d("replay2");
  EXPECT_EQ(run_msp("env replay " + q(d.path() / "missing.json")).code, 2);
  const auto f = d.path() / "truncated.json";
  std::ofstream(f) << msp_test::read_file(msp_test::reference_dir() / "classic_control_traces.json").substr(0, 5000);
  const auto r = run_msp("env replay " + q(f));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("truncated.json"), std::string::npos) << r.err;
}

TEST(EnvCli, PlayFromAPipe) {
  const auto r = run_msp("env play mazebase-lightkey --seed 17", "8\n8\nq\n");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("step 2"), std::string::npos) << r.out;
  // The plain-text map (envs::play_view): its edge and its legend, no colours.
  EXPECT_NE(r.out.find("+------------------------------+   A    agent (you)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wall (impassable)"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
  EXPECT_EQ(run_msp("env play no-such-env").code, 2);
}

}  // namespace
