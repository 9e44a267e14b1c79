#pragma once
/// Running an experiment and asking where it stands: what `msp experiment
/// FILE` and `msp experiment status DIR` do, as library calls.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "experiments/backend.h"
#include "experiments/experiment.h"

namespace experiments {

/// What to run, where and how.
struct ExperimentRequest {
  std::filesystem::path file;     ///< the experiment TOML file
  std::filesystem::path out;      ///< the experiment folder (empty: runs/<experiment name>)
  std::string backend = "local";  ///< "local" or "slurm"
  std::vector<std::string> only;  ///< labels to run (empty: every run)
  StartOptions start;             ///< the backend's knobs
  bool ignore_disk = false;       ///< start even if the estimate exceeds the free space (Note [disk check])
};

/// Note [experiment lock]: two `msp experiment` processes laying out or
/// running the same folder would interleave their writes, so the first holds
/// DIR/.lock (an flock the kernel drops when the holder dies, even by
/// SIGKILL) while it plans and runs (local) or submits (Slurm), but not while
/// it waits for a Slurm array, so that a resubmission can go on meanwhile.
/// Each run folder has its own lock too (Note [run folder lock]).
///
/// Loads the file, lays the experiment out in its folder (plan_experiment),
/// and starts every selected run that is neither done nor under way: the
/// local backend runs them to the end, the Slurm one submits them (and with
/// a check first that the disk can hold what they will write, disk.h; and
/// `start.wait` waits for the array). Returns the status code
/// (kStatusAllDone, or after a wait status_exit_code()). InputError for a
/// bad request (no such file or label, flags of the other backend, a folder
/// in use), and the errors of loading, planning and running.
int run_experiment(const ExperimentRequest& request);

/// Where an experiment folder's runs stand.
struct ExperimentStatus {
  Experiment experiment;
  std::string backend;           ///< "local" or "slurm": which ran it
  std::vector<RunState> states;  ///< in plan order
  int code = kStatusAllDone;     ///< status_exit_code(states)
};

/// The states of every run of the experiment in `dir`, from the run folders
/// and, for a Slurm experiment, squeue. InputError if `dir` is not an
/// experiment folder or a run lies outside it.
ExperimentStatus experiment_status(const std::filesystem::path& dir);

}  // namespace experiments
