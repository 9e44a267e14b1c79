#pragma once
/// Portable random draws for tensors: a uniform double on [0, 1) and a
/// standard normal pair from any uniform random bit generator (URBG) whose
/// range is [0, 2^k - 1], e.g. std::mt19937_64 seeded from one of msp's
/// streams (selfplay/streams.h). Never std::uniform_real_distribution or
/// std::normal_distribution, whose algorithms differ between standard
/// libraries: a seed fixes every draw on every platform.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace autograd {

/// A double uniform on [0, 1) made of 53 random bits from `rng` (one draw
/// from a 64-bit engine, two from a 32-bit one). Unlike
/// std::uniform_real_distribution its result is the same with every standard
/// library. The engine's range must be [0, 2^k - 1].
template <class URBG>
double uniform01(URBG& rng) {
  using R = typename URBG::result_type;
  static_assert(std::is_unsigned_v<R>, "uniform01: the generator must produce unsigned integers");
  static_assert(URBG::min() == 0, "uniform01: the generator's range must start at 0");
  constexpr R range = URBG::max();
  static_assert(range != 0 && (range & (range + 1)) == 0, "uniform01: the generator's range must be 2^k - 1");
  constexpr int k = [] {  // bits per draw
    int n = 0;
    for (R r = range; r != 0; r >>= 1) ++n;
    return n;
  }();
  // Concatenate the top bits of successive draws until 53 bits are collected.
  std::uint64_t acc = 0;
  int have = 0;
  while (have < 53) {
    const int need = k < 53 - have ? k : 53 - have;
    const std::uint64_t draw = static_cast<std::uint64_t>(rng());
    acc = (acc << need) | (draw >> (k - need));
    have += need;
  }
  return static_cast<double>(acc) * 0x1.0p-53;
}

/// Two independent standard normal draws from two uniform01 draws u1, u2
/// (Box-Muller): r = sqrt(-2 log(1 - u1)), (r cos(2 pi u2), r sin(2 pi u2)).
/// 1 - u1 is in (0, 1], so the log is finite.
template <class URBG>
std::pair<double, double> normal_pair(URBG& rng) {
  const double u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  const double r = std::sqrt(-2.0 * std::log1p(-u1));
  const double theta = 6.283185307179586 * u2;
  return {r * std::cos(theta), r * std::sin(theta)};
}

}  // namespace autograd
