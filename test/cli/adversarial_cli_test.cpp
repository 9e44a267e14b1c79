// msp against a careless user and an attacker (docs/reliability.md, "Hostile
// input and damaged run folders"): damaged run folders are refused, never
// "finished" corrupt; no input crashes msp; signals, file size limits and
// full output streams end with the documented exit codes; run folders stay
// inside --out; reports and statuses count only the runs of their labels.
// The Slurm job script's quoting is SlurmCli.HostileNamesAndPathsStayInTheir
// PlaceInTheJobScript (experiment_backend_cli_test.cpp).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_util.h"
#include "support/reference_data.h"

namespace adversarial {

namespace fs = std::filesystem;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::run_msp_argv;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::write;

// No self-play: batch k is Bob's update k; checkpoints after batches 3, 6,
// ..., 24 and the last, 25; two are kept. The plain log format, whose bytes
// these tests cut and tear by hand (the compressed format's damage is in
// log_cli_test.cpp).
const char* kTiny =
    "env = \"mazebase-lightkey\"\n"
    "setting = \"no-selfplay\"\n"
    "target_episodes = 400\n"
    "batch_size = 16\n"
    "checkpoint_every = 3\n"
    "log.format = \"jsonl\"\n"
    "[network]\nfeatures = 8\n";

// Long enough (about a second or two) to be signalled while it trains.
const char* kLong =
    "env = \"mazebase-lightkey\"\n"
    "setting = \"no-selfplay\"\n"
    "target_episodes = 15000\n"
    "batch_size = 16\n"
    "checkpoint_every = 25\n"
    "log.format = \"jsonl\"\n"
    "[network]\nfeatures = 8\n";

std::vector<std::string> checkpoints(const fs::path& run) {
  std::vector<std::string> out;
  std::error_code ec;
  for (fs::directory_iterator it(run / "checkpoints", ec), end; !ec && it != end; it.increment(ec)) {
    out.push_back(it->path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The byte offset just after Bob's update `n` in a log (where the checkpoint
// of batch n, no self-play, recorded the log's end).
std::size_t offset_after_update(const std::string& log, int n) {
  const std::string key = "\"agent\":\"bob\",\"update\":" + std::to_string(n) + ",";
  const auto at = log.find(key);
  EXPECT_NE(at, std::string::npos) << key;
  return log.find('\n', at) + 1;
}

bool wait_for_file(const fs::path& p, std::chrono::seconds limit = std::chrono::seconds(60)) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    std::error_code ec;
    if (fs::exists(p, ec) && fs::file_size(p, ec) > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

class Adversarial : public ::testing::Test {
 protected:
  // A finished tiny run, once per test, and its files.
  fs::path reference() {
    const fs::path ref = dir_.path() / "reference";
    if (!fs::exists(ref / "summary.json")) {
      const auto cfg = write(dir_.path() / "tiny.toml", kTiny);
      const auto r = run_msp("train -q --config " + q(cfg) + " --out " + q(ref));
      EXPECT_EQ(r.code, 0) << r.err;
    }
    return ref;
  }
  // A copy of the reference run with summary.json and exploration.jsonl
  // removed: the state of a run stopped after its last checkpoint.
  fs::path unfinished_copy(const std::string& name) {
    const fs::path run = dir_.path() / name;
    fs::remove_all(run);
    fs::copy(reference(), run, fs::copy_options::recursive);
    fs::remove(run / "summary.json");
    fs::remove(run / "exploration.jsonl");
    fs::remove(run / ".lock");
    return run;
  }
  void expect_same_as_reference(const fs::path& run) {
    for (const char* f : {"log.jsonl", "summary.json"}) {
      EXPECT_EQ(slurp(run / f), slurp(reference() / f)) << run << " " << f;
    }
  }
  // An experiment folder, laid out by hand (nothing runs), whose only run
  // (label no-selfplay, seed 1) is a copy of `run_source`.
  fs::path experiment_with(const std::string& name, const fs::path& run_source) {
    const fs::path exp = dir_.path() / name;
    fs::create_directories(exp / "runs" / "no-selfplay");
    write(exp / "experiment.toml", std::string(kTiny) +
                                       "[experiment]\nname = \"tiny\"\n"
                                       "settings = [\"no-selfplay\"]\nseeds = [1]\n");
    fs::copy(run_source, exp / "runs" / "no-selfplay" / "seed-1", fs::copy_options::recursive);
    return exp;
  }
  // An uninterrupted run of `config` in `name`.
  fs::path whole_run(const char* config, const std::string& name) {
    const fs::path run = dir_.path() / name;
    const auto cfg = write(dir_.path() / (name + ".toml"), config);
    const auto r = run_msp("train -q --config " + q(cfg) + " --out " + q(run));
    EXPECT_EQ(r.code, 0) << r.err;
    return run;
  }
  ScratchDir dir_{"adversarial"};
};

// Issue case 3: a log shorter than its checkpoint says is never extended.
TEST_F(Adversarial, AResumeNeverExtendsALogShorterThanItsCheckpoint) {
  const std::string ref_log = slurp(reference() / "log.jsonl");
  ASSERT_EQ(checkpoints(reference()), (std::vector<std::string>{"ckpt-24.safetensors.zst", "ckpt-25.safetensors.zst"}));

  // Truncated to half: neither kept checkpoint fits; refused, file untouched.
  {
    const fs::path run = unfinished_copy("half");
    fs::resize_file(run / "log.jsonl", ref_log.size() / 2);
    const std::string before = slurp(run / "log.jsonl");
    const auto r = run_msp("train -q --resume " + q(run));
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("run " + run.string() + " is damaged"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("fewer than the"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("start the run over"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("resume from"), std::string::npos) << "no checkpoint fits: " << r.err;
    EXPECT_EQ(slurp(run / "log.jsonl"), before) << "the log was changed";
    EXPECT_FALSE(fs::exists(run / "summary.json"));
    // And `status` says damaged (exit 7), naming the file.
    const fs::path exp = experiment_with("half-exp", run);
    const auto s = run_msp("experiment status " + q(exp));
    EXPECT_EQ(s.code, 7) << s.out << s.err;
    EXPECT_NE(s.out.find("damaged"), std::string::npos) << s.out;
    EXPECT_NE(s.out.find("log.jsonl has"), std::string::npos) << s.out;
  }
  // Truncated to what ckpt-24 recorded: the message names it, and following
  // its advice finishes the run exactly.
  {
    const fs::path run = unfinished_copy("at24");
    fs::resize_file(run / "log.jsonl", offset_after_update(ref_log, 24));
    const auto r = run_msp("train -q --resume " + q(run));
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("resume from ckpt-24.safetensors.zst"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(ckpt-25.safetensors.zst)"), std::string::npos) << r.err;
    fs::remove(run / "checkpoints" / "ckpt-25.safetensors.zst");
    const auto again = run_msp("train -q --resume " + q(run));
    ASSERT_EQ(again.code, 0) << again.err;
    expect_same_as_reference(run);
  }
  // Cut mid-line beyond the offset is fine (a crash's torn tail): resumed.
  {
    const fs::path run = unfinished_copy("torn");
    std::ofstream(run / "log.jsonl", std::ios::app) << "{\"kind\":\"tar";
    const auto r = run_msp("train -q --resume " + q(run));
    ASSERT_EQ(r.code, 0) << r.err;
    expect_same_as_reference(run);
  }
  // Missing, a folder, a symbolic link (never followed, its target untouched).
  for (const char* how : {"missing", "folder", "symlink"}) {
    const fs::path run = unfinished_copy(std::string("log-") + how);
    fs::remove(run / "log.jsonl");
    const fs::path target = dir_.path() / (std::string("target-") + how);
    write(target, "precious\n");
    if (std::string(how) == "folder") fs::create_directory(run / "log.jsonl");
    if (std::string(how) == "symlink") fs::create_symlink(target, run / "log.jsonl");
    const auto r = run_msp("train -q --resume " + q(run));
    EXPECT_EQ(r.code, 2) << how << ": " << r.err;
    EXPECT_NE(r.err.find("is damaged"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(target), "precious\n");
    EXPECT_FALSE(fs::exists(run / "summary.json"));
  }
}

// Every file of a run folder shortened, removed or replaced by a folder:
// resume refuses (2) or cannot write (4) or finishes byte-identically (0);
// status and report never crash. Never a finished run with a wrong log.
TEST_F(Adversarial, EveryFileOfARunFolderDamagedEveryWay) {
  struct Case {
    std::string file;
    std::string how;
    int resume;  // expected exit code of --resume
  };
  const std::vector<Case> cases = {
      {"config.toml", "shorten", 2},
      {"config.toml", "remove", 2},
      {"config.toml", "folder", 2},
      {"log.jsonl", "shorten", 2},
      {"log.jsonl", "remove", 2},
      {"log.jsonl", "folder", 2},
      {"timing.jsonl", "shorten", 0},
      {"timing.jsonl", "remove", 0},
      {"timing.jsonl", "folder", 4},
      {"checkpoints/ckpt-25.safetensors.zst", "shorten", 0},
      {"checkpoints/ckpt-25.safetensors.zst", "remove", 0},
      {"checkpoints/ckpt-25.safetensors.zst", "folder", 4},  // its re-write cannot replace a folder
      {"checkpoints", "remove", 0},
      {"checkpoints", "file", 4},
  };
  int n = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file + " " + c.how);
    const fs::path run = unfinished_copy("case" + std::to_string(n++));
    const fs::path f = run / c.file;
    // Half of each file; config.toml to its first line's comment (its length
    // varies with the scratch folder's name, named in the origins).
    if (c.how == "shorten") fs::resize_file(f, c.file == "config.toml" ? 40 : fs::file_size(f) / 2);
    if (c.how == "remove" || c.how == "folder" || c.how == "file") fs::remove_all(f);
    if (c.how == "folder") fs::create_directory(f);
    if (c.how == "file") write(f, "not a folder\n");
    const fs::path exp = experiment_with("exp" + std::to_string(n), run);
    const fs::path in_exp = exp / "runs" / "no-selfplay" / "seed-1";
    const auto st = run_msp("experiment status " + q(exp));
    EXPECT_LT(st.code, 128) << st.err;
    EXPECT_TRUE(st.code == 6 || st.code == 7) << st.code << st.out << st.err;
    const auto rep = run_msp("report --no-figures -q " + q(exp));
    EXPECT_LT(rep.code, 128) << rep.err;
    const auto r = run_msp("train -q --resume " + q(in_exp));
    EXPECT_EQ(r.code, c.resume) << r.err;
    if (r.code != 0) {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    }
    if (r.code == 0) {
      expect_same_as_reference(in_exp);
    } else {
      EXPECT_FALSE(fs::exists(in_exp / "summary.json")) << "finished after a refusal";
    }
  }
}

// A finished run damaged afterwards: status names it damaged.
TEST_F(Adversarial, StatusTellsAFinishedRunWhoseFilesWereDamaged) {
  for (const char* what : {"log-short", "log-gone", "exploration-gone", "summary-garbled"}) {
    SCOPED_TRACE(what);
    const fs::path run = dir_.path() / (std::string("done-") + what);
    fs::copy(reference(), run, fs::copy_options::recursive);
    const std::string w = what;
    if (w == "log-short") fs::resize_file(run / "log.jsonl", fs::file_size(run / "log.jsonl") / 2);
    if (w == "log-gone") fs::remove(run / "log.jsonl");
    if (w == "exploration-gone") fs::remove(run / "exploration.jsonl");
    if (w == "summary-garbled") write(run / "summary.json", "{\"target_ep");
    const fs::path exp = experiment_with(std::string("exp-") + what, run);
    const auto s = run_msp("experiment status " + q(exp));
    // exploration.jsonl matters only to self-play runs: this one has none to miss.
    EXPECT_EQ(s.code, w == "exploration-gone" ? 0 : 7) << s.out << s.err;
  }
}

// Issue case 9: a run of another configuration copied into a label's folder
// is not counted as that label.
TEST_F(Adversarial, ReportAndStatusRefuseARunOfAnotherConfiguration) {
  const fs::path other = dir_.path() / "other";
  const auto r = run_msp("train -q --config " + q(write(dir_.path() / "o.toml", kTiny)) +
                         " --set loss.gamma=0.5 --out " + q(other));
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path exp = experiment_with("copied", reference());
  const fs::path slot = exp / "runs" / "no-selfplay" / "seed-1";
  fs::remove_all(slot);
  fs::copy(other, slot, fs::copy_options::recursive);
  const auto rep = run_msp("report --no-figures -q " + q(exp));
  EXPECT_EQ(rep.code, 2) << rep.err;
  EXPECT_NE(rep.err.find("run no-selfplay/seed-1"), std::string::npos) << rep.err;
  EXPECT_NE(rep.err.find("not a run of label no-selfplay"), std::string::npos) << rep.err;
  const auto st = run_msp("experiment status " + q(exp));
  EXPECT_EQ(st.code, 7) << st.out << st.err;
  EXPECT_NE(st.out.find("different configuration"), std::string::npos) << st.out;
}

// Issue case 2: no run folder outside --out, whatever the symlinks say.
TEST_F(Adversarial, RunFoldersResolveInsideTheExperimentFolder) {
  const auto cfg = write(dir_.path() / "exp.toml", std::string(kTiny) +
                                                       "[experiment]\nname = \"tiny\"\n"
                                                       "settings = [\"no-selfplay\"]\nseeds = [1]\n");
  const fs::path outside = dir_.path() / "outside";
  fs::create_directories(outside);
  const fs::path exp = dir_.path() / "exp";
  fs::create_directories(exp / "runs");
  fs::create_directory_symlink(outside, exp / "runs" / "no-selfplay");
  const auto r = run_msp("experiment -q " + q(cfg) + " --out " + q(exp));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("resolves outside the experiment folder"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_empty(outside)) << "something was written outside --out";
  // The same folder for status and report.
  fs::remove(exp / "runs" / "no-selfplay");
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp)).code, 0);
  fs::rename(exp / "runs" / "no-selfplay", outside / "moved");
  fs::create_directory_symlink(outside / "moved", exp / "runs" / "no-selfplay");
  EXPECT_EQ(run_msp("experiment status " + q(exp)).code, 2);
  EXPECT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 2);
}

// Issue case 4: deep TOML is exit 2 with a message, not a crash, in train and
// experiment alike; inline tables too.
TEST_F(Adversarial, DeeplyNestedTomlIsBadInputNotACrash) {
  std::string dotted, header = "[", inline_tables = "x = ";
  for (int i = 0; i < 9000; ++i) {
    dotted += i == 0 ? "a" : ".a";
    header += i == 0 ? "a" : ".a";
  }
  for (int i = 0; i < 200; ++i) inline_tables += "{a=";
  inline_tables += "1" + std::string(200, '}');
  std::string deep_quoted = "[";
  for (int i = 0; i < 500000; ++i) deep_quoted += i == 0 ? "\"a\"" : ".\"a\"";
  for (const std::string& text :
       {dotted + " = 1\n", header + "]\nx = 1\n", inline_tables + "\n", deep_quoted + "]\n"}) {
    const auto f = write(dir_.path() / "deep.toml", text);
    const auto e =
        write(dir_.path() / "deep-exp.toml", text + "[experiment]\nsettings = [\"no-selfplay\"]\nseeds = [1]\n");
    for (const std::string& cmd : {"train -q --config " + q(f) + " --out " + q(dir_.path() / "r"),
                                   "experiment -q " + q(e) + " --out " + q(dir_.path() / "e")}) {
      const auto r = run_msp(cmd);
      EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err.substr(0, 300);
      EXPECT_TRUE(r.err.find("dotted key of") != std::string::npos ||
                  r.err.find("nest deeper than") != std::string::npos)
          << r.err.substr(0, 300);
      EXPECT_LT(r.err.size(), 400u);
    }
  }
  // The fuzzer's regression inputs for the configuration loaders.
  for (const auto& entry : fs::directory_iterator(msp_cli_test::source_dir() / "test/fuzz/regressions/fuzz_config")) {
    const auto r = run_msp("train -q --config " + q(entry.path()) + " --out " + q(dir_.path() / "reg"));
    EXPECT_EQ(r.code, 2) << entry.path() << ": " << r.err.substr(0, 300);
    const auto x = run_msp("experiment -q " + q(entry.path()) + " --out " + q(dir_.path() / "reg-exp"));
    EXPECT_EQ(x.code, 2) << entry.path() << ": " << x.err.substr(0, 300);
  }
  // msp's own deepest keys still read: [experiment.set.LABEL] with a dotted key.
  const auto ok =
      write(dir_.path() / "ok.toml", std::string(kTiny) +
                                         "[experiment]\nsettings = [\"m\"]\nseeds = [1]\n"
                                         "[experiment.set.m]\nsetting = \"memory\"\nmemory.kind = \"last\"\n");
  EXPECT_EQ(run_msp("experiment -q " + q(ok) + " --out " + q(dir_.path() / "ok")).code, 0);
}

// Issue case 5: a file size limit with SIGXFSZ at its default (kill) is a
// full disk: exit 4, complete lines, and the run resumes.
TEST_F(Adversarial, FileSizeLimitIsExitFourNotASignal) {
  const fs::path run = dir_.path() / "fsize";
  const auto cfg = write(dir_.path() / "tiny.toml", kTiny);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const rlimit rl{60 * 1024, 60 * 1024};  // the log outgrows it; SIGXFSZ left at its default
    ::setrlimit(RLIMIT_FSIZE, &rl);
    ::signal(SIGXFSZ, SIG_DFL);
    const int fd = ::open((dir_.path() / "err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    ::execl(msp_cli_test::msp_binary(), msp_cli_test::msp_binary(), "train", "-q", "--config", cfg.c_str(), "--out",
            run.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const int code = msp_cli_test::wait_exit(pid);
  const std::string err = slurp(dir_.path() / "err");
  EXPECT_EQ(code, 4) << err;
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  const std::string log = slurp(run / "log.jsonl");
  EXPECT_TRUE(log.empty() || log.back() == '\n') << "a torn line";
  const auto resumed = run_msp("train -q --resume " + q(run));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  expect_same_as_reference(run);
}

// SIGINT and SIGTERM stop at a batch boundary with a checkpoint and exit
// 130 / 143; the run then resumes byte-identically.
TEST_F(Adversarial, SignalsStopAtABatchBoundaryAndTheRunResumesExactly) {
  const fs::path whole = whole_run(kLong, "long-whole");
  const auto cfg = write(dir_.path() / "long.toml", kLong);
  for (const int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(sig);
    const fs::path run = dir_.path() / ("long-" + std::to_string(sig));
    const fs::path err = dir_.path() / ("err-" + std::to_string(sig));
    const int pid = msp_cli_test::spawn_msp({"train", "-q", "--config", cfg.string(), "--out", run.string()},
                                            dir_.path() / "out", err);
    ASSERT_TRUE(wait_for_file(run / "log.jsonl"));
    ::kill(pid, sig);
    const int code = msp_cli_test::wait_exit(pid);
    const std::string msg = slurp(err);
    if (code == 0) GTEST_SKIP() << "the run finished before the signal arrived";
    EXPECT_EQ(code, 128 + sig) << msg;
    EXPECT_NE(msg.find(sig == SIGINT ? "SIGINT" : "SIGTERM"), std::string::npos) << msg;
    EXPECT_NE(msg.find("msp train --resume"), std::string::npos) << msg;
    EXPECT_FALSE(fs::exists(run / "summary.json"));
    const std::string log = slurp(run / "log.jsonl");
    EXPECT_TRUE(!log.empty() && log.back() == '\n');
    const auto resumed = run_msp("train -q --resume " + q(run));
    ASSERT_EQ(resumed.code, 0) << resumed.err;
    for (const char* f : {"log.jsonl", "summary.json"}) EXPECT_EQ(slurp(run / f), slurp(whole / f)) << f;
  }
}

// Issue case 6: a running local experiment is in progress (5), its runs not
// yet started queued; stopped by SIGTERM, it needs starting again (6).
TEST_F(Adversarial, StatusTellsARunningLocalExperimentFromAStoppedOne) {
  const auto cfg = write(dir_.path() / "exp.toml", std::string(kLong) +
                                                       "[experiment]\nname = \"long\"\n"
                                                       "settings = [\"no-selfplay\"]\nseeds = [1, 2, 3]\n");
  const fs::path exp = dir_.path() / "exp";
  const int pid = msp_cli_test::spawn_msp({"experiment", "-q", cfg.string(), "--out", exp.string(), "-j", "1"},
                                          dir_.path() / "out", dir_.path() / "err");
  ASSERT_TRUE(wait_for_file(exp / "runs" / "no-selfplay" / "seed-1" / "log.jsonl"));
  const auto running = run_msp("experiment status " + q(exp));
  ::kill(pid, SIGTERM);
  const int code = msp_cli_test::wait_exit(pid);
  if (code == 0) GTEST_SKIP() << "the experiment finished before status looked";
  EXPECT_EQ(code, 128 + SIGTERM) << slurp(dir_.path() / "err");
  EXPECT_EQ(running.code, 5) << running.out << running.err;
  EXPECT_NE(running.out.find("no-selfplay/seed-3  queued"), std::string::npos) << running.out;
  const auto stopped = run_msp("experiment status " + q(exp));
  EXPECT_EQ(stopped.code, 6) << stopped.out << stopped.err;
}

// Issue case 7: checkpoints of earlier sessions are pruned; temporaries of
// interrupted writes are removed on start.
TEST_F(Adversarial, CheckpointsArePrunedAcrossSessionsAndTemporariesRemoved) {
  const fs::path whole = whole_run(kLong, "prune-whole");
  const auto cfg = write(dir_.path() / "long.toml", kLong);
  const fs::path run = dir_.path() / "prune";
  for (int session = 0; session < 6; ++session) {
    std::error_code ec;
    const auto start = fs::exists(run / "log.jsonl") ? fs::file_size(run / "log.jsonl", ec) : 0;
    const int pid = msp_cli_test::spawn_msp({"train", "-q", "--config", cfg.string(), "--out", run.string()},
                                            dir_.path() / "out", dir_.path() / "err");
    // Let it get far enough for a checkpoint of its own (every 25 batches,
    // about 40 KB of log), then kill it.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < until) {
      const auto now = fs::exists(run / "log.jsonl") ? fs::file_size(run / "log.jsonl", ec) : 0;
      if (now > start + 60000 || ::waitpid(pid, nullptr, WNOHANG) != 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ::kill(pid, SIGKILL);
    msp_cli_test::wait_exit(pid);
    // Killed between a checkpoint's write and the prune, a session leaves one more.
    EXPECT_LE(checkpoints(run).size(), 3u) << ::testing::PrintToString(checkpoints(run));
  }
  write(run / "checkpoints" / ".ckpt-1.safetensors.tmp.999.0", "half a checkpoint");
  write(run / ".config.toml.tmp.999.1", "half a config");
  const auto r = run_msp_argv({"train", "-q", "--resume", run.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_LE(checkpoints(run).size(), 2u) << ::testing::PrintToString(checkpoints(run));
  EXPECT_FALSE(fs::exists(run / "checkpoints" / ".ckpt-1.safetensors.tmp.999.0"));
  EXPECT_FALSE(fs::exists(run / ".config.toml.tmp.999.1"));
  for (const char* f : {"log.jsonl", "summary.json"}) EXPECT_EQ(slurp(run / f), slurp(whole / f)) << f;
}

// Issue case 8: concurrent reports of one folder all succeed, equal.
TEST_F(Adversarial, ConcurrentReportsOfOneFolderAllSucceed) {
  const fs::path exp = experiment_with("reports", reference());
  std::vector<int> pids;
  for (int i = 0; i < 4; ++i) {
    pids.push_back(msp_cli_test::spawn_msp({"report", "-q", "--no-figures", exp.string()},
                                           dir_.path() / ("rout" + std::to_string(i)),
                                           dir_.path() / ("rerr" + std::to_string(i))));
  }
  for (std::size_t i = 0; i < pids.size(); ++i) {
    EXPECT_EQ(msp_cli_test::wait_exit(pids[i]), 0) << slurp(dir_.path() / ("rerr" + std::to_string(i)));
  }
  const std::string together = slurp(exp / "report.md");
  ASSERT_EQ(run_msp("report -q --no-figures " + q(exp)).code, 0);
  EXPECT_EQ(slurp(exp / "report.md"), together);
  for (const auto& e : fs::directory_iterator(exp / "figures")) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// Issue case 10: resource and output limits, and numbers out of range.
TEST_F(Adversarial, LimitsAndRangesAreCheckedWithShortMessages) {
  // A batch that cannot fit: refused before allocation, with the figures.
  auto r = run_msp("train -q --set batch_size=2000000000 --out " + q(dir_.path() / "big"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("needs about"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("available"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_.path() / "big" / "log.jsonl"));
  // A full standard output is exit 4, not an empty file and 0.
  for (const char* cmd : {"train --set env=acrobot --print-config", "train --list-keys", "env list"}) {
    const int code = std::system((std::string("'") + msp_cli_test::msp_binary() + "' " + cmd + " >/dev/full 2>'" +
                                  (dir_.path() / "full.err").string() + "'")
                                     .c_str());
    EXPECT_TRUE(WIFEXITED(code) && WEXITSTATUS(code) == 4) << cmd << ": " << slurp(dir_.path() / "full.err");
  }
  // Negative, non-finite or out-of-range flags.
  for (const char* cmd :
       {"experiment x.toml -j -3", "experiment x.toml -j 0", "bench -w env-acrobot --seconds nan",
        "bench -w env-acrobot --warmup inf", "bench -w env-acrobot --seed -1", "env play acrobot --seed -1",
        "report . --seed -5", "selftest --seed -1", "bench -w env-acrobot --threads 0", "report . --resamples -1"}) {
    r = run_msp(cmd);
    EXPECT_EQ(r.code, 2) << cmd << ": " << r.err;
  }
  // Errors quote a short excerpt of their input, never the input whole.
  const std::string huge(100000, 'k');
  for (const std::vector<std::string>& args : {std::vector<std::string>{"train", "--set", huge + "=1"},
                                               {"train", "--set", "seed=" + huge},
                                               {"train", "--set", "env=" + huge},
                                               {"train", "--preset", huge},
                                               {"env", "play", huge},
                                               {"experiment", "--only", huge, "x.toml"},
                                               {"bench", "-w", huge},
                                               {"train", "--bogus-" + huge}}) {
    const auto e = run_msp_argv(args, dir_.path());
    EXPECT_EQ(e.code, 2) << e.err.substr(0, 200);
    EXPECT_LT(e.err.size(), 1200u) << e.err.substr(0, 200);
  }
  const auto big_file = write(dir_.path() / "bigkey.toml", std::string(1 << 20, 'k') + " = 1\n");
  const auto e = run_msp("train -q --config " + q(big_file));
  EXPECT_EQ(e.code, 2);
  EXPECT_LT(e.err.size(), 400u) << e.err.substr(0, 200);
}

}  // namespace adversarial
