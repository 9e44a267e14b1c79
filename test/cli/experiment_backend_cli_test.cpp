// `msp experiment --backend slurm` and `msp experiment status` without a
// Slurm: a fake `sbatch` and `squeue` on PATH (shell scripts written by the
// test) stand in for the cluster. The real Slurm is exercised by
// scripts/check-slurm.sh (docs/cluster.md).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "cli/cli_util.h"

namespace {

namespace fs = std::filesystem;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::write;

const char* kExperiment =
    "env = \"mazebase-lightkey\"\n"
    "target_episodes = 600\n"
    "batch_size = 16\n"
    "checkpoint_every = 2\n"
    "[network]\nfeatures = 8\n"
    "[experiment]\nname = \"tiny\"\nsettings = [\"no-selfplay\", \"memory\"]\nseeds = [1, 2]\n";

const char* kBackendRuns[] = {"no-selfplay/seed-1", "no-selfplay/seed-2", "memory/seed-1", "memory/seed-2"};

// PATH set to `dir` (then /usr/bin:/bin unless `only`) for the guard's lifetime.
class PathGuard {
 public:
  PathGuard(const fs::path& dir, bool only = false) {
    const char* old = std::getenv("PATH");
    old_ = old != nullptr ? old : "";
    const std::string path = only ? dir.string() : dir.string() + ":/usr/bin:/bin";
    ::setenv("PATH", path.c_str(), 1);
  }
  ~PathGuard() { ::setenv("PATH", old_.c_str(), 1); }

