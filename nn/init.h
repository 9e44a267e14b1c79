#pragma once
/// nn::init: parameter initialisation driven by an explicit random generator,
/// with PyTorch's formulas (torch.nn.init and the reset_parameters() of
/// nn.Linear / nn.LSTM).
///
/// Every function takes the generator it draws from (any uniform random bit
/// generator whose range is a power of two, e.g. std::mt19937_64 or
/// std::mt19937), and fills a tensor entry by entry in row-major order, so a
/// seed fixes every weight on every platform. The distributions are PyTorch's;
/// the random streams are not (PyTorch's CPU generator is a different
/// algorithm), so weights are reproducible within msp, not across the two.
///
/// Note [default generator]
/// Module constructors that take no generator draw from one process-wide
/// std::mt19937_64 (like PyTorch's global generator), seeded with
/// kDefaultSeed at start-up and reseeded by manual_seed(). A program that builds
/// its modules in a fixed order therefore gets the same weights on every run;
/// draws are serialised by a mutex, but modules built concurrently from several
/// threads get an order-dependent share of the stream. Pass a generator for
/// thread-independent reproducibility.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <mutex>
#include <random>
#include <string>
#include <type_traits>
#include <utility>

#include "autograd/random.h"
#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn::init {

/// The seed of the default generator before any manual_seed() call.
inline constexpr std::uint64_t kDefaultSeed = 5489u;

/// A double uniform on [0, 1) made of 53 random bits (autograd/random.h).
using autograd::uniform01;

/// Fills `tensor` with U(low, high) draws, row-major (torch.nn.init.uniform_).
/// Each entry is low + (high - low) u with u from uniform01, rounded to T.
/// nn::Error if low > high or either bound is not finite.
template <typename T, class URBG>
void uniform_(autograd::BasicTensor<T>& tensor, double low, double high, URBG& rng) {
  if (!(low <= high) || !std::isfinite(low) || !std::isfinite(high)) {
    throw Error("init::uniform_: bounds [" + std::to_string(low) + ", " + std::to_string(high) +
                "] must be finite with low <= high");
  }
  autograd::Matrix<T>& v = tensor.value();
  for (Eigen::Index r = 0; r < v.rows(); ++r) {
    for (Eigen::Index c = 0; c < v.cols(); ++c) {
      v(r, c) = static_cast<T>(low + (high - low) * uniform01(rng));
    }
  }
}

/// Sets every entry to zero (torch.nn.init.zeros_).
template <typename T>
void zeros_(autograd::BasicTensor<T>& tensor) {
  tensor.value().setZero();
}

/// Sets every entry to `value` (torch.nn.init.constant_).
template <typename T>
void constant_(autograd::BasicTensor<T>& tensor, double value) {
  tensor.value().setConstant(static_cast<T>(value));
}

/// fan_in and fan_out of a weight in PyTorch's [out x in] layout:
/// fan_in = cols, fan_out = rows (torch.nn.init._calculate_fan_in_and_fan_out).
struct Fans {
  Eigen::Index fan_in = 0;
  Eigen::Index fan_out = 0;
};

/// The fans of `tensor` (see Fans).
template <typename T>
Fans fans(const autograd::BasicTensor<T>& tensor) {
  return {tensor.cols(), tensor.rows()};
}

/// Xavier/Glorot uniform (torch.nn.init.xavier_uniform_): U(-a, a) with
/// a = gain sqrt(6 / (fan_in + fan_out)). nn::Error for an empty tensor.
template <typename T, class URBG>
void xavier_uniform_(autograd::BasicTensor<T>& tensor, URBG& rng, double gain = 1.0) {
  const Fans f = fans(tensor);
  if (f.fan_in + f.fan_out == 0) throw Error("init::xavier_uniform_: the tensor is empty");
  const double bound = gain * std::sqrt(6.0 / static_cast<double>(f.fan_in + f.fan_out));
  uniform_(tensor, -bound, bound, rng);
}

/// Kaiming/He uniform in fan_in mode with the leaky_relu gain
/// (torch.nn.init.kaiming_uniform_(mode='fan_in', nonlinearity='leaky_relu')):
/// U(-b, b) with b = sqrt(2 / (1 + a^2)) sqrt(3 / fan_in). With a = sqrt(5)
/// this is PyTorch's default Linear weight init, b = 1 / sqrt(fan_in).
/// nn::Error when fan_in is 0.
template <typename T, class URBG>
void kaiming_uniform_(autograd::BasicTensor<T>& tensor, URBG& rng, double a = 0.0) {
  const Fans f = fans(tensor);
  if (f.fan_in == 0) throw Error("init::kaiming_uniform_: fan_in (the number of columns) is 0");
  const double gain = std::sqrt(2.0 / (1.0 + a * a));
  const double bound = gain * std::sqrt(3.0 / static_cast<double>(f.fan_in));
  uniform_(tensor, -bound, bound, rng);
}

/// PyTorch's nn.Linear.reset_parameters(): weight [out x in] by
/// kaiming_uniform_(a = sqrt(5)), i.e. U(-1/sqrt(in), 1/sqrt(in)), then the
/// bias (if defined) U(-1/sqrt(in), 1/sqrt(in)). Draws weight first, then bias.
template <typename T, class URBG>
void linear_default_(autograd::BasicTensor<T>& weight, autograd::BasicTensor<T>* bias, URBG& rng) {
  kaiming_uniform_(weight, rng, std::sqrt(5.0));
  if (bias != nullptr) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(fans(weight).fan_in));
    uniform_(*bias, -bound, bound, rng);
  }
}

/// PyTorch's nn.LSTM / nn.LSTMCell reset_parameters(): every parameter
/// U(-1/sqrt(hidden_size), 1/sqrt(hidden_size)), in the order given.
/// nn::Error when hidden_size is not positive.
template <typename T, class URBG>
void lstm_default_(Eigen::Index hidden_size, std::initializer_list<autograd::BasicTensor<T>*> params, URBG& rng) {
  if (hidden_size <= 0) throw Error("init::lstm_default_: hidden_size must be positive");
  const double bound = 1.0 / std::sqrt(static_cast<double>(hidden_size));
  for (autograd::BasicTensor<T>* p : params) uniform_(*p, -bound, bound, rng);
}

/// Reseeds the default generator (see Note [default generator]), like
/// torch.manual_seed.
void manual_seed(std::uint64_t seed);

namespace detail {
std::mutex& default_generator_mutex();
std::mt19937_64& default_generator();
}  // namespace detail

/// Calls fn(std::mt19937_64&) with the default generator, holding its mutex.
template <class F>
decltype(auto) with_default_generator(F&& fn) {
  std::lock_guard<std::mutex> lock(detail::default_generator_mutex());
  return std::forward<F>(fn)(detail::default_generator());
}

}  // namespace nn::init
