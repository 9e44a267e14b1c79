// Faults during training (docs/reliability.md): a non-finite value stops the
// run with exit 3 and keeps the last good checkpoint; an unwritable folder or
// a full disk is exit 4 and loses nothing; either way `--resume` afterwards
// finishes with the logs of an uninterrupted run.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/cli_util.h"
#include "support/reference_data.h"

namespace {

using msp_cli_test::msp_binary;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
namespace fs = std::filesystem;

using msp_cli_test::q;
using msp_cli_test::write;

// No self-play: Bob updates once per batch, so batch k is Bob's update k and
// (checkpoint_every = 3) checkpoints land on batches 3, 6, 9, ...
const char* kTinyNoSelfplay =
    "env = \"mazebase-lightkey\"\n"
    "setting = \"no-selfplay\"\n"
    "target_episodes = 400\n"
    "batch_size = 16\n"
    "checkpoint_every = 3\n"
    "log.format = \"jsonl\"\n"
    "[network]\nfeatures = 8\n";

// Small checkpoints (Acrobot's 6 inputs), a log that grows by ~100 bytes an
// episode: a file size limit stops it at the log or at a checkpoint.
const char* kAcrobot =
    "env = \"acrobot\"\n"
    "setting = \"no-selfplay\"\n"
    "target_episodes = 1500\n"
    "target_max_steps = 40\n"
    "batch_size = 8\n"
    "checkpoint_every = 4\n"
    "log.format = \"jsonl\"\n"
    "[network]\nfeatures = 8\n";

// The checkpoint batches in a run folder, ascending.
std::vector<int> checkpoint_batches(const fs::path& run) {
  std::vector<int> out;
  const std::regex name("ckpt-([0-9]+)\\.safetensors(\\.zst)?");
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    std::smatch m;
    const std::string f = e.path().filename().string();
    if (std::regex_match(f, m, name)) out.push_back(std::stoi(m[1]));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Every line of a JSON Lines file is a complete JSON object ending in '\n'.
void expect_complete_lines(const fs::path& p) {
  const std::string text = msp_test::read_file(p);
  ASSERT_TRUE(text.empty() || text.back() == '\n') << p << " ends in a torn line";
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    EXPECT_TRUE(nlohmann::json::parse(line, nullptr, false).is_object()) << p << ":" << n << ": " << line;
  }
}

// Runs `msp ARGS` with an environment variable set for it only.
msp_cli_test::Result run_msp_with_env(const char* name, const std::string& value, const std::string& args) {
  ::setenv(name, value.c_str(), 1);
  auto r = run_msp(args);
  ::unsetenv(name);
  return r;
}

// Runs `msp ARGS...` with RLIMIT_FSIZE = `limit` bytes and SIGXFSZ ignored, so
// a write past the limit fails with EFBIG like a write to a full disk fails
// with ENOSPC (no root, no special file system). Returns the exit code;
// stderr goes to `err`.
int run_with_file_size_limit(rlim_t limit, const std::vector<std::string>& args, const fs::path& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const rlimit rl{limit, limit};
    ::setrlimit(RLIMIT_FSIZE, &rl);
    ::signal(SIGXFSZ, SIG_IGN);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    std::vector<char*> argv{const_cast<char*>(msp_binary())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(msp_binary(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

class Reliability : public ::testing::Test {
 protected:
  // The uninterrupted run every faulted-then-resumed run must equal.
  std::string reference_log(const std::string& config_text, const std::string& tag) {
    const auto cfg = write(dir_.path() / (tag + ".toml"), config_text);
    const auto r = run_msp("train -q --config " + q(cfg) + " --out " + q(dir_.path() / (tag + "-whole")));
    EXPECT_EQ(r.code, 0) << r.err;
    return msp_test::read_file(dir_.path() / (tag + "-whole") / "log.jsonl");
  }
  void expect_same_as_reference(const fs::path& run, const std::string& tag) {
    for (const char* f : {"log.jsonl", "exploration.jsonl", "summary.json"}) {
      EXPECT_EQ(msp_test::read_file(run / f), msp_test::read_file(dir_.path() / (tag + "-whole") / f)) << f;
    }
  }
  ScratchDir dir_{"reliability"};
};

TEST_F(Reliability, NonFiniteLossStopsAtThatUpdateKeepsCheckpointsAndResumes) {
  const std::string whole = reference_log(kTinyNoSelfplay, "tiny");
  const auto cfg = dir_.path() / "tiny.toml";
  const auto run = dir_.path() / "poisoned";
  // Bob's parameter becomes NaN after batch 10 (no checkpoint is due there):
  // his next update, number 11, computes a NaN loss.
  const auto r = run_msp_with_env("MSP_TEST_POISON", "bob:10", "train -q --config " + q(cfg) + " --out " + q(run));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("bob update 11: the loss is not finite"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(run / "summary.json"));
  // The checkpoints of batches 6 and 9 (the two kept) are untouched by the failure.
  EXPECT_EQ(checkpoint_batches(run), (std::vector<int>{6, 9}));
  expect_complete_lines(run / "log.jsonl");
  const auto resumed = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("skipping damaged"), std::string::npos) << resumed.err;
  expect_same_as_reference(run, "tiny");
}

TEST_F(Reliability, NonFiniteParameterIsNeverWrittenToACheckpoint) {
  reference_log(kTinyNoSelfplay, "tiny");
  const auto cfg = dir_.path() / "tiny.toml";
  const auto run = dir_.path() / "poisoned";
  // Poisoned right before batch 9's checkpoint: the guard refuses to write it.
  const auto r = run_msp_with_env("MSP_TEST_POISON", "bob:9", "train -q --config " + q(cfg) + " --out " + q(run));
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("batch 9: parameter bob."), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the checkpoint was not written"), std::string::npos) << r.err;
  EXPECT_EQ(checkpoint_batches(run), (std::vector<int>{3, 6}));
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    EXPECT_EQ(e.path().filename().string().rfind('.', 0), std::string::npos) << "temporary left: " << e.path();
  }
  const auto resumed = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  expect_same_as_reference(run, "tiny");
}

TEST_F(Reliability, BadFaultInjectionValueIsBadInput) {
  const auto r = run_msp_with_env("MSP_TEST_POISON", "carol:x", "train -q --out " + q(dir_.path() / "x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("MSP_TEST_POISON"), std::string::npos) << r.err;
}

TEST_F(Reliability, UnwritableOutputFolderIsExitFourAtStart) {
  // A path below a regular file cannot be created, by root either (CI runs
  // as root, where chmod 0555 stops nothing).
  write(dir_.path() / "file", "not a folder\n");
  const auto bad = dir_.path() / "file" / "run";
  const auto r = run_msp("train -q --set target_episodes=10 --out " + q(bad));
  EXPECT_EQ(r.code, 4) << r.err;
  EXPECT_NE(r.err.find(bad.string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Not a directory"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;

  const auto e = write(dir_.path() / "exp.toml",
                       std::string(kTinyNoSelfplay) + "[experiment]\nsettings = [\"no-selfplay\"]\nseeds = [1]\n");
  const auto re = run_msp("experiment -q " + q(e) + " --out " + q(bad));
  EXPECT_EQ(re.code, 4) << re.err;
  EXPECT_NE(re.err.find(bad.string()), std::string::npos) << re.err;

  // A run folder whose log cannot be opened (here: a folder in its place).
  const auto run = dir_.path() / "run";
  fs::create_directories(run / "log.jsonl");
  const auto rl = run_msp("train -q --set target_episodes=10 --out " + q(run));
  EXPECT_EQ(rl.code, 4) << rl.err;
  EXPECT_NE(rl.err.find((run / "log.jsonl").string()), std::string::npos) << rl.err;

  if (::geteuid() != 0) {  // permissions only mean something to non-root
    const auto ro = dir_.path() / "readonly";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    const auto rp = run_msp("train -q --set target_episodes=10 --out " + q(ro / "run"));
    fs::permissions(ro, fs::perms::owner_all);
    EXPECT_EQ(rp.code, 4) << rp.err;
    EXPECT_NE(rp.err.find("Permission denied"), std::string::npos) << rp.err;
  }
}

TEST_F(Reliability, FullDiskAtTheLogLosesNothingAndResumes) {
  reference_log(kAcrobot, "acro");
  const auto run = dir_.path() / "full";
  const auto err = dir_.path() / "err.txt";
  // 100 KB: the 70 KB checkpoints fit, the 180 KB log runs out of room midway.
  const int code = run_with_file_size_limit(
      100 * 1024, {"train", "-q", "--config", (dir_.path() / "acro.toml").string(), "--out", run.string()}, err);
  const std::string msg = msp_test::read_file(err);
  EXPECT_EQ(code, 4) << msg;
  EXPECT_NE(msg.find((run / "log.jsonl").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  // The failed append was rolled back: complete lines only, below the limit.
  expect_complete_lines(run / "log.jsonl");
  EXPECT_LE(fs::file_size(run / "log.jsonl"), 100u * 1024);
  EXPECT_FALSE(checkpoint_batches(run).empty());
  const auto resumed = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("skipping damaged"), std::string::npos) << resumed.err;
  expect_same_as_reference(run, "acro");
}

TEST_F(Reliability, FullDiskAtACheckpointLosesNothingAndResumes) {
  reference_log(kTinyNoSelfplay, "tiny");
  const auto run = dir_.path() / "full";
  const auto err = dir_.path() / "err.txt";
  // A MazeBase checkpoint (Bob's 15600 x 8 weights and their Adam moments)
  // is about 500 KB compressed; the log stays far below 200 KB, so the first
  // checkpoint write fails.
  const int code = run_with_file_size_limit(
      200 * 1024, {"train", "-q", "--config", (dir_.path() / "tiny.toml").string(), "--out", run.string()}, err);
  const std::string msg = msp_test::read_file(err);
  EXPECT_EQ(code, 4) << msg;
  EXPECT_NE(msg.find("ckpt-3.safetensors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("File too large"), std::string::npos) << msg;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;
  EXPECT_TRUE(fs::is_empty(run / "checkpoints")) << "no checkpoint and no temporary may be left";
  expect_complete_lines(run / "log.jsonl");
  const auto resumed = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  expect_same_as_reference(run, "tiny");
}

}  // namespace
