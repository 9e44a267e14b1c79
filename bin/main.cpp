// msp: memory-augmented self-play, the command line.
#include <malloc.h>

#include <climits>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "bin/commands.h"
#include "bin/run_dir.h"
#include "selfplay/config.h"

namespace {

// Note [malloc tuning]
// Every update allocates and frees the batch's large matrices (the sparse
// input, activations, a 50 x 15600 gradient). With glibc's defaults those
// blocks are mmap'ed and returned to the kernel each time, so the next update
// page-faults them in again: in the profile of docs/performance.md that was
// 14-24% of the run in the kernel. Keep freed memory in the process, as the
// speed anchors do with GLIBC_TUNABLES (scripts/bench-side-by-side.sh).
// A user's own GLIBC_TUNABLES wins. Results are unaffected: only where memory
// comes from changes, not what is computed.
void tune_malloc() {
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return;
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
}

}  // namespace

int main(int argc, char** argv) {
  tune_malloc();
  CLI::App app{"msp: memory-augmented self-play (Sodhani & Pahuja, 2018), rebuilt in C++"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "msp 0.1.0");
  msp_cli::add_train_command(app);
  msp_cli::add_experiment_command(app);
  msp_cli::add_report_command(app);
  msp_cli::add_env_commands(app);
  msp_cli::add_selftest_command(app);
  msp_cli::add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : msp_cli::kBadInput;
  } catch (const msp_cli::Exit& e) {
    if (!e.message.empty()) std::cerr << "msp: " << e.message << "\n";
    return e.code;
  } catch (const selfplay::NonFiniteError& e) {
    std::cerr << "msp: training stopped: " << e.what() << "\n";
    return msp_cli::kNonFinite;
  } catch (const msp_cli::IoError& e) {
    std::cerr << "msp: cannot write: " << e.what() << "\n";
    return msp_cli::kIoError;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "msp: file system error: " << e.what() << "\n";
    return msp_cli::kIoError;
  } catch (const std::exception& e) {
    std::cerr << "msp: error: " << e.what() << "\n";
    return msp_cli::kBadInput;
  }
  return 0;
}
