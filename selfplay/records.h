#pragma once
/// What a training run reports (docs/selfplay.md, What is logged), and the observer that receives it.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <iosfwd>
#include <string>

namespace selfplay {

/// One finished target-task episode (Bob on the environment's own reward).
struct TargetRecord {
  std::int64_t episode = 0;    ///< 1-based index among target episodes (the curves' x-axis)
  double reward = 0.0;         ///< sum of the environment rewards, final one included
  int steps = 0;               ///< actions taken
  bool solved = false;         ///< the environment reported a terminal (goal) state
  std::int64_t env_steps = 0;  ///< all environment steps so far, self-play included
};

/// One finished self-play episode.
struct SelfPlayRecord {
  std::int64_t episode = 0;  ///< 1-based index among self-play episodes
  int tA = 0;                ///< Alice's actions, STOP included
  int tB = 0;                ///< Bob's actions
  double rA = 0.0;
  double rB = 0.0;
  bool success = false;        ///< Bob reached the target
  bool alice_stopped = false;  ///< Alice chose STOP (rather than running out of steps)
  std::int64_t env_steps = 0;
};

/// One optimizer step of one agent.
struct UpdateRecord {
  std::string agent;                 ///< "alice" or "bob"
  std::int64_t update = 0;           ///< 1-based count of this agent's updates
  std::int64_t target_episodes = 0;  ///< target episodes finished when the update ran
  int episodes = 0;                  ///< episodes in the batch
  int steps = 0;                     ///< agent steps in the batch
  double loss = 0.0;                 ///< the total that was backpropagated
  double actor_loss = 0.0;           ///< per batch_size, as backpropagated
  double critic_loss = 0.0;          ///< per batch_size, before the lambda weight
  double entropy = 0.0;              ///< mean policy entropy per step
  double grad_norm = 0.0;            ///< global L2 norm before any clipping
};

/// Receives every record of a run, in order. The default methods ignore it.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_target(const TargetRecord&) {}
  virtual void on_selfplay(const SelfPlayRecord&) {}
  virtual void on_update(const UpdateRecord&) {}
};

/// The JSON Lines encodings, one object per line with a leading `kind` field
/// and a fixed field order, so two runs with the same seed write identical
/// bytes. Numbers use the shortest representation that reads back exactly.
std::string to_json_line(const TargetRecord& r);
std::string to_json_line(const SelfPlayRecord& r);
std::string to_json_line(const UpdateRecord& r);

/// An Observer that writes every record as one JSON line to a stream.
class JsonlWriter : public Observer {
 public:
  explicit JsonlWriter(std::ostream& out) : out_(out) {}
  void on_target(const TargetRecord& r) override;
  void on_selfplay(const SelfPlayRecord& r) override;
  void on_update(const UpdateRecord& r) override;

 private:
  std::ostream& out_;
};

}  // namespace selfplay
