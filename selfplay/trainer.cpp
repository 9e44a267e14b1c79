#include "selfplay/trainer.h"

#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>

#include "autograd/ops.h"
#include "autograd/sparse.h"
#include "envs/registry.h"
#include "nn/checkpoint.h"
#include "nn/init.h"
#include "nn/optim/adam.h"
#include "nn/optim/rmsprop.h"
#include "selfplay/loss.h"
#include "selfplay/state_bytes.h"
#include "selfplay/streams.h"

namespace selfplay {

namespace {

envs::EnvOptions parse_env_options(const std::string& text) {
  envs::EnvOptions o;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw ConfigError("env_options: '" + item + "' is not key=value");
    }
    o.set(item.substr(0, eq), item.substr(eq + 1));
  }
  return o;
}

// The self-play environment takes env_options; the target one those with
// target.env_options over them (a key there replaces the same key).
std::unique_ptr<envs::Env> make_env(const Config& c, bool target) {
  envs::EnvOptions o = parse_env_options(c.env_options);
  if (target) {
    const envs::EnvOptions over = parse_env_options(c.target_env_options);
    for (const auto& [k, v] : over.values()) o.set(k, v);
  }
  // The trainer enforces t_max and target_max_steps itself; the
  // environment's own cap (gym's TimeLimit) would cut self-play short.
  if (!o.has("max_steps")) o.set("max_steps", "0");
  return envs::make(c.env, o);
}

}  // namespace

double estimate_peak_bytes(const Config& config) {
  config.validate();
  const auto env = make_env(config, true);
  const envs::EnvInfo& info = env->info();
  const bool sparse = info.obs_kind == envs::ObsKind::SparseBinary;
  const double dup = config.duplicate_grid ? 2.0 : 1.0;
  const double F = config.features, A = info.num_actions;
  // An agent's first layer sees [s ; g]; Alice's also the memory summary.
  const double D = 2.0 * dup * info.obs_dim + F;
  // Value, gradient, two optimizer moments and the sparse path's transposed
  // copy of the first layer (Agent's w1_t_), in float; the LSTM memory's
  // 4F x 2F gates alike.
  const double params = 2.0 * (D * F + F * (A + 2) + 4.0 * F * 2.0 * F) * 5.0 * 4.0;
  // One step: its stored observation pair, then at update time the input
  // rows and about a dozen F-wide activations and gradients.
  const double obs = sparse ? 2.0 * dup * info.max_obs_nnz * 8.0 : 2.0 * info.obs_dim * 8.0;
  const double per_step = 2.0 * obs + 12.0 * F * 4.0 + 8.0 * A * 4.0 + 64.0;
  const double steps = static_cast<double>(config.batch_size) *
                       std::max<double>(config.target_max_steps, config.selfplay_enabled() ? config.t_max : 0);
  const double pair = sparse ? 2.0 * info.max_obs_nnz * 4.0 : 2.0 * info.obs_dim * 8.0;
  const double reservoir = static_cast<double>(config.reservoir_size) * (pair + 64.0);
  const double memory = static_cast<double>(std::max(config.memory_k, config.memory_window)) * F * 4.0 * 8.0;
  return params + steps * per_step + reservoir + memory;
}

double position_distance(const envs::Observation& a, const envs::Observation& b, const std::vector<int>& dims) {
  double s = 0.0;
  for (const int i : dims) {
    const double d = a.values()[static_cast<std::size_t>(i)] - b.values()[static_cast<std::size_t>(i)];
    s += d * d;
  }
  return std::sqrt(s);
}

double normalized_distance(const envs::Observation& a, const envs::Observation& b, const std::vector<double>& range) {
  if (a.kind() != envs::ObsKind::Dense || b.kind() != envs::ObsKind::Dense || a.values().size() != range.size() ||
      b.values().size() != range.size()) {
    throw Error("normalized_distance: the observations must be dense with " + std::to_string(range.size()) +
                " values, one per range");
  }
  double s = 0.0;
  for (std::size_t i = 0; i < range.size(); ++i) {
    const double d = (a.values()[i] - b.values()[i]) / range[i];
    s += d * d;
  }
  return std::sqrt(s);
}

