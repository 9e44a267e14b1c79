#pragma once
/// selfplay::Config: every knob of a training run, as a plain struct.
///
/// Defaults are the `paper` preset of the algorithm in docs/selfplay.md ("The
/// algorithm", which decides where the paper is vague); the subsection each
/// field comes from is given in its comment. The command line and
/// the TOML configs fill this struct; `validate()` rejects out-of-range
/// values with a message naming the field.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace selfplay {

/// Root of the selfplay exception hierarchy.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A configuration value out of range or inconsistent with another.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A non-finite loss, gradient or parameter stopped training (see Trainer).
class NonFiniteError : public Error {
 public:
  using Error::Error;
};

/// The three experimental settings (docs/selfplay.md, Roles and settings).
enum class Setting { NoSelfPlay, SelfPlay, Memory };
/// Alice's episodic memory (docs/selfplay.md, Alice's memory).
enum class MemoryKind { None, Last, LastK, Lstm };
/// How gradients treat the memory summary (docs/selfplay.md, Alice's memory;
/// `Window`: "The learned memory").
enum class MemoryGrad { Detach, Bptt, Window };
/// Bob's task in self-play (docs/selfplay.md, One self-play episode).
enum class SelfPlayMode { Repeat, Reverse };
/// Interleaving of self-play and target episodes (docs/selfplay.md, Batches and schedule).
enum class Schedule { Alternate, Mixed };
/// Feature-layer activation (docs/selfplay.md, Networks). `ReluTanh` is the reference code's
/// MazeBase network (docs/reference-code.md, Networks, B5): live features
/// relu(tanh(.)), memory encodings tanh(.) only.
enum class Activation { Relu, Tanh, ReluTanh };
/// Critic loss (docs/selfplay.md, Returns and losses).
enum class CriticLoss { SmoothL1, Mse };
/// Advantage normalisation (docs/selfplay.md, Returns and losses).
enum class AdvantageNorm { None, Batch };
/// Optimizer per agent (docs/selfplay.md, Returns and losses).
enum class OptimizerKind { Adam, RMSprop };
/// Return normalisation (docs/reference-code.md, Returns and losses): `Episode` replaces each
/// episode's returns by (G - mean) / (population std + float32 epsilon) for
/// both the critic's target and the advantage.
enum class ReturnNorm { None, Episode };
/// Which action a target-task reward is credited to (docs/reference-code.md,
/// What one action records, Target episode, B2). `Aligned`: the action that produced it, final reward included.
/// `Reference`: the reward of action k goes to action k + 1, the final reward
/// is dropped, and the first action gets the reward the environment held at
/// reset (0; on MazeBase the last reward of the previous target episode).
enum class RewardAlignment { Aligned, Reference };
/// Bob's success test on dense observations. `All`: the L2 distance over
/// every observation entry (the paper; velocities included). `Positions`:
/// over the entries the environment declares as its configuration
/// (EnvInfo::position_dims: Acrobot's four angle cosines and sines,
/// CartPole's x and theta, MountainCar's position), velocities left out.
/// `Normalized`: over every entry, each difference divided by that entry's
/// range (EnvInfo::obs_high_per_dim - obs_low_per_dim), so the threshold is
/// a fraction of the observation space; needs finite per-entry bounds
/// (MountainCar, Acrobot; not CartPole, whose entries are unbounded).
enum class SuccessTest { All, Positions, Normalized };
/// Mixed schedule: what Alice's loss is divided by. `Batch`: batch_size, as
/// Bob's and as the original asymmetric self-play's one gradient batch;
/// `SelfplayEpisodes`: the number of her own (self-play) episodes in it.
enum class AliceDivisor { Batch, SelfplayEpisodes };
/// Named sets of values (docs/selfplay.md, Presets): `Paper` = the defaults; `ReferenceCode` =
/// every quirk of the paper's reference implementation (see apply_preset).
enum class Preset { Paper, ReferenceCode };
/// How a run's log and exploration pairs are stored (docs/report.md, "The
/// log"): `Zstd` ("jsonl.zst"), JSON Lines as concatenated zstd frames, the
/// default; `Plain` ("jsonl"), the text itself. Either decompresses to the
/// same bytes.
enum class LogFormat { Zstd, Plain };

