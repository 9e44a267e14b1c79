#pragma once
/// selfplay::TupleWindow: memory.grad = window's ring of the raw (s0, sT)
/// observations of Alice's last W self-play episodes (Note [the learned
/// memory], memory.cpp). The trainer keeps their encodings beside it; the
/// tuples are the window's state, saved and restored here.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <string>
#include <vector>

#include "envs/env.h"

namespace selfplay {

class TupleWindow {
 public:
  /// An empty window of capacity 0 (memory.grad is not window).
  TupleWindow() = default;
  /// An empty ring of `capacity` tuples, its 2 x capacity observations made
  /// by `env` once (no allocation after). Error if capacity is below 1.
  TupleWindow(int capacity, const envs::Env& env);

  int capacity() const { return capacity_; }
  /// Tuples held, at most capacity().
  int count() const { return count_; }
  /// The ring slot the next push() writes.
  int head() const { return head_; }
  /// The ring slot of the i-th oldest tuple (0 <= i < count()).
  int slot_of(int i) const { return (head_ - count_ + i + capacity_) % capacity_; }
  /// Observation j (0: s0, 1: sT) of the tuple in ring slot `slot`.
  const envs::Observation& at(int slot, int j) const { return tuples_[index(slot, j)]; }

  /// Copies (s0, sT) into the head's slot, overwriting the oldest tuple when
  /// full; returns the slot written.
  int push(const envs::Observation& s0, const envs::Observation& sT);

  /// The tuples, oldest first, as checkpoint section bytes
  /// (selfplay/state_bytes.h): the count, then each observation's values
  /// (dense) or indices (sparse), length-prefixed.
  std::string save_state() const;
  /// Restores save_state's bytes into slots 0..count-1 (head = count mod
  /// capacity); Error naming `section` for a truncated or garbled blob,
  /// more tuples than the capacity, an observation of the wrong size, or
  /// sparse indices that are not sorted positions.
  void load_state(const std::string& bytes, const std::string& section);

 private:
  std::size_t index(int slot, int j) const { return 2 * static_cast<std::size_t>(slot) + static_cast<std::size_t>(j); }

  int capacity_ = 0;
  int count_ = 0, head_ = 0;
  std::vector<envs::Observation> tuples_;  // tuple j of slot i is tuples_[2 i + j]
};

}  // namespace selfplay
