#pragma once
/// A generic conformance check for environments (after OpenSpiel's
/// RandomSimTest): it plays random episodes and checks the contract of
/// envs::Env that every environment must keep, whatever its rules.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace envs {

/// How much the conformance check plays. Chained setters:
/// `ConformanceOptions().episodes(5).seed(7)`.
class ConformanceOptions {
 public:
  /// Random episodes played by the main check (default 8).
  ConformanceOptions& episodes(int v) {
    episodes_ = v;
    return *this;
  }
  int episodes() const { return episodes_; }
  /// Steps after which an episode is abandoned if it has not ended (default
  /// 600; environments with a smaller step cap end first).
  ConformanceOptions& max_steps_per_episode(int v) {
    max_steps_per_episode_ = v;
    return *this;
  }
  int max_steps_per_episode() const { return max_steps_per_episode_; }
  /// Snapshot/restore round trips per episode, at random steps (default 3).
  ConformanceOptions& snapshots_per_episode(int v) {
    snapshots_per_episode_ = v;
    return *this;
  }
  int snapshots_per_episode() const { return snapshots_per_episode_; }
  /// Steps replayed after each restore (default 25).
  ConformanceOptions& replay_steps(int v) {
    replay_steps_ = v;
    return *this;
  }
  int replay_steps() const { return replay_steps_; }
  /// Seed of the environment and action generators (default 20180).
  ConformanceOptions& seed(std::uint64_t v) {
    seed_ = v;
    return *this;
  }
  std::uint64_t seed() const { return seed_; }
  /// Failures recorded before the check stops looking (default 20).
  ConformanceOptions& max_failures(int v) {
    max_failures_ = v;
    return *this;
  }
  int max_failures() const { return max_failures_; }

 private:
  int episodes_ = 8;
  int max_steps_per_episode_ = 600;
  int snapshots_per_episode_ = 3;
  int replay_steps_ = 25;
  std::uint64_t seed_ = 20180;
  int max_failures_ = 20;
};

/// What the conformance check found.
struct ConformanceReport {
  std::string env;      ///< the name checked
  int episodes = 0;     ///< episodes played (main check and determinism check)
  long long steps = 0;  ///< steps taken, replays included
  /// One line per failed property, naming the episode and step where known.
  std::vector<std::string> failures;
  bool ok() const { return failures.empty(); }
  /// The failures joined by newlines ("" when ok).
  std::string summary() const;
};

/// Checks the registered environment `name` built with `options`:
/// - EnvInfo sanity (name, actions and their names, observation kind/size,
///   sparse nnz bound, obs_low <= obs_high; per-entry bounds, if any, dense
///   only, obs_dim of each, low <= high, inside [obs_low, obs_high]) and
///   make_observation() matching it;
/// - every observation: the right kind and size; dense values finite and
///   within each entry's bounds (obs_low_per_dim / obs_high_per_dim, or
///   [obs_low, obs_high] when there are none); sparse indices strictly increasing, inside
///   [0, obs_dim), at most max_obs_nnz of them;
/// - done() equal to StepResult::done() after each step, and false after
///   reset in at least one episode (an episode may be over at reset);
///   truncated exactly when info().max_steps (if non-zero) is reached; rewards finite;
/// - snapshot/restore round trips: restoring gives back the observation,
///   rendering and done(), and replaying the same actions gives the same
///   observations, rewards and flags (also when restored into a second instance);
///   restoring an empty snapshot throws Error;
/// - the same seed gives the same episodes on two instances;
/// - actions -1 and num_actions throw InvalidAction whose message names the
///   action, and leave the state unchanged;
/// - render() is non-empty.
/// Errors thrown by the environment are caught and reported as failures;
/// only an unknown `name` or bad `options` throw (from envs::make).
ConformanceReport check_conformance(const std::string& name, const EnvOptions& options = {},
                                    const ConformanceOptions& conformance = {});

/// The same check on environments built by `factory` (called several times;
/// each call must give a fresh instance of the same environment). `name` is
/// what info().name must be and what the report is labelled with.
/// (A separate name, so that `check_conformance(name, {})` is not ambiguous.)
ConformanceReport check_conformance_of(const std::string& name, const std::function<std::unique_ptr<Env>()>& factory,
                                       const ConformanceOptions& conformance = {});

}  // namespace envs
