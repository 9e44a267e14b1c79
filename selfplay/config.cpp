#include "selfplay/config.h"

#include <array>
#include <charconv>
#include <cmath>
#include <functional>
#include <utility>

namespace selfplay {

namespace {

template <class E, std::size_t N>
std::string name_of(E v, const std::array<std::pair<E, const char*>, N>& table) {
  for (const auto& [e, n] : table) {
    if (e == v) return n;
  }
  return "?";
}

template <class E, std::size_t N>
E parse_of(const std::string& s, const std::string& field, const std::array<std::pair<E, const char*>, N>& table) {
  std::string allowed;
  for (const auto& [e, n] : table) {
    if (s == n) return e;
    allowed += (allowed.empty() ? "" : ", ") + std::string(n);
  }
  throw ConfigError(field + ": '" + s + "' is not one of " + allowed);
}

constexpr std::array<std::pair<Setting, const char*>, 3> kSetting{
    {{Setting::NoSelfPlay, "no-selfplay"}, {Setting::SelfPlay, "selfplay"}, {Setting::Memory, "memory"}}};
constexpr std::array<std::pair<MemoryKind, const char*>, 4> kMemory{{{MemoryKind::None, "none"},
                                                                     {MemoryKind::Last, "last"},
                                                                     {MemoryKind::LastK, "last-k"},
                                                                     {MemoryKind::Lstm, "lstm"}}};
constexpr std::array<std::pair<MemoryGrad, const char*>, 3> kMemoryGrad{
    {{MemoryGrad::Detach, "detach"}, {MemoryGrad::Bptt, "bptt"}, {MemoryGrad::Window, "window"}}};
constexpr std::array<std::pair<SelfPlayMode, const char*>, 2> kMode{
    {{SelfPlayMode::Repeat, "repeat"}, {SelfPlayMode::Reverse, "reverse"}}};
constexpr std::array<std::pair<Schedule, const char*>, 2> kSchedule{
    {{Schedule::Alternate, "alternate"}, {Schedule::Mixed, "mixed"}}};
constexpr std::array<std::pair<Activation, const char*>, 3> kActivation{
    {{Activation::Relu, "relu"}, {Activation::Tanh, "tanh"}, {Activation::ReluTanh, "relu-tanh"}}};
constexpr std::array<std::pair<CriticLoss, const char*>, 2> kCritic{
    {{CriticLoss::SmoothL1, "smooth-l1"}, {CriticLoss::Mse, "mse"}}};
constexpr std::array<std::pair<AdvantageNorm, const char*>, 2> kNorm{
    {{AdvantageNorm::None, "none"}, {AdvantageNorm::Batch, "batch"}}};
constexpr std::array<std::pair<OptimizerKind, const char*>, 2> kOptim{
    {{OptimizerKind::Adam, "adam"}, {OptimizerKind::RMSprop, "rmsprop"}}};
constexpr std::array<std::pair<ReturnNorm, const char*>, 2> kReturnNorm{
    {{ReturnNorm::None, "none"}, {ReturnNorm::Episode, "episode"}}};
constexpr std::array<std::pair<RewardAlignment, const char*>, 2> kAlignment{
    {{RewardAlignment::Aligned, "aligned"}, {RewardAlignment::Reference, "reference"}}};
constexpr std::array<std::pair<SuccessTest, const char*>, 3> kSuccessTest{
    {{SuccessTest::All, "all"}, {SuccessTest::Positions, "positions"}, {SuccessTest::Normalized, "normalized"}}};
constexpr std::array<std::pair<AliceDivisor, const char*>, 2> kAliceDivisor{
    {{AliceDivisor::Batch, "batch"}, {AliceDivisor::SelfplayEpisodes, "selfplay-episodes"}}};
constexpr std::array<std::pair<LogFormat, const char*>, 2> kLogFormat{
    {{LogFormat::Zstd, "jsonl.zst"}, {LogFormat::Plain, "jsonl"}}};
constexpr std::array<std::pair<Preset, const char*>, 2> kPreset{
    {{Preset::Paper, "paper"}, {Preset::ReferenceCode, "reference-code"}}};

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw ConfigError(field + ": " + what);
}

void validate_optim(const OptimConfig& o, const std::string& prefix) {
  require(std::isfinite(o.lr) && o.lr > 0, prefix + ".lr", "must be a positive number");
  require(o.beta1 >= 0 && o.beta1 < 1, prefix + ".beta1", "must be in [0, 1)");
  require(o.beta2 >= 0 && o.beta2 < 1, prefix + ".beta2", "must be in [0, 1)");
  require(o.eps > 0, prefix + ".eps", "must be positive");
  require(o.alpha >= 0 && o.alpha < 1, prefix + ".alpha", "must be in [0, 1)");
  require(o.rms_eps > 0, prefix + ".rms_eps", "must be positive");
  require(o.weight_decay >= 0, prefix + ".weight_decay", "must be non-negative");
  require(o.clip_grad_norm >= 0, prefix + ".clip_grad_norm", "must be non-negative (0 = off)");
}

}  // namespace

