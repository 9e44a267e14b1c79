// msp: memory-augmented self-play, the command line.
#include <signal.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "autograd/allocator.h"
#include "bin/commands.h"
#include "experiments/error.h"
#include "experiments/names.h"
#include "io/error.h"
#include "selfplay/config.h"

namespace msp_cli {

const CLI::Validator& finite_number() {
  static const CLI::Validator v(
      [](std::string& s) {
        double x = 0;
        const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
        if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(x)) {
          return "'" + experiments::excerpt(s, 40) + "' is not a finite number";
        }
        return std::string();
      },
      "FINITE");
  return v;
}

const CLI::Validator& non_negative_integer() {
  static const CLI::Validator v(
      [](std::string& s) {
        std::uint64_t x = 0;
        const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
        if (ec != std::errc() || p != s.data() + s.size()) {
          return "'" + experiments::excerpt(s, 40) + "' is not an integer in [0, 2^64)";
        }
        return std::string();
      },
      "UINT");
  return v;
}

}  // namespace msp_cli

namespace {

int run_command(CLI::App& app, int argc, char** argv);

// Note [checked standard output]: what a command printed must have reached
// its destination (`--print-config > file` on a full disk is exit 4, not an
// empty file and exit 0), whatever the command's own exit code.
int run(int argc, char** argv) {
  CLI::App app{"msp: memory-augmented self-play (Sodhani & Pahuja, 2018), rebuilt in C++"};
  const int rc = run_command(app, argc, argv);
  std::cout.flush();
  const bool cout_failed = !std::cout;
  if (std::fflush(stdout) != 0 || std::ferror(stdout) || cout_failed) {
    std::cerr << "msp: cannot write: standard output: the output is incomplete\n";
    return msp_cli::kIoError;
  }
  return rc;
}

int run_command(CLI::App& app, int argc, char** argv) {
  // Keeps freed memory in the process (Note [malloc tuning] in
  // autograd/allocator.cpp); GLIBC_TUNABLES, when set, wins.
  autograd::tune_allocator();
  app.require_subcommand(1);
  app.set_version_flag("--version", "msp " MSP_VERSION);  // the project's version (bin/CMakeLists.txt)
  msp_cli::add_train_command(app);
  msp_cli::add_experiment_command(app);
  msp_cli::add_report_command(app);
  msp_cli::add_reproduce_command(app);
  msp_cli::add_archive_command(app);
  msp_cli::add_env_commands(app);
  msp_cli::add_log_command(app);
  msp_cli::add_selftest_command(app);
  msp_cli::add_bench_command(app);
  using experiments::one_line;
  // Note [exit codes]: every error type maps to its exit code here, and only
  // here (README.md, docs/reliability.md "Exit codes").
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11 quotes the offending argument whole; quote a short excerpt.
    std::cerr << one_line(e.what(), 300) << "\nRun with --help for more information.\n";
    return e.get_exit_code() == 0 ? 0 : msp_cli::kBadInput;
  } catch (const msp_cli::Exit& e) {
    if (!e.message.empty()) std::cerr << "msp: " << one_line(e.message) << "\n";
    return e.code;
  } catch (const selfplay::NonFiniteError& e) {
    std::cerr << "msp: training stopped: " << one_line(e.what()) << "\n";
    return msp_cli::kNonFinite;
  } catch (const experiments::Interrupted& e) {
    std::cerr << "msp: " << one_line(e.what()) << "\n";
    return 128 + e.signal;
  } catch (const experiments::IoError& e) {
    std::cerr << "msp: cannot write: " << one_line(e.what()) << "\n";
    return msp_cli::kIoError;
  } catch (const io::Error& e) {
    std::cerr << "msp: cannot write: " << one_line(e.what()) << "\n";
    return msp_cli::kIoError;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "msp: file system error: " << one_line(e.what()) << "\n";
    return msp_cli::kIoError;
  } catch (const std::bad_alloc&) {
    std::cerr << "msp: error: out of memory (a configuration larger than this machine can hold?)\n";
    return msp_cli::kBadInput;
  } catch (const std::exception& e) {
    std::cerr << "msp: error: " << one_line(e.what()) << "\n";
    return msp_cli::kBadInput;
  } catch (...) {  // nothing may escape main: std::terminate would print no message
    std::cerr << "msp: error: an exception of unknown type\n";
    return msp_cli::kBadInput;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) makes a write past it fail with EFBIG, as a
  // full disk fails with ENOSPC, instead of killing msp mid-line: every
  // writer then rolls back and exits 4 (docs/reliability.md).
  ::signal(SIGXFSZ, SIG_IGN);
  // Setting up the command line can throw too (CLI11 rejects a malformed
  // option table): nothing may escape main without a message.
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "msp: error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "msp: error: an exception of unknown type\n";
  }
  return msp_cli::kBadInput;
}
