// Compressed run logs (docs/report.md, "The log"; Note [compressed logs] in
// experiments/run_log.h): the default format decompresses to the plain
// format's bytes; kill, stop, torn frames and a full disk leave the
// compressed bytes of an uninterrupted run; every reader reads plain,
// framed and zstd-tool files; `msp log cat | check | compress`; the disk
// estimate.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_util.h"
#include "io/lock.h"
#include "support/reference_data.h"

namespace log_cli {

namespace fs = std::filesystem;
using msp_cli_test::exploration_text;
using msp_cli_test::log_text;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::write;

// Self-play with memory: target, self-play and update lines, Alice's pairs;
// scheduled checkpoints every 5 Bob updates; about 10 frames of log.
const char* kRun =
    "env = \"mazebase-lightkey\"\n"
    "target_episodes = 2000\n"
    "batch_size = 16\n"
    "checkpoint_every = 5\n"
    "[network]\nfeatures = 8\n";

// Long enough to be stopped while it trains.
const char* kLong =
    "env = \"mazebase-lightkey\"\n"
    "setting = \"no-selfplay\"\n"
    "target_episodes = 20000\n"
    "batch_size = 16\n"
    "checkpoint_every = 25\n"
    "[network]\nfeatures = 8\n";

class LogCli : public ::testing::Test {
 protected:
  fs::path train(const char* config, const std::string& name, const std::string& extra = "") {
    const auto cfg = write(dir_.path() / (name + ".toml"), config);
    const fs::path run = dir_.path() / name;
    const auto r = run_msp("train -q --config " + q(cfg) + " " + extra + " --out " + q(run));
    EXPECT_EQ(r.code, 0) << r.err;
    return run;
  }
  // The same run with its checkpoint files and compressed bytes: `run` must
  // end with exactly `whole`'s log, pairs and summary.
  void expect_same_bytes(const fs::path& run, const fs::path& whole) {
    for (const char* f : {"log.jsonl.zst", "exploration.jsonl.zst", "summary.json"}) {
      EXPECT_EQ(slurp(run / f), slurp(whole / f)) << run << " " << f;
    }
  }
  ScratchDir dir_{"log_cli"};
};

TEST_F(LogCli, TheDefaultFormatDecompressesToThePlainFormatsBytes) {
  const fs::path zst = train(kRun, "zst");
  const fs::path plain = train(kRun, "plain", "--set log.format=jsonl");
  ASSERT_TRUE(fs::exists(zst / "log.jsonl.zst"));
  ASSERT_TRUE(fs::exists(plain / "log.jsonl"));
  EXPECT_FALSE(fs::exists(zst / "log.jsonl"));
  EXPECT_EQ(log_text(zst), slurp(plain / "log.jsonl"));
  EXPECT_EQ(exploration_text(zst), slurp(plain / "exploration.jsonl"));
  EXPECT_EQ(slurp(zst / "summary.json"), slurp(plain / "summary.json"));
  EXPECT_LT(fs::file_size(zst / "log.jsonl.zst") * 4, fs::file_size(plain / "log.jsonl"));
  // The zstd tool reads it: concatenated frames are one stream (RFC 8878).
  const fs::path out = dir_.path() / "by-zstd.jsonl";
  ASSERT_EQ(std::system(("zstd -q -dc '" + (zst / "log.jsonl.zst").string() + "' > '" + out.string() + "'").c_str()),
            0);
  EXPECT_EQ(slurp(out), slurp(plain / "log.jsonl"));
  // msp log cat gives the text; the reports of the two folders agree.
  const auto cat = run_msp("log cat " + q(zst));
  EXPECT_EQ(cat.code, 0);
  EXPECT_EQ(cat.out, slurp(plain / "log.jsonl"));
}

// A stop between scheduled checkpoints keeps its unframed text in the
// checkpoint: after SIGINT (or SIGTERM) and resume the compressed bytes are
// those of an uninterrupted run.
TEST_F(LogCli, AStoppedAndResumedRunWritesTheSameCompressedBytes) {
  const fs::path whole = train(kLong, "whole");
  const auto cfg = write(dir_.path() / "long.toml", kLong);
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path run = dir_.path() / ("stopped-" + std::to_string(sig));
    int stops = 0;
    for (int k = 0; k < 3; ++k) {
      const int pid = msp_cli_test::spawn_msp({"train", "-q", "--config", cfg.string(), "--out", run.string()},
                                              dir_.path() / "out", dir_.path() / "err");
      std::this_thread::sleep_for(std::chrono::milliseconds(300 + 150 * k));
      ::kill(pid, sig);
      const int code = msp_cli_test::wait_exit(pid);
      if (code == 128 + sig) ++stops;
    }
    if (stops == 0) GTEST_SKIP() << "every run finished before its signal";
    const auto r = run_msp("train -q --resume " + q(run));
    ASSERT_EQ(r.code, 0) << r.err;
    expect_same_bytes(run, whole);
  }
}

