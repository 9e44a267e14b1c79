// `msp report DIR`: the paper's tables and figures for an experiment folder.
#include <iostream>
#include <memory>

#include <fmt/core.h>

#include "bin/commands.h"
#include "experiments/error.h"
#include "experiments/names.h"
#include "reports/error.h"
#include "reports/report.h"

namespace msp_cli {

namespace {

struct ReportArgs {
  std::string dir;
  bool no_figures = false;
  std::string gnuplot = "gnuplot";
  int resamples = 10000;
  std::uint64_t seed = 20180611;
  bool quiet = false;
  bool per_seed = false;
  bool finished_only = false;
  int jobs = 0;
};

void run_report(const ReportArgs& a) {
  reports::ReportOptions o;
  o.dir = a.dir;
  o.figures = !a.no_figures;
  o.gnuplot = a.gnuplot;
  o.resamples = a.resamples;
  o.seed = a.seed;
  o.per_seed = a.per_seed;
  o.finished_only = a.finished_only;
  o.jobs = a.jobs;
  reports::ReportSummary s;
  try {
    s = reports::write_report(o);
  } catch (const reports::PlotError& e) {
    std::cerr << "msp: report: " << experiments::one_line(e.what()) << "\n";
    throw Exit{kBadInput, "report: the tables were written to " + (o.dir / "report.md").string() + " without figures"};
  } catch (const experiments::InputError& e) {
    throw Exit{kBadInput, std::string("report: ") + e.what()};
  }
  if (!a.quiet) {
    std::cerr << fmt::format(
        "msp: wrote {} ({} figure files{})\n", s.report.string(), s.figures.size(),
        s.unfinished_runs > 0 ? fmt::format("; {} of {} runs unfinished", s.unfinished_runs, s.runs) : std::string());
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand("report", "Write the paper's tables and figures for an experiment folder");
  cmd->add_option("dir", args->dir, "Experiment folder written by `msp experiment`")->required();
  cmd->add_flag("--no-figures", args->no_figures, "Write the figure data and gnuplot scripts but do not run gnuplot");
  cmd->add_option("--gnuplot", args->gnuplot, "The gnuplot program (a name on PATH or a path)")->capture_default_str();
  cmd->add_option("--resamples", args->resamples,
                  "Bootstrap resamples (the curve bands of the figures use at most 1000 per point)")
      ->capture_default_str()
      ->check(CLI::Range(100, 10000000));
  cmd->add_option("--seed", args->seed, "Seed of the bootstrap and permutation tests")
      ->check(non_negative_integer())
      ->capture_default_str();
  cmd->add_flag("--per-seed", args->per_seed, "Also draw every seed's curve (thin lines) in the reward figure");
  cmd->add_flag("--finished-only", args->finished_only,
                "Leave unfinished runs out of every table and figure (a partial run otherwise cuts every comparison "
                "to its length)");
  cmd->add_option("-j,--jobs", args->jobs,
                  "Threads reading the runs' logs (0: one per hardware thread); the report is the same for any number")
      ->capture_default_str()
      ->check(CLI::Range(0, 4096));
  cmd->add_flag("--quiet,-q", args->quiet, "Print nothing on success");
  cmd->footer(
      "Examples:\n"
      "  msp experiment configs/demo.toml --out runs/demo && msp report runs/demo\n"
      "  msp report runs/demo --no-figures      # tables only; figures/ gets the .dat and .gp files\n"
      "  msp report runs/demo --finished-only   # while seeds still run: compare the finished ones\n"
      "Writes DIR/report.md and DIR/figures/*.{png,svg,dat,gp}. The experiment file's [report] table sets\n"
      "window, checkpoints, threshold, paper, compare, baseline, solve_threshold and solve_window\n"
      "(see docs/report.md). Works on an unfinished experiment.\n"
      "Exit codes: 0 done, 2 bad input (not an experiment folder, a malformed log line, no target episodes,\n"
      "gnuplot missing or failing).");
  cmd->callback([args] { run_report(*args); });
}

}  // namespace msp_cli
