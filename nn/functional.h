#pragma once
/// nn::functional: stateless building blocks with PyTorch's semantics
/// (torch.nn.functional): linear layers, row-wise softmax, losses, entropy.
///
/// Shapes are 2-D and row-major: a row is a sample. The derivative of each
/// function is stated in its comment, with `g` the upstream gradient of the
/// result. Instantiated for float and double. Errors are nn::Error and name
/// the function, the argument and the shapes.

#include <optional>
#include <utility>
#include <vector>

#include "autograd/sparse.h"
#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn::functional {

/// How a loss reduces its elementwise values, as PyTorch's `reduction=`.
enum class Reduction {
  None,  ///< keep the elementwise losses (same shape as the input)
  Mean,  ///< mean of all elements -> [1 x 1] (PyTorch's default)
  Sum,   ///< sum of all elements -> [1 x 1]
};

/// y = x W^T + b (torch.nn.functional.linear) for x [B x in], weight
/// [out x in] and bias [1 x out]; an undefined bias means none. One op:
/// d/dx = g W, d/dW = g^T x, d/db = column sums of g.
/// nn::Error on mismatched shapes.
template <typename T>
autograd::BasicTensor<T> linear(const autograd::BasicTensor<T>& x, const autograd::BasicTensor<T>& weight,
                                const autograd::BasicTensor<T>& bias);

/// The same for a constant sparse batch x [B x in] (autograd::sparse_linear):
/// only the columns of weight that x touches are read and receive gradient.
template <typename T>
autograd::BasicTensor<T> linear(const autograd::SparseMatrix<T>& x, const autograd::BasicTensor<T>& weight,
                                const autograd::BasicTensor<T>& bias);

/// Row-wise softmax (torch.softmax(x, dim=1)). d/dx = y * (g - rowsum(g * y)).
template <typename T>
autograd::BasicTensor<T> softmax(const autograd::BasicTensor<T>& x);

/// Row-wise log-softmax (torch.log_softmax(x, dim=1)).
/// d/dx = g - softmax(x) * rowsum(g).
template <typename T>
autograd::BasicTensor<T> log_softmax(const autograd::BasicTensor<T>& x);

/// Applies a reduction to elementwise losses: the tensor itself, its mean or
/// its sum.
template <typename T>
autograd::BasicTensor<T> reduce(const autograd::BasicTensor<T>& losses, Reduction reduction);

/// Squared error (input - target)^2, reduced (torch.nn.functional.mse_loss).
/// input and target must have the same shape (PyTorch would broadcast with a
/// warning; we refuse). With d = input - target and N elements:
/// d/dinput = 2 d g (None), 2 d g / N (Mean), 2 d g (Sum); d/dtarget = -d/dinput.
template <typename T>
autograd::BasicTensor<T> mse_loss(const autograd::BasicTensor<T>& input, const autograd::BasicTensor<T>& target,
                                  Reduction reduction = Reduction::Mean);

/// Smooth L1 (Huber-like) loss, reduced (torch.nn.functional.smooth_l1_loss):
/// with d = input - target, l(d) = 0.5 d^2 / beta if |d| < beta, else
/// |d| - 0.5 beta; beta = 0 is the L1 loss |d|. One elementwise op before the
/// reduction: dl/dd = d / beta for |d| < beta (so -1 <= dl/dd <= 1), sign(d)
/// otherwise (sign(d), 0 at d = 0, when beta = 0); d/dinput = g dl/dd,
/// d/dtarget = -g dl/dd, then divided by N for Mean.
/// nn::Error for mismatched shapes or a negative beta.
template <typename T>
autograd::BasicTensor<T> smooth_l1_loss(const autograd::BasicTensor<T>& input, const autograd::BasicTensor<T>& target,
                                        Reduction reduction = Reduction::Mean, double beta = 1.0);

/// Huber loss, reduced (torch.nn.functional.huber_loss): with
/// d = input - target, l(d) = 0.5 d^2 if |d| < delta, else
/// delta (|d| - 0.5 delta); huber_loss = delta * smooth_l1_loss(beta = delta).
/// dl/dd = d for |d| <= delta, delta sign(d) outside (PyTorch's backward);
/// d/dinput = g dl/dd, d/dtarget = -g dl/dd, divided by N for Mean.
/// nn::Error for mismatched shapes or delta <= 0 (PyTorch requires delta > 0).
template <typename T>
autograd::BasicTensor<T> huber_loss(const autograd::BasicTensor<T>& input, const autograd::BasicTensor<T>& target,
                                    Reduction reduction = Reduction::Mean, double delta = 1.0);

