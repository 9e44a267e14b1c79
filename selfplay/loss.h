#pragma once
/// Returns and the REINFORCE-with-baseline loss of docs/selfplay.md, Returns and losses, as plain
/// functions so they can be checked on a hand-computed episode.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <vector>

#include "autograd/tensor.h"
#include "selfplay/buffer.h"
#include "selfplay/config.h"

namespace selfplay {

/// Return-to-go G_t = sum_{k>=t} gamma^(k-t) r_k within each episode, for
/// episodes laid end to end: episode e spans [starts[e], starts[e+1]).
/// Throws Error when `starts` does not cover `rewards` exactly.
std::vector<double> discounted_returns(const std::vector<double>& rewards, const std::vector<int>& starts,
                                       double gamma);

/// Which reward a target-task action is credited with (docs/selfplay.md, Returns and losses; B2 of
/// docs/reference-code.md, Bugs and oddities). Feed it each step's environment reward in
/// order; it returns the reward for the action that was just taken:
///   aligned    that action's own reward (the final reward included);
///   reference  the reward the action's observation carried: `at_reset` for
///              the first action, the previous action's reward after that
///              (so the final reward is never credited).
class RewardCredit {
 public:
  /// `at_reset`: the reward the environment holds before the first action.
  RewardCredit(RewardAlignment alignment, double at_reset) : alignment_(alignment), carried_(at_reset) {}
  /// The reward to credit to the action whose environment reward is `reward`.
  double next(double reward) {
    if (alignment_ == RewardAlignment::Aligned) return reward;
    const double r = carried_;
    carried_ = reward;
    return r;
  }

 private:
  RewardAlignment alignment_;
  double carried_;
};

/// The reference code's per-episode return normalisation
/// (docs/reference-code.md, Returns and losses): within each episode (laid out as in
/// discounted_returns) G^_t = (G_t - mean(G)) / (std(G) + eps), std the
/// population std over that episode's steps and eps the float32 machine
/// epsilon (2^-23, about 1.19e-7). A one-step episode, or one whose returns
/// are all equal, gives zeros. Error when `starts` does not cover `returns`.
std::vector<double> normalize_episode_returns(const std::vector<double>& returns, const std::vector<int>& starts);

/// The reference code's actor weights (docs/reference-code.md, Returns and losses):
/// gamma^t for step t of its episode, t counted forward from the episode's
/// first step (so w = 1, gamma, gamma^2, ... in every episode).
std::vector<double> forward_discount_weights(const std::vector<int>& starts, double gamma);

struct LossOptions {
  CriticLoss critic = CriticLoss::SmoothL1;
  double critic_lambda = 0.1;
  double entropy_beta = 0.0;
  AdvantageNorm normalize_advantage = AdvantageNorm::None;
  /// Episode losses are summed, then divided by this (docs/selfplay.md, Returns and losses).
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
/// tape), the chosen actions and the returns G (N each), and optional actor
/// weights w (N values; empty: all 1):
///   A_t = G_t - V_t with V_t a constant (optionally normalised over the batch:
///   (A - mean) / (std + 1e-8), population std),
///   actor = -sum_t log softmax(logits_t)[a_t] A_t w_t,
///   critic = sum_t smooth_l1(V_t, G_t) (beta 1) or sum_t (V_t - G_t)^2,
///   entropy = sum_t H(softmax(logits_t)),
///   total = (actor + lambda critic - beta entropy) / batch_size.
template <typename T>
LossTerms<T> actor_critic_loss(const autograd::BasicTensor<T>& logits, const autograd::BasicTensor<T>& values,
                               const std::vector<int>& actions, const std::vector<double>& returns,
                               const LossOptions& options, const std::vector<double>& actor_weights = {});

/// The loss the trainer optimises for one agent's update batch, as `config`
/// says: returns G of `steps.rewards()` per episode with config.gamma
/// (normalised per episode with loss.return_normalization = "episode"), actor
/// weights gamma^t with loss.actor_gamma_weight, then actor_critic_loss with
/// the config's critic, lambda, entropy bonus, advantage normalisation and
/// batch size (or `divisor` when positive: the mixed schedule's Alice with
/// schedule.mixed_alice_divisor = "selfplay-episodes"). `logits` and
/// `values` are the agent's outputs for `steps`.
template <typename T>
LossTerms<T> update_loss(const Config& config, const StepBuffer& steps, const autograd::BasicTensor<T>& logits,
                         const autograd::BasicTensor<T>& values, int divisor = 0);

}  // namespace selfplay
