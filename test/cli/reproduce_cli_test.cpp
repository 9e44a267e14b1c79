// `msp reproduce`: --check on the committed pages, a changed number named,
// a stray numeral refused, --plan's costs, and the CI page regenerated from
// a fresh run equal to the committed one outside its provenance block, with a
// perturbed log changing it (issue 28).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/cli_util.h"

namespace {

namespace fs = std::filesystem;
using msp_cli_test::q;
using msp_cli_test::run_msp;
using msp_cli_test::ScratchDir;
using msp_cli_test::slurp;
using msp_cli_test::source_dir;

const char* kSmokePage = "docs/results/reproduce-smoke.md";

/// A copy of the repository's CI page, its template, data, configuration and
/// a manifest of that page alone, under `root`.
void copy_smoke_page(const fs::path& root) {
  const fs::path src = source_dir();
  for (const char* p : {"docs/results/reproduce-smoke.md", "docs/results/templates/reproduce-smoke.md",
                        "docs/results/reproduce-smoke/report-data.json", "configs/reproduce-smoke.toml"}) {
    fs::create_directories((root / p).parent_path());
    fs::copy_file(src / p, root / p);
  }
  msp_cli_test::write(root / "docs/results/manifest.toml",
                      "[[page]]\npage = \"docs/results/reproduce-smoke.md\"\n"
                      "template = \"docs/results/templates/reproduce-smoke.md\"\nliterals = [\"0.05\"]\n"
                      "[[page.data]]\nid = \"d\"\nconfig = \"configs/reproduce-smoke.toml\"\n"
                      "report = \"docs/results/reproduce-smoke\"\n");
}

std::string check_args(const fs::path& root) {
  return "reproduce --check --root " + q(root) + " --manifest " + q(root / "docs/results/manifest.toml");
}

/// The page's text without the lines of its provenance block.
std::string outside_provenance(const std::string& page) {
  std::string out, line;
  std::istringstream in(page);
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.find("<!-- provenance -->") != std::string::npos) inside = true;
    if (!inside) out += line + "\n";
    if (line.find("<!-- /provenance -->") != std::string::npos) inside = false;
  }
  return out;
}

