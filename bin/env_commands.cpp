// `msp env list | play | replay`: the environments from the command line.
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>
#include <termios.h>
#include <unistd.h>

#include "bin/commands.h"
#include "envs/env.h"
#include "envs/registry.h"
#include "envs/text_map.h"
#include "envs/traces.h"

namespace msp_cli {

namespace {

// ---- list ----

void run_list() {
  for (const std::string& name : envs::names()) {
    const std::unique_ptr<envs::Env> env = envs::make(name);
    const envs::EnvInfo& info = env->info();
    fmt::print("{}\n  {}\n  actions:", name, envs::description(name));
    for (std::size_t i = 0; i < info.action_names.size(); ++i) {
      fmt::print("{} {} = {}", i == 0 ? "" : ",", i, info.action_names[i]);
    }
    if (info.obs_kind == envs::ObsKind::Dense) {
      fmt::print("\n  observation: dense, {} values", info.obs_dim);
    } else {
      fmt::print("\n  observation: sparse 0/1, width {}, at most {} ones", info.obs_dim, info.max_obs_nnz);
    }
    if (info.max_steps > 0) {
      fmt::print("; step cap {} by default (option max_steps)\n", info.max_steps);
    } else {
      fmt::print("; no step cap by default\n");
    }
    if (const std::string o = envs::options_help(name); !o.empty()) fmt::print("  options: {}\n", o);
  }
}

// ---- play ----

struct PlayArgs {
  std::string name;
  std::uint64_t seed = 0;
  std::vector<std::string> options;
};

// Note [play keys]: action i is the digit i for the first ten actions (so the
// keys match the action numbers `msp env list` prints), then letters, skipping
// the command keys q (quit), r (reset) and h (help).
char key_for_action(int i) {
  if (i < 10) return static_cast<char>('0' + i);
  int k = i - 10;
  for (char c = 'a'; c <= 'z'; ++c) {
    if (c == 'q' || c == 'r' || c == 'h') continue;
    if (k-- == 0) return c;
  }
  return '\0';  // more actions than keys: not playable from the keyboard
}

int action_for_key(char key, int num_actions) {
  for (int i = 0; i < num_actions; ++i) {
    if (key_for_action(i) == key) return i;
  }
  return -1;
}

// Puts a terminal into non-canonical mode (one key at a time, no echo) and
// restores it on scope exit; does nothing when stdin is not a terminal, where
// keys are read from the piped text instead.
class RawTerminal {
 public:
  RawTerminal() {
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  RawTerminal(const RawTerminal&) = delete;
  RawTerminal& operator=(const RawTerminal&) = delete;

 private:
  termios saved_{};
  bool active_ = false;
};

envs::EnvOptions parse_options(const std::vector<std::string>& items) {
  envs::EnvOptions options;
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw Exit{kBadInput, "env play: --option '" + item + "' is not of the form key=value"};
    }
    options.set(item.substr(0, eq), item.substr(eq + 1));
  }
  return options;
}

void print_keys(const envs::Env& env) {
  fmt::print("keys:");
  for (int i = 0; i < env.num_actions(); ++i) {
    const char k = key_for_action(i);
    if (k != '\0') fmt::print("  {} = {}", k, env.action_names()[static_cast<std::size_t>(i)]);
  }
  fmt::print("  |  r = reset, h = help, q = quit\n");
}

void run_play(const PlayArgs& args) {
  const std::unique_ptr<envs::Env> env = envs::make(args.name, parse_options(args.options));
  envs::Rng rng(args.seed);
  env->reset(rng);
  fmt::print("{}: {} (seed {})\n", args.name, envs::description(args.name), args.seed);
  print_keys(*env);
  fmt::print("\n{}", envs::play_view(*env));
  std::fflush(stdout);

  RawTerminal raw;
  long long step = 0;
  long long total_steps = 0;
  int episode = 1;
  double episode_return = 0.0;
  auto start_episode = [&] {
    env->reset(rng);
    step = 0;
    episode_return = 0.0;
    ++episode;
    fmt::print("\n--- episode {} ---\n{}", episode, envs::play_view(*env));
  };
  char key = 0;
  while (std::cin.get(key)) {
    if (key == ' ' || key == '\n' || key == '\r' || key == '\t') continue;
    if (key == 'q') break;
    if (key == 'h' || key == '?') {
      print_keys(*env);
    } else if (key == 'r') {
      start_episode();
    } else if (const int action = action_for_key(key, env->num_actions()); action >= 0) {
      const envs::StepResult r = env->step(action);
      ++step;
      ++total_steps;
      episode_return += r.reward;
      fmt::print("\n{}step {}  action {} ({})  reward {:g}  return {:g}{}{}\n", envs::play_view(*env), step, action,
                 env->action_names()[static_cast<std::size_t>(action)], r.reward, episode_return,
                 r.terminal ? "  TERMINAL" : "", r.truncated ? "  TRUNCATED (step cap)" : "");
      if (r.done()) {
        fmt::print("episode {} over after {} steps with return {:g}; resetting\n", episode, step, episode_return);
        start_episode();
      }
    } else {
      fmt::print("unknown key '{}'; ", key);
      print_keys(*env);
    }
    std::fflush(stdout);
  }
  fmt::print("\nquit after {} steps over {} episode(s)\n", total_steps, episode);
}

// ---- replay ----

void run_replay(const std::string& file) {
  envs::ReplayReport report;
  try {
    report = envs::replay_trace_file(file);
  } catch (const envs::ParseError& e) {
    throw Exit{kBadInput, std::string("env replay: ") + e.what()};
  }
  fmt::print("{}: {} layout\n", file, report.layout);
  long long mismatching = 0;
  for (const envs::ReplayEnvResult& r : report.envs) {
    fmt::print("  {:<18} {:>4} episodes {:>7} steps  worst deviation {:.3g}{}", r.env, r.episodes, r.steps,
               r.worst_deviation, r.worst_deviation == 0.0 ? " (bit-identical)" : "");
    if (r.mismatches > 0) fmt::print("  {} MISMATCHES", r.mismatches);
    fmt::print("\n");
    mismatching += r.mismatches;
  }
  if (report.ok()) {
    fmt::print("every step matches within the tolerances\n");
    return;
  }
  for (const std::string& m : report.mismatches) fmt::print("  mismatch: {}\n", m);
  std::fflush(stdout);
  throw Exit{kMismatch,
             "env replay: " + std::to_string(mismatching) + " mismatch(es); the first: " + report.mismatches.front()};
}

}  // namespace