// A torn final frame (a crash in the middle of a write) is cut on resume.
TEST_F(LogCli, ATornFinalFrameIsCutOnResume) {
  const fs::path whole = train(kRun, "whole");
  const fs::path run = dir_.path() / "torn";
  fs::copy(whole, run, fs::copy_options::recursive);
  fs::remove(run / "summary.json");
  fs::remove(run / "exploration.jsonl.zst");
  const std::string framed = slurp(whole / "log.jsonl.zst");
  // The first half of its first frame, appended: a frame that never ended.
  std::ofstream(run / "log.jsonl.zst", std::ios::binary | std::ios::app) << framed.substr(0, 200);
  const auto check = run_msp("log check " + q(run));
  EXPECT_EQ(check.code, 1) << check.out;
  EXPECT_NE(check.out.find("torn tail"), std::string::npos) << check.out;
  // The reader still reads everything before it.
  EXPECT_EQ(run_msp("log cat " + q(run)).out, log_text(whole));
  const auto r = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(r.code, 0) << r.err;
  expect_same_bytes(run, whole);
  EXPECT_EQ(run_msp("log check " + q(run)).code, 0);
}

// msp log check: a corrupted checksum and a truncated file are exit 1,
// named; a log shorter than its checkpoint is damaged for a resume too.
TEST_F(LogCli, CheckNamesACorruptFrameAndALogShorterThanItsCheckpoint) {
  const fs::path whole = train(kRun, "whole");
  const auto ok = run_msp("log check " + q(whole));
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
  EXPECT_NE(ok.out.find("zstd frames"), std::string::npos) << ok.out;
  // A flipped byte in the last frame's checksum.
  const fs::path bad = dir_.path() / "bad";
  fs::copy(whole, bad, fs::copy_options::recursive);
  std::string bytes = slurp(bad / "log.jsonl.zst");
  bytes[bytes.size() - 2] = static_cast<char>(bytes[bytes.size() - 2] ^ 0x40);
  write(bad / "log.jsonl.zst", bytes);
  const auto c = run_msp("log check " + q(bad));
  EXPECT_EQ(c.code, 1) << c.out;
  EXPECT_NE(c.out.find("does not decode"), std::string::npos) << c.out;
  const auto cat = run_msp("log cat " + q(bad));
  EXPECT_EQ(cat.code, 2) << cat.err;
  EXPECT_NE(cat.err.find("log.jsonl.zst"), std::string::npos) << cat.err;
  const auto rep = run_msp("report -q --no-figures " + q(bad));
  EXPECT_LT(rep.code, 128);
  // Cut back to half: shorter than the checkpoint accounts for.
  const fs::path short_run = dir_.path() / "short";
  fs::copy(whole, short_run, fs::copy_options::recursive);
  fs::remove(short_run / "summary.json");
  fs::resize_file(short_run / "log.jsonl.zst", fs::file_size(whole / "log.jsonl.zst") / 2);
  const auto s = run_msp("log check " + q(short_run));
  EXPECT_EQ(s.code, 1) << s.out;
  const auto r = run_msp("train -q --resume " + q(short_run));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("is damaged"), std::string::npos) << r.err;
  // And a file that is no run folder, or a missing one: bad input.
  EXPECT_EQ(run_msp("log check " + q(dir_.path() / "nothing")).code, 2);
}

