#include "envs/random.h"

#include <cmath>
#include <stdexcept>
#include <unordered_set>

namespace envs {

namespace {
constexpr int kN = static_cast<int>(Rng::kStateWords);
constexpr int kM = 397;
constexpr std::uint32_t kMatrixA = 0x9908b0dfU;
constexpr std::uint32_t kUpperMask = 0x80000000U;
constexpr std::uint32_t kLowerMask = 0x7fffffffU;
}  // namespace

void Rng::init_genrand(std::uint32_t s) {
  auto& mt = state_.mt;
  mt[0] = s;
  for (int i = 1; i < kN; ++i) {
    mt[i] = 1812433253U * (mt[i - 1] ^ (mt[i - 1] >> 30)) + static_cast<std::uint32_t>(i);
  }
  state_.index = kN;
}

void Rng::init_by_array(const std::uint32_t* key, int key_length) {
  auto& mt = state_.mt;
  init_genrand(19650218U);
  int i = 1;
  int j = 0;
  for (int k = (kN > key_length ? kN : key_length); k; --k) {
    mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1664525U)) + key[j] + static_cast<std::uint32_t>(j);
    ++i;
    ++j;
    if (i >= kN) {
      mt[0] = mt[kN - 1];
      i = 1;
    }
    if (j >= key_length) j = 0;
  }
  for (int k = kN - 1; k; --k) {
    mt[i] = (mt[i] ^ ((mt[i - 1] ^ (mt[i - 1] >> 30)) * 1566083941U)) - static_cast<std::uint32_t>(i);
    ++i;
    if (i >= kN) {
      mt[0] = mt[kN - 1];
      i = 1;
    }
  }
  mt[0] = 0x80000000U;  // MSB is 1, assuring a non-zero initial array
  state_.index = kN;
}

void Rng::seed(std::uint64_t n) {
  std::uint32_t key[2] = {static_cast<std::uint32_t>(n & 0xffffffffU), static_cast<std::uint32_t>(n >> 32)};
  init_by_array(key, key[1] != 0 ? 2 : 1);
}

void Rng::twist() {
  // The reference genrand_uint32 refill, split into its three ranges so the
  // indices need no modulo (the hot part of map generation).
  auto& mt = state_.mt;
  auto mix = [](std::uint32_t a, std::uint32_t b) {
    const std::uint32_t y = (a & kUpperMask) | (b & kLowerMask);
    return (y >> 1) ^ ((y & 1U) ? kMatrixA : 0U);
  };
  int k = 0;
  for (; k < kN - kM; ++k) mt[k] = mt[k + kM] ^ mix(mt[k], mt[k + 1]);
  for (; k < kN - 1; ++k) mt[k] = mt[k + (kM - kN)] ^ mix(mt[k], mt[k + 1]);
  mt[kN - 1] = mt[kM - 1] ^ mix(mt[kN - 1], mt[0]);
  state_.index = 0;
}

std::uint32_t Rng::next_u32() {
  if (state_.index >= static_cast<std::uint32_t>(kN)) twist();
  std::uint32_t y = state_.mt[state_.index++];
  y ^= (y >> 11);
  y ^= (y << 7) & 0x9d2c5680U;
  y ^= (y << 15) & 0xefc60000U;
  y ^= (y >> 18);
  return y;
}

