#pragma once
/// `msp reproduce`: every results page from its experiments (issue 28).
///
/// Note [reproduce manifest]: docs/results/manifest.toml lists each results
/// page with the experiments it rests on:
///
///     [[page]]
///     page = "docs/results/equal-experience.md"
///     template = "docs/results/templates/equal-experience.md"   # absent: typed by hand
///     literals = ["6x6"]                   # numerals the template may hold outside placeholders
///     region = "results"                   # only this part of the page is rendered (below)
///     [[page.data]]
///     id = "mc"                            # the placeholders' ID (Note [rendered pages])
///     config = "configs/control-mountaincar-steps.toml"
///     report = "docs/results/positive-controls/control-mountaincar-steps"   # committed report + data
///     labels = []                          # the labels it needs (empty: all)
///     [[page.data]]
///     id = "paper"
///     file = "reports/paper-numbers.json"  # a committed data file, read as it is
///
/// Paths are relative to the repository's root. A page with a template is
/// rendered from the report-data.json of each data set's report folder; a
/// page without one is still typed by hand, and the manifest lists its
/// experiments so that `--plan` can cost them. A page with a `region` (the
/// README, whose results paragraph sits among typed set-up text) has the
/// template rendered between its lines `<!-- msp:REGION -->` and
/// `<!-- /msp:REGION -->`, and the rest of it is left as it is.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "experiments/backend.h"

namespace reports {

struct PageDataSet {
  std::string id;
  /// A committed data file read as it is (`file = "reports/paper-numbers.json"`, the paper's own
  /// numbers) instead of an experiment: then config, report and labels are empty.
  std::filesystem::path file;
  std::filesystem::path config;  ///< the experiment file
  std::filesystem::path report;  ///< the committed report folder (report.md, report-data.json, figures/)
  std::vector<std::string> labels;
};

struct ResultsPage {
  std::filesystem::path page;
  std::filesystem::path tmpl;  ///< empty: typed by hand, not rendered from data yet
  std::vector<std::string> literals;
  std::string region;  ///< non-empty: only the page's part between its region markers is rendered
  std::vector<PageDataSet> data;
  bool rendered() const { return !tmpl.empty(); }
};

struct Manifest {
  std::filesystem::path root;  ///< the repository root the paths are relative to
  std::vector<ResultsPage> pages;
};

/// Reads the manifest. RenderError for a malformed one (with the key), a
/// duplicate page or data id, a path that leaves the root.
Manifest load_manifest(const std::filesystem::path& file, const std::filesystem::path& root);

/// The pages named by `names` (paths as the manifest spells them, or their
/// file names), all pages when `names` is empty; RenderError for a name
/// that is not a page of the manifest.
std::vector<const ResultsPage*> select_pages(const Manifest& m, const std::vector<std::string>& names);

/// `page` with the text between its lines `<!-- msp:REGION -->` and `<!-- /msp:REGION -->` replaced by
/// `body`; RenderError naming `what` when a marker is missing.
std::string splice_region(const std::string& page, const std::string& region, const std::string& body,
                          const std::string& what);

/// A rendered page's text from the data sets found under `data_root(set)`:
/// `report_dir(set)/report-data.json` for each of the page's sets.
/// `page_names` fills {{page.NAME}}.
std::string render_from(const Manifest& m, const ResultsPage& p, const std::vector<std::filesystem::path>& report_dirs,
                        const std::map<std::string, std::string>& page_names);

/// What `--check` found on one page.
struct PageCheck {
  std::filesystem::path page;
  bool rendered = false;  ///< false: typed by hand (not checked)
  std::string problem;    ///< empty: the committed page is what its data renders
};

/// Re-renders every selected rendered page from its committed data and
/// compares it with the committed page outside the provenance block; also
/// the template's stray numerals. Reads no raw log.
std::vector<PageCheck> check_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages);

/// `--plan`: per page and data set, the experiment, its runs, and the CPU
/// time its committed data measured (sum of the runs' wall times at one
/// run per core) or "not measured".
std::string plan_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages);

struct ReproduceOptions {
  std::filesystem::path runs;      ///< where the experiments run (DIR/<id>/ per data set)
  std::filesystem::path page_out;  ///< empty: write the page and the report folders in place
  std::string backend = "local";
  experiments::StartOptions start;
  bool figures = true;
  /// Run nothing: render each page from its committed report data (after a
  /// template is edited).
  bool from_data = false;
  /// Run, report and copy each page's report folders, but render nothing:
  /// the data of record of a page still typed by hand, made again so that
  /// its template can be written.
  bool data_only = false;
  std::map<std::string, std::string> page_names;  ///< {{page.NAME}}: see page_names()
};

/// The provenance names of a page rendered now: `commit` (git's HEAD of
/// `root`, "unknown" without git), `date` (UTC, YYYY-MM-DD) and `version`.
std::map<std::string, std::string> page_names(const std::filesystem::path& root, const std::string& version);

/// Runs or resumes each selected page's experiments, reports them and
/// renders the page. Returns experiments::kStatusInProgress when some runs
/// are still pending (Slurm: submitted; run again to render), else 0.
/// RenderError for a page typed by hand, unless `data_only`.
int reproduce_pages(const Manifest& m, const std::vector<const ResultsPage*>& pages, const ReproduceOptions& o);

}  // namespace reports