std::string to_string(Setting v) { return name_of(v, kSetting); }
std::string to_string(MemoryKind v) { return name_of(v, kMemory); }
std::string to_string(MemoryGrad v) { return name_of(v, kMemoryGrad); }
std::string to_string(SelfPlayMode v) { return name_of(v, kMode); }
std::string to_string(Schedule v) { return name_of(v, kSchedule); }
std::string to_string(Activation v) { return name_of(v, kActivation); }
std::string to_string(CriticLoss v) { return name_of(v, kCritic); }
std::string to_string(AdvantageNorm v) { return name_of(v, kNorm); }
std::string to_string(OptimizerKind v) { return name_of(v, kOptim); }
std::string to_string(ReturnNorm v) { return name_of(v, kReturnNorm); }
std::string to_string(RewardAlignment v) { return name_of(v, kAlignment); }
std::string to_string(Preset v) { return name_of(v, kPreset); }
std::string to_string(SuccessTest v) { return name_of(v, kSuccessTest); }
std::string to_string(AliceDivisor v) { return name_of(v, kAliceDivisor); }
std::string to_string(LogFormat v) { return name_of(v, kLogFormat); }

Setting parse_setting(const std::string& s, const std::string& f) { return parse_of(s, f, kSetting); }
MemoryKind parse_memory_kind(const std::string& s, const std::string& f) { return parse_of(s, f, kMemory); }
MemoryGrad parse_memory_grad(const std::string& s, const std::string& f) { return parse_of(s, f, kMemoryGrad); }
SelfPlayMode parse_selfplay_mode(const std::string& s, const std::string& f) { return parse_of(s, f, kMode); }
Schedule parse_schedule(const std::string& s, const std::string& f) { return parse_of(s, f, kSchedule); }
Activation parse_activation(const std::string& s, const std::string& f) { return parse_of(s, f, kActivation); }
CriticLoss parse_critic_loss(const std::string& s, const std::string& f) { return parse_of(s, f, kCritic); }
AdvantageNorm parse_advantage_norm(const std::string& s, const std::string& f) { return parse_of(s, f, kNorm); }
OptimizerKind parse_optimizer(const std::string& s, const std::string& f) { return parse_of(s, f, kOptim); }
ReturnNorm parse_return_norm(const std::string& s, const std::string& f) { return parse_of(s, f, kReturnNorm); }
RewardAlignment parse_reward_alignment(const std::string& s, const std::string& f) {
  return parse_of(s, f, kAlignment);
}
Preset parse_preset(const std::string& s, const std::string& f) { return parse_of(s, f, kPreset); }
SuccessTest parse_success_test(const std::string& s, const std::string& f) { return parse_of(s, f, kSuccessTest); }
AliceDivisor parse_alice_divisor(const std::string& s, const std::string& f) { return parse_of(s, f, kAliceDivisor); }
LogFormat parse_log_format(const std::string& s, const std::string& f) { return parse_of(s, f, kLogFormat); }