/// Options of cross_entropy (torch::nn::functional::CrossEntropyFuncOptions).
/// Not a template: one type for float and double.
class CrossEntropyOptions {
 public:
  /// A rescaling weight per class (K entries); empty (the default) means 1.
  CrossEntropyOptions& weight(std::vector<double> w) {
    weight_ = std::move(w);
    return *this;
  }
  const std::vector<double>& weight() const { return weight_; }
  /// Label smoothing in [0, 1]: the target becomes (1 - s) one_hot + s / K.
  CrossEntropyOptions& label_smoothing(double s) {
    label_smoothing_ = s;
    return *this;
  }
  double label_smoothing() const { return label_smoothing_; }
  CrossEntropyOptions& reduction(Reduction r) {
    reduction_ = r;
    return *this;
  }
  Reduction reduction() const { return reduction_; }
  /// A target value whose rows are left out: loss 0, no gradient, not in the
  /// Mean's denominator (PyTorch's default -100).
  CrossEntropyOptions& ignore_index(int i) {
    ignore_index_ = i;
    return *this;
  }
  int ignore_index() const { return ignore_index_; }

 private:
  std::vector<double> weight_;
  double label_smoothing_ = 0.0;
  Reduction reduction_ = Reduction::Mean;
  int ignore_index_ = -100;
};

/// Cross entropy of logits input [N x K] against class indices target
/// (N entries in [0, K) or ignore_index), torch.nn.functional.cross_entropy.
/// With lp = log_softmax(input), w the class weights (1 without weight), s the
/// label smoothing, and m_i = 0 where t_i = ignore_index, 1 elsewhere:
///   l_i = m_i ((1 - s) (-w_{t_i} lp_{i,t_i}) + (s / K) (-sum_c w_c lp_{i,c})).
/// None -> [N x 1] of l_i; Sum -> sum_i l_i; Mean -> sum_i l_i / sum_i m_i w_{t_i}
/// (PyTorch's weighted mean: the number of kept rows without weights; NaN
/// when every row is ignored). One op (ignored rows get no gradient): with
/// a_{ic} = (1 - s) w_{t_i} [c = t_i] + (s / K) w_c (divided by sum w_{t_i}
/// for Mean), d/dinput_{ic} = g_i (softmax_{ic} sum_c' a_{ic'} - a_{ic}).
/// nn::Error for a target of the wrong length or out of range, a weight of
/// the wrong length, or a smoothing outside [0, 1]. An ignore_index inside
/// [0, K) ignores that class's rows, as in PyTorch.
template <typename T>
autograd::BasicTensor<T> cross_entropy(const autograd::BasicTensor<T>& input, const std::vector<int>& target,
                                       const CrossEntropyOptions& options = {});

/// Options of nll_loss (torch::nn::functional::NLLLossFuncOptions).
class NLLLossOptions {
 public:
  /// A weight per class (K entries); empty (the default) means 1.
  NLLLossOptions& weight(std::vector<double> w) {
    weight_ = std::move(w);
    return *this;
  }
  const std::vector<double>& weight() const { return weight_; }
  NLLLossOptions& reduction(Reduction r) {
    reduction_ = r;
    return *this;
  }
  Reduction reduction() const { return reduction_; }
  /// A target value whose rows are left out (PyTorch's default -100), as in
  /// CrossEntropyOptions.
  NLLLossOptions& ignore_index(int i) {
    ignore_index_ = i;
    return *this;
  }
  int ignore_index() const { return ignore_index_; }

 private:
  std::vector<double> weight_;
  Reduction reduction_ = Reduction::Mean;
  int ignore_index_ = -100;
};

/// Negative log-likelihood of log-probabilities input [N x K] at class
/// indices target (torch.nn.functional.nll_loss): l_i = -m_i w_{t_i} input_{i,t_i}
/// with m_i = 0 for an ignored row (t_i = ignore_index), 1 otherwise;
/// None -> [N x 1], Sum, or Mean = sum_i l_i / sum_i m_i w_{t_i}. One op:
/// d/dinput_{i,t_i} = -g_i m_i w_{t_i} (over sum m_i w_{t_i} for Mean), 0 elsewhere.
/// nn::Error as cross_entropy.
template <typename T>
autograd::BasicTensor<T> nll_loss(const autograd::BasicTensor<T>& input, const std::vector<int>& target,
                                  const NLLLossOptions& options = {});

