// experiments/disk.h: the estimate of what a run writes, against what runs
// of each environment and setting then write.
#include <gtest/gtest.h>

#include "experiments/config_file.h"
#include "experiments/disk.h"
#include "experiments/run_folder.h"
#include "support/scratch_dir.h"

namespace {

namespace fs = std::filesystem;

selfplay::Config config_of(const std::vector<std::string>& sets) {
  selfplay::Config c;
  std::vector<experiments::Assignment> a;
  for (const auto& s : sets) a.push_back(experiments::parse_override(s));
  c = experiments::resolve(a, "test");
  c.validate();
  return c;
}

TEST(Disk, TheEstimateIsWithinTwiceWhatRunsWrite) {
  const std::vector<std::vector<std::string>> cases = {
      {"env=acrobot", "setting=no-selfplay", "target_episodes=300"},
      {"env=acrobot", "setting=memory", "target_episodes=300"},
      {"env=mountaincar", "setting=selfplay", "target_episodes=300"},
      {"env=mazebase-lightkey", "setting=no-selfplay", "target_episodes=4000", "batch_size=32"},
      {"env=mazebase-lightkey", "setting=memory", "target_episodes=3000", "batch_size=32"},
      {"env=mazebase-lightkey", "setting=memory", "target_episodes=3000", "batch_size=32", "log.format=jsonl"},
  };
  msp::test::ScratchDir d("disk");
  int n = 0;
  for (const auto& sets : cases) {
    const selfplay::Config c = config_of(sets);
    const fs::path run = d.path() / ("run" + std::to_string(n++));
    experiments::run_in_dir(run, c, experiments::RunOptions{});
    const double wrote = static_cast<double>(experiments::folder_bytes(run));
    const double estimate = static_cast<double>(experiments::estimate_run_bytes(c));
    EXPECT_GT(wrote, 0);
    EXPECT_LE(estimate, 2 * wrote) << ::testing::PrintToString(sets) << ": wrote " << wrote;
    EXPECT_GE(estimate, wrote / 2) << ::testing::PrintToString(sets) << ": wrote " << wrote;
  }
}

TEST(Disk, HumanBytes) {
  EXPECT_EQ(experiments::human_bytes(999), "999 bytes");
  EXPECT_EQ(experiments::human_bytes(1234567), "1.2 MB");
  EXPECT_EQ(experiments::human_bytes(32100000000), "32.1 GB");
}

}  // namespace