void Config::validate() const {
  require(target_episodes >= 0, "target_episodes", "must be non-negative");
  require(env_step_budget >= 0, "env_step_budget", "must be non-negative (0: no budget)");
  require(!env.empty(), "env", "must name a registered environment");
  require(target_max_steps >= 1, "target_max_steps", "must be at least 1");
  require(features >= 1 && features <= 100000, "network.features", "must be in [1, 100000]");
  require(t_max >= 1, "selfplay.t_max", "must be at least 1");
  require(std::isfinite(reward_scale) && reward_scale >= 0, "selfplay.reward_scale", "must be non-negative");
  require(std::isfinite(success_threshold) && success_threshold > 0, "selfplay.success_threshold", "must be positive");
  require(memory_k >= 1, "memory.k", "must be at least 1");
  require(memory_window >= 1 && memory_window <= 1024, "memory.window", "must be in [1, 1024]");
  require(!(memory_write_after_update && memory_grad == MemoryGrad::Window), "memory.write_after_update",
          "has no meaning with memory.grad = window, which re-encodes every episode with the current weights");
  require(setting != Setting::Memory || memory != MemoryKind::None, "memory.kind",
          "the memory setting needs a memory kind (last, last-k or lstm)");
  require(std::isfinite(gamma) && gamma >= 0 && gamma <= 1, "loss.gamma", "must be in [0, 1]");
  require(std::isfinite(entropy_beta) && entropy_beta >= 0, "loss.entropy_beta", "must be non-negative");
  require(std::isfinite(critic_lambda) && critic_lambda >= 0, "loss.critic_lambda", "must be non-negative");
  require(batch_size >= 1, "batch_size", "must be at least 1");
  validate_optim(alice_optim, "alice.optim");
  validate_optim(bob_optim, "bob.optim");
  require(target_ratio >= 0, "schedule.target_ratio", "must be non-negative");
  require(setting == Setting::NoSelfPlay || schedule != Schedule::Alternate || target_ratio >= 1,
          "schedule.target_ratio", "must be at least 1 with the alternate schedule, or no target episode is ever run");
  require(mixed_target_prob > 0 && mixed_target_prob <= 1, "schedule.mixed_target_prob", "must be in (0, 1]");
  require(reservoir_size >= 0, "log.reservoir_size", "must be non-negative");
  require(log_update_every >= 1, "log.update_every", "must be at least 1 (1 = every update)");
  require(log_selfplay_every >= 1, "log.selfplay_every", "must be at least 1 (1 = every self-play episode)");
  require(checkpoint_every >= 0, "checkpoint_every", "must be non-negative");
  require(checkpoint_keep >= 1, "checkpoint.keep", "must be at least 1 (a run resumes from its newest checkpoint)");
}

namespace {

std::string num(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

template <class I>
I parse_int(const std::string& key, const std::string& text) {
  I v{};
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size()) {
    throw ConfigError(key + ": '" + text + "' is not an integer in range");
  }
  return v;
}

bool parse_bool(const std::string& key, const std::string& text) {
  if (text == "true") return true;
  if (text == "false") return false;
  throw ConfigError(key + ": '" + text + "' is not true or false");
}

double parse_double(const std::string& key, const std::string& text) {
  double v = 0;
  auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v)) {
    throw ConfigError(key + ": '" + text + "' is not a finite number");
  }
  return v;
}

// One row per configuration field: its key, its kind, and how to read and
// write it as text. to_key_values(), set() and field_kind() all use this one
// table, so a field cannot be printed but not settable, or the reverse.
struct Field {
  std::string key;
  FieldKind kind;
  std::function<std::string(const Config&)> get;
  std::function<void(Config&, const std::string&)> set;
};

