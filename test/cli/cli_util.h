#pragma once
/// Helpers for command-line tests: run the msp binary, capture its output.

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "support/scratch_dir.h"

namespace msp_cli_test {

struct Result {
  int code = -1;    ///< exit code (or 128 + signal)
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// The msp binary under test: $MSP_TEST_BINARY when set (CI points it at a
/// ThreadSanitizer build of msp), else the one built beside these tests.
const char* msp_binary();

/// Runs `msp ARGS` (a shell-quoted argument string) with stdin from `input`
/// (empty: /dev/null) in the current directory.
Result run_msp(const std::string& args, const std::string& input = "");

/// Runs msp with exactly these arguments (no shell: any byte but NUL is safe
/// in them), stdin from /dev/null, in `cwd` (empty: the current directory).
Result run_msp_argv(const std::vector<std::string>& args, const std::filesystem::path& cwd = {});

/// Starts msp with these arguments in the background, stdout and stderr to
/// the files `out` and `err`; returns its pid.
int spawn_msp(const std::vector<std::string>& args, const std::filesystem::path& out, const std::filesystem::path& err);

/// Waits for the child `pid`: its exit code, or 128 + the signal that ended it.
int wait_exit(int pid);

/// A fresh scratch folder, removed on destruction (test/support/scratch_dir.h).
using msp::test::ScratchDir;

/// `p` in single quotes, for an argument string run_msp passes to the shell.
inline std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// Writes `text` to `p` (replacing it) and returns `p`.
inline std::filesystem::path write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

/// The whole content of the file `p` (empty if it cannot be read).
std::string slurp(const std::filesystem::path& p);

/// A run folder's log (log.jsonl.zst, or log.jsonl) and its text,
/// decompressed; "" when it has none.
std::filesystem::path log_file(const std::filesystem::path& run);
std::string log_text(const std::filesystem::path& run);
/// The same for Alice's pairs (exploration.jsonl.zst or exploration.jsonl).
std::string exploration_text(const std::filesystem::path& run);

/// The repository root (for configs/).
std::filesystem::path source_dir();

/// One key of a resolved configuration: its value text (string values
/// without their quotes) and its origin comment ("" when none).
struct ConfigLine {
  std::string value;
  std::string origin;
};

/// The dotted keys of a resolved configuration as msp writes it
/// (`msp train --print-config`, a run's config.toml: top-level keys, then
/// `[table]` sections of `key = value  # origin` lines).
std::map<std::string, ConfigLine> config_lines(const std::string& toml);
/// config_lines without the origins: key -> value text.
std::map<std::string, std::string> config_values(const std::string& toml);

}  // namespace msp_cli_test
