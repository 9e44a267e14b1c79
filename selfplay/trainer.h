#pragma once
/// selfplay::Trainer: memory-augmented asymmetric self-play (docs/selfplay.md, The algorithm).
///
///   selfplay::Config config;             // defaults: the paper preset
///   config.env = "mazebase-lightkey";
///   selfplay::Trainer trainer(config);
///   selfplay::JsonlWriter log(std::cout);
///   trainer.run(log);                    // until config.target_episodes
///
/// A seed fixes everything: weights, environment starts, sampling. The run
/// advances one *batch* at a time (a batch of episodes followed by the
/// updates it feeds); between batches every buffer is empty, which is where
/// checkpoints are taken, so a resumed run continues exactly as the
/// uninterrupted one would.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "envs/env.h"
#include "nn/checkpoint.h"
#include "nn/optim/optimizer.h"
#include "selfplay/agent.h"
#include "selfplay/buffer.h"
#include "selfplay/config.h"
#include "selfplay/memory.h"
#include "selfplay/records.h"
#include "selfplay/reservoir.h"
#include "selfplay/window.h"

namespace selfplay {

/// Progress counters of a run.
struct Progress {
  std::int64_t target_episodes = 0;
  std::int64_t selfplay_episodes = 0;
  std::int64_t env_steps = 0;  ///< every environment step, self-play included
  std::int64_t target_steps = 0;
  std::int64_t alice_updates = 0;
  std::int64_t bob_updates = 0;
  std::int64_t batches = 0;  ///< batches completed
  int phase = 0;             ///< alternate: 0 = self-play batch next, 1..n = target batch
};

/// A rough upper bound of the bytes a Trainer of `config` holds at its peak
/// (docs/reliability.md, "Resource limits"): both agents' parameters with
/// their gradients and optimizer moments, one batch of episodes at the
/// longest (batch_size x the step cap) with its update-time activations,
/// the memory, and the exploration reservoir. Builds the two environments to
/// learn their sizes, nothing else; callers compare it with the memory the
/// machine has before a Trainer allocates any of it. ConfigError for a
/// config a Trainer would refuse.
double estimate_peak_bytes(const Config& config);

class Trainer {
 public:
  /// Validates the config, builds both environments (with their own step
  /// caps off: the trainer enforces t_max and target_max_steps), both agents,
  /// Alice's memory and both optimizers, all from `config.seed`.
  explicit Trainer(const Config& config);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// Runs batches until `config.target_episodes` target episodes are done,
  /// or `after_batch` returns false. Every record goes to `observer`.
  /// NonFiniteError stops the run at the offending update, naming the agent,
  /// the update and the quantity (loss, gradient norm or a parameter); the
  /// trainer is then unusable, resume from the last checkpoint.
  void run(Observer& observer, const std::function<bool(Trainer&)>& after_batch = {});
  /// Runs exactly one batch (no-op when finished). Returns false when finished.
  bool run_batch(Observer& observer);
  /// True once `config.target_episodes` target episodes are done, or the
  /// environment-step budget (`config.env_step_budget`, when not 0) is spent.
  bool finished() const {
    return progress_.target_episodes >= config_.target_episodes ||
           (config_.env_step_budget > 0 && progress_.env_steps >= config_.env_step_budget);
  }

  const Config& config() const { return config_; }
  const Progress& progress() const { return progress_; }
  const Reservoir& reservoir() const { return reservoir_; }
  Agent<float>& alice() { return *alice_; }
  Agent<float>& bob() { return *bob_; }
  EpisodicMemory<float>& memory() { return *memory_; }

  /// Writes a checkpoint (both agents, both optimizers, memory, every RNG
  /// stream, counters, the reservoir and the config) atomically to `path`.
  /// `extra` counters (e.g. the command line's log offset) are stored too.
  /// `extra` and `blobs` are the caller's own counters and byte strings
  /// (the run folder's log offset and pending text), stored beside the
  /// trainer's state as blobs "extra" and "run.<name>".
  void save_checkpoint(const std::filesystem::path& path, const std::map<std::string, std::int64_t>& extra = {},
                       const std::map<std::string, std::string>& blobs = {}) const;
  /// Restores a checkpoint written by a trainer with the same config;
  /// nn::CheckpointError (or selfplay::Error for a config mismatch) naming
  /// the file otherwise.
  /// Returns the `extra` counters saved with it.
  std::map<std::string, std::int64_t> load_checkpoint(const std::filesystem::path& path);
  /// The same from a checkpoint already loaded (and verified).
  std::map<std::string, std::int64_t> load_checkpoint(const nn::Checkpoint& ck);

