#include "selfplay/loss.h"

#include <cmath>
#include <string>

#include "autograd/ops.h"
#include "nn/functional.h"

namespace selfplay {

std::vector<double> discounted_returns(const std::vector<double>& rewards, const std::vector<int>& starts,
                                       double gamma) {
  if (starts.empty() || starts.front() != 0 || starts.back() != static_cast<int>(rewards.size())) {
    throw Error("discounted_returns: episode starts must run from 0 to the number of rewards (" +
                std::to_string(rewards.size()) + ")");
  }
  std::vector<double> g(rewards.size(), 0.0);
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    if (starts[e + 1] < starts[e]) throw Error("discounted_returns: episode starts must not decrease");
    double acc = 0.0;
    for (int t = starts[e + 1] - 1; t >= starts[e]; --t) {
      acc = rewards[static_cast<std::size_t>(t)] + gamma * acc;
      g[static_cast<std::size_t>(t)] = acc;
    }
  }
  return g;
}

template <typename T>
LossTerms<T> actor_critic_loss(const autograd::BasicTensor<T>& logits, const autograd::BasicTensor<T>& values,
                               const std::vector<int>& actions, const std::vector<double>& returns,
                               const LossOptions& options) {
  using Tensor = autograd::BasicTensor<T>;
  using Mat = autograd::Matrix<T>;
  namespace F = nn::functional;
  const Eigen::Index n = logits.rows();
  if (values.rows() != n || values.cols() != 1 || static_cast<Eigen::Index>(actions.size()) != n ||
      static_cast<Eigen::Index>(returns.size()) != n) {
    throw Error("actor_critic_loss: logits has " + std::to_string(n) + " rows but values is " +
                autograd::shape_str(values.rows(), values.cols()) + ", with " + std::to_string(actions.size()) +
                " actions and " + std::to_string(returns.size()) + " returns");
  }
  if (options.batch_size < 1) throw Error("actor_critic_loss: batch_size must be at least 1");

  Mat g(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) g(i, 0) = static_cast<T>(returns[static_cast<std::size_t>(i)]);
  // The baseline is a constant in the advantage (spec §5).
  Mat adv = g - values.value();
  if (options.normalize_advantage == AdvantageNorm::Batch && n > 0) {
    const T mean = adv.mean();
    const T var = (adv.array() - mean).square().mean();
    adv = ((adv.array() - mean) / (std::sqrt(var) + T(1e-8))).matrix();
  }

  const Tensor log_probs = autograd::log_softmax(logits);
  const Tensor chosen = autograd::pick(log_probs, actions);
  const Tensor actor = -autograd::sum(chosen * Tensor::constant(adv));
  const Tensor target = Tensor::constant(g);
  const Tensor critic = options.critic == CriticLoss::SmoothL1
                            ? F::smooth_l1_loss(values, target, F::Reduction::Sum, 1.0)
                            : F::mse_loss(values, target, F::Reduction::Sum);
  const Tensor entropy = autograd::sum(F::entropy_from_log_probs(log_probs));

  const T inv_batch = T(1) / static_cast<T>(options.batch_size);
  Tensor total = actor + critic * static_cast<T>(options.critic_lambda);
  if (options.entropy_beta != 0.0) total = total - entropy * static_cast<T>(options.entropy_beta);
  total = total * inv_batch;

  LossTerms<T> out;
  out.total = total;
  out.actor = static_cast<double>(actor.item()) / options.batch_size;
  out.critic = static_cast<double>(critic.item()) / options.batch_size;
  out.entropy = n > 0 ? static_cast<double>(entropy.item()) / static_cast<double>(n) : 0.0;
  return out;
}

template LossTerms<float> actor_critic_loss(const autograd::BasicTensor<float>&, const autograd::BasicTensor<float>&,
                                            const std::vector<int>&, const std::vector<double>&, const LossOptions&);
template LossTerms<double> actor_critic_loss(const autograd::BasicTensor<double>&,
                                             const autograd::BasicTensor<double>&, const std::vector<int>&,
                                             const std::vector<double>&, const LossOptions&);

}  // namespace selfplay
