// msp: memory-augmented self-play, the command line.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>

#include "autograd/allocator.h"
#include "bin/commands.h"
#include "bin/run_dir.h"
#include "selfplay/config.h"

namespace {

int run(int argc, char** argv) {
  // Keeps freed memory in the process (Note [malloc tuning] in
  // autograd/allocator.cpp); GLIBC_TUNABLES, when set, wins.
  autograd::tune_allocator();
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
  } catch (...) {  // nothing may escape main: std::terminate would print no message
    std::cerr << "msp: error: an exception of unknown type\n";
    return msp_cli::kBadInput;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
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