template <class M>
Field int_field(const char* key, M Config::*m) {
  return {key, FieldKind::Integer, [m](const Config& c) { return std::to_string(c.*m); },
          [m, key](Config& c, const std::string& v) { c.*m = parse_int<M>(key, v); }};
}
Field double_field(const char* key, double Config::*m) {
  return {key, FieldKind::Number, [m](const Config& c) { return num(c.*m); },
          [m, key](Config& c, const std::string& v) { c.*m = parse_double(key, v); }};
}
Field string_field(const char* key, std::string Config::*m) {
  return {key, FieldKind::String, [m](const Config& c) { return c.*m; },
          [m](Config& c, const std::string& v) { c.*m = v; }};
}
Field bool_field(const char* key, bool Config::*m) {
  return {key, FieldKind::Boolean, [m](const Config& c) { return std::string(c.*m ? "true" : "false"); },
          [m, key](Config& c, const std::string& v) { c.*m = parse_bool(key, v); }};
}
template <class E>
Field enum_field(const char* key, E Config::*m, E (*parse)(const std::string&, const std::string&)) {
  return {key, FieldKind::String, [m](const Config& c) { return to_string(c.*m); },
          [m, key, parse](Config& c, const std::string& v) { c.*m = parse(v, key); }};
}

void add_optim_fields(std::vector<Field>& f, const std::string& prefix, OptimConfig Config::*o) {
  auto key = [&](const char* leaf) { return prefix + "." + leaf; };
  const std::string k = key("kind");
  f.push_back({k, FieldKind::String, [o](const Config& c) { return to_string((c.*o).kind); },
               [o, k](Config& c, const std::string& v) { (c.*o).kind = parse_optimizer(v, k); }});
  auto dbl = [&](const char* leaf, double OptimConfig::*m) {
    const std::string kk = key(leaf);
    f.push_back({kk, FieldKind::Number, [o, m](const Config& c) { return num((c.*o).*m); },
                 [o, m, kk](Config& c, const std::string& v) { (c.*o).*m = parse_double(kk, v); }});
  };
  dbl("lr", &OptimConfig::lr);
  dbl("beta1", &OptimConfig::beta1);
  dbl("beta2", &OptimConfig::beta2);
  dbl("eps", &OptimConfig::eps);
  dbl("alpha", &OptimConfig::alpha);
  dbl("rms_eps", &OptimConfig::rms_eps);
  dbl("weight_decay", &OptimConfig::weight_decay);
  dbl("clip_grad_norm", &OptimConfig::clip_grad_norm);
}