double Rng::random() {
  const std::uint32_t a = next_u32() >> 5;
  const std::uint32_t b = next_u32() >> 6;
  return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

std::uint64_t Rng::getrandbits(int k) {
  if (k <= 0 || k > 64) throw std::invalid_argument("Rng::getrandbits: k must be in 1..64");
  if (k <= 32) return next_u32() >> (32 - k);
  // CPython fills 32-bit words least significant first; the last word is
  // truncated from the top.
  const std::uint64_t lo = next_u32();
  const std::uint64_t hi = next_u32() >> (64 - k);
  return lo | (hi << 32);
}

std::uint64_t Rng::randbelow(std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("Rng::randbelow: n must be positive");
  int k = 0;
  for (std::uint64_t v = n; v != 0; v >>= 1) ++k;  // n.bit_length()
  std::uint64_t r = getrandbits(k);
  while (r >= n) r = getrandbits(k);
  return r;
}

std::int64_t Rng::randint(std::int64_t a, std::int64_t b) {
  if (b < a) throw std::invalid_argument("Rng::randint: empty range");
  return a + static_cast<std::int64_t>(randbelow(static_cast<std::uint64_t>(b - a) + 1));
}

std::int64_t Rng::randrange(std::int64_t stop) {
  if (stop <= 0) throw std::invalid_argument("Rng::randrange: empty range (stop must be positive)");
  return static_cast<std::int64_t>(randbelow(static_cast<std::uint64_t>(stop)));
}

std::int64_t Rng::randrange(std::int64_t start, std::int64_t stop, std::int64_t step) {
  // Widths are computed in unsigned arithmetic so that extreme bounds do not
  // overflow; CPython uses unbounded ints, so any representable range works.
  if (step == 1) {
    if (stop <= start) throw std::invalid_argument("Rng::randrange: empty range");
    const std::uint64_t width = static_cast<std::uint64_t>(stop) - static_cast<std::uint64_t>(start);
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(start) + randbelow(width));
  }
  if (step == 0) throw std::invalid_argument("Rng::randrange: zero step");
  // n = (width + step - 1) // step for step > 0, (width + step + 1) // step
  // for step < 0: the number of candidates, ceil(width / step).
  std::uint64_t n = 0;
  if (step > 0) {
    if (stop <= start) throw std::invalid_argument("Rng::randrange: empty range");
    const std::uint64_t width = static_cast<std::uint64_t>(stop) - static_cast<std::uint64_t>(start);
    const auto ustep = static_cast<std::uint64_t>(step);
    n = width / ustep + (width % ustep != 0 ? 1 : 0);
  } else {
    if (stop >= start) throw std::invalid_argument("Rng::randrange: empty range");
    const std::uint64_t width = static_cast<std::uint64_t>(start) - static_cast<std::uint64_t>(stop);
    const std::uint64_t ustep = 0 - static_cast<std::uint64_t>(step);
    n = width / ustep + (width % ustep != 0 ? 1 : 0);
  }
  const std::uint64_t r = randbelow(n);
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(start) + static_cast<std::uint64_t>(step) * r);
}

std::vector<std::size_t> Rng::sample_indices(std::size_t n, std::size_t k) {
  if (k > n) throw std::invalid_argument("Rng::sample: sample larger than population");
  std::vector<std::size_t> result(k);
  // Note [sample algorithm choice]: CPython 3.11 compares n with the size a
  // set of k entries would need: setsize = 21, plus 4 ** ceil(log(3k, 4)) for
  // k > 5, where math.log(x, 4) is computed as log(x) / log(4) in doubles.
  // The same doubles are used here so that the branch, and hence the draws,
  // agree.
  std::uint64_t setsize = 21;
  if (k > 5) {
    const double m = std::ceil(std::log(static_cast<double>(k) * 3.0) / std::log(4.0));
    setsize += m >= 31 ? (std::uint64_t{1} << 62) : (std::uint64_t{1} << (2 * static_cast<int>(m)));
  }
  if (n <= setsize) {
    std::vector<std::size_t> pool(n);
    for (std::size_t i = 0; i < n; ++i) pool[i] = i;
    for (std::size_t i = 0; i < k; ++i) {
      const auto j = static_cast<std::size_t>(randbelow(n - i));
      result[i] = pool[j];
      pool[j] = pool[n - i - 1];  // move the non-selected item into the vacancy
    }
  } else {
    std::unordered_set<std::size_t> selected;
    for (std::size_t i = 0; i < k; ++i) {
      auto j = static_cast<std::size_t>(randbelow(n));
      while (selected.count(j) != 0) j = static_cast<std::size_t>(randbelow(n));
      selected.insert(j);
      result[i] = j;
    }
  }
  return result;
}

}  // namespace envs
