#include <cmath>
#include <string>

#include "nn/optim/optimizer.h"

namespace nn::optim {

// torch.nn.utils.clip_grad_norm_ (1.13, norm_type 2):
//   total = || (||g_1||, ..., ||g_n||) ||_2,  coef = max_norm / (total + 1e-6),
//   every g_i *= min(coef, 1).
// The norms are accumulated in double for both precisions.
template <typename T>
double clip_grad_norm_(const std::vector<autograd::BasicTensor<T>>& params, double max_norm) {
  if (!(max_norm >= 0.0)) throw Error("clip_grad_norm_: max_norm must be >= 0, got " + std::to_string(max_norm));
  double sum_sq = 0.0;
  for (const auto& p : params) {
    if (!p.defined() || !p.has_grad()) continue;
    const autograd::Matrix<T>& g = p.grad();
    for (Eigen::Index i = 0; i < g.size(); ++i) {
      const double v = static_cast<double>(g.data()[i]);
      sum_sq += v * v;
    }
  }
  const double total = std::sqrt(sum_sq);
  const double coef = max_norm / (total + 1e-6);
  if (coef < 1.0 || std::isnan(coef)) {
    const T c = static_cast<T>(coef);
    for (auto p : params) {  // a copy of the handle shares the gradient
      if (!p.defined() || !p.has_grad()) continue;
      p.mutable_grad() *= c;
    }
  }
  return total;
}

template double clip_grad_norm_(const std::vector<autograd::BasicTensor<float>>&, double);
template double clip_grad_norm_(const std::vector<autograd::BasicTensor<double>>&, double);

}  // namespace nn::optim