const std::vector<Field>& fields() {
  static const std::vector<Field> table = [] {
    std::vector<Field> f;
    // First, so that applying the printed keys in order resolves the same
    // config: setting a preset overwrites the fields it covers.
    f.push_back({"preset", FieldKind::String, [](const Config& c) { return to_string(c.preset); },
                 [](Config& c, const std::string& v) { apply_preset(c, parse_preset(v, "preset")); }});
    f.push_back(enum_field("setting", &Config::setting, &parse_setting));
    f.push_back(int_field("seed", &Config::seed));
    f.push_back(int_field("target_episodes", &Config::target_episodes));
    f.push_back(int_field("env_step_budget", &Config::env_step_budget));
    f.push_back(string_field("env", &Config::env));
    f.push_back(string_field("env_options", &Config::env_options));
    f.push_back(int_field("target_max_steps", &Config::target_max_steps));
    f.push_back(string_field("target.env_options", &Config::target_env_options));
    f.push_back(enum_field("target.reward_alignment", &Config::reward_alignment, &parse_reward_alignment));
    f.push_back(int_field("network.features", &Config::features));
    f.push_back(enum_field("network.activation", &Config::activation, &parse_activation));
    f.push_back(bool_field("network.duplicate_grid", &Config::duplicate_grid));
    f.push_back(bool_field("network.zero_goal_half", &Config::zero_goal_half));
    f.push_back(int_field("selfplay.t_max", &Config::t_max));
    f.push_back(double_field("selfplay.reward_scale", &Config::reward_scale));
    f.push_back(enum_field("selfplay.mode", &Config::mode, &parse_selfplay_mode));
    f.push_back(double_field("selfplay.success_threshold", &Config::success_threshold));
    f.push_back(enum_field("selfplay.success_test", &Config::success_test, &parse_success_test));
    f.push_back(bool_field("selfplay.success_at_start", &Config::success_at_start));
    f.push_back(bool_field("selfplay.dummy_terminal_step", &Config::dummy_terminal_step));
    f.push_back(enum_field("memory.kind", &Config::memory, &parse_memory_kind));
    f.push_back(int_field("memory.k", &Config::memory_k));
    f.push_back(enum_field("memory.grad", &Config::memory_grad, &parse_memory_grad));
    f.push_back(int_field("memory.window", &Config::memory_window));
    f.push_back(bool_field("memory.write_after_update", &Config::memory_write_after_update));
    f.push_back(double_field("loss.gamma", &Config::gamma));
    f.push_back(enum_field("loss.return_normalization", &Config::return_normalization, &parse_return_norm));
    f.push_back(bool_field("loss.actor_gamma_weight", &Config::actor_gamma_weight));
    f.push_back(enum_field("loss.normalize_advantage", &Config::normalize_advantage, &parse_advantage_norm));
    f.push_back(double_field("loss.entropy_beta", &Config::entropy_beta));
    f.push_back(enum_field("loss.critic", &Config::critic_loss, &parse_critic_loss));
    f.push_back(double_field("loss.critic_lambda", &Config::critic_lambda));
    f.push_back(int_field("batch_size", &Config::batch_size));
    add_optim_fields(f, "alice.optim", &Config::alice_optim);
    add_optim_fields(f, "bob.optim", &Config::bob_optim);
    f.push_back(enum_field("schedule.kind", &Config::schedule, &parse_schedule));
    f.push_back(int_field("schedule.target_ratio", &Config::target_ratio));
    f.push_back(double_field("schedule.mixed_target_prob", &Config::mixed_target_prob));
    f.push_back(enum_field("schedule.mixed_alice_divisor", &Config::mixed_alice_divisor, &parse_alice_divisor));
    f.push_back(int_field("log.reservoir_size", &Config::reservoir_size));
    f.push_back(int_field("log.update_every", &Config::log_update_every));
    f.push_back(int_field("log.selfplay_every", &Config::log_selfplay_every));
    f.push_back(enum_field("log.format", &Config::log_format, parse_log_format));
    f.push_back(int_field("checkpoint_every", &Config::checkpoint_every));
    f.push_back(int_field("checkpoint.keep", &Config::checkpoint_keep));
    return f;
  }();
  return table;
}

const Field& find_field(const std::string& key) {
  for (const Field& f : fields()) {
    if (key == f.key) return f;
  }
  throw ConfigError("unknown configuration key '" + key + "'");
}

}  // namespace

std::vector<std::pair<std::string, std::string>> Config::to_key_values() const {
  std::vector<std::pair<std::string, std::string>> kv;
  for (const Field& f : fields()) kv.emplace_back(f.key, f.get(*this));
  return kv;
}

// Note [run identity]: what a run *is* is every key but those that only say
// how it is recorded. A run folder, an experiment's copy of its file and a
// checkpoint's fingerprint compare identities, so an experiment file that
// thins its logs or keeps fewer checkpoints still resumes its folder.
bool Config::is_identity_key(const std::string& key) {
  return key != "log.format" && key != "log.update_every" && key != "log.selfplay_every" && key != "checkpoint.keep";
}

std::vector<std::pair<std::string, std::string>> Config::identity_key_values() const {
  std::vector<std::pair<std::string, std::string>> kv;
  for (const Field& f : fields()) {
    if (is_identity_key(f.key)) kv.emplace_back(f.key, f.get(*this));
  }
  return kv;
}

void Config::set(const std::string& key, const std::string& value) { find_field(key).set(*this, value); }

std::vector<std::string> Config::keys() {
  std::vector<std::string> k;
  for (const Field& f : fields()) k.emplace_back(f.key);
  return k;
}

FieldKind Config::field_kind(const std::string& key) { return find_field(key).kind; }

