#pragma once
/// `msp report DIR`: the paper's tables and figures for an experiment folder
/// written by `msp experiment` (see experiment.h for the layout and the
/// [report] table). Writes DIR/report.md and, per figure, a data file, a
/// gnuplot script, a PNG and an SVG in DIR/figures/. docs/report.md explains
/// every section and the statistics.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace reports {

struct ReportOptions {
  std::filesystem::path dir;        ///< the experiment folder
  bool figures = true;              ///< run gnuplot (false: write the data files and scripts only)
  std::string gnuplot = "gnuplot";  ///< the gnuplot program (a name on PATH or a path)
  int resamples = 10000;            ///< bootstrap resamples
  std::uint64_t seed = 20180611;    ///< bootstrap and permutation seed
  bool per_seed = false;            ///< draw each seed's running mean under the seed mean (reward_episodes)
  /// Leave every unfinished run out of the tables and figures (listed as
  /// left out in the runs table), so a stopped or running seed does not cut
  /// every comparison to its length.
  bool finished_only = false;
  /// Threads that read the runs' logs (0: one per hardware thread); the report is the same for any number.
  int jobs = 0;
};

struct ReportSummary {
  std::filesystem::path report;                ///< DIR/report.md
  std::vector<std::filesystem::path> figures;  ///< the PNG and SVG files drawn
  int runs = 0;
  int unfinished_runs = 0;
};

/// Reads the experiment in `options.dir`, computes every table and writes
/// the report. Errors: ConfigFileError (not an experiment folder, or a bad
/// experiment.toml), ReportInputError (a malformed log or exploration line,
/// with file:line; no target episode in any run), PlotError (gnuplot missing
/// or failing; report.md is still written, with links to the scripts).
ReportSummary write_report(const ReportOptions& options);

}  // namespace reports