std::string to_string(Setting v);
std::string to_string(MemoryKind v);
std::string to_string(MemoryGrad v);
std::string to_string(SelfPlayMode v);
std::string to_string(Schedule v);
std::string to_string(Activation v);
std::string to_string(CriticLoss v);
std::string to_string(AdvantageNorm v);
std::string to_string(OptimizerKind v);
std::string to_string(ReturnNorm v);
std::string to_string(RewardAlignment v);
std::string to_string(Preset v);
std::string to_string(SuccessTest v);
std::string to_string(AliceDivisor v);
std::string to_string(LogFormat v);

/// Parse the names printed by to_string; ConfigError listing the allowed
/// names otherwise. `field` names the config key in the message.
Setting parse_setting(const std::string& s, const std::string& field = "setting");
MemoryKind parse_memory_kind(const std::string& s, const std::string& field = "memory.kind");
MemoryGrad parse_memory_grad(const std::string& s, const std::string& field = "memory.grad");
SelfPlayMode parse_selfplay_mode(const std::string& s, const std::string& field = "selfplay.mode");
Schedule parse_schedule(const std::string& s, const std::string& field = "schedule.kind");
Activation parse_activation(const std::string& s, const std::string& field = "network.activation");
CriticLoss parse_critic_loss(const std::string& s, const std::string& field = "loss.critic");
AdvantageNorm parse_advantage_norm(const std::string& s, const std::string& field = "loss.normalize_advantage");
OptimizerKind parse_optimizer(const std::string& s, const std::string& field = "optim.kind");
ReturnNorm parse_return_norm(const std::string& s, const std::string& field = "loss.return_normalization");
RewardAlignment parse_reward_alignment(const std::string& s, const std::string& field = "target.reward_alignment");
Preset parse_preset(const std::string& s, const std::string& field = "preset");
SuccessTest parse_success_test(const std::string& s, const std::string& field = "selfplay.success_test");
AliceDivisor parse_alice_divisor(const std::string& s, const std::string& field = "schedule.mixed_alice_divisor");
LogFormat parse_log_format(const std::string& s, const std::string& field = "log.format");

/// How a configuration value is written in a file: an integer, a number
/// (integer or decimal), a string (names of enum values included), or a
/// boolean (`true` / `false`).
enum class FieldKind { Integer, Number, String, Boolean };

/// Per-agent optimizer settings (PyTorch defaults; docs/selfplay.md, Returns and losses: Adam, lr 1e-3).
struct OptimConfig {
  OptimizerKind kind = OptimizerKind::Adam;
  double lr = 1e-3;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;  ///< Adam
  double alpha = 0.99;                            ///< RMSprop smoothing (PyTorch default)
  double rms_eps = 1e-8;                          ///< RMSprop eps (PyTorch default)
  double weight_decay = 0.0;
  double clip_grad_norm = 0.0;  ///< 0 = no clipping (docs/selfplay.md, Returns and losses: off)
};

struct Config {
  /// The preset these values started from (docs/selfplay.md, Presets). Informational once the
  /// config is resolved: every value it set is in the other fields.
  /// `set("preset", ...)` applies it (see apply_preset).
  Preset preset = Preset::Paper;

  // --- run -----------------------------------------------------------------
  Setting setting = Setting::Memory;
  std::uint64_t seed = 1;
  /// The run ends after this many target episodes (docs/selfplay.md, Batches and schedule: the x-axis).
  std::int64_t target_episodes = 10000;
  /// An environment-step budget: the run also ends, after the target or
  /// self-play episode that reaches it, once `env_step_budget` environment
  /// steps (self-play included) are done. 0 = no budget. For baselines
  /// matched to self-play on experience rather than on target episodes
  /// (docs/selfplay.md, Batches and schedule). Like target_episodes it may
  /// grow on a resume.
  std::int64_t env_step_budget = 0;