 private:
  // The constructor's steps.
  void set_success_test(const envs::EnvInfo& info);
  void build_agents(const envs::EnvInfo& info);
  void allocate_rollout_state(const envs::EnvInfo& info);
  void selfplay_episode(Observer& observer);
  // selfplay_episode's steps. A turn: the steps an agent took, and whether
  // it ended by choice (Alice's STOP) or success (Bob reached his target).
  struct Turn {
    int steps = 0;
    bool done = false;
  };
  bool bob_reached(const envs::Observation& a, const envs::Observation& b) const;
  Turn alice_turn(envs::Env& env, const float* summary);
  Turn bob_turn(envs::Env& env, const envs::Observation& target, int tA);
  void reward_selfplay_episode(int tB, double rA, double rB, const float* summary);
  void remember_selfplay_episode(const float* summary);
  void target_episode(Observer& observer);
  void update_alice(Observer& observer);
  void update_bob(Observer& observer);
  bool window_mode() const { return config_.memory_grad == MemoryGrad::Window && memory_->enabled(); }
  void window_begin_batch();
  void window_before_episode();
  void window_after_episode();
  void flush_pending_write();
  // load_checkpoint's steps.
  void restore_networks(const nn::Checkpoint& ck);
  void restore_rng_streams(const nn::Checkpoint& ck);
  void apply_update(const char* agent, const StepBuffer& steps, const Agent<float>::Output& out,
                    const std::vector<std::pair<std::string, autograd::Tensor>>& params,
                    nn::optim::Optimizer<float>& optimizer, const OptimConfig& oc, std::int64_t update,
                    Observer& observer, int divisor);

  Config config_;
  Progress progress_;
  std::unique_ptr<envs::Env> sp_env_, target_env_;
  std::unique_ptr<Agent<float>> alice_, bob_;
  std::unique_ptr<EpisodicMemory<float>> memory_;
  std::unique_ptr<nn::optim::Optimizer<float>> alice_opt_, bob_opt_;
  std::vector<std::pair<std::string, autograd::Tensor>> alice_params_;

  // Random streams, each derived from config.seed.
  envs::Rng sp_env_rng_, target_env_rng_;
  std::mt19937_64 alice_rng_, bob_rng_, schedule_rng_;
  Reservoir reservoir_;

  // Rollout state, sized once.
  envs::Observation obs_, s0_, sT_, target_obs_;
  StepBuffer alice_buf_, bob_buf_;
  StepBuffer encode_buf_;               // [s0 ; sT] of the batch's episodes (bptt)
  std::vector<float> alice_summaries_;  // per Alice step: the memory summary used
  EpisodicMemory<float>::State memory_at_batch_start_;
  // memory.grad = window (Note [the learned memory], memory.cpp): the raw
  // (s0, sT) of Alice's last W self-play episodes, a ring; their encodings
  // under the current weights (a ring of [W x F] in the same slots, valid
  // while window_enc_fresh_); the window's encodings oldest first; the
  // summary Alice reads; how many tuples preceded the batch's first
  // self-play episode.
  TupleWindow window_;
  std::vector<float> window_enc_, window_linear_, window_summary_;
  // lstm: each slot's input gates [W x 4F] under the current weights (valid
  // with its encoding), and the window's rows of them, oldest first (Note
  // [the window's input gates], memory.cpp).
  std::vector<float> window_gates_;
  std::vector<const float*> window_gate_rows_;
  bool window_enc_fresh_ = false;
  int window_preceding_ = 0;
  // memory.write_after_update: the last self-play episode's (s0, sT), not
  // yet written (flushed before the next self-play episode or after
  // Alice's update, whichever comes first).
  envs::Observation pending_s0_, pending_sT_;
  bool write_pending_ = false;
  std::vector<float> encoding_;
  int episodes_in_batch_ = 0;
  // The target environment's last reward (B2, reference alignment): MazeBase
  // does not clear it at reset, so it is credited to the next episode's
  // first action; checkpointed with that alignment.
  bool target_env_stale_reward_ = false;
  double target_last_reward_ = 0.0;
  // The observation entries Bob's success distance covers; empty: all
  // (selfplay.success_test).
  std::vector<int> success_dims_;
  // selfplay.success_test = normalized: each entry's range (high - low);
  // empty otherwise.
  std::vector<double> success_range_;
};

/// The Euclidean distance between two dense observations over the entries
/// `dims` only (selfplay.success_test = positions).
double position_distance(const envs::Observation& a, const envs::Observation& b, const std::vector<int>& dims);

/// The Euclidean distance between two dense observations with entry i's
/// difference divided by `range[i]` (selfplay.success_test = normalized:
/// the ranges are EnvInfo::obs_high_per_dim - obs_low_per_dim). Throws
/// Error unless both are dense with range.size() values.
double normalized_distance(const envs::Observation& a, const envs::Observation& b, const std::vector<double>& range);

}  // namespace selfplay
