#pragma once
/// envs::Rng: CPython's `random` module, bit for bit.
///
/// Python MazeBase draws its maps from the global `random` module, so a maze
/// generated from seed 17 here must be the maze Python generates after
/// `random.seed(17)`. CPython's generator is MT19937 (the same engine as
/// std::mt19937) but it is seeded through `init_by_array` with the 32-bit
/// words of |seed|, and `random()` combines two outputs into 53 bits. Every
/// environment takes its randomness from this one type.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <ranges>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

namespace envs {

class Rng {
 public:
  /// Seeds as CPython's `random.seed(seed)` does for an int argument.
  explicit Rng(std::uint64_t seed = 0) { this->seed(seed); }

  /// CPython `random.seed(n)` for a non-negative int n: init_by_array over
  /// the 32-bit words of n, least significant first (one word for n < 2^32).
  void seed(std::uint64_t n);

  /// One 32-bit MT19937 output (CPython's genrand_uint32).
  std::uint32_t next_u32();

  /// CPython `random.random()`: (a*2^26 + b) / 2^53 with a = u32 >> 5,
  /// b = u32 >> 6; uniform on [0, 1) with 53 random bits.
  double random();

  /// CPython `random.uniform(a, b)`: a + (b - a) * random().
  double uniform(double a, double b) { return a + (b - a) * random(); }

  /// CPython `random.getrandbits(k)` for 0 < k <= 64.
  std::uint64_t getrandbits(int k);

  /// CPython `random._randbelow(n)` (getrandbits rejection sampling), n >= 1.
  std::uint64_t randbelow(std::uint64_t n);

  /// CPython `random.randint(a, b)`: a + randbelow(b - a + 1).
  std::int64_t randint(std::int64_t a, std::int64_t b);

  /// CPython 3.11 `random.randrange(stop)`: randbelow(stop); throws
  /// std::invalid_argument if stop <= 0 (CPython: "empty range").
  std::int64_t randrange(std::int64_t stop);

  /// CPython 3.11 `random.randrange(start, stop, step)`: for step 1,
  /// start + randbelow(stop - start); otherwise n = ceil((stop - start) /
  /// step) candidates and start + step * randbelow(n). Throws
  /// std::invalid_argument for step 0 or an empty range.
  std::int64_t randrange(std::int64_t start, std::int64_t stop, std::int64_t step = 1);

  /// CPython `random.choice(seq)`: seq[randbelow(len(seq))], returned by
  /// reference. Throws std::out_of_range on an empty sequence (CPython
  /// raises IndexError) without consuming randomness.
  template <std::ranges::random_access_range R>
  decltype(auto) choice(R&& seq) {
    const auto n = static_cast<std::uint64_t>(std::ranges::size(seq));
    if (n == 0) throw std::out_of_range("Rng::choice: cannot choose from an empty sequence");
    return std::ranges::begin(seq)[static_cast<std::ptrdiff_t>(randbelow(n))];
  }

  /// CPython `random.shuffle(x)` in place: for i = len-1 down to 1,
  /// j = randbelow(i + 1), swap x[i] and x[j].
  template <std::ranges::random_access_range R>
  void shuffle(R&& seq) {
    const auto n = static_cast<std::uint64_t>(std::ranges::size(seq));
    auto first = std::ranges::begin(seq);
    for (std::uint64_t i = n; i-- > 1;) {
      const std::uint64_t j = randbelow(i + 1);
      using std::swap;
      swap(first[static_cast<std::ptrdiff_t>(i)], first[static_cast<std::ptrdiff_t>(j)]);
    }
  }

  /// The positions CPython 3.11 `random.sample(range(n), k)` returns, in
  /// order. CPython picks one of two algorithms by size (a partial
  /// Fisher-Yates over a pool when n is small relative to k, rejection of
  /// repeats otherwise); both are reproduced, so the draws match. Throws
  /// std::invalid_argument if k > n.
  std::vector<std::size_t> sample_indices(std::size_t n, std::size_t k);

  /// CPython 3.11 `random.sample(population, k)` (without `counts`).
  template <class T>
  std::vector<T> sample(std::span<const T> population, std::size_t k) {
    std::vector<T> out;
    out.reserve(k);
    for (std::size_t i : sample_indices(population.size(), k)) out.push_back(population[i]);
    return out;
  }

  /// Words of the Mersenne Twister's state (MT19937's n).
  static constexpr std::size_t kStateWords = 624;
  /// The full generator state (kStateWords words + position, which is at
  /// most kStateWords), for checkpoints.
  struct State {
    std::array<std::uint32_t, kStateWords> mt{};
    std::uint32_t index = 0;
  };
  State state() const { return state_; }
  void set_state(const State& s) { state_ = s; }

 private:
  void init_genrand(std::uint32_t s);
  void init_by_array(const std::uint32_t* key, int key_length);
  void twist();
  State state_;
};

}  // namespace envs
