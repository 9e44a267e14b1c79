#pragma once
/// Child processes: the one way msp runs another program (gnuplot, sbatch,
/// squeue). No shell parses the arguments.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <filesystem>
#include <string>
#include <vector>

namespace io {

/// How a child ended and what it printed.
struct CommandResult {
  bool started = false;  ///< false: it could not be started (`error` says why)
  int exit_code = -1;    ///< its exit status, when it exited
  int signal = 0;        ///< the signal that killed it, or 0
  std::string out;       ///< its standard output (empty when discarded)
  std::string err;       ///< its standard error
  std::string error;     ///< why it could not be started
  /// The exit code as a shell reports it: the status, 128 + a signal, or -1.
  int code() const { return !started ? -1 : signal != 0 ? 128 + signal : exit_code; }
};

/// Options of run_command().
struct CommandOptions {
  std::filesystem::path cwd;  ///< the child's working directory (empty: ours)
  bool keep_stdout = true;    ///< false: its standard output goes to /dev/null
};

/// Note [running a command]: runs `argv` (argv[0] a path) with posix_spawn,
/// standard input from /dev/null, standard output and error captured
/// through unlinked temporary files (no pipe to deadlock on however much it
/// prints), the working directory set by a file action, not in this
/// process. Waits for it. Never throws for the child's failure: the result
/// says; io::Error only when no temporary file can be made.
CommandResult run_command(const std::vector<std::string>& argv, const CommandOptions& options = {});

/// The first executable file `name` on PATH, or an empty path.
std::filesystem::path find_on_path(const std::string& name);

/// This process's executable (/proc/self/exe); io::Error if unknown.
std::filesystem::path self_executable();

}  // namespace io
