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

TEST(RefactorHashes, ScaledDemoAndTraceReplaysMatchTheCommittedHashes) {
  ScratchDir d("refactor_hashes");
  std::string demo = slurp(msp_cli_test::source_dir() / "configs" / "demo.toml");
  const std::vector<std::pair<std::string, std::string>> cuts = {
      {"target_episodes = 120000", "target_episodes = 6000"},
      {"seeds = [1, 2, 3]", "seeds = [1, 2]"},
      {"window = 5000", "window = 500"},
      {"checkpoints = [30000, 60000, 120000]", "checkpoints = [1500, 3000, 6000]"}};
  for (const auto& [from, to] : cuts) {
    const auto at = demo.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    demo.replace(at, from.size(), to);
  }
  const auto cfg = write(d.path() / "demo.toml", demo);
  const fs::path exp = d.path() / "demo";
  // Relative paths: a run's config.toml names the file its keys came from.
  const auto r = msp_cli_test::run_msp_argv({"experiment", "-q", "demo.toml", "--out", "demo", "-j", "2"}, d.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto rep = msp_cli_test::run_msp_argv({"report", "-q", "--no-figures", "demo"}, d.path());
  ASSERT_EQ(rep.code, 0) << rep.err;

  std::vector<fs::path> files = files_under(exp / "runs", std::regex(".*"));
  files.erase(
      std::remove_if(files.begin(), files.end(), [](const fs::path& p) { return p.filename() == "timing.jsonl"; }),
      files.end());  // wall-clock figures (Note [timing stays out of the logs])
  for (const char* f : {"experiment.toml", "experiment.json", "report.md"}) files.push_back(exp / f);
  for (const auto& f : files_under(exp / "figures", std::regex(".*\\.(dat|gp)"))) files.push_back(f);
  // The golden traces, replayed: what `msp env replay` prints.
  // (From the source folder, so that the path it prints is the same in every clone.)
  for (const char* trace : {"classic_control_traces.json", "mazebase_lightkey_traces.json"}) {
    const auto rr = msp_cli_test::run_msp_argv({"env", "replay", std::string("test/data/reference/") + trace},
                                               msp_cli_test::source_dir());
    ASSERT_EQ(rr.code, 0) << rr.err;
    files.push_back(write(exp / (std::string("replay-") + trace + ".txt"), rr.out + rr.err));
  }
  const std::string got = sha256_lines(exp, files);
  const fs::path want_file = msp_cli_test::source_dir() / "test" / "data" / "refactor" / "scaled-demo.sha256";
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

}  // namespace refactor_hashes