TEST(ReproduceCli, CheckPassesOnEveryCommittedPage) {
  const fs::path root = source_dir();
  const auto r = run_msp(check_args(root));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("reproduce-smoke.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("equal-experience.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("results-early.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("paper-mazebase.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("paper-acrobot.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("README.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ablation.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("paper-claims.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mountaincar-threshold.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("positive-controls.md: every number is its data's"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("10 rendered pages agree with their committed data; 0 typed by hand"), std::string::npos)
      << r.err;
}

TEST(ReproduceCli, CheckNamesTheFirstNumberThatDiffers) {
  ScratchDir dir("reproduce-changed");
  copy_smoke_page(dir.path());
  ASSERT_EQ(run_msp(check_args(dir.path())).code, 0);
  // Change the first decimal number of the page's body by one in its last digit.
  const fs::path page = dir.path() / kSmokePage;
  std::string text = slurp(page);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(-\d\.\d\d\d)")));
  const std::string original = m.str();
  std::string changed = original;
  changed.back() = changed.back() == '9' ? '0' : static_cast<char>(changed.back() + 1);
  const auto pos = static_cast<std::size_t>(m.position());
  const auto line = 1 + std::count(text.begin(), text.begin() + m.position(), '\n');
  text.replace(pos, original.size(), changed);
  msp_cli_test::write(page, text);
  const auto r = run_msp(check_args(dir.path()));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("reproduce-smoke.md:" + std::to_string(line) + ": the page says " + changed +
                       " where its data gives " + original),
            std::string::npos)
      << r.err;
}

TEST(ReproduceCli, ANumeralTypedIntoATemplateIsRefused) {
  ScratchDir dir("reproduce-stray");
  copy_smoke_page(dir.path());
  const fs::path tmpl = dir.path() / "docs/results/templates/reproduce-smoke.md";
  msp_cli_test::write(tmpl, slurp(tmpl) + "\nSelf-play wins by 0.42.\n");
  const auto r = run_msp(check_args(dir.path()));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("0.42 is a numeral outside a placeholder"), std::string::npos) << r.err;
}

TEST(ReproduceCli, PlanListsEveryPageWithItsCost) {
  const fs::path root = source_dir();
  const auto r =
      run_msp("reproduce --plan --root " + q(root) + " --manifest " + q(root / "docs/results/manifest.toml"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("docs/results/reproduce-smoke.md (rendered from data)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("configs/reproduce-smoke.toml (4 runs)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(4 of 4 runs timed)"), std::string::npos) << r.out;
  for (const char* page : {"paper-mazebase.md", "paper-acrobot.md", "paper-claims.md", "ablation.md",
                           "positive-controls.md", "README.md"}) {
    EXPECT_NE(r.out.find(page), std::string::npos) << page << "\n" << r.out;
  }
  // A data set that names its labels is costed for those labels' runs only.
  EXPECT_NE(
      r.out.find("configs/control-lightkey.toml (30 runs, labels no-selfplay, selfplay-repeat, selfplay-reverse)"),
      std::string::npos)
      << r.out;
  EXPECT_NE(run_msp("reproduce --plan --check").code, 0);
  EXPECT_EQ(run_msp("reproduce no-such-page.md --plan --root " + q(root) + " --manifest " +
                    q(root / "docs/results/manifest.toml"))
                .code,
            2);
}

// Note [plan estimates]: an experiment not yet run is costed from its
// configuration's most env steps at the measured seconds per step of runs of
// the same environment and kind; without such runs, only its steps are given.
TEST(ReproduceCli, PlanEstimatesWhatHasNotRunFromWhatHas) {
  ScratchDir dir("reproduce-plan-estimate");
  const fs::path root = dir.path();
  copy_smoke_page(root);
  msp_cli_test::write(root / "configs/tiny-acrobot.toml",
                      "env = \"acrobot\"\ntarget_episodes = 10000\ntarget_max_steps = 500\n"
                      "[experiment]\nname = \"tiny-acrobot\"\nsettings = [\"no-selfplay\"]\nseeds = [1]\n");
  // The smoke experiment under another name: not yet run (an experiment two data sets share is costed once).
  std::string again = slurp(root / "configs/reproduce-smoke.toml");
  again.replace(again.find("name = \"reproduce-smoke\""), 24, "name = \"smoke-again\"");
  msp_cli_test::write(root / "configs/smoke-again.toml", again);
  {
    std::ofstream(root / "docs/results/manifest.toml", std::ios::app)
        << "[[page]]\npage = \"docs/results/typed.md\"\n"
           "[[page.data]]\nid = \"again\"\nconfig = \"configs/smoke-again.toml\"\nreport = \"docs/results/again\"\n"
           "[[page.data]]\nid = \"acro\"\nconfig = \"configs/tiny-acrobot.toml\"\nreport = \"docs/results/acro\"\n";
  }
  const auto r =
      run_msp("reproduce --plan --root " + q(root) + " --manifest " + q(root / "docs/results/manifest.toml"));
  ASSERT_EQ(r.code, 0) << r.err;
  // The smoke configuration at most: 2 no-self-play runs of 4,000 episodes x 40 steps, 2 self-play runs with
  // 1,000 self-play episodes (4 target batches per self-play batch) x t_max 80 besides: 0.8M steps.
  const auto data = nlohmann::json::parse(slurp(root / "docs/results/reproduce-smoke/report-data.json"));
  double wall[2] = {0, 0}, steps[2] = {0, 0};
  for (const auto& run : data["runs"]) {
    const int sp = data["labels"][run["label"].get<std::string>()]["setting"] == "no-selfplay" ? 0 : 1;
    wall[sp] += run["wall_s"].get<double>();
    steps[sp] += run["env_steps"].get<double>();
  }
  const double expected = 2 * 160000 * wall[0] / steps[0] + 2 * 240000 * wall[1] / steps[1];
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m,
                                std::regex(R"(again: .*estimated at most about [0-9.]+ CPU-hours \(([0-9]+) CPU-s\): )"
                                           R"(at most 0\.8M env steps from the configuration)")))
      << r.out;
  EXPECT_NEAR(std::stod(m[1].str()), expected, 0.51) << r.out;
  EXPECT_NE(r.out.find("acro: configs/tiny-acrobot.toml (1 runs) -> docs/results/acro: not measured (no "
                       "report-data.json); at most 5.0M env steps from the configuration, not costed: no measured "
                       "run of acrobot no-self-play"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("estimated for 1 experiment not yet measured, and 1 experiment neither measured nor costed."),
            std::string::npos)
      << r.out;
}

TEST(ReproduceCli, AFreshRunRendersTheCommittedPageAndAPerturbedLogChangesIt) {
  ScratchDir dir("reproduce-fresh");
  const fs::path root = source_dir();
  const fs::path runs = dir.path() / "runs", pages = dir.path() / "pages";
  const auto r = run_msp("reproduce " + std::string(kSmokePage) + " --root " + q(root) + " --manifest " +
                         q(root / "docs/results/manifest.toml") + " --runs " + q(runs) + " --page-out " + q(pages) +
                         " --no-figures -q -j 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string fresh = slurp(pages / "reproduce-smoke.md");
  ASSERT_FALSE(fresh.empty());
  EXPECT_EQ(outside_provenance(fresh), outside_provenance(slurp(root / kSmokePage)));
  EXPECT_NE(fresh.find("<!-- provenance -->"), std::string::npos);
  // Each run process says what built it (Note [run host]); the page matched, so no FMA (Note [no fused
  // multiply-add] in CMakeLists.txt).
  std::ifstream timing(runs / "reproduce-smoke/runs/selfplay/seed-1/timing.jsonl");
  std::string start;
  std::getline(timing, start);
  const auto host = nlohmann::json::parse(start);
  EXPECT_EQ(host["kind"], "start");
  EXPECT_EQ(host["fma"], false) << start;

  // A page typed by hand cannot be rendered, but --data-only makes its data of record from the same runs
  // (finished: reported again, not run again) and copies its report folder, writing no page.
  ScratchDir typed("reproduce-data-only");
  copy_smoke_page(typed.path());
  {
    std::ofstream(typed.path() / "docs/results/manifest.toml", std::ios::app)
        << "[[page]]\npage = \"docs/results/typed.md\"\n[[page.data]]\nid = \"t\"\n"
           "config = \"configs/reproduce-smoke.toml\"\nreport = \"docs/results/typed-data\"\n";
  }
  const std::string typed_args = " --root " + q(typed.path()) + " --manifest " +
                                 q(typed.path() / "docs/results/manifest.toml") + " --runs " + q(runs) +
                                 " --no-figures -q";
  const auto refused = run_msp("reproduce docs/results/typed.md" + typed_args);
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_NE(refused.err.find("--data-only"), std::string::npos) << refused.err;
  const auto data_only = run_msp("reproduce docs/results/typed.md --data-only" + typed_args);
  ASSERT_EQ(data_only.code, 0) << data_only.err;
  EXPECT_FALSE(fs::exists(typed.path() / "docs/results/typed.md"));
  const auto copied = nlohmann::json::parse(slurp(typed.path() / "docs/results/typed-data/report-data.json"));
  const auto made = nlohmann::json::parse(slurp(runs / "reproduce-smoke/report-data.json"));
  EXPECT_EQ(copied["runs"][0]["log_sha256"], made["runs"][0]["log_sha256"]);
  EXPECT_TRUE(fs::exists(typed.path() / "docs/results/typed-data/report.md"));

  // One reward of the last window of one run, changed in its log: the report
  // data and so the rendered page change, and --check against it names it.
  const fs::path run = runs / "reproduce-smoke/runs/no-selfplay/seed-1";
  std::string log = msp_cli_test::log_text(run);
  const std::string last = "{\"kind\":\"target\",\"episode\":4000,\"reward\":";
  const auto at = log.find(last);
  ASSERT_NE(at, std::string::npos);
  const auto end = log.find(',', at + last.size());
  log.replace(at + last.size(), end - at - last.size(), "0.0");
  fs::remove(msp_cli_test::log_file(run));
  msp_cli_test::write(run / "log.jsonl", log);
  ASSERT_EQ(run_msp("report " + q(runs / "reproduce-smoke") + " --no-figures -q").code, 0);
  ScratchDir other("reproduce-perturbed");
  copy_smoke_page(other.path());
  fs::copy_file(runs / "reproduce-smoke/report-data.json",
                other.path() / "docs/results/reproduce-smoke/report-data.json", fs::copy_options::overwrite_existing);
  const auto c = run_msp(check_args(other.path()));
  EXPECT_EQ(c.code, 1) << c.err;
  EXPECT_NE(c.err.find("the page says"), std::string::npos) << c.err;
}

}  // namespace

namespace {

// The paper's numbers live in one committed file that the report compiles in
// and a page reads as a data set of its own.
TEST(ReproduceCli, APageReadsThePapersNumbersFromTheirOneFile) {
  ScratchDir dir("reproduce-paper");
  const fs::path root = dir.path();
  fs::create_directories(root / "reports");
  fs::copy_file(source_dir() / "reports/paper-numbers.json", root / "reports/paper-numbers.json");
  fs::create_directories(root / "docs/results/templates");
  msp_cli_test::write(root / "docs/results/templates/p.md",
                      "The paper's self-play at its first MazeBase row: {{paper:mazebase.rows.selfplay[0] | .3f}} "
                      "({{paper:mazebase.table}}, {{paper:mazebase.seeds}} seeds); its Acrobot memory peak "
                      "{{paper:acrobot.peaks.memory | .2f}}.\n");
  msp_cli_test::write(root / "docs/results/manifest.toml",
                      "[[page]]\npage = \"docs/results/p.md\"\ntemplate = \"docs/results/templates/p.md\"\n"
                      "[[page.data]]\nid = \"paper\"\nfile = \"reports/paper-numbers.json\"\n");
  const std::string common = " --root " + q(root) + " --manifest " + q(root / "docs/results/manifest.toml");
  ASSERT_EQ(run_msp("reproduce docs/results/p.md --from-data" + common).code, 0);
  EXPECT_EQ(slurp(root / "docs/results/p.md"),
            "The paper's self-play at its first MazeBase row: -4.650 (Table 2, 5 seeds); its Acrobot memory peak "
            "-568.80.\n");
  EXPECT_EQ(run_msp("reproduce --check -q" + common).code, 0);
  const auto plan = run_msp("reproduce --plan" + common);
  EXPECT_NE(plan.out.find("paper: reports/paper-numbers.json (a committed data file; nothing to run)"),
            std::string::npos)
      << plan.out;
  // A data set is a file or an experiment, not both.
  msp_cli_test::write(root / "docs/results/manifest.toml",
                      "[[page]]\npage = \"docs/results/p.md\"\ntemplate = \"docs/results/templates/p.md\"\n"
                      "[[page.data]]\nid = \"paper\"\nfile = \"reports/paper-numbers.json\"\nconfig = \"x.toml\"\n");
  EXPECT_EQ(run_msp("reproduce --check" + common).code, 2);
}

// A page whose results sit among typed text (the README): only its region is rendered and checked.
TEST(ReproduceCli, ARegionOfATypedPageIsRenderedAndCheckedAlone) {
  ScratchDir dir("reproduce-region");
  const fs::path root = dir.path();
  fs::create_directories(root / "reports");
  fs::copy_file(source_dir() / "reports/paper-numbers.json", root / "reports/paper-numbers.json");
  fs::create_directories(root / "docs/results/templates");
  msp_cli_test::write(root / "docs/results/templates/readme.md",
                      "Self-play at the first row: {{paper:mazebase.rows.selfplay[0] | .3f}}.\n");
  const std::string before = "# msp\n\nInstall with 2 commands.\n\n", after = "\nTyped, 3 lines.\n";
  msp_cli_test::write(root / "README.md",
                      before + "<!-- msp:results -->\nold words, 1.0\n<!-- /msp:results -->" + after);
  msp_cli_test::write(root / "docs/results/manifest.toml",
                      "[[page]]\npage = \"README.md\"\ntemplate = \"docs/results/templates/readme.md\"\n"
                      "region = \"results\"\n[[page.data]]\nid = \"paper\"\nfile = \"reports/paper-numbers.json\"\n");
  const std::string common = " --root " + q(root) + " --manifest " + q(root / "docs/results/manifest.toml");
  ASSERT_EQ(run_msp("reproduce README.md --from-data -q" + common).code, 0);
  const std::string rendered =
      before + "<!-- msp:results -->\nSelf-play at the first row: -4.650.\n<!-- /msp:results -->" + after;
  EXPECT_EQ(slurp(root / "README.md"), rendered);
  EXPECT_EQ(run_msp("reproduce --check -q" + common).code, 0);
  // Typed text outside the region is the page's own: changing it is no difference.
  msp_cli_test::write(root / "README.md", "# msp, edited\n" + rendered.substr(rendered.find('\n') + 1));
  EXPECT_EQ(run_msp("reproduce --check -q" + common).code, 0);
  // A number inside it is the data's.
  std::string changed = slurp(root / "README.md");
  changed.replace(changed.find("-4.650"), 6, "-4.651");
  msp_cli_test::write(root / "README.md", changed);
  const auto c = run_msp("reproduce --check" + common);
  EXPECT_EQ(c.code, 1);
  EXPECT_NE(c.err.find("-4.651"), std::string::npos) << c.err;
  // Without its closing marker the page cannot be rendered.
  msp_cli_test::write(root / "README.md", before + "<!-- msp:results -->\nwords\n");
  const auto m = run_msp("reproduce --check" + common);
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.err.find("has no line '<!-- /msp:results -->'"), std::string::npos) << m.err;
  // A region needs a template, and a name of a-z, 0-9 and '-'.
  msp_cli_test::write(root / "docs/results/manifest.toml", "[[page]]\npage = \"README.md\"\nregion = \"results\"\n");
  EXPECT_EQ(run_msp("reproduce --check" + common).code, 2);
  msp_cli_test::write(root / "docs/results/manifest.toml",
                      "[[page]]\npage = \"README.md\"\ntemplate = \"t.md\"\nregion = \"Results!\"\n");
  EXPECT_EQ(run_msp("reproduce --check" + common).code, 2);
}

}  // namespace