// A disk that fills mid-run: exit 4, nothing lost, the run resumes exactly
// once there is room (Note [write fault injection], io/file.h).
TEST_F(LogCli, AFullDiskMidRunLosesNothingAndResumesExactly) {
  const fs::path whole = train(kRun, "whole");
  const auto cfg = write(dir_.path() / "run.toml", kRun);
  const fs::path run = dir_.path() / "full";
  const auto size = fs::file_size(whole / "log.jsonl.zst");
  for (const std::string& file : {"log.jsonl.zst:" + std::to_string(size / 2), std::string("ckpt-:1000")}) {
    ::setenv("MSP_TEST_FULL_DISK", file.c_str(), 1);
    const auto r = run_msp("train -q --config " + q(cfg) + " --out " + q(run));
    ::unsetenv("MSP_TEST_FULL_DISK");
    EXPECT_EQ(r.code, 4) << file << ": " << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(run / "summary.json"));
  }
  const auto r = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(r.code, 0) << r.err;
  expect_same_bytes(run, whole);
}

// msp log compress: plain logs of finished runs become framed ones, checked
// first; a running run (its lock held) and an unfinished one are left alone;
// an interrupted compress is finished; msp reads every format.
TEST_F(LogCli, CompressReplacesPlainLogsOfFinishedRunsOnly) {
  const fs::path exp = dir_.path() / "exp";
  const auto cfg = write(dir_.path() / "exp.toml", "log.format = \"jsonl\"\n" + std::string(kRun) +
                                                       "[experiment]\nname = \"e\"\nsettings = [\"memory\"]\n"
                                                       "seeds = [1, 2, 3, 4]\n");
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp)).code, 0);
  const fs::path r1 = exp / "runs/memory/seed-1", r2 = exp / "runs/memory/seed-2", r3 = exp / "runs/memory/seed-3",
                 r4 = exp / "runs/memory/seed-4";
  const std::string plain1 = slurp(r1 / "log.jsonl");
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  const std::string report_before = slurp(exp / "report.md");
  fs::remove(r2 / "summary.json");  // unfinished
  // seed-3: an interrupted compress: its .zst written, its plain file still there.
  ASSERT_EQ(std::system(("zstd -q '" + (r3 / "log.jsonl").string() + "'").c_str()), 0);
  {
    io::FileLock held(r4 / ".lock", false);  // seed-4 is "running"
    ASSERT_TRUE(held.held());
    const auto r = run_msp("log compress " + q(exp));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("1 running, 1 unfinished"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(r1 / "log.jsonl"));
  EXPECT_TRUE(fs::exists(r1 / "log.jsonl.zst"));
  EXPECT_EQ(log_text(r1), plain1);
  EXPECT_TRUE(fs::exists(r2 / "log.jsonl")) << "an unfinished run keeps its plain log";
  EXPECT_FALSE(fs::exists(r3 / "log.jsonl")) << "the interrupted compress was finished";
  EXPECT_TRUE(fs::exists(r4 / "log.jsonl")) << "a running run is left alone";
  // Every reader reads the mix of plain, framed and zstd-tool files alike.
  write(r2 / "summary.json", slurp(r1 / "summary.json"));
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  EXPECT_EQ(slurp(exp / "report.md"), report_before);
  const auto st = run_msp("experiment status " + q(exp));
  EXPECT_EQ(st.code, 0) << st.out << st.err;
  EXPECT_NE(st.out.find("disk"), std::string::npos) << st.out;
  EXPECT_NE(st.out.find(" MB"), std::string::npos) << st.out;
}

// An experiment file that thins its logs or keeps fewer checkpoints resumes
// its folder (Note [run identity]); one that changes the run is refused.
TEST_F(LogCli, LogKeysAreNoPartOfARunsIdentity) {
  const auto cfg = write(dir_.path() / "exp.toml", std::string(kRun) +
                                                       "[experiment]\nname = \"e\"\nsettings = [\"memory\"]\n"
                                                       "seeds = [1]\n");
  const fs::path exp = dir_.path() / "exp";
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp)).code, 0);
  std::string text = slurp(cfg);
  text.insert(text.find("[network]"), "[log]\nupdate_every = 5\nselfplay_every = 2\n[checkpoint]\nkeep = 1\n");
  const auto thinner = write(dir_.path() / "thinner.toml", text);
  const auto r = run_msp("experiment -q " + q(thinner) + " --out " + q(exp));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(exp / "runs/memory/seed-1/config.toml").find("selfplay_every = 2"), std::string::npos);
  const auto other = write(dir_.path() / "other.toml", text + "");
  std::string t2 = slurp(other);
  t2.replace(t2.find("batch_size = 16"), 15, "batch_size = 32");
  write(other, t2);
  EXPECT_EQ(run_msp("experiment -q " + q(other) + " --out " + q(exp)).code, 2);
}

