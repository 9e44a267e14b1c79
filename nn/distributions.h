#pragma once
/// nn::Categorical: one categorical distribution per row of a logits tensor
/// (torch.distributions.Categorical(logits=...)).

#include <cmath>
#include <string>
#include <vector>

#include "autograd/tensor.h"
#include "nn/init.h"
#include "nn/module.h"

namespace nn {

/// Row i of `logits` [B x K] is the distribution softmax(logits(i, :)) over
/// the K categories 0..K-1. log_prob and entropy are differentiable in the
/// logits; sample is not (as in PyTorch). Logits may be -inf (a masked
/// category, never sampled) but not NaN or +inf, and every row needs at least
/// one finite logit.
template <typename T>
class BasicCategorical {
 public:
  using Tensor = autograd::BasicTensor<T>;

  /// nn::Error for an undefined or empty logits tensor or invalid values.
  explicit BasicCategorical(Tensor logits);

  /// One category per row, drawn by inverse transform from one
  /// nn::init::uniform01 draw of `rng` per row, in row order (any URBG whose
  /// range is a power of two, e.g. std::mt19937_64). Categories of probability
  /// 0 are never drawn. The stream differs from PyTorch's torch.multinomial.
  template <class URBG>
  std::vector<int> sample(URBG& rng) const;

  /// log p(actions[i]) for each row -> [B x 1] (d/dlogits(i, j) =
  /// g_i ([j = a_i] - p_ij)). nn::Error unless there is one action per row,
  /// each in [0, K).
  Tensor log_prob(const std::vector<int>& actions) const;
  /// The entropy of each row -> [B x 1] (nn::functional::entropy).
  Tensor entropy() const;
  /// The probabilities [B x K] (softmax of the logits).
  Tensor probs() const { return probs_; }
  /// The normalised logits log p [B x K], as PyTorch's Categorical.logits.
  Tensor logits() const { return log_probs_; }

  Eigen::Index batch_size() const { return log_probs_.rows(); }
  Eigen::Index num_categories() const { return log_probs_.cols(); }

 private:
  Tensor log_probs_;  // log_softmax(logits)
  Tensor probs_;      // softmax(logits)
};

using Categorical = BasicCategorical<float>;
using CategoricalD = BasicCategorical<double>;

template <typename T>
template <class URBG>
std::vector<int> BasicCategorical<T>::sample(URBG& rng) const {
  const autograd::Matrix<T>& lp = log_probs_.value();
  std::vector<int> out(static_cast<std::size_t>(lp.rows()));
  std::vector<double> p(static_cast<std::size_t>(lp.cols()));
  for (Eigen::Index i = 0; i < lp.rows(); ++i) {
    // Note [inverse transform]: probabilities are exp(log p) in double with
    // std::exp (exactly 0 for a masked -inf category; see Note [entropy of
    // masked logits] in functional.cpp); the uniform is scaled by the row's
    // total, so rounding can never push the draw past the last category; a
    // strict < skips categories of probability 0.
    double total = 0.0;
    for (Eigen::Index j = 0; j < lp.cols(); ++j) {
      p[static_cast<std::size_t>(j)] = std::exp(static_cast<double>(lp(i, j)));
      total += p[static_cast<std::size_t>(j)];
    }
    const double u = init::uniform01(rng) * total;
    double cdf = 0.0;
    int chosen = -1;
    int last_positive = 0;
    for (Eigen::Index j = 0; j < lp.cols(); ++j) {
      const double pj = p[static_cast<std::size_t>(j)];
      if (pj > 0.0) last_positive = static_cast<int>(j);
      cdf += pj;
      if (chosen < 0 && u < cdf) chosen = static_cast<int>(j);
    }
    out[static_cast<std::size_t>(i)] = chosen < 0 ? last_positive : chosen;
  }
  return out;
}

extern template class BasicCategorical<float>;
extern template class BasicCategorical<double>;

}  // namespace nn