  // --- environment ----------------------------------------------------------
  /// Registered name (`envs::names()`), e.g. "mazebase-lightkey", "acrobot".
  std::string env = "mazebase-lightkey";
  /// Options passed to envs::make, as "key=value;key=value" (e.g. "width=8;height=8").
  std::string env_options;
  /// Target-task step cap (docs/selfplay.md, Batches and schedule: Mazebase
  /// 50, Acrobot 1000; CartPole 500 and MountainCar 200, gym's caps).
  /// Environment default.
  int target_max_steps = 50;
  /// Options of the target task's environment only, over env_options
  /// (same syntax; a key here replaces the same key there). Self-play
  /// episodes use env_options alone: e.g. `goal_side=far` makes the Light
  /// Key target task hard, `reward=sparse` MountainCar's reward sparse.
  std::string target_env_options;
  /// Reward credit in target episodes (docs/selfplay.md, Returns and losses; `reference`: B2).
  RewardAlignment reward_alignment = RewardAlignment::Aligned;

  // --- network (docs/selfplay.md, Networks) ----------------------------------
  int features = 50;  ///< F: Mazebase 50, classic control 10 (environment default)
  Activation activation = Activation::Relu;
  /// B9: each MazeBase observation enters the network twice, [s ; s ; g ; g]
  /// (the reference code's `info = np.array(obs)` slip); 4D wide instead of
  /// 2D. Sparse observations only.
  bool duplicate_grid = false;
  /// The no-self-play network's input: true, [s ; 0] (Bob's self-play
  /// network with its goal half zero); false, [s] alone (the reference
  /// code's separate baseline script, docs/reference-code.md, No-self-play
  /// baseline: the same function class, a narrower first layer, so another
  /// initialisation). Only the no-selfplay setting reads it.
  bool zero_goal_half = true;

  // --- self-play (docs/selfplay.md, One self-play episode) --------------------
  /// Alice + Bob step budget: Mazebase 80, Acrobot 2000, CartPole 1000,
  /// MountainCar 400 (environment default).
  int t_max = 80;
  double reward_scale = 0.1;
  SelfPlayMode mode = SelfPlayMode::Repeat;
  /// Continuous envs: Bob succeeds when ||obs - target|| < threshold
  /// (environment default: 0.1; MountainCar 0.2, the original's).
  double success_threshold = 0.1;
  /// Which observation entries the success distance covers, and in which
  /// units (dense envs).
  SuccessTest success_test = SuccessTest::All;
  /// Whether Bob's success test also runs on his start state, before his
  /// first action, so that a task Alice left where it began counts as
  /// solved at tB = 0 (msp's protocol, docs/selfplay.md, One self-play
  /// episode; the original's MazeBase code). false: it runs only after each
  /// of Bob's actions, so a success has tB >= 1 (the original's rllab
  /// MountainCar and SwimmerGather, docs/deviations.md).
  bool success_at_start = true;
  /// B3 (docs/reference-code.md, Self-play episode): after Bob's turn each agent takes one
  /// extra sampled action on (end, end) that carries its terminal reward and
  /// enters the loss; off: rA / rB go to each agent's last real action.
  bool dummy_terminal_step = false;

  // --- memory (docs/selfplay.md, Alice's memory) --------------------------------
  MemoryKind memory = MemoryKind::Lstm;
  int memory_k = 10;  ///< last-k window
  MemoryGrad memory_grad = MemoryGrad::Detach;
  /// memory.grad = window: how many previous self-play episodes W the LSTM
  /// memory is unrolled over (last / last-k use their own k). See
  /// docs/selfplay.md "The learned memory" for how the default was chosen.
  int memory_window = 10;
  /// Write Alice's memory after her update (the reference code: the last
  /// episode of a batch is encoded with the updated weights, at batch 1
  /// every episode) instead of right after the episode. detach / bptt only.
  bool memory_write_after_update = false;

