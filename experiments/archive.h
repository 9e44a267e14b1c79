#pragma once
/// `msp archive DIR`: an experiment folder packed for deposit (issue 28).
///
/// Note [experiment archive]: the archive is a plain POSIX tar (made by the
/// system's `tar`; the logs inside are already zstd-compressed) of one top
/// folder named after the experiment, holding experiment.toml and
/// experiment.json, report.md and report-data.json when there, and per run
/// its config.toml, log, exploration pairs, summary.json and timing.jsonl:
/// everything `msp report` reads, and no checkpoint unless asked (they are
/// for resuming, not for checking a result, and are most of a folder's
/// bytes). Its MANIFEST.sha256 lists every other file's SHA-256 in the
/// format of coreutils' `sha256sum`, so that after `tar -xf` a reader checks
/// it with `sha256sum -c MANIFEST.sha256`; the archive's own digest is
/// written beside it (FILE.sha256) for a page to cite. docs/reproduce.md
/// says how to deposit it.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace experiments {

struct ArchiveOptions {
  std::filesystem::path dir;  ///< the experiment folder
  std::filesystem::path out;  ///< the archive (empty: DIR's name + ".tar" beside DIR)
  bool with_checkpoints = false;
  bool allow_unfinished = false;  ///< pack runs that are not done (else refused)
  bool force = false;             ///< replace an existing archive
};

struct ArchiveSummary {
  std::filesystem::path archive;
  std::string sha256;              ///< of the archive file
  std::vector<std::string> files;  ///< the packed files, relative to the top folder (MANIFEST.sha256 first)
  std::int64_t bytes = 0;          ///< the archive's size
};

/// Packs the experiment (Note [experiment archive]). InputError for a
/// folder that is not an experiment, a run that is not done (without
/// allow_unfinished), an existing archive (without force), or `tar`
/// missing or failing; io::Error when a file cannot be read.
ArchiveSummary archive_experiment(const ArchiveOptions& options);

}  // namespace experiments
