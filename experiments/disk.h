#pragma once
/// What an experiment costs on disk: estimated before it runs, measured per
/// run folder after (docs/report.md, "Disk").

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "experiments/experiment.h"

namespace experiments {

/// The bytes a run of `config` leaves in its folder when finished: its
/// compressed (or plain) log from the records the configuration implies
/// (target, self-play and update lines at their measured sizes and
/// compression), Alice's pairs, checkpoint.keep checkpoints (the parameters
/// saved and their Adam moments, compressed as measured), and the small
/// files. Within about 2x of what runs then write (tested).
std::int64_t estimate_run_bytes(const selfplay::Config& config);

/// The most environment steps a run of `config` can take: its target
/// episodes at their cap plus the self-play episodes its schedule implies at
/// t_max each (Alice and Bob share t_max), or its env_step_budget when that
/// is smaller. `msp reproduce --plan` costs an experiment not yet run from it.
double max_run_env_steps(const selfplay::Config& config);

/// The bytes of every file under `dir` (0 if it does not exist).
std::int64_t folder_bytes(const std::filesystem::path& dir);

/// The bytes the runs `todo` of the plan will add: for a label with a
/// finished run in the folder, that run's size (scaled by target episodes),
/// else the estimate from the configuration; minus what the runs' folders
/// already hold.
struct DiskEstimate {
  std::int64_t need = 0;       ///< bytes still to be written
  std::int64_t available = 0;  ///< free bytes on the experiment folder's file system
  int measured = 0;            ///< runs estimated from a finished run of their label
  int configured = 0;          ///< runs estimated from their configuration
};
DiskEstimate estimate_disk(const Plan& plan, const std::vector<std::size_t>& todo);

/// InputError naming both figures when the estimate exceeds the free space
/// (Note [disk check]); "3.2 GB" style figures.
void check_disk(const DiskEstimate& e, const std::filesystem::path& dir);

/// 1234567 -> "1.2 MB".
std::string human_bytes(std::int64_t bytes);

}  // namespace experiments