  // --- returns and losses (docs/selfplay.md, Returns and losses) ----------------
  double gamma = 0.99;
  /// Per-episode return normalisation (docs/reference-code.md, Returns and losses, B1).
  ReturnNorm return_normalization = ReturnNorm::None;
  /// Weight the actor term of step t of an episode by gamma^t, t counted
  /// forward from the episode's first step (docs/reference-code.md, Returns and losses).
  bool actor_gamma_weight = false;
  AdvantageNorm normalize_advantage = AdvantageNorm::None;
  double entropy_beta = 0.0;
  CriticLoss critic_loss = CriticLoss::SmoothL1;
  double critic_lambda = 0.1;
  /// Episodes per optimizer step (docs/selfplay.md, Batches and schedule:
  /// Mazebase 256, Acrobot 1; environment default, classic control 1).
  int batch_size = 256;
  OptimConfig alice_optim;
  OptimConfig bob_optim;

  // --- schedule (docs/selfplay.md, Batches and schedule) ----------------------------
  Schedule schedule = Schedule::Alternate;
  /// alternate: target batches per self-play batch (Mazebase 4, Acrobot 100;
  /// environment default, classic control 100).
  int target_ratio = 4;
  /// mixed: probability that an episode is a target episode.
  double mixed_target_prob = 0.2;
  /// mixed: Alice's loss divisor (Note [mixed alice divisor] in trainer.cpp).
  AliceDivisor mixed_alice_divisor = AliceDivisor::Batch;

  // --- logging (docs/selfplay.md, What is logged) --------------------------------------
  /// Reservoir of Alice's (s0, sT) pairs for the exploration analysis.
  int reservoir_size = 2000;
  /// Write every N-th update record of each agent (updates N, 2N, ...) to the
  /// log; 1 = every one. Read only by the command line's log writer: the
  /// training is the same whatever N (docs/selfplay.md, What is logged).
  int log_update_every = 1;
  /// Write every N-th self-play record (self-play episodes N, 2N, ...); 1 =
  /// every one. Like log_update_every, read only by the log writer.
  int log_selfplay_every = 1;
  /// How the log is stored (a folder keeps the format it was started in).
  LogFormat log_format = LogFormat::Zstd;
  /// Checkpoint every this many updates of Bob (0 = only at the end).
  int checkpoint_every = 0;
  /// How many of a run's newest checkpoints are kept (older ones are deleted).
  int checkpoint_keep = 2;

  /// Where each value came from, by key (to_key_values' keys): "env default
  /// (acrobot)", "preset paper", "file configs/x.toml", "--set", ... A key
  /// not listed holds the built-in default. Filled by resolve_config,
  /// apply_env_defaults and apply_preset; shown by `--print-config` and a
  /// run's config.toml. Informational: not part of to_key_values(), so
  /// never compared.
  std::map<std::string, std::string> origins;

  /// Throws ConfigError naming the first invalid field.
  void validate() const;

  /// Every field as (dotted key, value text) in a fixed order, numbers in
  /// their shortest exact form: the resolved configuration of a run, and what
  /// a checkpoint compares to refuse a resume under another configuration.
  std::vector<std::pair<std::string, std::string>> to_key_values() const;
  /// to_key_values() without the keys that are not part of a run's identity
  /// (Note [run identity]): log.format, log.update_every, log.selfplay_every
  /// and checkpoint.keep change what is written about a run, not the run;
  /// an experiment file that changes them resumes its folder.
  std::vector<std::pair<std::string, std::string>> identity_key_values() const;
  /// Whether `key` is one of those (see identity_key_values()).
  static bool is_identity_key(const std::string& key);
  /// Sets the field `key` (as printed by to_key_values) from text; ConfigError
  /// naming the key for an unknown key or a value that does not parse.
  /// `preset` applies that preset's values now (apply_preset); to put a
  /// preset under explicit keys whatever their order, use resolve_config.
  void set(const std::string& key, const std::string& value);
  /// Every key, in to_key_values order.
  static std::vector<std::string> keys();
  /// The kind of value `key` takes; ConfigError for an unknown key.
  static FieldKind field_kind(const std::string& key);

