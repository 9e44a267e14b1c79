// Note [refactor hashes]: what the command line writes must not change when
// code moves between libraries (the thin-command-line redesign): a scaled
// demo experiment (configs/demo.toml's keys, 6,000 target episodes, seeds 1
// and 2) and its report, and the replays of the golden traces, are hashed and
// compared with test/data/refactor/scaled-demo.sha256, committed before the
// move. Every run's files count, checkpoints included; of the report, the
// text and the figures' data and scripts (not gnuplot's PNG and SVG).
//
// An intended change of output regenerates the file, in its own commit that
// says why:
//   MSP_WRITE_REFACTOR_HASHES=1 build/test/cli_test --gtest_filter='RefactorHashes.*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_util.h"

namespace refactor_hashes {

namespace fs = std::filesystem;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::write;

// "HASH  NAME" lines (sha256sum's format) for `files`, named relative to `root`.
std::string sha256_lines(const fs::path& root, const std::vector<fs::path>& files) {
  std::string out;
  for (const fs::path& f : files) {
    const std::string cmd = "sha256sum < '" + f.string() + "'";
    FILE* p = ::popen(cmd.c_str(), "r");
    EXPECT_NE(p, nullptr) << cmd;
    if (p == nullptr) continue;
    char buf[128] = {0};
    const std::size_t n = std::fread(buf, 1, 64, p);
    ::pclose(p);
    EXPECT_EQ(n, 64u) << cmd;
    out += std::string(buf, 64) + "  " + fs::relative(f, root).string() + "\n";
  }
  return out;
}

// Every regular file under `dir` whose name matches `keep`, sorted.
std::vector<fs::path> files_under(const fs::path& dir, const std::regex& keep) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name[0] != '.' && std::regex_match(name, keep)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// configs/NAME with `cuts` applied, run into DIR/out (from DIR, so that the
// paths a run's config.toml and the report name are relative), reported;
// the list of files to hash.
std::vector<fs::path> run_scaled(const fs::path& dir, const std::string& name,
                                 const std::vector<std::pair<std::string, std::string>>& cuts,
                                 const std::string& out = "out") {
  std::string text = slurp(msp_cli_test::source_dir() / "configs" / name);
  for (const auto& [from, to] : cuts) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << name << ": " << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  write(dir / name, text);
  const auto r = msp_cli_test::run_msp_argv({"experiment", "-q", name, "--out", out, "-j", "2"}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  const auto rep = msp_cli_test::run_msp_argv({"report", "-q", "--no-figures", out}, dir);
  EXPECT_EQ(rep.code, 0) << rep.err;
  const fs::path exp = dir / out;
  std::vector<fs::path> files = files_under(exp / "runs", std::regex(".*"));
  files.erase(
      std::remove_if(files.begin(), files.end(), [](const fs::path& p) { return p.filename() == "timing.jsonl"; }),
      files.end());  // wall-clock figures (Note [timing stays out of the logs])
  for (const char* f : {"experiment.toml", "experiment.json", "report.md"}) files.push_back(exp / f);
  for (const auto& f : files_under(exp / "figures", std::regex(".*\\.(dat|gp)"))) files.push_back(f);
  return files;
}

// The hashes of `files` against test/data/refactor/NAME (or written there).
void expect_committed_hashes(const fs::path& root, const std::vector<fs::path>& files, const std::string& name) {
  const std::string got = sha256_lines(root, files);
  const fs::path want_file = msp_cli_test::source_dir() / "test" / "data" / "refactor" / name;
  if (std::getenv("MSP_WRITE_REFACTOR_HASHES") != nullptr) {
    fs::create_directories(want_file.parent_path());
    write(want_file, got);
    GTEST_SKIP() << "wrote " << want_file;
  }
  const std::string want = slurp(want_file);
  ASSERT_FALSE(want.empty()) << want_file << " is missing";
  // Line by line, so that a failure names the files that changed.
  std::istringstream a(got), b(want);
  std::string x, y;
  for (;;) {
    const bool more_got = static_cast<bool>(std::getline(a, x));
    const bool more_want = static_cast<bool>(std::getline(b, y));
    if (!more_got && !more_want) break;
    EXPECT_EQ(x, y);
    x.clear();
    y.clear();
  }
}

TEST(RefactorHashes, ScaledDemoAndTraceReplaysMatchTheCommittedHashes) {
  ScratchDir d("refactor_hashes");
  std::vector<fs::path> files =
      run_scaled(d.path(), "demo.toml",
                 {{"target_episodes = 120000", "target_episodes = 6000"},
                  {"seeds = [1, 2, 3]", "seeds = [1, 2]"},
                  {"window = 5000", "window = 500"},
                  {"checkpoints = [30000, 60000, 120000]", "checkpoints = [1500, 3000, 6000]"}},
                 "demo");
  // The golden traces, replayed: what `msp env replay` prints (from the
  // source folder, so that the path it prints is the same in every clone).
  const fs::path exp = d.path() / "demo";
  for (const char* trace : {"classic_control_traces.json", "mazebase_lightkey_traces.json"}) {
    const auto rr = msp_cli_test::run_msp_argv({"env", "replay", std::string("test/data/reference/") + trace},
                                               msp_cli_test::source_dir());
    ASSERT_EQ(rr.code, 0) << rr.err;
    files.push_back(write(exp / (std::string("replay-") + trace + ".txt"), rr.out + rr.err));
  }
  expect_committed_hashes(exp, files, "scaled-demo.sha256");
}

// configs/paper-acrobot.toml scaled down: dense observations, batch-1
// updates, the learned memory, the solve-rate and Acrobot paper sections,
// pairwise comparisons. Hashed with the binary of b5e9d88, before the move.
TEST(RefactorHashes, ScaledAcrobotGridMatchesTheCommittedHashes) {
  ScratchDir d("refactor_hashes_acrobot");
  const std::vector<fs::path> files =
      run_scaled(d.path(), "paper-acrobot.toml",
                 {{"target_episodes = 50000", "target_episodes = 300"},
                  {"checkpoint_every = 2000", "checkpoint_every = 100"},
                  {"seeds = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]", "seeds = [1, 2]"},
                  {"window = 2000", "window = 50"},
                  {"checkpoints = [10000, 20000, 30000, 40000, 50000]", "checkpoints = [100, 200, 300]"},
                  {"solve_window = 100", "solve_window = 20"}});
  expect_committed_hashes(d.path() / "out", files, "scaled-acrobot.sha256");
}

}  // namespace refactor_hashes
