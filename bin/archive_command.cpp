// `msp archive DIR`: an experiment folder packed for deposit, with a SHA-256
// manifest (experiments/archive.h).
#include <iostream>
#include <memory>

#include <fmt/core.h>

#include "bin/commands.h"
#include "experiments/archive.h"
#include "experiments/disk.h"

namespace msp_cli {

void add_archive_command(CLI::App& app) {
  auto args = std::make_shared<experiments::ArchiveOptions>();
  auto quiet = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("archive", "Pack an experiment folder's logs and configurations for deposit");
  cmd->add_option("dir", args->dir, "Experiment folder written by `msp experiment`")->required();
  cmd->add_option("--out,-o", args->out, "The archive (default: DIR.tar beside DIR)");
  cmd->add_flag("--with-checkpoints", args->with_checkpoints, "Also pack the runs' checkpoints (for resuming)");
  cmd->add_flag("--allow-unfinished", args->allow_unfinished, "Pack runs that are not done, as they are");
  cmd->add_flag("--force", args->force, "Replace an existing archive");
  cmd->add_flag("--quiet,-q", *quiet, "Print nothing on success");
  cmd->footer(
      "Examples:\n"
      "  msp archive runs/control-mountaincar-steps          # runs/control-mountaincar-steps.tar (+ .sha256)\n"
      "  tar -xf control-mountaincar-steps.tar && cd control-mountaincar-steps && sha256sum -c MANIFEST.sha256\n"
      "Packs experiment.toml/json, report.md, report-data.json and each run's config, log, exploration pairs,\n"
      "summary and timing (no checkpoints unless asked) with MANIFEST.sha256, the SHA-256 of every file in\n"
      "sha256sum's format; writes the archive's own digest to FILE.sha256 (docs/reproduce.md: depositing).\n"
      "Exit codes: 0 done, 2 bad input (not an experiment folder, a run not done, the archive exists, tar\n"
      "missing or failing), 4 a file could not be written.");
  cmd->callback([args, quiet] {
    const experiments::ArchiveSummary s = experiments::archive_experiment(*args);
    if (!*quiet) {
      std::cerr << fmt::format("msp: wrote {} ({} files, {}); sha256 {}\n", s.archive.string(), s.files.size(),
                               experiments::human_bytes(s.bytes), s.sha256);
    }
  });
}

}  // namespace msp_cli
