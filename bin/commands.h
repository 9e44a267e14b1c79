#pragma once
/// The msp command line's subcommands. Each add_* function registers one
/// command group on the CLI11 app; its callbacks throw on errors, and main()
/// turns exceptions into one line on stderr and an exit code.

#include <string>

#include <CLI/CLI.hpp>

namespace msp_cli {

/// Exit codes (documented in README.md and each command's --help).
enum ExitCode : int {
  kOk = 0,
  kMismatch = 1,   ///< a check ran and found a difference (e.g. env replay)
  kBadInput = 2,   ///< malformed arguments, config, checkpoint or trace file
  kNonFinite = 3,  ///< training stopped on a non-finite loss/gradient/parameter
  kIoError =
      4,  ///< a file system operation failed: an output could not be written (unwritable folder, full disk, I/O error)
};

/// Thrown by a command to exit with a specific code after printing `what()`.
struct Exit {
  int code;
  std::string message;
};

/// CLI11 validators every numeric flag uses with its range: a finite number
/// (CLI::Range lets NaN through), and a non-negative integer for the
/// unsigned options (CLI11 reads "-1" into a std::uint64_t as 2^64 - 1).
const CLI::Validator& finite_number();
const CLI::Validator& non_negative_integer();

/// `msp env list | play | replay`.
void add_env_commands(CLI::App& app);
/// `msp train`: one run into a folder (bin/train_command.cpp).
void add_train_command(CLI::App& app);
/// `msp experiment`: a grid of settings x seeds (bin/experiment_command.cpp).
void add_experiment_command(CLI::App& app);
/// `msp report`: an experiment's tables and figures (bin/report_command.cpp).
void add_report_command(CLI::App& app);
/// `msp log cat | check | compress` (bin/log_command.cpp).
void add_log_command(CLI::App& app);
/// `msp selftest`: the autograd gradient-check self-test.
void add_selftest_command(CLI::App& app);
/// `msp reproduce`: results pages from their data (bin/reproduce_command.cpp).
void add_reproduce_command(CLI::App& app);
/// `msp archive`: an experiment folder packed for deposit (bin/archive_command.cpp).
void add_archive_command(CLI::App& app);
/// `msp bench`: steps per second of a workload (bin/bench_command.cpp).
void add_bench_command(CLI::App& app);

}  // namespace msp_cli
