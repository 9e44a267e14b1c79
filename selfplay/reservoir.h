#pragma once
/// selfplay::Reservoir: the exploration analysis's sample of Alice's
/// episodes (docs/selfplay.md).

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "envs/env.h"

namespace selfplay {

/// Alice's (s0, sT) observation pairs, a uniform reservoir sample over all
/// self-play episodes (Vitter's algorithm R) for the exploration analysis.
class Reservoir {
 public:
  struct Pair {
    std::int64_t episode = 0;
    std::vector<double> start, end;                ///< dense observations
    std::vector<std::int32_t> start_idx, end_idx;  ///< sparse observations
  };
  explicit Reservoir(int capacity = 0, std::uint64_t seed = 0) : capacity_(capacity), rng_(seed) {}
  void offer(std::int64_t episode, const envs::Observation& s0, const envs::Observation& sT);
  const std::vector<Pair>& pairs() const { return pairs_; }
  int capacity() const { return capacity_; }
  std::int64_t seen() const { return seen_; }

  /// The sampling stream (saved as its own checkpoint section).
  std::mt19937_64& rng() { return rng_; }
  const std::mt19937_64& rng() const { return rng_; }
  /// Replaces the sample and the count of episodes offered so far.
  void restore(std::vector<Pair> pairs, std::int64_t seen) {
    pairs_ = std::move(pairs);
    seen_ = seen;
  }

  /// The sample and the count as checkpoint section bytes
  /// (selfplay/state_bytes.h); the stream is saved apart (rng()).
  std::string save_state() const;
  /// Restores save_state's bytes; Error naming `section` for a truncated or
  /// garbled blob, more pairs than the capacity, or a count of pairs that
  /// algorithm R cannot leave after that many episodes (then the reservoir
  /// is unchanged).
  void load_state(const std::string& bytes, const std::string& section);

 private:
  int capacity_;
  std::int64_t seen_ = 0;
  std::mt19937_64 rng_;
  std::vector<Pair> pairs_;
};

}  // namespace selfplay
