// `msp train`: one run into a folder, resumable.
#include <algorithm>
#include <iostream>
#include <memory>

#include <fmt/core.h>
#include <fmt/ranges.h>

#include "bin/commands.h"
#include "envs/registry.h"
#include "experiments/config_file.h"
#include "experiments/progress.h"
#include "experiments/run_folder.h"
#include "selfplay/config.h"

namespace msp_cli {

namespace {

using experiments::Assignment;
using experiments::ConfigFileError;
using experiments::load_config_file;
using experiments::parse_override;
using experiments::ProgressPrinter;
using experiments::read_run_config;
using experiments::resolve;
using experiments::RunOptions;
using experiments::RunProgress;
using experiments::RunStatus;
using experiments::StopOnSignals;
using experiments::to_toml;

struct TrainArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string preset;
  std::string out = "runs/train";
  std::string resume;
  bool quiet = false;
  bool wait_for_lock = false;
  bool list_keys = false;
  bool print_config = false;
};

void run_train(const TrainArgs& a) {
  if (a.list_keys) {
    // Each key with the default of the default environment; the keys whose
    // default follows the environment list every environment's value.
    const selfplay::Config defaults = selfplay::resolve_config({});
    const auto& env_keys = selfplay::env_default_keys();
    std::vector<std::vector<std::pair<std::string, std::string>>> per_env;
    for (const std::string& env : selfplay::env_default_names()) {
      per_env.push_back(selfplay::resolve_config({{"env", env}}).to_key_values());
    }
    const auto kv = defaults.to_key_values();
    for (std::size_t i = 0; i < kv.size(); ++i) {
      const auto& [k, v] = kv[i];
      if (std::find(env_keys.begin(), env_keys.end(), k) == env_keys.end()) {
        fmt::print("{} = {}\n", k, v);
        continue;
      }
      std::string by_env;
      for (std::size_t e = 0; e < per_env.size(); ++e) {
        by_env += (e == 0 ? "" : ", ") + selfplay::env_default_names()[e] + " " + per_env[e][i].second;
      }
      fmt::print("{} = {}  # env default: {}\n", k, v, by_env);
    }
    return;
  }
  std::filesystem::path dir;
  selfplay::Config config;
  if (!a.resume.empty()) {
    if (!a.config.empty() || !a.sets.empty() || !a.preset.empty()) {
      throw Exit{kBadInput,
                 "train: --resume takes its configuration from the run folder; drop --config/--set/--preset"};
    }
    dir = a.resume;
    if (!std::filesystem::exists(dir / "config.toml")) {
      throw Exit{kBadInput, "train: " + dir.string() + " is not a run folder (no config.toml)"};
    }
    config = read_run_config(dir);
  } else {
    // The file's keys, then --preset, then --set: the last preset named is
    // applied first of all, every explicit key over it.
    std::vector<Assignment> extra;
    if (!a.preset.empty()) extra.push_back(parse_override("preset=" + a.preset, "--preset"));
    for (const auto& s : a.sets) extra.push_back(parse_override(s));
    if (!a.config.empty()) {
      config = load_config_file(a.config, extra);
    } else {
      config = resolve(extra, "--set");
    }
    try {
      config.validate();
    } catch (const selfplay::ConfigError& e) {
      throw ConfigFileError(e.what());
    }
    // An environment no run could make is an error now, not after --print-config has shown it.
    const std::vector<std::string> known = envs::names();
    if (std::find(known.begin(), known.end(), config.env) == known.end()) {
      throw ConfigFileError(
          fmt::format("env: unknown environment '{}' (known: {})", config.env, fmt::join(known, ", ")));
    }
    dir = a.out;
  }
  if (a.print_config) {
    std::cout << to_toml(config);
    return;
  }
  const StopOnSignals stop_on_signals;  // Note [stopping on a signal] (run_dir.h)
  ProgressPrinter printer(a.quiet);
  RunOptions opts;
  opts.label = config.env + " " + selfplay::to_string(config.setting) + " seed " + std::to_string(config.seed);
  opts.on_progress = [&](const RunProgress& p) { printer.update(p); };
  opts.wait_for_lock = a.wait_for_lock;
  const RunStatus st = run_in_dir(dir, config, opts);
  printer.finish();
  if (st == RunStatus::AlreadyFinished) {
    std::cerr << "msp: " << dir.string() << " is already finished (summary.json exists)\n";
  } else if (!a.quiet) {
    std::cerr << "msp: run finished in " << dir.string() << "\n";
  }
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  auto* cmd = app.add_subcommand("train", "Train one run (one setting, one seed) into a folder");
  cmd->add_option("--config,-c", args->config, "TOML configuration file (keys: --list-keys)")->check(CLI::ExistingFile);
  cmd->add_option("--set,-s", args->sets, "Override one key, e.g. --set loss.gamma=0.95 (repeatable)");
  cmd->add_option("--preset", args->preset,
                  "Start from a preset: paper (the default) or reference-code; every key of --config and --set "
                  "overrides it (docs/selfplay.md)");
  cmd->add_option("--out,-o", args->out, "Run folder")->capture_default_str();
  cmd->add_option("--resume", args->resume, "Continue the run in this folder from its newest valid checkpoint");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress display");
  cmd->add_flag("--wait-for-lock", args->wait_for_lock,
                "If another msp is training this folder, wait for it to end (then resume, or find it finished) "
                "instead of exiting 2");
  cmd->add_flag("--list-keys", args->list_keys,
                "Print every configuration key with its default (per environment where it depends on it), then exit");
  cmd->add_flag("--print-config", args->print_config,
                "Print the resolved configuration as TOML, each value's origin in a comment, then exit");
  cmd->footer(
      "Examples:\n"
      "  msp train --set env=mazebase-lightkey --set target_episodes=20000 --out runs/one\n"
      "  msp train --set env=acrobot --out runs/a   # the paper's Acrobot: F 10, batch 1, cap 1000, t_max 2000\n"
      "  msp train --set env=mountaincar --print-config   # every value and where it came from\n"
      "  msp train --preset reference-code --set env=acrobot --out runs/ref   # the reference code's quirks\n"
      "  msp train --resume runs/one         # after an interruption: continues exactly\n"
      "The folder gets config.toml (resolved), log.jsonl, timing.jsonl, checkpoints/, summary.json.\n"
      "Ctrl-C (SIGINT) or SIGTERM stops at the next batch boundary with a checkpoint; --resume then\n"
      "continues byte-identically, as it does after kill -9 or a power cut (a second Ctrl-C ends msp at once).\n"
      "Exit codes: 0 done, 2 bad input (also a damaged run folder: a log shorter than its checkpoint),\n"
      "3 non-finite loss/gradient/parameter, 4 an output could not be written (unwritable folder, full disk,\n"
      "file size limit), 130 / 143 stopped by SIGINT / SIGTERM (resumable).");
  cmd->callback([args] { run_train(*args); });
}

}  // namespace msp_cli
