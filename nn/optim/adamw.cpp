#include "nn/optim/adamw.h"

#include <algorithm>
#include <cmath>

namespace nn::optim {

using autograd::Matrix;

void AdamWOptions::validate() const {
  detail::require(lr_ >= 0.0, "AdamW", "invalid learning rate " + std::to_string(lr_) + " (must be >= 0)");
  detail::require(eps_ >= 0.0, "AdamW", "invalid epsilon " + std::to_string(eps_) + " (must be >= 0)");
  detail::require(beta1_ >= 0.0 && beta1_ < 1.0, "AdamW",
                  "invalid beta1 " + std::to_string(beta1_) + " (must be in [0, 1))");
  detail::require(beta2_ >= 0.0 && beta2_ < 1.0, "AdamW",
                  "invalid beta2 " + std::to_string(beta2_) + " (must be in [0, 1))");
  detail::require(weight_decay_ >= 0.0, "AdamW",
                  "invalid weight_decay " + std::to_string(weight_decay_) + " (must be >= 0)");
}

template <typename T>
BasicAdamW<T>::BasicAdamW(std::vector<std::pair<std::string, Tensor>> named_params, const AdamWOptions& options)
    : GroupedOptimizer<T, AdamWOptions>("AdamW", std::move(named_params), options) {}

template <typename T>
BasicAdamW<T>::BasicAdamW(const std::vector<Tensor>& params, const AdamWOptions& options)
    : GroupedOptimizer<T, AdamWOptions>("AdamW", params, options) {}

template <typename T>
BasicAdamW<T>::BasicAdamW(const std::vector<Group>& groups, const AdamWOptions& defaults)
    : GroupedOptimizer<T, AdamWOptions>("AdamW", groups, defaults) {}

template <typename T>
std::vector<std::string> BasicAdamW<T>::slot_names(const AdamWOptions& options) const {
  std::vector<std::string> names{"exp_avg", "exp_avg_sq"};
  if (options.amsgrad()) names.emplace_back("max_exp_avg_sq");
  return names;
}

// Note [AdamW's order]: each line follows one tensor call of PyTorch 1.13's
// _single_tensor_adamw with its operands in the CPU kernel's order, so that
// in double the parameters agree bit for bit with PyTorch's (0 ulp over the
// optim_groups_schedulers golden case):
//   param.mul_(1 - lr wd)                          p = p c
//   exp_avg.mul_(beta1).add_(grad, alpha=1 - beta1) m = fma(g, 1 - beta1, m beta1)
//   exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
//                                                  v = fma((1 - beta2) g, g, v beta2)
//   denom = (exp_avg_sq.sqrt() / bc2_sqrt).add_(eps)
//   param.addcdiv_(exp_avg, denom, value=-step_size)
//                                                  p = p + ((-step_size) m) / denom
// The fused multiply-adds are PyTorch's: add_ with alpha is vec::fmadd(b,
// alpha, a), and addcmul's self + value t1 t2 is compiled into one (Debian's
// AVX2 build, which the golden values come from; measured on 400 random
// entries: these forms match every one, the unfused ones miss about 12%).
// -ffp-contract=off leaves std::fma fused, as it is an explicit call. The scalars (1 - lr wd, 1 - beta, the bias
// corrections, the step size) are Python floats in PyTorch: doubles here,
// then rounded to T.
template <typename T>
void BasicAdamW<T>::update(const AdamWOptions& options, Matrix<T>& p, const Matrix<T>& grad,
                           detail::ParamState<T>& s) const {
  const T beta1 = static_cast<T>(options.beta1());
  const T beta2 = static_cast<T>(options.beta2());
  const T one_minus_beta1 = static_cast<T>(1.0 - options.beta1());
  const T one_minus_beta2 = static_cast<T>(1.0 - options.beta2());
  const T eps = static_cast<T>(options.eps());
  const T decay = static_cast<T>(1.0 - options.lr() * options.weight_decay());

  const double t = static_cast<double>(s.step);
  const double bias_correction1 = 1.0 - std::pow(options.beta1(), t);
  const double bias_correction2 = 1.0 - std::pow(options.beta2(), t);
  const T neg_step_size = static_cast<T>(-(options.lr() / bias_correction1));
  const T bias_correction2_sqrt = static_cast<T>(std::sqrt(bias_correction2));

  Matrix<T>& exp_avg = s.slots[0];
  Matrix<T>& exp_avg_sq = s.slots[1];
  Matrix<T>* max_exp_avg_sq = options.amsgrad() ? &s.slots[2] : nullptr;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const T g = grad.data()[i];
    T& m = exp_avg.data()[i];
    T& v = exp_avg_sq.data()[i];
    p.data()[i] = p.data()[i] * decay;
    m = std::fma(g, one_minus_beta1, m * beta1);
    v = std::fma(one_minus_beta2 * g, g, v * beta2);
    T second = v;
    if (max_exp_avg_sq != nullptr) {
      T& vm = max_exp_avg_sq->data()[i];
      vm = std::max(vm, v);  // torch.maximum
      second = vm;
    }
    const T denom = std::sqrt(second) / bias_correction2_sqrt + eps;
    p.data()[i] = p.data()[i] + neg_step_size * m / denom;
  }
}

template class BasicAdamW<float>;
template class BasicAdamW<double>;

}  // namespace nn::optim