void add_env_commands(CLI::App& app) {
  CLI::App* env = app.add_subcommand("env", "Environments: list them, play one, replay golden traces");
  env->require_subcommand(1);
  env->footer(
      "Examples:\n"
      "  msp env list\n"
      "  msp env play acrobot --seed 3\n"
      "  msp env replay test/data/reference/classic_control_traces.json");

  CLI::App* list = env->add_subcommand("list", "List the registered environments with their actions");
  list->footer("Example:\n  msp env list");
  list->callback([] { run_list(); });

  auto play_args = std::make_shared<PlayArgs>();
  CLI::App* play = env->add_subcommand(
      "play",
      "Play an environment from the keyboard: one key per action, the rendering, reward and step count "
      "after each step; q quits, the episode restarts when it ends. Keys are read one at a time from a "
      "terminal, or from piped text");
  play->add_option("name", play_args->name, "Environment name (see `msp env list`)")->required();
  play->add_option("--seed", play_args->seed, "Seed of the reset randomness")
      ->check(non_negative_integer())
      ->capture_default_str();
  play->add_option("--option,-o", play_args->options, "Environment option key=value (repeatable)")
      ->type_size(1)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  play->footer(
      "Examples:\n"
      "  msp env play acrobot --seed 3\n"
      "  msp env play cartpole --option max_steps=100\n"
      "  printf '1\\n2\\nq\\n' | msp env play acrobot");
  play->callback([play_args] { run_play(*play_args); });

  auto replay_file = std::make_shared<std::string>();
  CLI::App* replay = env->add_subcommand(
      "replay",
      "Replay a golden trace file (classic-control or MazeBase LightKey layout) against our environments. "
      "Exit 0 when every step matches within the tolerances, 1 on a mismatch (naming episode and step), "
      "2 when the file cannot be read or parsed");
  replay->add_option("file", *replay_file, "Trace file (JSON)")->required();
  replay->footer(
      "Example:\n"
      "  msp env replay test/data/reference/classic_control_traces.json");
  replay->callback([replay_file] { run_replay(*replay_file); });
}

}  // namespace msp_cli