namespace {

std::unique_ptr<nn::optim::Optimizer<float>> make_optimizer(
    const OptimConfig& oc, std::vector<std::pair<std::string, autograd::Tensor>> params) {
  if (oc.kind == OptimizerKind::Adam) {
    return std::make_unique<nn::optim::Adam>(
        std::move(params),
        nn::optim::AdamOptions().lr(oc.lr).betas(oc.beta1, oc.beta2).eps(oc.eps).weight_decay(oc.weight_decay));
  }
  return std::make_unique<nn::optim::RMSprop>(
      std::move(params),
      nn::optim::RMSpropOptions().lr(oc.lr).alpha(oc.alpha).eps(oc.rms_eps).weight_decay(oc.weight_decay));
}

double grad_norm_and_clip(const std::vector<autograd::Tensor>& params, double max_norm) {
  if (max_norm > 0) return nn::optim::clip_grad_norm_(params, max_norm);
  double s = 0.0;
  for (const auto& p : params) {
    if (p.has_grad()) s += p.grad().template cast<double>().squaredNorm();
  }
  return std::sqrt(s);
}

void check_finite_params(const std::vector<std::pair<std::string, autograd::Tensor>>& params, const char* agent,
                         std::int64_t update) {
  for (const auto& [name, p] : params) {
    if (!p.value().allFinite()) {
      throw NonFiniteError(std::string(agent) + " update " + std::to_string(update) + ": parameter " + name +
                           " is not finite");
    }
  }
}

// The config fields that must agree for a resume (the budgets may grow).
// Keys added after checkpoints were first written (the preset and the
// reference-code switches) are left out while they hold their default, so a
// checkpoint of an earlier msp still resumes under the same configuration.
// A stored fingerprint without the lines of keys that are not part of a
// run's identity (checkpoints written before Note [run identity] held
// log.update_every when it was not 1).
std::string identity_lines(const std::string& fingerprint) {
  std::string out;
  std::size_t begin = 0;
  while (begin < fingerprint.size()) {
    std::size_t end = fingerprint.find('\n', begin);
    if (end == std::string::npos) end = fingerprint.size();
    const std::string line = fingerprint.substr(begin, end - begin);
    const auto eq = line.find('=');
    if (eq == std::string::npos || Config::is_identity_key(line.substr(0, eq))) out += line + "\n";
    begin = end + 1;
  }
  return out;
}

std::string resume_fingerprint(const Config& c) {
  static const std::set<std::string> later{"preset",
                                           "target.reward_alignment",
                                           "network.duplicate_grid",
                                           "selfplay.dummy_terminal_step",
                                           "loss.return_normalization",
                                           "loss.actor_gamma_weight",
                                           "network.zero_goal_half",
                                           "memory.window",
                                           "memory.write_after_update",
                                           "target.env_options",
                                           "selfplay.success_test",
                                           "selfplay.success_at_start",
                                           "schedule.mixed_alice_divisor",
                                           "log.update_every"};
  static const std::map<std::string, std::string> defaults = [] {
    std::map<std::string, std::string> d;
    for (const auto& [k, v] : Config{}.to_key_values()) d[k] = v;
    return d;
  }();
  std::string out;
  for (const auto& [k, v] : c.to_key_values()) {
    if (k == "target_episodes" || k == "env_step_budget" || k == "checkpoint_every") continue;
    // Note [run identity] (config.cpp): how a run is recorded is no part of
    // it; log.update_every was (when not 1) until the identity said so, and
    // load_checkpoint drops it from older fingerprints.
    if (!Config::is_identity_key(k)) continue;
    if (later.count(k) && defaults.at(k) == v) continue;
    out += k + "=" + v + "\n";
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------
// Trainer

Trainer::Trainer(const Config& config)
    : config_(config),
      sp_env_rng_(stream_seed(config.seed, Stream::SelfPlayEnv)),
      target_env_rng_(stream_seed(config.seed, Stream::TargetEnv)),
      alice_rng_(stream_seed(config.seed, Stream::SampleAlice)),
      bob_rng_(stream_seed(config.seed, Stream::SampleBob)),
      schedule_rng_(stream_seed(config.seed, Stream::Schedule)),
      reservoir_(config.reservoir_size, stream_seed(config.seed, Stream::Reservoir)) {
  config_.validate();
  sp_env_ = make_env(config_, false);
  target_env_ = make_env(config_, true);
  const envs::EnvInfo& info = target_env_->info();
  {
    const envs::EnvInfo& sp = sp_env_->info();
    if (sp.obs_kind != info.obs_kind || sp.obs_dim != info.obs_dim || sp.num_actions != info.num_actions) {
      throw ConfigError("target.env_options: '" + config_.target_env_options +
                        "' changes the observation or the actions; the target task must share them with self-play");
    }
  }
  set_success_test(info);
  // Python MazeBase's reset() keeps the last reward (envs/mazebase_lightkey.h).
  target_env_stale_reward_ = config_.env.rfind("mazebase", 0) == 0;

  build_agents(info);
  allocate_rollout_state(info);
}

// selfplay.success_test: the entries Bob's success distance covers, or each entry's range.
void Trainer::set_success_test(const envs::EnvInfo& info) {
  if (config_.success_test == SuccessTest::Positions) {
    if (info.obs_kind != envs::ObsKind::Dense || info.position_dims.empty()) {
      throw ConfigError(
          "selfplay.success_test: positions needs a dense environment that declares its position "
          "entries; " +
          config_.env + " does not");
    }
    success_dims_ = info.position_dims;
  }
  if (config_.success_test == SuccessTest::Normalized) {
    if (info.obs_kind != envs::ObsKind::Dense) {
      throw ConfigError("selfplay.success_test: normalized needs a dense environment; " + config_.env +
                        "'s observations are sparse 0/1 and its success test is exact equality");
    }
    if (info.obs_low_per_dim.size() != static_cast<std::size_t>(info.obs_dim) ||
        info.obs_high_per_dim.size() != static_cast<std::size_t>(info.obs_dim)) {
      throw ConfigError("selfplay.success_test: normalized needs per-entry observation bounds; " + config_.env +
                        " declares none");
    }
    for (int i = 0; i < info.obs_dim; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double range = info.obs_high_per_dim[k] - info.obs_low_per_dim[k];
      if (!std::isfinite(range) || !(range > 0)) {
        throw ConfigError(
            "selfplay.success_test: normalized needs a finite, non-empty range for every "
            "observation entry; " +
            config_.env + "'s entry " + std::to_string(i) + " is unbounded or empty");
      }
      success_range_.push_back(range);
    }
  }
}

// Both agents, Alice's memory and both optimizers, each from its own seed stream.
void Trainer::build_agents(const envs::EnvInfo& info) {
  AgentSpec bob_spec;
  bob_spec.obs_kind = info.obs_kind;
  bob_spec.obs_dim = info.obs_dim;
  bob_spec.num_actions = info.num_actions;
  bob_spec.features = config_.features;
  bob_spec.activation = config_.activation;
  if (config_.duplicate_grid && info.obs_kind != envs::ObsKind::SparseBinary) {
    throw ConfigError("network.duplicate_grid: " + config_.env +
                      " has dense observations; only MazeBase's sparse grid can be duplicated");
  }
  bob_spec.duplicate_obs = config_.duplicate_grid;
  AgentSpec alice_spec = bob_spec;
  bob_spec.goal_input = config_.selfplay_enabled() || config_.zero_goal_half;
  alice_spec.num_actions = info.num_actions + 1;  // STOP, last
  alice_spec.with_memory = config_.effective_memory() != MemoryKind::None;

  std::mt19937_64 init_bob(stream_seed(config_.seed, Stream::InitBob));
  bob_ = std::make_unique<Agent<float>>(bob_spec, init_bob);
  std::mt19937_64 init_alice(stream_seed(config_.seed, Stream::InitAlice));
  alice_ = std::make_unique<Agent<float>>(alice_spec, init_alice);
  std::mt19937_64 init_memory(stream_seed(config_.seed, Stream::InitMemory));
  memory_ = std::make_unique<EpisodicMemory<float>>(config_.effective_memory(), config_.features, config_.memory_k,
                                                    init_memory, config_.memory_window);

  alice_params_ = alice_->named_parameters();
  if (config_.memory_grad != MemoryGrad::Detach && memory_->kind() == MemoryKind::Lstm) {
    for (auto& [n, p] : memory_->named_parameters()) alice_params_.emplace_back("memory." + n, p);
  }
  alice_opt_ = make_optimizer(config_.alice_optim, alice_params_);
  bob_opt_ = make_optimizer(config_.bob_optim, bob_->named_parameters());
}

// The rollout state, sized once so that no episode allocates.
void Trainer::allocate_rollout_state(const envs::EnvInfo& info) {
  obs_ = target_env_->make_observation();
  s0_ = target_env_->make_observation();
  sT_ = target_env_->make_observation();
  target_obs_ = target_env_->make_observation();
  alice_buf_ = StepBuffer(info.obs_kind, info.obs_dim);
  bob_buf_ = StepBuffer(info.obs_kind, info.obs_dim);
  encode_buf_ = StepBuffer(info.obs_kind, info.obs_dim);
  encoding_.assign(static_cast<std::size_t>(config_.features), 0.0f);
  memory_at_batch_start_ = memory_->state();
  if (window_mode()) {
    const int W = memory_->window();
    const auto WF = static_cast<std::size_t>(W) * static_cast<std::size_t>(config_.features);
    window_ = TupleWindow(W, *target_env_);
    window_enc_.assign(WF, 0.0f);
    window_linear_.assign(WF, 0.0f);
    window_summary_.assign(static_cast<std::size_t>(config_.features), 0.0f);
    if (memory_->kind() == MemoryKind::Lstm) {
      window_gates_.assign(WF * 4, 0.0f);
      window_gate_rows_.assign(static_cast<std::size_t>(W), nullptr);
    }
  }
  if (config_.memory_write_after_update) {
    pending_s0_ = target_env_->make_observation();
    pending_sT_ = target_env_->make_observation();
  }
}

// memory.grad = window: the batch's tuple buffer starts with the (up to W)
// tuples before the batch, oldest first.
void Trainer::window_begin_batch() {
  encode_buf_.clear();
  window_preceding_ = window_.count();
  for (int i = 0; i < window_.count(); ++i) {
    const int slot = window_.slot_of(i);
    encode_buf_.add_step(window_.at(slot, 0), &window_.at(slot, 1), 0);
  }
}

// The summary of the coming episode, from the window's tuples encoded with
// the current weights (re-encoded only after the weights changed).
void Trainer::window_before_episode() {
  const int W = memory_->window();
  const auto F = static_cast<std::size_t>(config_.features);
  const bool gates = !window_gates_.empty();
  if (!window_enc_fresh_) {
    for (int slot = 0; slot < W; ++slot) {
      if (slot >= window_.count() && window_.count() < W) continue;  // never written
      alice_->encode(window_.at(slot, 0), window_.at(slot, 1), window_enc_.data() + slot * F);
      if (gates)
        memory_->input_gates(window_enc_.data() + slot * F,
                             window_gates_.data() + static_cast<std::size_t>(slot) * 4 * F);
    }
    window_enc_fresh_ = true;
  }
  if (gates) {
    for (int i = 0; i < window_.count(); ++i) {
      window_gate_rows_[static_cast<std::size_t>(i)] =
          window_gates_.data() + static_cast<std::size_t>(window_.slot_of(i)) * 4 * F;
    }
    memory_->window_summary_from_input_gates(window_gate_rows_.data(), window_.count(), window_summary_.data());
    return;
  }
  for (int i = 0; i < window_.count(); ++i) {
    const int slot = window_.slot_of(i);
    std::copy_n(window_enc_.data() + static_cast<std::size_t>(slot) * F, F,
                window_linear_.data() + static_cast<std::size_t>(i) * F);
  }
  memory_->window_summary(window_linear_.data(), window_.count(), window_summary_.data());
}

void Trainer::window_after_episode() {
  const auto F = static_cast<std::size_t>(config_.features);
  const auto slot = static_cast<std::size_t>(window_.push(s0_, sT_));
  alice_->encode(s0_, sT_, window_enc_.data() + slot * F);
  if (!window_gates_.empty()) memory_->input_gates(window_enc_.data() + slot * F, window_gates_.data() + slot * 4 * F);
  encode_buf_.add_step(s0_, &sT_, 0);
}

void Trainer::flush_pending_write() {
  if (!write_pending_) return;
  alice_->encode(pending_s0_, pending_sT_, encoding_.data());
  memory_->write(encoding_.data());
  write_pending_ = false;
}

Trainer::~Trainer() = default;

void Trainer::run(Observer& observer, const std::function<bool(Trainer&)>& after_batch) {
  while (run_batch(observer)) {
    if (after_batch && !after_batch(*this)) return;
  }
}

bool Trainer::run_batch(Observer& observer) {
  if (finished()) return false;
  const int B = config_.batch_size;
  memory_at_batch_start_ = memory_->state();
  if (window_mode()) window_begin_batch();
  episodes_in_batch_ = 0;
  if (config_.schedule == Schedule::Mixed && config_.selfplay_enabled()) {
    // docs/selfplay.md, Batches and schedule (mixed): each episode is a target episode with probability p;
    // both kinds share one update batch.
    for (int i = 0; i < B && !finished(); ++i) {
      if (nn::init::uniform01(schedule_rng_) < config_.mixed_target_prob) {
        target_episode(observer);
      } else {
        selfplay_episode(observer);
      }
    }
    update_alice(observer);
    update_bob(observer);
  } else if (config_.selfplay_enabled() && progress_.phase == 0) {
    // Only an environment-step budget can end the run inside a self-play batch.
    for (int i = 0; i < B && !finished(); ++i) selfplay_episode(observer);
    update_alice(observer);
    update_bob(observer);
  } else {
    for (int i = 0; i < B && !finished(); ++i) target_episode(observer);
    update_bob(observer);
  }
  if (config_.selfplay_enabled() && config_.schedule == Schedule::Alternate) {
    progress_.phase = (progress_.phase + 1) % (config_.target_ratio + 1);
  }
  ++progress_.batches;
  return !finished();
}

// Bob's success test (selfplay.success_test) between his observation and his target.
bool Trainer::bob_reached(const envs::Observation& a, const envs::Observation& b) const {
  if (a.kind() != envs::ObsKind::Dense) return envs::equal(a, b);
  if (!success_range_.empty()) return normalized_distance(a, b, success_range_) < config_.success_threshold;
  if (success_dims_.empty()) return envs::distance(a, b) < config_.success_threshold;
  return position_distance(a, b, success_dims_) < config_.success_threshold;
}

// Alice: act until STOP or t_max; the environment's reward and termination
// are ignored (an environment that reached a terminal state stays as its
// rules say). Leaves her last observation in sT_.
Trainer::Turn Trainer::alice_turn(envs::Env& env, const float* summary) {
  const int stop = alice_->spec().num_actions - 1;
  Turn turn;
  env.observe(obs_);
  while (turn.steps < config_.t_max) {
    const int a = alice_->act(obs_, &s0_, summary, alice_rng_);
    alice_buf_.add_step(obs_, &s0_, a);
    ++turn.steps;
    if (a == stop) {
      turn.done = true;
      break;
    }
    env.step(a);
    ++progress_.env_steps;
    env.observe(obs_);
  }
  sT_ = obs_;
  return turn;
}

// Bob: from the environment as it is now, towards `target`, within what is
// left of t_max after Alice's tA steps; done = success.
Trainer::Turn Trainer::bob_turn(envs::Env& env, const envs::Observation& target, int tA) {
  Turn turn;
  env.observe(obs_);
  while (true) {
    // Note [success at start]: with selfplay.success_at_start = false the
    // test is skipped on Bob's start state, as the original's rllab envs
    // test only after a Bob step. A failure at tB = 0 (Alice used all of
    // t_max) then has rA = rB = 0 and no Bob step in the buffer, as a
    // tB = 0 success has by default.
    if ((turn.steps > 0 || config_.success_at_start) && bob_reached(obs_, target)) {
      turn.done = true;
      break;
    }
    if (tA + turn.steps >= config_.t_max) break;
    const int a = bob_->act(obs_, &target, nullptr, bob_rng_);
    bob_buf_.add_step(obs_, &target, a);
    ++turn.steps;
    env.step(a);
    ++progress_.env_steps;
    env.observe(obs_);
  }
  return turn;
}

// docs/selfplay.md, One self-play episode: rewards on each agent's last real
// action (or its dummy step).
void Trainer::reward_selfplay_episode(int tB, double rA, double rB, const float* summary) {
  if (config_.dummy_terminal_step) {
    // B3 (docs/reference-code.md, Self-play episode): one more sampled action per agent on
    // (end, end), carrying the terminal reward; Bob gets his even when he
    // took no real action. Nothing steps the environment.
    const int a = alice_->act(sT_, &sT_, summary, alice_rng_);
    alice_buf_.add_step(sT_, &sT_, a);
    const int b = bob_->act(obs_, &obs_, nullptr, bob_rng_);
    bob_buf_.add_step(obs_, &obs_, b);
  }
  alice_buf_.add_reward(rA);  // Alice always acts at least once
  alice_buf_.end_episode();
  if (tB > 0 || config_.dummy_terminal_step) {
    bob_buf_.add_reward(rB);
    bob_buf_.end_episode();
  }
}

// Alice's memory after the episode: the summary she read, and (s0, sT)
// written now, later or into the window, as the config says.
void Trainer::remember_selfplay_episode(const float* summary) {
  alice_summaries_.insert(alice_summaries_.end(), summary, summary + memory_->features());
  if (window_mode()) {
    window_after_episode();
  } else if (config_.memory_write_after_update) {
    // The reference code writes after the episode's update call (see
    // flush_pending_write): same weights, unless this episode ends the batch.
    pending_s0_ = s0_;
    pending_sT_ = sT_;
    write_pending_ = true;
  } else {
    // docs/selfplay.md, Alice's memory: write after the episode, with Alice's feature layer now.
    alice_->encode(s0_, sT_, encoding_.data());
    memory_->write(encoding_.data());
  }
  if (config_.memory_grad == MemoryGrad::Bptt) encode_buf_.add_step(s0_, &sT_, 0);
}

// docs/selfplay.md, One self-play episode.
void Trainer::selfplay_episode(Observer& observer) {
  envs::Env& env = *sp_env_;
  flush_pending_write();
  env.reset(sp_env_rng_);
  env.observe(s0_);
  const envs::Snapshot start = env.snapshot();
  if (window_mode()) window_before_episode();
  const float* summary = !memory_->enabled() ? nullptr : window_mode() ? window_summary_.data() : memory_->summary();

  const Turn alice = alice_turn(env, summary);
  // Bob: repeat restarts from s0 with target sT; reverse continues with target s0.
  const envs::Observation* target;
  if (config_.mode == SelfPlayMode::Repeat) {
    env.restore(start);
    target = &sT_;
  } else {
    target = &s0_;
  }
  const Turn bob = bob_turn(env, *target, alice.steps);
  const int tA = alice.steps, tB = bob.steps;

  const double rA = config_.reward_scale * std::max(0, tB - tA);
  const double rB = tB > 0 ? -config_.reward_scale * tB : 0.0;  // never -0
  reward_selfplay_episode(tB, rA, rB, summary);
  if (memory_->enabled()) remember_selfplay_episode(summary);
  ++progress_.selfplay_episodes;
  reservoir_.offer(progress_.selfplay_episodes, s0_, sT_);

  SelfPlayRecord r;
  r.episode = progress_.selfplay_episodes;
  r.tA = tA;
  r.tB = tB;
  r.rA = rA;
  r.rB = rB;
  r.success = bob.done;
  r.alice_stopped = alice.done;
  r.env_steps = progress_.env_steps;
  observer.on_selfplay(r);
}

// docs/selfplay.md, Networks and Batches and schedule: Bob on the environment's own
// reward, target half zero.
void Trainer::target_episode(Observer& observer) {
  envs::Env& env = *target_env_;
  env.reset(target_env_rng_);
  double total = 0.0;
  int steps = 0;
  bool solved = false;
  // B2 (docs/reference-code.md, What one action records, Target episode): with the reference alignment each
  // action is credited the reward its observation carried, i.e. the previous
  // action's; the first action gets the reward held at reset (MazeBase keeps
  // the previous episode's last one; others 0), the last reward is dropped.
  RewardCredit credit(config_.reward_alignment, target_env_stale_reward_ ? target_last_reward_ : 0.0);
  env.observe(obs_);
  while (steps < config_.target_max_steps && !env.done()) {
    const int a = bob_->act(obs_, nullptr, nullptr, bob_rng_);
    bob_buf_.add_step(obs_, nullptr, a);
    const envs::StepResult res = env.step(a);
    bob_buf_.add_reward(credit.next(res.reward));
    target_last_reward_ = res.reward;
    total += res.reward;
    ++steps;
    ++progress_.env_steps;
    ++progress_.target_steps;
    env.observe(obs_);
    if (res.terminal) solved = true;
    if (res.done()) break;
  }
  bob_buf_.end_episode();
  ++progress_.target_episodes;

  TargetRecord r;
  r.episode = progress_.target_episodes;
  r.reward = total;
  r.steps = steps;
  r.solved = solved;
  r.env_steps = progress_.env_steps;
  observer.on_target(r);
}

// docs/selfplay.md, Returns and losses: the loss of one agent's batch, one backward, optional clipping,
// one optimizer step, and its record. Non-finite values stop the run.
void Trainer::apply_update(const char* agent, const StepBuffer& steps, const Agent<float>::Output& out,
                           const std::vector<std::pair<std::string, autograd::Tensor>>& params,
                           nn::optim::Optimizer<float>& optimizer, const OptimConfig& oc, std::int64_t update,
                           Observer& observer, int divisor) {
  const LossTerms<float> loss = update_loss(config_, steps, out.logits, out.values, divisor);
  const std::string where = std::string(agent) + " update " + std::to_string(update);
  if (!std::isfinite(loss.total.item())) throw NonFiniteError(where + ": the loss is not finite");
  optimizer.zero_grad();
  loss.total.backward();
  std::vector<autograd::Tensor> tensors;
  tensors.reserve(params.size());
  for (const auto& [n, p] : params) tensors.push_back(p);
  const double norm = grad_norm_and_clip(tensors, oc.clip_grad_norm);
  if (!std::isfinite(norm)) throw NonFiniteError(where + ": the gradient norm is not finite");
  optimizer.step();
  check_finite_params(params, agent, update);

  UpdateRecord r;
  r.agent = agent;
  r.update = update;
  r.target_episodes = progress_.target_episodes;
  r.episodes = steps.episodes();
  r.steps = steps.steps();
  r.loss = loss.total.item();
  r.actor_loss = loss.actor;
  r.critic_loss = loss.critic;
  r.entropy = loss.entropy;
  r.grad_norm = norm;
  observer.on_update(r);
}

void Trainer::update_alice(Observer& observer) {
  if (alice_buf_.steps() == 0) {
    alice_buf_.clear();
    encode_buf_.clear();
    alice_summaries_.clear();
    flush_pending_write();
    return;
  }
  const std::int64_t update = progress_.alice_updates + 1;
  autograd::Tensor memory_rows;
  if (memory_->enabled()) {
    const int F = memory_->features();
    const int E = alice_buf_.episodes();
    const auto& starts = alice_buf_.episode_start();
    if (config_.memory_grad == MemoryGrad::Detach) {
      autograd::Matrix<float> m(alice_buf_.steps(), F);
      for (int e = 0; e < E; ++e) {
        for (int t = starts[e]; t < starts[e + 1]; ++t) {
          for (int f = 0; f < F; ++f) m(t, f) = alice_summaries_[static_cast<std::size_t>(e) * F + f];
        }
      }
      memory_rows = autograd::Tensor::constant(std::move(m));
    } else if (config_.memory_grad == MemoryGrad::Window) {
      // Note [the learned memory]: every tuple the batch's summaries read,
      // encoded on the tape with the current weights, then the window
      // summaries of the batch's E episodes, spread over their steps.
      const autograd::Tensor enc = alice_->encodings_batch(encode_buf_);
      const autograd::Tensor per_episode = memory_->window_summaries(enc, window_preceding_, E);
      autograd::SparseMatrix<float> select(alice_buf_.steps(), E);
      select.reserve(Eigen::VectorXi::Constant(alice_buf_.steps(), 1));
      for (int e = 0; e < E; ++e) {
        for (int t = starts[e]; t < starts[e + 1]; ++t) select.insert(t, e) = 1.0f;
      }
      select.makeCompressed();
      memory_rows = autograd::sparse_matmul(select, per_episode);
    } else {
      // docs/selfplay.md, Alice's memory (bptt): recompute the batch's encodings and summaries on the
      // tape from the state at the start of the batch, then spread each
      // episode's summary over its steps with a 0/1 selection matrix.
      const autograd::Tensor enc = alice_->encodings_batch(encode_buf_);
      const autograd::Tensor per_episode = memory_->batch_summaries(memory_at_batch_start_, enc);
      autograd::SparseMatrix<float> select(alice_buf_.steps(), E);
      select.reserve(Eigen::VectorXi::Constant(alice_buf_.steps(), 1));
      for (int e = 0; e < E; ++e) {
        for (int t = starts[e]; t < starts[e + 1]; ++t) select.insert(t, e) = 1.0f;
      }
      select.makeCompressed();
      memory_rows = autograd::sparse_matmul(select, per_episode);
    }
  }
  const auto out = alice_->forward_batch(alice_buf_, memory_rows);
  // Note [mixed alice divisor]: in the mixed schedule only the self-play
  // share of a batch is Alice's; divided by batch_size (the default, as the
  // original asymmetric self-play's one gradient batch) her step is scaled
  // by that share, e.g. 0.9 at a target-episode probability of 0.1.
  // `selfplay-episodes` divides by her own episodes instead. The alternate
  // schedule's self-play batches hold batch_size episodes of hers: equal.
  const int divisor =
      config_.schedule == Schedule::Mixed && config_.mixed_alice_divisor == AliceDivisor::SelfplayEpisodes
          ? alice_buf_.episodes()
          : config_.batch_size;
  apply_update("alice", alice_buf_, out, alice_params_, *alice_opt_, config_.alice_optim, update, observer, divisor);
  alice_->refresh();
  memory_->refresh();
  window_enc_fresh_ = false;
  flush_pending_write();
  progress_.alice_updates = update;
  alice_buf_.clear();
  encode_buf_.clear();
  alice_summaries_.clear();
}

void Trainer::update_bob(Observer& observer) {
  if (bob_buf_.steps() == 0) {
    bob_buf_.clear();
    return;
  }
  const std::int64_t update = progress_.bob_updates + 1;
  const auto out = bob_->forward_batch(bob_buf_, autograd::Tensor());
  apply_update("bob", bob_buf_, out, bob_->named_parameters(), *bob_opt_, config_.bob_optim, update, observer,
               config_.batch_size);
  bob_->refresh();
  progress_.bob_updates = update;
  bob_buf_.clear();
}

// ---------------------------------------------------------------------------
// Checkpoints

namespace {

std::string extra_counters_bytes(const std::map<std::string, std::int64_t>& extra) {
  ByteWriter w;
  w.put<std::uint64_t>(extra.size());
  for (const auto& [k, v] : extra) {
    w.put_span(k.data(), k.size());
    w.put<std::int64_t>(v);
  }
  return w.take();
}

void add_progress(nn::Checkpoint& ck, const Progress& progress) {
  ck.set_counter("target_episodes", progress.target_episodes);
  ck.set_counter("selfplay_episodes", progress.selfplay_episodes);
  ck.set_counter("env_steps", progress.env_steps);
  ck.set_counter("target_steps", progress.target_steps);
  ck.set_counter("alice_updates", progress.alice_updates);
  ck.set_counter("bob_updates", progress.bob_updates);
  ck.set_counter("batches", progress.batches);
  ck.set_counter("phase", progress.phase);
}

}  // namespace

// Note [checkpoint contents]
// A checkpoint is taken between batches, when every rollout buffer is empty,
// so the run's whole state is: both agents and optimizers, the memory (its
// LSTM weights and its state), every random stream, the progress counters,
// and the reservoir. The config is stored as text and compared on load.
//
// Note [component state]
// Each component that owns state saves and restores it itself, as LibTorch's
// modules and optimizers do: the memory (EpisodicMemory::save_state), the
// window's tuples (TupleWindow), the reservoir (Reservoir), the random
// streams (save_rng_state, selfplay/state_bytes.h, for the two generator
// types). The trainer only names the sections and composes them; a
// component's load refuses a truncated or garbled section with an Error
// naming it. The section bytes are those the trainer packed by hand before
// (checkpoints of earlier builds resume unchanged).
void Trainer::save_checkpoint(const std::filesystem::path& path, const std::map<std::string, std::int64_t>& extra,
                              const std::map<std::string, std::string>& blobs) const {
  nn::Checkpoint ck;
  for (const auto& [name, bytes] : blobs) ck.set_blob("run." + name, bytes);
  ck.set_blob("extra", extra_counters_bytes(extra));
  // Note [what a checkpoint leaves out]: without self-play Alice and the
  // memory never act or learn, so they hold what the seed made; a resume
  // makes them again (a checkpoint that has them, an older one, still loads).
  const bool alice_learns = config_.selfplay_enabled();
  if (alice_learns) ck.add_module("alice", *alice_);
  ck.add_module("bob", *bob_);
  if (alice_learns && memory_->kind() == MemoryKind::Lstm) ck.add_module("memory", *memory_);
  if (alice_learns) ck.add_optimizer("alice", *alice_opt_);
  ck.add_optimizer("bob", *bob_opt_);
  add_progress(ck, progress_);
  ck.set_blob("rng.selfplay_env", save_rng_state(sp_env_rng_));
  ck.set_blob("rng.target_env", save_rng_state(target_env_rng_));
  ck.set_blob("rng.alice", save_rng_state(alice_rng_));
  ck.set_blob("rng.bob", save_rng_state(bob_rng_));
  ck.set_blob("rng.schedule", save_rng_state(schedule_rng_));
  ck.set_blob("rng.reservoir", save_rng_state(reservoir_.rng()));
  if (config_.reward_alignment == RewardAlignment::Reference) {
    ByteWriter w;
    w.put<double>(target_last_reward_);
    ck.set_blob("target.last_reward", w.take());
  }
  ck.set_blob("memory.state", memory_->save_state());
  if (window_mode()) ck.set_blob("memory.window", window_.save_state());
  ck.set_blob("reservoir", reservoir_.save_state());
  ck.set_meta("config", resume_fingerprint(config_));
  ck.save(path.string());
}

std::map<std::string, std::int64_t> Trainer::load_checkpoint(const std::filesystem::path& path) {
  return load_checkpoint(nn::Checkpoint::load(path.string()));
}

namespace {

// The caller's counters saved beside the trainer's state (blob "extra").
std::map<std::string, std::int64_t> read_extra_counters(const std::string& bytes) {
  std::map<std::string, std::int64_t> extra;
  ByteReader r(bytes, "extra");
  const std::uint64_t n = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    std::vector<char> key;
    r.get_vector(key);
    extra[std::string(key.begin(), key.end())] = r.get<std::int64_t>();
  }
  r.finish();
  return extra;
}

Progress read_progress(const nn::Checkpoint& ck, int target_ratio) {
  Progress p;
  p.target_episodes = ck.counter("target_episodes");
  p.selfplay_episodes = ck.counter("selfplay_episodes");
  p.env_steps = ck.counter("env_steps");
  p.target_steps = ck.counter("target_steps");
  p.alice_updates = ck.counter("alice_updates");
  p.bob_updates = ck.counter("bob_updates");
  p.batches = ck.counter("batches");
  p.phase = static_cast<int>(ck.counter("phase"));
  if (p.phase < 0 || p.phase > target_ratio) throw Error("checkpoint " + ck.source() + ": phase out of range");
  return p;
}

}  // namespace

// Note [what a checkpoint leaves out] (save_checkpoint).
void Trainer::restore_networks(const nn::Checkpoint& ck) {
  const bool alice_learns = config_.selfplay_enabled();
  if (alice_learns || ck.has_module("alice")) ck.restore_module("alice", *alice_);
  ck.restore_module("bob", *bob_);
  if (memory_->kind() == MemoryKind::Lstm && (alice_learns || ck.has_module("memory"))) {
    ck.restore_module("memory", *memory_);
  }
  if (alice_learns || ck.has_optimizer("alice")) ck.restore_optimizer("alice", *alice_opt_);
  ck.restore_optimizer("bob", *bob_opt_);
}

void Trainer::restore_rng_streams(const nn::Checkpoint& ck) {
  load_rng_state(sp_env_rng_, ck.blob("rng.selfplay_env"), "rng.selfplay_env");
  load_rng_state(target_env_rng_, ck.blob("rng.target_env"), "rng.target_env");
  load_rng_state(alice_rng_, ck.blob("rng.alice"), "alice");
  load_rng_state(bob_rng_, ck.blob("rng.bob"), "bob");
  load_rng_state(schedule_rng_, ck.blob("rng.schedule"), "schedule");
  load_rng_state(reservoir_.rng(), ck.blob("rng.reservoir"), "reservoir");
}

std::map<std::string, std::int64_t> Trainer::load_checkpoint(const nn::Checkpoint& ck) {
  std::map<std::string, std::int64_t> extra = read_extra_counters(ck.blob("extra"));
  if (identity_lines(ck.meta("config")) != resume_fingerprint(config_)) {
    throw Error("checkpoint " + ck.source() +
                " was written by a run with a different configuration; resume it with the configuration it "
                "was written with");
  }
  restore_networks(ck);
  const Progress p = read_progress(ck, config_.target_ratio);
  restore_rng_streams(ck);
  double last_reward = 0.0;
  if (config_.reward_alignment == RewardAlignment::Reference) {
    ByteReader r(ck.blob("target.last_reward"), "target.last_reward");
    last_reward = r.get<double>();
    r.finish();
  }
  memory_->load_state(ck.blob("memory.state"), "memory.state");
  if (window_mode()) {
    window_.load_state(ck.blob("memory.window"), "memory.window");
    window_enc_fresh_ = false;
  }
  reservoir_.load_state(ck.blob("reservoir"), "reservoir");
  progress_ = p;
  target_last_reward_ = last_reward;
  alice_->refresh();
  bob_->refresh();
  memory_->refresh();
  alice_buf_.clear();
  bob_buf_.clear();
  encode_buf_.clear();
  alice_summaries_.clear();
  return extra;
}

}  // namespace selfplay
