#include "selfplay/loss.h"

#include <cmath>
#include <limits>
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

namespace {

void check_starts(const char* fn, const std::vector<int>& starts, std::size_t n) {
  if (starts.empty() || starts.front() != 0 || starts.back() != static_cast<int>(n)) {
    throw Error(std::string(fn) + ": episode starts must run from 0 to the number of steps (" + std::to_string(n) +
                ")");
  }
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    if (starts[e + 1] < starts[e]) throw Error(std::string(fn) + ": episode starts must not decrease");
  }
}

}  // namespace

std::vector<double> normalize_episode_returns(const std::vector<double>& returns, const std::vector<int>& starts) {
  check_starts("normalize_episode_returns", starts, returns.size());
  // torch.finfo(torch.float32).eps, as the reference code adds it.
  const double eps = static_cast<double>(std::numeric_limits<float>::epsilon());
  std::vector<double> out(returns.size(), 0.0);
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    const auto b = static_cast<std::size_t>(starts[e]), end = static_cast<std::size_t>(starts[e + 1]);
    if (end == b) continue;
    const double n = static_cast<double>(end - b);
    double sum = 0.0;
    for (std::size_t t = b; t < end; ++t) sum += returns[t];
    const double mean = sum / n;
    double ss = 0.0;
    for (std::size_t t = b; t < end; ++t) ss += (returns[t] - mean) * (returns[t] - mean);
    const double denom = std::sqrt(ss / n) + eps;
    for (std::size_t t = b; t < end; ++t) out[t] = (returns[t] - mean) / denom;
  }
  return out;
}

std::vector<double> forward_discount_weights(const std::vector<int>& starts, double gamma) {
  if (starts.empty() || starts.front() != 0) throw Error("forward_discount_weights: episode starts must begin at 0");
  check_starts("forward_discount_weights", starts, static_cast<std::size_t>(starts.back()));
  std::vector<double> w(static_cast<std::size_t>(starts.back()), 0.0);
  for (std::size_t e = 0; e + 1 < starts.size(); ++e) {
    double g = 1.0;
    for (int t = starts[e]; t < starts[e + 1]; ++t) {
      w[static_cast<std::size_t>(t)] = g;
      g *= gamma;
    }
  }
  return w;
}

template <typename T>
LossTerms<T> actor_critic_loss(const autograd::BasicTensor<T>& logits, const autograd::BasicTensor<T>& values,
                               const std::vector<int>& actions, const std::vector<double>& returns,
                               const LossOptions& options, const std::vector<double>& actor_weights) {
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
  if (!actor_weights.empty() && static_cast<Eigen::Index>(actor_weights.size()) != n) {
    throw Error("actor_critic_loss: " + std::to_string(actor_weights.size()) + " actor weights for " +
                std::to_string(n) + " steps");
  }

  Mat g(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) g(i, 0) = static_cast<T>(returns[static_cast<std::size_t>(i)]);
  // The baseline is a constant in the advantage (docs/selfplay.md, Returns and losses).
  Mat adv = g - values.value();
  if (options.normalize_advantage == AdvantageNorm::Batch && n > 0) {
    const T mean = adv.mean();
    const T var = (adv.array() - mean).square().mean();
    adv = ((adv.array() - mean) / (std::sqrt(var) + T(1e-8))).matrix();
  }

  const Tensor log_probs = autograd::log_softmax(logits);
  const Tensor chosen = autograd::pick(log_probs, actions);
  if (!actor_weights.empty()) {
    for (Eigen::Index i = 0; i < n; ++i) adv(i, 0) *= static_cast<T>(actor_weights[static_cast<std::size_t>(i)]);
  }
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

template <typename T>
LossTerms<T> update_loss(const Config& config, const StepBuffer& steps, const autograd::BasicTensor<T>& logits,
                         const autograd::BasicTensor<T>& values, int divisor) {
  std::vector<double> returns = discounted_returns(steps.rewards(), steps.episode_start(), config.gamma);
  if (config.return_normalization == ReturnNorm::Episode) {
    returns = normalize_episode_returns(returns, steps.episode_start());
  }
  std::vector<double> weights;
  if (config.actor_gamma_weight) weights = forward_discount_weights(steps.episode_start(), config.gamma);
  LossOptions o;
  o.critic = config.critic_loss;
  o.critic_lambda = config.critic_lambda;
  o.entropy_beta = config.entropy_beta;
  o.normalize_advantage = config.normalize_advantage;
  o.batch_size = divisor > 0 ? divisor : config.batch_size;
  return actor_critic_loss(logits, values, steps.actions(), returns, o, weights);
}

template LossTerms<float> actor_critic_loss(const autograd::BasicTensor<float>&, const autograd::BasicTensor<float>&,
                                            const std::vector<int>&, const std::vector<double>&, const LossOptions&,
                                            const std::vector<double>&);
template LossTerms<double> actor_critic_loss(const autograd::BasicTensor<double>&, const autograd::BasicTensor<double>&,
                                             const std::vector<int>&, const std::vector<double>&, const LossOptions&,
                                             const std::vector<double>&);
template LossTerms<float> update_loss(const Config&, const StepBuffer&, const autograd::BasicTensor<float>&,
                                      const autograd::BasicTensor<float>&, int);
template LossTerms<double> update_loss(const Config&, const StepBuffer&, const autograd::BasicTensor<double>&,
                                       const autograd::BasicTensor<double>&, int);

}  // namespace selfplay
