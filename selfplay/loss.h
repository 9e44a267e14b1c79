#pragma once
/// Returns and the REINFORCE-with-baseline loss of spec §5, as plain
/// functions so they can be checked on a hand-computed episode.

#include <vector>

#include "autograd/tensor.h"
#include "selfplay/config.h"

namespace selfplay {

/// Return-to-go G_t = sum_{k>=t} gamma^(k-t) r_k within each episode, for
/// episodes laid end to end: episode e spans [starts[e], starts[e+1]).
/// Throws Error when `starts` does not cover `rewards` exactly.
std::vector<double> discounted_returns(const std::vector<double>& rewards, const std::vector<int>& starts,
                                       double gamma);

struct LossOptions {
  CriticLoss critic = CriticLoss::SmoothL1;
  double critic_lambda = 0.1;
  double entropy_beta = 0.0;
  AdvantageNorm normalize_advantage = AdvantageNorm::None;
  /// Episode losses are summed, then divided by this (spec §5).
  int batch_size = 1;
};

/// The loss of one update batch and its parts (as doubles, for logging).
template <typename T>
struct LossTerms {
  autograd::BasicTensor<T> total;  ///< (actor + lambda critic - beta entropy) / batch_size
  double actor = 0.0;              ///< -sum_t log pi(a_t|x_t) A_t, / batch_size
  double critic = 0.0;             ///< sum_t l(V_t, G_t), / batch_size (before lambda)
  double entropy = 0.0;            ///< mean entropy per step
};

/// Builds the loss from the batch's logits [N x A] and values [N x 1] (on the
/// tape), the chosen actions and the returns G (N each):
///   A_t = G_t - V_t with V_t a constant (optionally normalised over the batch:
///   (A - mean) / (std + 1e-8), population std),
///   actor = -sum_t log softmax(logits_t)[a_t] A_t,
///   critic = sum_t smooth_l1(V_t, G_t) (beta 1) or sum_t (V_t - G_t)^2,
///   entropy = sum_t H(softmax(logits_t)),
///   total = (actor + lambda critic - beta entropy) / batch_size.
template <typename T>
LossTerms<T> actor_critic_loss(const autograd::BasicTensor<T>& logits, const autograd::BasicTensor<T>& values,
                               const std::vector<int>& actions, const std::vector<double>& returns,
                               const LossOptions& options);

}  // namespace selfplay