// Note [environment defaults]
// Some keys have no right value independent of the environment: a target
// step cap of 50 suits MazeBase and stops MountainCar's car before it can
// ever reach the flag (gym's own cap is 200). Those keys take their default
// from the environment, under the preset and every explicit key:
//   mazebase-*   the paper's MazeBase values (arXiv 1805.11016, its Table 1
//                and text): cap 50, batch 256, F 50, t_max 80, ratio 4;
//   acrobot      the paper's Acrobot values: cap 1000, batch 1, F 10,
//                t_max 2000, ratio 100, success within 0.1;
//   cartpole,    gym's own step caps (CartPole-v1 500, MountainCar-v0 200)
//   mountaincar  and the paper's classic-control values for the rest (batch
//                1, F 10, ratio 100), t_max twice the cap as on Acrobot;
//                MountainCar's success threshold 0.2 on (position,
//                velocity) is the original asymmetric self-play's
//                (Sukhbaatar et al. 2017, `sp_state_thres`).
// The optimiser, the losses and the rest of the schedule stay the preset's.
// An environment without an entry keeps Config's built-in values.
EnvDefaults env_defaults(const std::string& env) {
  if (env.rfind("mazebase", 0) == 0) {
    return {.target_max_steps = 50,
            .batch_size = 256,
            .features = 50,
            .t_max = 80,
            .success_threshold = 0.1,
            .target_ratio = 4,
            .why = "the paper's MazeBase settings"};
  }
  if (env == "acrobot") {
    return {.target_max_steps = 1000,
            .batch_size = 1,
            .features = 10,
            .t_max = 2000,
            .success_threshold = 0.1,
            .target_ratio = 100,
            .why = "the paper's Acrobot settings"};
  }
  if (env == "cartpole") {
    return {.target_max_steps = 500,
            .batch_size = 1,
            .features = 10,
            .t_max = 1000,
            .success_threshold = 0.1,
            .target_ratio = 100,
            .why = "gym CartPole-v1's cap 500; the paper's classic-control settings"};
  }
  if (env == "mountaincar") {
    return {.target_max_steps = 200,
            .batch_size = 1,
            .features = 10,
            .t_max = 400,
            .success_threshold = 0.2,
            .target_ratio = 100,
            .why = "gym MountainCar-v0's cap 200; the paper's classic-control settings; the original's threshold 0.2"};
  }
  // Config's built-in values: MazeBase's (EnvDefaults' own defaults).
  return {.why = "built-in defaults (no entry for this environment)"};
}

const std::vector<std::string>& env_default_keys() {
  static const std::vector<std::string> k{"target_max_steps",           "network.features", "selfplay.t_max",
                                          "selfplay.success_threshold", "batch_size",       "schedule.target_ratio"};
  return k;
}

std::vector<std::string> env_default_names() { return {"acrobot", "cartpole", "mazebase-lightkey", "mountaincar"}; }

void apply_env_defaults(Config& c) {
  const EnvDefaults d = env_defaults(c.env);
  c.target_max_steps = d.target_max_steps;
  c.features = d.features;
  c.t_max = d.t_max;
  c.success_threshold = d.success_threshold;
  c.batch_size = d.batch_size;
  c.target_ratio = d.target_ratio;
  for (const std::string& k : env_default_keys()) c.origins[k] = "env default (" + c.env + ")";
}