 private:
  std::string old_;
};

// A folder with fake Slurm commands.
struct FakeSlurm {
  explicit FakeSlurm(const fs::path& root) : bin(root / "fakebin") { fs::create_directories(bin); }
  void command(const std::string& name, const std::string& body) const {
    write(bin / name, "#!/bin/sh\n" + body);
    fs::permissions(bin / name, fs::perms::owner_all);
  }
  fs::path bin;
};

// An sbatch that records its arguments, checks that every run folder has its
// config.toml before it is called, and prints a job id.
std::string recording_sbatch(const fs::path& dir, const std::string& job) {
  return "echo \"$@\" >>'" + (dir / "sbatch.args").string() + "'\n" + "for r in '" + (dir / "exp").string() +
         "'/runs/*/seed-*; do\n"
         "  [ -f \"$r/config.toml\" ] || { echo \"sbatch: no $r/config.toml\" >&2; exit 9; }\n"
         "done\n"
         "echo " +
         job + "\n";
}

// What a finished run folder holds besides config.toml (its log, Alice's
// pairs, the summary last), so that status sees it done, not damaged.
void fake_done(const fs::path& run) {
  write(run / "log.jsonl", "{\"kind\":\"target\",\"episode\":600}\n");
  write(run / "exploration.jsonl", "");
  write(run / "summary.json", "{\"target_episodes\": 600}\n");
}

std::string submit(const fs::path& cfg, const fs::path& out, const std::string& extra = "") {
  return "experiment " + q(cfg) + " --out " + q(out) + " --backend slurm " + extra;
}

TEST(SlurmCli, LaysOutEveryRunAndSubmitsOneArrayWithItsJobScript) {
  ScratchDir d("slurm_submit");
  FakeSlurm fake(d.path());
  fake.command("sbatch", recording_sbatch(d.path(), "4242"));
  fake.command("squeue", "exit 0\n");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  PathGuard path(fake.bin);
  const auto r = run_msp(
      submit(cfg, d.path() / "exp", "--sbatch-arg=--time=00:10:00 --sbatch-arg=--partition=short --max-parallel 3"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, "4242\n");
  EXPECT_NE(r.err.find("submitted 4 of 4 runs"), std::string::npos) << r.err;
  const std::string script = slurp(d.path() / "exp" / "slurm.sbatch");
  for (const char* line : {"#SBATCH --array=0-3%3\n", "#SBATCH --cpus-per-task=1\n", "#SBATCH --time=00:10:00\n",
                           "#SBATCH --partition=short\n", "#SBATCH --requeue\n", "#SBATCH --job-name=msp-tiny\n",
                           "train --quiet --resume \"$run\" --wait-for-lock\n", "  runs/memory/seed-2  # 3\n"}) {
    EXPECT_NE(script.find(line), std::string::npos) << line << "\n" << script;
  }
  EXPECT_EQ(slurp(d.path() / "sbatch.args"),
            "--parsable " + fs::absolute(d.path() / "exp" / "slurm.sbatch").string() + "\n");
  EXPECT_EQ(slurp(d.path() / "exp" / "slurm" / "jobs.txt"), "4242 0-3\n");
  for (const char* run : kBackendRuns) EXPECT_TRUE(fs::exists(d.path() / "exp" / "runs" / run / "config.toml")) << run;

  // The user's own --cpus-per-task replaces the default of one.
  const auto r2 = run_msp(submit(cfg, d.path() / "exp", "--sbatch-arg=--cpus-per-task=4"));
  ASSERT_EQ(r2.code, 0) << r2.err;
  const std::string script2 = slurp(d.path() / "exp" / "slurm.sbatch");
  EXPECT_EQ(script2.find("--cpus-per-task=1"), std::string::npos) << script2;
  EXPECT_NE(script2.find("#SBATCH --cpus-per-task=4\n"), std::string::npos) << script2;
}

TEST(SlurmCli, ResubmitsOnlyRunsThatAreNeitherDoneNorUnderWay) {
  ScratchDir d("slurm_resubmit");
  FakeSlurm fake(d.path());
  fake.command("sbatch", recording_sbatch(d.path(), "7"));
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  const fs::path exp = d.path() / "exp";
  const std::string script = fs::absolute(exp / "slurm.sbatch").string();
  PathGuard path(fake.bin);
  fake.command("squeue", "exit 0\n");
  ASSERT_EQ(run_msp(submit(cfg, exp)).code, 0);
  // Run 0 finished, run 2 still queued in job 7: only 1 and 3 go again.
  fake_done(exp / "runs" / kBackendRuns[0]);
  fake.command("squeue", "echo '7|2|PENDING|Priority|0|" + script + "'\necho '7|1|CANCELLED|None|0|" + script + "'\n");
  const auto r = run_msp(submit(cfg, exp));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(exp / "slurm.sbatch").find("#SBATCH --array=1,3\n"), std::string::npos)
      << slurp(exp / "slurm.sbatch");
  EXPECT_NE(r.err.find("1 runs of tiny are still queued or running"), std::string::npos) << r.err;
  // Nothing left to submit: no sbatch call, exit 0.
  for (const char* run : kBackendRuns) fake_done(exp / "runs" / run);
  fake.command("sbatch", "echo called >&2; exit 1\n");
  const auto none = run_msp(submit(cfg, exp));
  EXPECT_EQ(none.code, 0) << none.err;
  EXPECT_NE(none.err.find("nothing to submit"), std::string::npos) << none.err;
}

TEST(SlurmCli, NoSbatchOnPathIsExitTwo) {
  ScratchDir d("slurm_nosbatch");
  fs::create_directories(d.path() / "empty");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  PathGuard path(d.path() / "empty", true);
  const auto r = run_msp(submit(cfg, d.path() / "exp"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no sbatch on PATH"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
}

TEST(SlurmCli, ARefusedScriptIsExitTwoWithSbatchsReason) {
  ScratchDir d("slurm_refused");
  FakeSlurm fake(d.path());
  fake.command("sbatch", "echo 'sbatch: error: invalid partition specified: nope' >&2\nexit 1\n");
  fake.command("squeue", "exit 0\n");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  PathGuard path(fake.bin);
  const auto r = run_msp(submit(cfg, d.path() / "exp", "--sbatch-arg=--partition=nope"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sbatch refused"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("invalid partition specified: nope"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.path() / "exp" / "slurm" / "jobs.txt"));
}

TEST(SlurmCli, ARunFolderOfAnotherConfigurationIsExitTwoNamingTheRun) {
  ScratchDir d("slurm_otherconfig");
  FakeSlurm fake(d.path());
  fake.command("sbatch", recording_sbatch(d.path(), "1"));
  fake.command("squeue", "exit 0\n");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  PathGuard path(fake.bin);
  ASSERT_EQ(run_msp(submit(cfg, d.path() / "exp")).code, 0);
  const fs::path run_cfg = d.path() / "exp" / "runs" / "memory" / "seed-2" / "config.toml";
  std::string text = slurp(run_cfg);
  const auto at = text.find("batch_size = 16");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 15, "batch_size = 32");
  write(run_cfg, text);
  const auto r = run_msp(submit(cfg, d.path() / "exp"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("run memory/seed-2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("different configuration"), std::string::npos) << r.err;
}

TEST(SlurmCli, StatusCombinesRunFoldersWithTheQueue) {
  ScratchDir d("slurm_status");
  FakeSlurm fake(d.path());
  fake.command("sbatch", recording_sbatch(d.path(), "55"));
  fake.command("squeue", "exit 0\n");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  const fs::path exp = d.path() / "exp";
  const std::string script = fs::absolute(exp / "slurm.sbatch").string();
  PathGuard path(fake.bin);
  ASSERT_EQ(run_msp(submit(cfg, exp)).code, 0);
  auto task_out = [&](int task, const std::string& text) {
    write(exp / "slurm" / ("55_" + std::to_string(task) + ".out"), text);
  };

  // 0 running, 1 queued, 2 done, 3 killed by the time limit.
  fake_done(exp / "runs" / kBackendRuns[2]);
  write(exp / "runs" / kBackendRuns[3] / "log.jsonl", "{\"kind\":\"update\",\"target_episodes\":160}\n");
  write(exp / "runs" / kBackendRuns[3] / "slurm.log", "2026-01-01T00:00:00Z task 55_3 started on n1 (restart 0)\n");
  task_out(3, "slurmstepd: error: *** JOB 58 ON n1 CANCELLED AT 2026-01-01T01:00:00 DUE TO TIME LIMIT ***\n");
  fake.command("squeue", "echo '55|0|RUNNING|None|0|" + script + "'\n" + "echo '55|1|PENDING|Priority|0|" + script +
                             "'\n" + "echo '55|3|TIMEOUT|TimeLimit|0|" + script + "'\n" +
                             "echo '99|0|RUNNING|None|0|/elsewhere/slurm.sbatch'\n");
  auto r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 6) << r.out << r.err;
  EXPECT_NE(r.out.find("no-selfplay/seed-1  running"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("no-selfplay/seed-2  queued"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PENDING (Priority)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("memory/seed-1       done"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("memory/seed-2       failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("160/600"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("TIMEOUT (TimeLimit): resubmit to resume it"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("DUE TO TIME LIMIT"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("1 done, 1 running, 1 queued, 1 failed, 0 unstarted"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--backend slurm"), std::string::npos) << r.err;

  // Task 3 ended with exit 3 and Slurm has forgotten it: the exit code comes
  // from the run folder's slurm.log, the reason from the task's output.
  write(exp / "runs" / kBackendRuns[3] / "slurm.log",
        "2026-01-01T00:00:00Z task 55_3 started on n1 (restart 0)\n2026-01-01T00:01:00Z task 55_3 exit 3\n");
  task_out(3, "msp: training stopped: bob update 11: the loss is not finite\n");
  fake.command("squeue",
               "echo '55|0|RUNNING|None|0|" + script + "'\n" + "echo '55|1|PENDING|Priority|0|" + script + "'\n");
  r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 6) << r.out << r.err;
  {
    // run, state, episodes, the bytes its folder holds (a few KB here), exit code, task
    const std::size_t row = r.out.find("memory/seed-2       failed               160/600  ");
    ASSERT_NE(row, std::string::npos) << r.out;
    const std::string line = r.out.substr(row, r.out.find('\n', row) - row);
    EXPECT_NE(line.find(" KB     3  55_3"), std::string::npos) << line;
  }
  EXPECT_NE(r.out.find("the loss is not finite"), std::string::npos) << r.out;

  // Nothing failed, some under way: 5. Everything done: 0.
  fake_done(exp / "runs" / kBackendRuns[3]);
  EXPECT_EQ(run_msp("experiment status -q " + q(exp)).code, 5);
  for (const char* run : kBackendRuns) fake_done(exp / "runs" / run);
  r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("4 done"), std::string::npos) << r.err;

  // No squeue reachable: states from the folders alone, said so.
  fake.command("squeue", "echo 'squeue: error: Unable to contact slurm controller' >&2; exit 1\n");
  for (const char* f : {"summary.json", "log.jsonl", "exploration.jsonl"})
    fs::remove(exp / "runs" / kBackendRuns[1] / f);
  r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 6) << r.err;
  EXPECT_NE(r.err.find("Unable to contact slurm controller"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("no-selfplay/seed-2  unstarted"), std::string::npos) << r.out;
}

// With log.update_every thinning the update lines away, the status of an
// unfinished run still reads how far it got, from its target lines.
TEST(ExperimentCli, StatusReadsHowFarAThinnedLogGot) {
  ScratchDir d("thin_status");
  std::string text = kExperiment;
  text.insert(text.find("[experiment]"), "[log]\nupdate_every = 1000000\n");
  const auto cfg = write(d.path() / "exp.toml", text);
  const fs::path exp = d.path() / "exp";
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp) + " -j 2").code, 0);
  const fs::path run = exp / "runs" / kBackendRuns[0];
  EXPECT_EQ(msp_cli_test::log_text(run).find("\"kind\":\"update\""), std::string::npos);
  fs::remove(run / "summary.json");
  const auto r = run_msp("experiment status " + q(exp));
  EXPECT_NE(r.out.find("600/600"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::string(kBackendRuns[0]) + "  failed"), std::string::npos) << r.out;
}

TEST(ExperimentCli, StatusOfALocalExperimentFromItsFolders) {
  ScratchDir d("local_status");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  const fs::path exp = d.path() / "exp";
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp) + " -j 2").code, 0);
  auto r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("tiny (local): 4 runs: 4 done"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("600/600"), std::string::npos) << r.out;

  // A run whose folder lock is held is running; once let go, unfinished, failed.
  const fs::path busy = exp / "runs" / kBackendRuns[1];
  fs::remove(busy / "summary.json");
  const int fd = ::open((busy / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 5) << r.out << r.err;
  EXPECT_NE(r.out.find("no-selfplay/seed-2  running"), std::string::npos) << r.out;
  // ... and neither `msp train` nor `msp experiment` writes beside it.
  const auto train = run_msp("train -q --resume " + q(busy));
  EXPECT_EQ(train.code, 2);
  EXPECT_NE(train.err.find("in use by another msp"), std::string::npos) << train.err;
  ::close(fd);
  r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 6) << r.out << r.err;
  EXPECT_NE(r.out.find("no-selfplay/seed-2  failed"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("msp experiment " + (exp / "experiment.toml").string()), std::string::npos) << r.err;

  // Starting it again finishes that run alone.
  const auto again = run_msp("experiment " + q(exp / "experiment.toml") + " --out " + q(exp));
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.err.find("(3 already done)"), std::string::npos) << again.err;
  EXPECT_EQ(run_msp("experiment status -q " + q(exp)).code, 0);
}

// A label stopped by an environment-step budget before its target episodes
// is a finished run: status says done, a second start runs nothing, and its
// summary holds the steps that stopped it.
TEST(ExperimentCli, ARunStoppedByItsStepBudgetIsDone) {
  ScratchDir d("step_budget");
  const auto cfg = write(d.path() / "exp.toml",
                         "env = \"mazebase-lightkey\"\ntarget_episodes = 100000\nenv_step_budget = 3000\n"
                         "batch_size = 16\ncheckpoint_every = 2\n[network]\nfeatures = 8\n"
                         "[experiment]\nname = \"budget\"\nsettings = [\"no-selfplay\", \"selfplay\"]\n"
                         "seeds = [1]\n");
  const fs::path exp = d.path() / "exp";
  ASSERT_EQ(run_msp("experiment -q " + q(cfg) + " --out " + q(exp) + " -j 2").code, 0);
  for (const char* run : {"no-selfplay/seed-1", "selfplay/seed-1"}) {
    const std::string summary = slurp(exp / "runs" / run / "summary.json");
    const auto at = summary.find("\"env_steps\": ");
    ASSERT_NE(at, std::string::npos) << summary;
    const long steps = std::stol(summary.substr(at + 13));
    EXPECT_GE(steps, 3000) << run;
    EXPECT_LT(steps, 3000 + 80) << run;  // within one episode (t_max 80, target cap 50)
  }
  auto r = run_msp("experiment status " + q(exp));
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.err.find("budget (local): 2 runs: 2 done"), std::string::npos) << r.err;
  // Its line says why it has fewer target episodes than its total.
  EXPECT_NE(r.out.find("/100000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopped by its environment-step budget: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" of 3000 env steps"), std::string::npos) << r.out;
  r = run_msp("experiment " + q(exp / "experiment.toml") + " --out " + q(exp));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("(2 already done)"), std::string::npos) << r.err;
  // The report counts them finished, says what stopped them, and warns of nothing.
  r = run_msp("report -q --no-figures " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string md = slurp(exp / "report.md");
  EXPECT_NE(md.find("| no-selfplay/seed-1 | finished (step budget) | "), std::string::npos) << md;
  EXPECT_NE(md.find(" / 3000 | "), std::string::npos) << md;
  EXPECT_NE(md.find("All 2 runs finished."), std::string::npos) << md;
  EXPECT_EQ(md.find("is marked finished"), std::string::npos) << md;
}

TEST(ExperimentCli, OnlyRunsTheGivenLabelsOfAFolderLaidOutForTheWholeFile) {
  ScratchDir d("local_only");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  const fs::path exp = d.path() / "exp";
  auto r = run_msp("experiment " + q(cfg) + " --out " + q(exp) + " --only memory -j 2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("finished: 2 runs of 4 (--only) (0 already done)"), std::string::npos) << r.err;
  for (const char* run : kBackendRuns) {
    const bool memory = std::string(run).rfind("memory/", 0) == 0;
    EXPECT_TRUE(fs::exists(exp / "runs" / run / "config.toml")) << run;
    EXPECT_EQ(fs::exists(exp / "runs" / run / "summary.json"), memory) << run;
  }
  // An unknown label names the file's labels, and nothing is run.
  r = run_msp("experiment " + q(cfg) + " --out " + q(exp) + " --only memory --only selfplay");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--only selfplay: no such label"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("its labels: no-selfplay, memory)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(exp / "runs" / kBackendRuns[0] / "summary.json"));
  // The whole file then runs what --only left.
  r = run_msp("experiment " + q(cfg) + " --out " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("finished: 4 runs (2 already done)"), std::string::npos) << r.err;
  EXPECT_EQ(run_msp("experiment status -q " + q(exp)).code, 0);
}

TEST(ExperimentCli, AFileThatAddsALabelResumesItsFolderOneThatChangesARunIsRefused) {
  ScratchDir d("local_grow");
  const std::string base =
      "env = \"mazebase-lightkey\"\ntarget_episodes = 600\nbatch_size = 16\ncheckpoint_every = 2\n"
      "[network]\nfeatures = 8\n[experiment]\nname = \"tiny\"\nseeds = [1]\n";
  const fs::path exp = d.path() / "exp";
  const auto small = write(d.path() / "small.toml", base + "settings = [\"no-selfplay\"]\n");
  ASSERT_EQ(run_msp("experiment -q " + q(small) + " --out " + q(exp)).code, 0);
  const std::string first_log = msp_cli_test::log_text(exp / "runs" / "no-selfplay" / "seed-1");
  // A new label: only its run runs, the first is left as it was.
  const auto grown = write(d.path() / "grown.toml", base + "settings = [\"no-selfplay\", \"memory\"]\n");
  auto r = run_msp("experiment " + q(grown) + " --out " + q(exp));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("finished: 2 runs (1 already done)"), std::string::npos) << r.err;
  EXPECT_EQ(msp_cli_test::log_text(exp / "runs" / "no-selfplay" / "seed-1"), first_log);
  EXPECT_EQ(slurp(exp / "experiment.toml"), slurp(grown));
  // Dropping a run, or changing one, is another experiment.
  r = run_msp("experiment " + q(small) + " --out " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("holds another experiment"), std::string::npos) << r.err;
  const auto changed =
      write(d.path() / "changed.toml", base +
                                           "settings = [\"no-selfplay\", \"memory\"]\n[experiment.set.no-selfplay]\n"
                                           "setting = \"no-selfplay\"\n\"loss.entropy_beta\" = 0.5\n");
  r = run_msp("experiment " + q(changed) + " --out " + q(exp));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("holds another experiment"), std::string::npos) << r.err;
}