  /// Whether this run plays self-play episodes at all.
  bool selfplay_enabled() const { return setting != Setting::NoSelfPlay; }
  /// The memory kind actually in use (None unless setting == Memory).
  MemoryKind effective_memory() const { return setting == Setting::Memory ? memory : MemoryKind::None; }
};

/// The values of the keys whose right value depends on the environment
/// (Note [environment defaults] in selfplay/config.cpp).
struct EnvDefaults {
  int target_max_steps = 50;
  int batch_size = 256;
  int features = 50;
  int t_max = 80;
  double success_threshold = 0.1;
  int target_ratio = 4;
  /// Where the values come from, for documentation ("the paper's Table 1").
  std::string why;
};

/// The keys EnvDefaults covers, in to_key_values order.
const std::vector<std::string>& env_default_keys();

/// The defaults of a built-in environment (`mazebase-*`, acrobot, cartpole,
/// mountaincar); an environment without an entry (one registered by a
/// user) gets the built-in defaults of Config, MazeBase's.
EnvDefaults env_defaults(const std::string& env);

/// The environments that have their own defaults, sorted.
std::vector<std::string> env_default_names();

/// Sets the environment defaults of config.env on `config`, recording
/// "env default (<env>)" as each key's origin.
void apply_env_defaults(Config& config);

/// Sets the values of `preset` (docs/selfplay.md, Presets) on `config`, and config.preset,
/// recording "preset <name>" as the origin of each key it sets. A preset
/// sets only the keys it is about, the same keys for every preset, so
/// applying one replaces another:
///   paper           loss.return_normalization = "none",
///                   loss.actor_gamma_weight = false, loss.gamma = 0.99,
///                   loss.critic_lambda = 0.1,
///                   target.reward_alignment = "aligned",
///                   selfplay.dummy_terminal_step = false,
///                   network.activation = "relu",
///                   network.duplicate_grid = false, memory.kind = "lstm",
///                   memory.k = 10, network.zero_goal_half = true,
///                   memory.write_after_update = false (the defaults of
///                   Config);
///   reference-code  loss.return_normalization = "episode",
///                   loss.actor_gamma_weight = true, loss.gamma = 0.1,
///                   loss.critic_lambda = 0.1,
///                   target.reward_alignment = "reference",
///                   selfplay.dummy_terminal_step = true,
///                   memory.kind = "last-k", memory.k = 10,
///                   network.zero_goal_half = false,
///                   memory.write_after_update = true, and by `env`:
///                   MazeBase (mazebase-*) network.activation = "relu-tanh",
///                   network.duplicate_grid = true; acrobot
///                   network.features = 128; otherwise the paper's relu
///                   and no duplicate grid.
/// Both also set network.features: the environment's default width
/// (env_defaults, origin "env default (<env>)") except where a preset has
/// its own (reference-code on acrobot, origin the preset).
/// It reads config.env, so set the environment first (resolve_config does).
void apply_preset(Config& config, Preset preset);

/// The configuration that `assignments` (key, value text as Config::set
/// takes them) describe, lowest first:
///   1. the built-in defaults of Config;
///   2. the environment defaults of the environment named by the last `env`
///      assignment (apply_env_defaults);
///   3. the preset named by the last `preset` assignment (paper when none;
///      apply_preset), which sets only the keys it is about;
///   4. every other assignment, in order.
/// So an explicit key always overrides the preset, and a preset the
/// environment's default, wherever they are written. `sources`, when not
/// empty, holds one origin label per assignment ("file x.toml", "--set")
/// for Config::origins; otherwise explicit keys are labelled "explicit".
/// ConfigError naming the key for an unknown key or a bad value; the result
/// is not validated.
Config resolve_config(const std::vector<std::pair<std::string, std::string>>& assignments,
                      const std::vector<std::string>& sources = {});

}  // namespace selfplay