// Note [presets]
// A preset is a set of values for a fixed list of fields, applied after the
// environment's defaults and before any explicit key (resolve_config), so a
// file or `--set` can change any one of them. Both presets set the same
// fields, so the preset a config names is the last one applied, and the
// paper preset undoes the reference-code one. A preset sets only what it is
// about (the losses, the reward credit, the network's form, the memory): the
// width stays the environment's (Note [environment defaults]) unless the
// preset has its own, as the reference code's Acrobot policy (F = 128). The
// reference code's width and activation differ per environment (its
// policies are hard-coded per env), hence the env test; other environments
// get only the environment-independent quirks.
void apply_preset(Config& c, Preset preset) {
  const Config paper;
  const bool mazebase = c.env.rfind("mazebase", 0) == 0;
  const bool acrobot = c.env == "acrobot";
  const std::string origin = "preset " + to_string(preset);
  c.preset = preset;
  c.origins["preset"] = origin;
  // Every field a preset covers, each named once with its key: first the
  // paper's value, which the reference-code preset then replaces below.
  const auto from_paper = [&](const char* key, auto Config::*field) {
    c.*field = paper.*field;
    c.origins[key] = origin;
  };
  from_paper("loss.return_normalization", &Config::return_normalization);
  from_paper("loss.actor_gamma_weight", &Config::actor_gamma_weight);
  from_paper("loss.gamma", &Config::gamma);
  from_paper("loss.critic_lambda", &Config::critic_lambda);
  from_paper("target.reward_alignment", &Config::reward_alignment);
  from_paper("selfplay.dummy_terminal_step", &Config::dummy_terminal_step);
  from_paper("network.activation", &Config::activation);
  from_paper("network.duplicate_grid", &Config::duplicate_grid);
  from_paper("memory.kind", &Config::memory);
  from_paper("memory.k", &Config::memory_k);
  from_paper("network.zero_goal_half", &Config::zero_goal_half);
  from_paper("memory.write_after_update", &Config::memory_write_after_update);
  // The width: the environment's, unless this preset has its own (so a
  // paper preset applied over reference-code undoes its 128).
  c.features = env_defaults(c.env).features;
  c.origins["network.features"] = "env default (" + c.env + ")";
  if (preset == Preset::Paper) return;
  // docs/reference-code.md: "Returns and losses" (returns, losses), "What one
  // action records" / "Target episode" / B2 (alignment), "Self-play episode" /
  // B3 (dummy step), "Networks" / B5 (activation), B9 (input), "Networks"
  // (Acrobot F = 128), "Memory" (the last-10 average is the only memory it can run).
  c.return_normalization = ReturnNorm::Episode;
  c.actor_gamma_weight = true;
  c.gamma = 0.1;
  c.critic_lambda = 0.1;
  c.reward_alignment = RewardAlignment::Reference;
  c.dummy_terminal_step = true;
  c.memory = MemoryKind::LastK;
  c.memory_k = 10;
  // "No-self-play baseline": its network reads [s]; "Self-play episode":
  // Alice's memory is written after each episode's update call.
  c.zero_goal_half = false;
  c.memory_write_after_update = true;
  if (mazebase) {
    c.activation = Activation::ReluTanh;
    c.duplicate_grid = true;
  }
  if (acrobot) {
    c.features = 128;
    c.origins["network.features"] = origin;
  }
}

Config resolve_config(const std::vector<std::pair<std::string, std::string>>& assignments,
                      const std::vector<std::string>& sources) {
  if (!sources.empty() && sources.size() != assignments.size()) {
    throw ConfigError("resolve_config: " + std::to_string(sources.size()) + " sources for " +
                      std::to_string(assignments.size()) + " assignments");
  }
  auto source_of = [&](std::size_t i) { return sources.empty() ? std::string("explicit") : sources[i]; };
  std::size_t env = assignments.size(), preset = assignments.size();
  for (std::size_t i = 0; i < assignments.size(); ++i) {
    if (assignments[i].first == "env") env = i;
    if (assignments[i].first == "preset") preset = i;
  }
  Config c;
  if (env != assignments.size()) c.set("env", assignments[env].second);
  apply_env_defaults(c);
  if (preset != assignments.size()) {
    c.set("preset", assignments[preset].second);
    c.origins["preset"] = source_of(preset);
  } else {
    apply_preset(c, Preset::Paper);
    c.origins["preset"] = "default";
  }
  for (std::size_t i = 0; i < assignments.size(); ++i) {
    const auto& [k, v] = assignments[i];
    if (k == "preset") continue;
    c.set(k, v);
    c.origins[k] = source_of(i);
  }
  return c;
}

}  // namespace selfplay
