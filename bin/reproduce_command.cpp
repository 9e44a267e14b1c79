// `msp reproduce [PAGE...]`: every results page from its experiments, or
// checked against its committed data (reports/reproduce.h).
#include <iostream>
#include <memory>

#include <fmt/core.h>

#include "bin/commands.h"
#include "experiments/backend.h"
#include "reports/error.h"
#include "reports/reproduce.h"

namespace msp_cli {

namespace {

struct ReproduceArgs {
  std::vector<std::string> pages;
  std::string manifest = "docs/results/manifest.toml";
  std::string root = ".";
  std::string runs = "runs/reproduce";
  std::string page_out;
  bool check = false;
  bool plan = false;
  bool no_figures = false;
  reports::ReproduceOptions options;
};

int run_check(const reports::Manifest& m, const std::vector<const reports::ResultsPage*>& pages, bool quiet) {
  std::string first;
  std::size_t checked = 0, typed = 0;
  for (const reports::PageCheck& c : reports::check_pages(m, pages)) {
    if (!c.rendered) {
      ++typed;
      if (!quiet)
        std::cerr << fmt::format("msp: reproduce: {}: typed by hand, not rendered from data yet\n", c.page.string());
      continue;
    }
    ++checked;
    if (c.problem.empty()) {
      if (!quiet) std::cerr << fmt::format("msp: reproduce: {}: every number is its data's\n", c.page.string());
    } else {
      std::cerr << "msp: reproduce: " << c.problem << "\n";
      if (first.empty()) first = c.problem;
    }
  }
  if (!first.empty()) throw Exit{kMismatch, "reproduce --check: " + first};
  if (!quiet) {
    std::cerr << fmt::format(
        "msp: reproduce --check: {} rendered pages agree with their committed data; {} typed by hand\n", checked,
        typed);
  }
  return 0;
}

void run_reproduce(ReproduceArgs& a) {
  if (a.options.from_data && (a.check || a.plan)) {
    throw Exit{kBadInput, "reproduce: --from-data renders pages; --check and --plan only read them"};
  }
  if (a.options.data_only && (a.check || a.plan || a.options.from_data)) {
    throw Exit{kBadInput, "reproduce: --data-only runs and reports; --check, --plan and --from-data do not"};
  }
  if (a.check && a.plan) throw Exit{kBadInput, "reproduce: --check and --plan are two questions: ask one"};
  reports::Manifest m;
  std::vector<const reports::ResultsPage*> pages;
  try {
    m = reports::load_manifest(a.manifest, a.root);
    pages = reports::select_pages(m, a.pages);
  } catch (const reports::Error& e) {
    throw Exit{kBadInput, std::string("reproduce: ") + e.what()};
  }
  if (a.plan) {
    std::cout << reports::plan_pages(m, pages);
    return;
  }
  if (a.check) {
    run_check(m, pages, a.options.start.quiet);
    return;
  }
  a.options.runs = a.runs;
  a.options.page_out = a.page_out;
  a.options.figures = !a.no_figures;
  a.options.page_names = reports::page_names(a.root, MSP_VERSION);
  int code = 0;
  try {
    code = reports::reproduce_pages(m, pages, a.options);
  } catch (const reports::RenderError& e) {
    throw Exit{kBadInput, std::string("reproduce: ") + e.what()};
  }
  if (code == experiments::kStatusInProgress) {
    std::cerr << "msp: reproduce: runs are still pending; run the same command again when they end to render\n";
    throw Exit{code, ""};
  }
}

}  // namespace

void add_reproduce_command(CLI::App& app) {
  auto args = std::make_shared<ReproduceArgs>();
  auto* cmd = app.add_subcommand("reproduce", "Regenerate results pages from their experiments, or check them");
  cmd->add_option("pages", args->pages, "Pages of the manifest (default: every page)");
  cmd->add_flag("--check", args->check,
                "Re-render every page from its committed report data and compare (reads no raw log; exit 1 naming "
                "the first number that differs)");
  cmd->add_flag("--plan", args->plan, "Print what each page rests on and what it costs, and run nothing");
  cmd->add_option("--runs", args->runs, "Where the experiments run (one folder per experiment)")->capture_default_str();
  cmd->add_option("--page-out", args->page_out,
                  "Write the rendered pages here and leave the committed pages and report folders alone");
  cmd->add_option("--manifest", args->manifest, "The manifest of pages")->capture_default_str();
  cmd->add_option("--root", args->root, "The repository root the manifest's paths are relative to")
      ->capture_default_str();
  cmd->add_option("--backend", args->options.backend, "local or slurm (as msp experiment)")->capture_default_str();
  cmd->add_option("--jobs,-j", args->options.start.jobs, "local: runs in parallel (default: all cores)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--sbatch-arg", args->options.start.sbatch_args, "slurm: one sbatch option (repeatable)")
      ->allow_extra_args(false);
  cmd->add_flag("--wait", args->options.start.wait, "slurm: wait for the array, then report and render");
  cmd->add_flag("--no-figures", args->no_figures, "Report without running gnuplot");
  cmd->add_flag("--from-data", args->options.from_data,
                "Run nothing: render the pages from their committed report data (after editing a template)");
  cmd->add_flag("--data-only", args->options.data_only,
                "Run, report and copy the report folders, render nothing (also for a page typed by hand)");
  cmd->add_flag("--quiet,-q", args->options.start.quiet, "No progress display");
  cmd->footer(
      "Examples:\n"
      "  msp reproduce --check                          # every committed page against its committed data\n"
      "  msp reproduce --plan                           # what each page rests on, and its CPU-hours\n"
      "  msp reproduce docs/results/reproduce-smoke.md  # run, report and render one page in place\n"
      "  msp reproduce PAGE --runs /scratch/r --page-out /tmp/pages   # leave the repository alone\n"
      "  msp reproduce docs/results/equal-experience.md --from-data    # re-render after editing its template\n"
      "  msp reproduce docs/results/ablation.md --data-only   # a typed page's data of record, made again\n"
      "The manifest (docs/results/manifest.toml) lists every page with the experiments and labels it rests\n"
      "on; a page is rendered from the report-data.json that `msp report` writes (docs/reproduce.md).\n"
      "Exit codes: 0 done, 1 --check found a number that differs, 2 bad input (a malformed manifest or\n"
      "template, missing data, a page typed by hand), 5 runs still pending (slurm: run again to render).");
  cmd->callback([args] { run_reproduce(*args); });
}

}  // namespace msp_cli