/// Binary cross entropy of probabilities input in [0, 1] against target
/// (torch.nn.functional.binary_cross_entropy):
/// l = -w (t log p + (1 - t) log(1 - p)), each log clamped to >= -100 as
/// PyTorch does; then reduced (Mean over all elements). `weight` is undefined
/// (1) or broadcasts to input's shape ([1 x n], [B x 1], same shape); it is a
/// constant. One elementwise op: d/dp = g w (p - t) / max(p (1 - p), 1e-12)
/// (PyTorch's backward), d/dt = g w (log(1 - p) - log p) with the clamped logs.
/// nn::Error for mismatched shapes or an input outside [0, 1].
template <typename T>
autograd::BasicTensor<T> binary_cross_entropy(const autograd::BasicTensor<T>& input,
                                              const autograd::BasicTensor<T>& target,
                                              Reduction reduction = Reduction::Mean,
                                              const autograd::BasicTensor<T>& weight = {});

/// Binary cross entropy of logits x against target t
/// (torch.nn.functional.binary_cross_entropy_with_logits), in PyTorch's stable
/// form with q = (pos_weight - 1) t + 1 (q = 1 without pos_weight):
/// l = w ((1 - t) x + q (log1p(exp(-|x|)) + max(-x, 0))), then reduced.
/// `weight` broadcasts to x's shape; `pos_weight` broadcasts to x's shape (a
/// [1 x n] row: one per class); both are constants, undefined means none.
/// One elementwise op: d/dx = g w ((1 - t) - q sigmoid(-x)) (= g w (sigmoid(x) - t)
/// without pos_weight), d/dt = g w ((pos_weight - 1) softplus(-x) - x).
template <typename T>
autograd::BasicTensor<T> binary_cross_entropy_with_logits(const autograd::BasicTensor<T>& input,
                                                          const autograd::BasicTensor<T>& target,
                                                          Reduction reduction = Reduction::Mean,
                                                          const autograd::BasicTensor<T>& weight = {},
                                                          const autograd::BasicTensor<T>& pos_weight = {});

/// Layer normalisation over each row of x [B x F]
/// (torch.nn.functional.layer_norm(x, (F,), weight, bias, eps)):
///   mu_i = mean_j x_ij,  var_i = mean_j (x_ij - mu_i)^2 (biased),
///   xhat = (x - mu) / sqrt(var + eps),  y = xhat w + b,
/// with weight and bias [1 x F] rows (undefined: none). One op: with
/// gh = g w (g without weight) and rstd = 1 / sqrt(var + eps),
///   d/dx_ij = rstd (gh_ij - mean_j gh_ij - xhat_ij mean_j (gh_ij xhat_ij)),
///   d/dw = colsum(g xhat), d/db = colsum(g).
/// nn::Error for a weight or bias that is not [1 x F], or eps < 0.
template <typename T>
autograd::BasicTensor<T> layer_norm(const autograd::BasicTensor<T>& x, const autograd::BasicTensor<T>& weight = {},
                                    const autograd::BasicTensor<T>& bias = {}, double eps = 1e-5);

/// Rows of a table: indices (N entries in [0, K)) and weight [K x D] ->
/// [N x D], row i = weight row indices[i] (torch.nn.functional.embedding).
/// One op whose backward adds g's row i into row indices[i] of the weight's
/// gradient in place (ctx.buffer: only the rows looked up are touched, O(N D)),
/// except the padding_idx row, which gets none (PyTorch's padding_idx).
/// nn::Error for an index out of range.
template <typename T>
autograd::BasicTensor<T> embedding(const std::vector<int>& indices, const autograd::BasicTensor<T>& weight,
                                   std::optional<Eigen::Index> padding_idx = std::nullopt);

/// Entropy of the softmax distribution of each row of `logits` [B x K]
/// -> [B x 1]: H = -sum_j p_j log p_j with log p = log_softmax(logits)
/// (torch.distributions.Categorical(logits=...).entropy()). A category whose
/// log-probability is -inf (a masked logit) contributes 0, as in PyTorch.
/// d/dlogits_j = -g p_j (log p_j + H).
template <typename T>
autograd::BasicTensor<T> entropy(const autograd::BasicTensor<T>& logits);

/// The entropy of rows given their log-probabilities lp [B x K] -> [B x 1]
/// (the part of entropy() after the log_softmax; shared with Categorical):
/// H_i = -sum_j exp(lp_ij) lp_ij over the entries that are not -inf. One op:
/// dH_i/dlp_ij = -g_i exp(lp_ij) (lp_ij + 1), and 0 where lp_ij = -inf.
template <typename T>
autograd::BasicTensor<T> entropy_from_log_probs(const autograd::BasicTensor<T>& log_probs);

}  // namespace nn::functional
