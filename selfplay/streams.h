#pragma once
/// The random streams of a run, each seeded from the run's seed.
///
/// Note [random streams]
/// Every random decision draws from its own stream, seeded from config.seed
/// through splitmix64 with a distinct stream id, so that changing one part
/// (say, Alice's policy) never shifts the randomness of another (the target
/// environment's starts). The ids are part of what makes results
/// reproducible across versions: never renumber them.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>

namespace selfplay {

enum class Stream : std::uint64_t {
  InitAlice = 1,
  InitBob = 2,
  InitMemory = 3,
  SelfPlayEnv = 4,
  TargetEnv = 5,
  SampleAlice = 6,
  SampleBob = 7,
  Schedule = 8,
  Reservoir = 9,
};

/// splitmix64's finaliser (Steele, Lea & Flood 2014).
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// The seed of stream `s` of a run seeded `seed`.
constexpr std::uint64_t stream_seed(std::uint64_t seed, Stream s) {
  return splitmix64(splitmix64(seed) ^ (static_cast<std::uint64_t>(s) * 0xd1b54a32d192ed03ULL));
}

}  // namespace selfplay
