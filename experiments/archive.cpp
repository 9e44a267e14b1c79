#include "experiments/archive.h"

#include <algorithm>
#include <fstream>

#include <fmt/core.h>

#include "experiments/error.h"
#include "experiments/experiment.h"
#include "experiments/names.h"
#include "experiments/runner.h"
#include "io/file.h"
#include "io/process.h"
#include "io/sha256.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

// The files of a run folder `msp report` reads (Note [experiment archive]).
constexpr const char* kArchivedRunFiles[] = {"config.toml",           "log.jsonl.zst",     "log.jsonl",
                                             "exploration.jsonl.zst", "exploration.jsonl", "summary.json",
                                             "timing.jsonl"};

std::vector<fs::path> archived_files(const fs::path& dir, const Experiment& e, bool with_checkpoints) {
  std::vector<fs::path> out;
  for (const char* f : {"experiment.toml", "experiment.json", "report.md", "report-data.json"}) {
    if (fs::is_regular_file(dir / f)) out.emplace_back(f);
  }
  for (const ExperimentRun& r : e.runs) {
    for (const char* f : kArchivedRunFiles) {
      if (fs::is_regular_file(dir / r.dir / f)) out.push_back(r.dir / f);
    }
    if (with_checkpoints && fs::is_directory(dir / r.dir / "checkpoints")) {
      std::vector<fs::path> cps;
      for (const auto& c : fs::directory_iterator(dir / r.dir / "checkpoints")) {
        if (c.is_regular_file() && !io::is_atomic_write_temporary(c.path().filename().string())) {
          cps.push_back(r.dir / "checkpoints" / c.path().filename());
        }
      }
      std::sort(cps.begin(), cps.end());
      out.insert(out.end(), cps.begin(), cps.end());
    }
  }
  return out;
}

}  // namespace

ArchiveSummary archive_experiment(const ArchiveOptions& o) {
  const fs::path dir = fs::absolute(o.dir).lexically_normal();
  const fs::path top_dir = dir.filename().empty() ? dir.parent_path() : dir;
  const Experiment e = load_experiment_dir(top_dir);
  check_runs_inside(e, top_dir);
  if (!o.allow_unfinished) {
    const ExperimentStatus st = experiment_status(top_dir);
    for (std::size_t i = 0; i < st.states.size(); ++i) {
      if (st.states[i].kind != RunStateKind::Done) {
        throw InputError(
            fmt::format("archive: run {} is {}, not done: an archive is of finished runs (finish it with "
                        "`msp experiment`, or pass --allow-unfinished to pack it as it is)",
                        e.runs[i].name, to_string(st.states[i].kind)));
      }
    }
  }
  ArchiveSummary s;
  s.archive = o.out.empty() ? fs::path(top_dir.string() + ".tar") : fs::absolute(o.out);
  if (fs::exists(s.archive) && !o.force) {
    throw InputError("archive: " + s.archive.string() + " exists (pass --force to replace it)");
  }
  const fs::path tar = io::find_on_path("tar");
  if (tar.empty()) throw InputError("archive: the `tar` program is not on PATH");
  const std::vector<fs::path> files = archived_files(top_dir, e, o.with_checkpoints);
  std::string manifest;
  for (const fs::path& f : files) manifest += io::sha256_file_hex(top_dir / f) + "  " + f.string() + "\n";
  io::write_text_atomically(top_dir / "MANIFEST.sha256", manifest);
  // The names go to tar NUL-separated in a file, never through a shell.
  const std::string top = top_dir.filename().string();
  std::string list = top + "/MANIFEST.sha256";
  list += '\0';
  s.files.emplace_back("MANIFEST.sha256");
  for (const fs::path& f : files) {
    list += top + "/" + f.string();
    list += '\0';
    s.files.push_back(f.string());
  }
  const fs::path list_file = s.archive.string() + ".files";
  io::write_text_atomically(list_file, list);
  const fs::path partial = s.archive.string() + ".partial";
  const io::CommandResult r =
      io::run_command({tar.string(), "--create", "--format=posix", "--sort=name", "--owner=0", "--group=0",
                       "--numeric-owner", "--file", partial.string(), "--directory", top_dir.parent_path().string(),
                       "--null", "--verbatim-files-from", "--files-from", list_file.string()});
  fs::remove(list_file);
  if (r.code() != 0) {
    fs::remove(partial);
    throw InputError("archive: tar failed (" + std::to_string(r.code()) + "): " + one_line(r.err + r.error));
  }
  fs::rename(partial, s.archive);
  s.sha256 = io::sha256_file_hex(s.archive);
  s.bytes = static_cast<std::int64_t>(fs::file_size(s.archive));
  io::write_text_atomically(s.archive.string() + ".sha256", s.sha256 + "  " + s.archive.filename().string() + "\n");
  return s;
}

}  // namespace experiments
