// `msp log cat | check | compress`: a run's log as text, checked, or
// compressed in place (experiments/log_tools.h).
#include <iostream>
#include <memory>

#include <fmt/core.h>

#include "bin/commands.h"
#include "experiments/log_tools.h"

namespace msp_cli {

namespace {

void run_cat(const std::string& arg) {
  const auto file = experiments::log_argument(arg);
  experiments::cat_log(file, std::cout);
}

void run_check(const std::string& arg, bool quiet) {
  const experiments::LogCheck c = experiments::check_log(arg);
  if (!quiet) {
    fmt::print("{}: {}, {} bytes, {} complete lines ({} target)", c.file.string(),
               c.compressed ? fmt::format("{} zstd frames", c.frames) : std::string("plain JSON Lines"), c.bytes,
               c.lines, c.target_lines);
    if (!c.checkpoint.empty() && c.checkpoint_offset >= 0) {
      fmt::print("; checkpoint {} at byte {} ({} lines before it)", c.checkpoint, c.checkpoint_offset,
                 c.checkpoint_lines);
    }
    fmt::print("\n");
    for (const auto& n : c.notes) fmt::print("  note: {}\n", n);
    for (const auto& p : c.problems) fmt::print("  problem: {}\n", p);
  }
  if (!c.problems.empty()) throw Exit{kMismatch, ""};
}

void run_compress(const std::string& dir, bool quiet) {
  const experiments::CompressReport r = experiments::compress_logs(dir);
  if (quiet) return;
  for (const auto& n : r.notes) std::cerr << "msp: " << n << "\n";
  std::cerr << fmt::format(
      "msp: compressed the logs of {} run folders ({:.1f} MB of text to {:.1f} MB); left alone: {} running, {} "
      "unfinished\n",
      r.compressed, static_cast<double>(r.bytes_before) / 1e6, static_cast<double>(r.bytes_after) / 1e6,
      r.skipped_running, r.skipped_unfinished);
}

}  // namespace

void add_log_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("log", "Read, check or compress run logs (log.jsonl.zst and log.jsonl)");
  cmd->require_subcommand(1);
  auto path = std::make_shared<std::string>();
  auto* cat = cmd->add_subcommand("cat", "Write a log's text to standard output (for jq, grep, ...)");
  cat->add_option("run", *path, "A run folder, or a log or exploration file (plain or compressed)")->required();
  cat->callback([path] { run_cat(*path); });

  auto check_path = std::make_shared<std::string>();
  auto check_quiet = std::make_shared<bool>(false);
  auto* check = cmd->add_subcommand("check", "Check a run's log: every frame's checksum, torn tails, its checkpoint");
  check->add_option("run", *check_path, "A run folder")->required();
  check->add_flag("--quiet,-q", *check_quiet, "Print nothing; the exit code says");
  check->callback([check_path, check_quiet] { run_check(*check_path, *check_quiet); });

  auto dir = std::make_shared<std::string>();
  auto compress_quiet = std::make_shared<bool>(false);
  auto* compress =
      cmd->add_subcommand("compress", "Compress every plain log of the finished runs under a folder, in place");
  compress->add_option("dir", *dir, "A folder of run folders (an experiment folder, or runs/)")->required();
  compress->add_flag("--quiet,-q", *compress_quiet, "Print nothing on success");
  compress->callback([dir, compress_quiet] { run_compress(*dir, *compress_quiet); });
  cmd->footer(
      "Examples:\n"
      "  msp log cat runs/demo/runs/memory/seed-1 | jq -c 'select(.kind == \"target\")' | head\n"
      "  msp log check runs/demo/runs/memory/seed-1\n"
      "  msp log compress runs/        # plain logs of finished runs -> log.jsonl.zst, verified first\n"
      "A compressed log is a concatenation of zstd frames; `zstd -dc FILE` and pandas\n"
      "(pd.read_json(FILE, lines=True)) read it too (docs/report.md).\n"
      "Exit codes: 0 done (check: no problem), 1 check found a problem (a torn tail, a corrupt frame, a log\n"
      "that disagrees with its checkpoint or summary), 2 bad input, 4 an output could not be written.");
}

}  // namespace msp_cli