// log.selfplay_every thins the self-play lines; the curriculum section says
// which runs its rows rest on a sample of (Note [thinned self-play lines]).
TEST_F(LogCli, TheReportSaysWhenItsSelfPlayRowsRestOnThinnedLines) {
  std::string text = std::string(kRun) + "[experiment]\nname = \"t\"\nsettings = [\"selfplay\"]\nseeds = [1, 2]\n";
  const auto plain_cfg = write(dir_.path() / "plain.toml", text);
  text.insert(text.find("[network]"), "[log]\nselfplay_every = 3\n");
  const auto thin_cfg = write(dir_.path() / "thin.toml", text);
  const fs::path plain = dir_.path() / "plain", thin = dir_.path() / "thin";
  ASSERT_EQ(run_msp("experiment -q " + q(plain_cfg) + " --out " + q(plain)).code, 0);
  ASSERT_EQ(run_msp("experiment -q " + q(thin_cfg) + " --out " + q(thin)).code, 0);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(plain)).code, 0);
  ASSERT_EQ(run_msp("report -q --no-figures " + q(thin)).code, 0);
  const std::string a = slurp(plain / "report.md"), b = slurp(thin / "report.md");
  EXPECT_EQ(a.find("Thinned logs"), std::string::npos);
  EXPECT_NE(b.find("*Thinned logs:* 2 of 2 runs logged only every N-th self-play episode"), std::string::npos) << b;
  EXPECT_NE(b.find("(every 3)"), std::string::npos);
  // The thinned log holds a third of the self-play lines, the target lines all.
  const auto count = [](const std::string& log, const char* kind) {
    std::size_t n = 0;
    for (std::size_t at = log.find(kind); at != std::string::npos; at = log.find(kind, at + 1)) ++n;
    return n;
  };
  const std::string la = run_msp("log cat " + q(plain / "runs/selfplay/seed-1")).out;
  const std::string lb = run_msp("log cat " + q(thin / "runs/selfplay/seed-1")).out;
  EXPECT_EQ(count(la, "{\"kind\":\"target\""), count(lb, "{\"kind\":\"target\""));
  const std::size_t sa = count(la, "{\"kind\":\"selfplay\""), sb = count(lb, "{\"kind\":\"selfplay\"");
  EXPECT_GT(sa, 30U);
  EXPECT_EQ(sb, sa / 3);
}

// The disk check: a grid that cannot fit is refused with both figures.
TEST_F(LogCli, AnExperimentThatCannotFitIsRefusedUnlessIgnored) {
  const auto cfg = write(dir_.path() / "huge.toml",
                         "env = \"mazebase-lightkey\"\nsetting = \"no-selfplay\"\ntarget_episodes = 100000000000\n"
                         "[network]\nfeatures = 8\n[experiment]\nname = \"huge\"\nsettings = [\"no-selfplay\"]\n"
                         "seeds = [1, 2]\n");
  const fs::path exp = dir_.path() / "huge";
  const auto r = run_msp("experiment -q " + q(cfg) + " --out " + q(exp));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("would write about"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("free"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--ignore-disk"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(exp / "runs/no-selfplay/seed-1/log.jsonl.zst"));
  // --ignore-disk starts it (stopped at once here).
  const int pid =
      msp_cli_test::spawn_msp({"experiment", "-q", cfg.string(), "--out", exp.string(), "--ignore-disk", "-j", "1"},
                              dir_.path() / "out", dir_.path() / "err");
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(exp / "runs/no-selfplay/seed-1/checkpoints") && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGTERM);
  EXPECT_EQ(msp_cli_test::wait_exit(pid), 128 + SIGTERM) << slurp(dir_.path() / "err");
}

}  // namespace log_cli