TEST(SlurmCli, OnlySubmitsTheGivenLabels) {
  ScratchDir d("slurm_only");
  FakeSlurm fake(d.path());
  fake.command("sbatch", recording_sbatch(d.path(), "11"));
  fake.command("squeue", "exit 0\n");
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  PathGuard path(fake.bin);
  const auto r = run_msp(submit(cfg, d.path() / "exp", "--only no-selfplay"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("submitted 2 of 4 runs"), std::string::npos) << r.err;
  EXPECT_NE(slurp(d.path() / "exp" / "slurm.sbatch").find("#SBATCH --array=0-1\n"), std::string::npos)
      << slurp(d.path() / "exp" / "slurm.sbatch");
}

TEST(ExperimentCli, StatusAndFileArgumentsAreCheckedWithExitTwo) {
  ScratchDir d("status_args");
  auto r = run_msp("experiment status " + q(d.path()));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not an experiment folder"), std::string::npos) << r.err;
  r = run_msp("experiment --out " + q(d.path() / "x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("FILE is required"), std::string::npos) << r.err;
  const auto cfg = write(d.path() / "exp.toml", kExperiment);
  r = run_msp("experiment " + q(cfg) + " --out " + q(d.path() / "x") + " --backend pbs");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("allowed: local, slurm"), std::string::npos) << r.err;
  r = run_msp("experiment " + q(cfg) + " --out " + q(d.path() / "x") + " --sbatch-arg=--time=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("need --backend slurm"), std::string::npos) << r.err;
}

}  // namespace

namespace hostile {

// `s` as a TOML basic string: quotes, backslashes and control characters
// escaped (\uXXXX), so that the file says exactly `s`.
std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// The words sbatch reads from what follows "#SBATCH" on a line
// (src/sbatch/opt.c, _get_argument): a backslash takes the next character
// literally, quotes group, an unescaped '#' ends the line, white space
// separates words.
std::vector<std::string> sbatch_words(const std::string& rest) {
  std::vector<std::string> words;
  std::string w;
  bool in_word = false, escape = false;
  char quote = 0;
  for (const char c : rest) {
    if (escape) {
      w += c;
      escape = false;
      in_word = true;
    } else if (c == '\\') {
      escape = in_word = true;
    } else if (quote != 0) {
      if (c == quote) {
        quote = 0;
      } else {
        w += c;
      }
    } else if (c == '"' || c == '\'') {
      quote = c;
      in_word = true;
    } else if (c == '#') {
      break;
    } else if (c == ' ' || c == '\t') {
      if (in_word) words.push_back(w);
      w.clear();
      in_word = false;
    } else {
      w += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(w);
  return words;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::string line;
  for (const char c : text) {
    if (c == '\n') {
      out.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  return out;
}

std::string experiment_named(const std::string& name, const std::string& label = "no-selfplay") {
  return std::string("env = \"mazebase-lightkey\"\ntarget_episodes = 16\nbatch_size = 16\n[network]\nfeatures = 8\n") +
         "[experiment]\nname = " + toml_string(name) + "\nsettings = [" + toml_string(label) + "]\nseeds = [1]\n" +
         (label == "no-selfplay" ? "" : "[experiment.set." + toml_string(label) + "]\nsetting = \"no-selfplay\"\n");
}

}  // namespace hostile

// Note [job script quoting] (bin/backend_slurm.cpp): no name can put a line of
// its own into the job script, and a hostile --out path lands in it as the
// very path, read back as sbatch and bash read it.
TEST(SlurmCli, HostileNamesAndPathsStayInTheirPlaceInTheJobScript) {
  using hostile::experiment_named;
  ScratchDir d("slurm_hostile");
  FakeSlurm fake(d.path());
  fake.command("sbatch", "echo 77\n");
  fake.command("squeue", "exit 0\n");
  PathGuard path(fake.bin);
  const fs::path pwned = d.path() / "PWNED";

  // Names and labels: refused where the file is read, naming the key;
  // nothing is laid out and no script is written.
  std::vector<std::string> bad = {"x\ntouch " + pwned.string(),
                                  "x$(touch " + pwned.string() + ")",
                                  "../../X",
                                  "/tmp/x",
                                  "",
                                  "a/",
                                  "./a",
                                  ".",
                                  "..",
                                  "a b",
                                  "-rf",
                                  "x;y",
                                  "x'y",
                                  std::string(65, 'a'),
                                  "\xc3\xa9t\xc3\xa9",
                                  "a\\b",
                                  "*"};
  for (int c = 1; c < 0x20; ++c) bad.push_back("a" + std::string(1, static_cast<char>(c)) + "b");
  bad.push_back("a\x7f");
  for (std::size_t i = 0; i < bad.size(); ++i) {
    for (const bool as_label : {false, true}) {
      const auto cfg =
          write(d.path() / "bad.toml", as_label ? experiment_named("ok", bad[i]) : experiment_named(bad[i]));
      const fs::path out = d.path() / ("out-" + std::to_string(i) + (as_label ? "-label" : "-name"));
      const auto r =
          msp_cli_test::run_msp_argv({"experiment", cfg.string(), "--out", out.string(), "--backend", "slurm"});
      EXPECT_EQ(r.code, 2) << i << (as_label ? " label " : " name ") << r.err;
      EXPECT_NE(r.err.find(as_label ? "experiment.settings" : "experiment.name"), std::string::npos) << r.err;
      EXPECT_NE(r.err.find("not a valid name"), std::string::npos) << r.err;
      EXPECT_FALSE(fs::exists(out / "slurm.sbatch")) << i;
      EXPECT_FALSE(fs::exists(out / "runs")) << i;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line, control characters escaped: " << r.err;
    }
  }
  // Without experiment.name the file's name is the default: a hostile one
  // must be given a name.
  {
    const auto cfg = write(d.path() / "a b.toml",
                           "env = \"acrobot\"\n[experiment]\nsettings = [\"no-selfplay\"]\n"
                           "seeds = [1]\n");
    const auto r = msp_cli_test::run_msp_argv({"experiment", cfg.string(), "--backend", "slurm"}, d.path());
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("set experiment.name"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d.path() / "runs")) << "the default --out must not be laid out";
  }

  // A hostile --out: every character a shell, sbatch or Slurm's file name
  // patterns would read as syntax.
  const fs::path out = d.path() / ("we ird 'q' \"dq\" $(touch " + pwned.string() + ") `touch " + pwned.string() +
                                   "` #h %A %% ;s & | < > * ? ~ !x {a,b} \\t");
  // ... except the backslash, which no Slurm pattern escapes: refused.
  {
    const auto cfg = write(d.path() / "ok.toml", experiment_named("ok"));
    const auto r =
        msp_cli_test::run_msp_argv({"experiment", cfg.string(), "--out", out.string(), "--backend", "slurm"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("backslash"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "nothing laid out";
    // A newline in --out, or in an --sbatch-arg, has no escape in an #SBATCH line.
    const fs::path nl = d.path() / "new\nline";
    const auto rn =
        msp_cli_test::run_msp_argv({"experiment", cfg.string(), "--out", nl.string(), "--backend", "slurm"});
    EXPECT_EQ(rn.code, 2) << rn.err;
    EXPECT_NE(rn.err.find("control character"), std::string::npos) << rn.err;
    EXPECT_FALSE(fs::exists(nl));
    const auto ra =
        msp_cli_test::run_msp_argv({"experiment", cfg.string(), "--out", (d.path() / "sa").string(), "--backend",
                                    "slurm", "--sbatch-arg=--time=1\ntouch " + pwned.string()});
    EXPECT_EQ(ra.code, 2) << ra.err;
    EXPECT_FALSE(fs::exists(d.path() / "sa" / "slurm.sbatch"));
  }
  const fs::path weird = out.parent_path() / out.filename().string().substr(0, out.filename().string().size() - 3);
  const auto cfg = write(d.path() / "ok.toml", experiment_named("ok"));
  const auto r = msp_cli_test::run_msp_argv(
      {"experiment", cfg.string(), "--out", weird.string(), "--backend", "slurm", "--sbatch-arg=--time=00:10:00"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string script = slurp(weird / "slurm.sbatch");
  const std::string abs = fs::absolute(weird).lexically_normal().string();
  std::string pattern;
  for (const char c : abs + "/slurm") pattern += c == '%' ? std::string("%%") : std::string(1, c);
  pattern += "/%A_%a.out";

  // Every line is what msp meant: the header, comments, #SBATCH lines of one
  // word each, and the bash body, whose values bash reads back exactly.
  const std::vector<std::string> want_sbatch = {"--job-name=msp-ok", "--array=0",           "--ntasks=1",
                                                "--cpus-per-task=1", "--output=" + pattern, "--open-mode=append",
                                                "--requeue",         "--time=00:10:00"};
  std::vector<std::string> got_sbatch;
  const auto lines = hostile::lines_of(script);
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0], "#!/bin/bash");
  std::size_t body = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.rfind("#SBATCH ", 0) == 0) {
      const auto words = hostile::sbatch_words(l.substr(8));
      ASSERT_EQ(words.size(), 1u) << l;
      got_sbatch.push_back(words[0]);
    } else if (l.rfind("# ", 0) == 0) {
      EXPECT_EQ(got_sbatch.size(), 0u) << "comments come before the #SBATCH lines: " << l;
    } else {
      body = i;
      break;
    }
  }
  EXPECT_EQ(got_sbatch, want_sbatch);
  ASSERT_GT(body, 0u);
  EXPECT_EQ(lines[body], "");
  EXPECT_EQ(lines[body + 1], "set -u");
  // The assignments, through bash itself: msp, experiment and the run list.
  std::string assignments;
  for (std::size_t i = body + 1; i < lines.size() && lines[i].rfind("task=", 0) != 0; ++i)
    assignments += lines[i] + "\n";
  write(d.path() / "assign.sh",
        assignments + "printf '%s\\n' \"$msp\" \"$experiment\" \"${#runs[@]}\" \"${runs[@]}\"\n");
  const std::string values_file = (d.path() / "values").string();
  const int rc = std::system(("cd '" + d.path().string() + "' && bash assign.sh >'" + values_file + "'").c_str());
  ASSERT_EQ(rc, 0);
  EXPECT_EQ(slurp(values_file), std::string(fs::canonical(msp_cli_test::msp_binary()).string()) + "\n" + abs +
                                    "\n1\nruns/no-selfplay/seed-1\n");
  EXPECT_FALSE(fs::exists(pwned)) << "a command of the path ran";
  EXPECT_FALSE(fs::exists(d.path() / "PWNED2"));
}
