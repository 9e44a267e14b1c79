#include "nn/init.h"

namespace nn::init {

namespace detail {

std::mutex& default_generator_mutex() {
  static std::mutex mutex;
  return mutex;
}

std::mt19937_64& default_generator() {
  static std::mt19937_64 generator(kDefaultSeed);
  return generator;
}

}  // namespace detail

void manual_seed(std::uint64_t seed) {
  with_default_generator([seed](std::mt19937_64& g) { g.seed(seed); });
}

}  // namespace nn::init
