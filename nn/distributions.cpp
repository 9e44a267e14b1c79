#include "nn/distributions.h"

#include <cmath>
#include <limits>
#include <string>

#include "autograd/ops.h"
#include "nn/functional.h"

namespace nn {

template <typename T>
BasicCategorical<T>::BasicCategorical(Tensor logits) {
  if (!logits.defined()) throw Error("Categorical: logits is an undefined tensor");
  const autograd::Matrix<T>& z = logits.value();
  if (z.rows() == 0 || z.cols() == 0) {
    throw Error("Categorical: logits is " + autograd::shape_str(z.rows(), z.cols()) +
                "; it needs at least one row and one category");
  }
  for (Eigen::Index i = 0; i < z.rows(); ++i) {
    bool any_finite = false;
    for (Eigen::Index j = 0; j < z.cols(); ++j) {
      const T v = z(i, j);
      if (std::isnan(v) || v == std::numeric_limits<T>::infinity()) {
        throw Error("Categorical: logits(" + std::to_string(i) + ", " + std::to_string(j) + ") is " +
                    std::to_string(v) + "; logits must be finite or -inf");
      }
      any_finite = any_finite || std::isfinite(v);
    }
    if (!any_finite) throw Error("Categorical: every logit of row " + std::to_string(i) + " is -inf");
  }
  log_probs_ = autograd::log_softmax(logits);
  probs_ = autograd::softmax(logits);
}

template <typename T>
typename BasicCategorical<T>::Tensor BasicCategorical<T>::log_prob(const std::vector<int>& actions) const {
  if (static_cast<Eigen::Index>(actions.size()) != batch_size()) {
    throw Error("Categorical::log_prob: " + std::to_string(actions.size()) + " actions for " +
                std::to_string(batch_size()) + " rows; need one per row");
  }
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (actions[i] < 0 || actions[i] >= num_categories()) {
      throw Error("Categorical::log_prob: action " + std::to_string(actions[i]) + " in row " + std::to_string(i) +
                  " is outside [0, " + std::to_string(num_categories()) + ")");
    }
  }
  return autograd::pick(log_probs_, actions);
}

template <typename T>
typename BasicCategorical<T>::Tensor BasicCategorical<T>::entropy() const {
  return functional::entropy_from_log_probs(log_probs_);
}

template class BasicCategorical<float>;
template class BasicCategorical<double>;

}  // namespace nn
