#pragma once
/// nn::Dropout: torch.nn.Dropout with msp's explicit generators. In training
/// mode each element is kept with probability 1 - p and scaled by
/// 1 / (1 - p); in evaluation mode (module.eval()) the input passes through.

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// Dropout (torch.nn.Dropout(p)). The mask is drawn from an engine the module
/// owns (std::mt19937_64), seeded from the caller's generator or a seed, one
/// autograd::uniform01 per element in row-major order: an element is kept
/// when u >= p. So a seed fixes every mask on every platform, but the masks
/// are not PyTorch's (a different random stream; docs/nn.md, "Where we
/// differ"). In training mode y = x m / (1 - p) with m in {0, 1} (p = 1:
/// y = 0); one op with d/dx = g m / (1 - p). In evaluation mode, or for
/// p = 0, forward returns x itself (no node).
template <typename T>
class BasicDropout : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;

  /// Seeds the module's engine with one draw of `rng`. nn::Error unless
  /// 0 <= p <= 1 (PyTorch's check).
  BasicDropout(double p, std::mt19937_64& rng);
  /// Seeds the module's engine with `seed`.
  BasicDropout(double p, std::uint64_t seed);

  /// Any shape -> the same shape; draws a new mask on every call in training
  /// mode.
  Tensor forward(const Tensor& x);
  double p() const { return p_; }
  /// Reseeds the engine (the masks that follow are those of a fresh module
  /// with this seed).
  void manual_seed(std::uint64_t seed) { engine_.seed(seed); }
  /// The engine's state (std::mt19937_64's text form), so that the deep copy
  /// of a module holding this one draws the same masks (nn::Cloneable).
  std::string get_extra_state() const override;
  /// Takes get_extra_state() output; nn::Error if it is not an engine state.
  void set_extra_state(const std::string& state) override;

 private:
  template <typename>
  friend class BasicDropout;  // a twin copies the engine

  double p_;
  std::mt19937_64 engine_;
};

using Dropout = BasicDropout<float>;
using DropoutD = BasicDropout<double>;

extern template class BasicDropout<float>;
extern template class BasicDropout<double>;

}  // namespace nn
