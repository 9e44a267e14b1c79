#pragma once
/// nn::functional: stateless building blocks with PyTorch's semantics
/// (torch.nn.functional): linear layers, row-wise softmax, losses, entropy.
///
/// Shapes are 2-D and row-major: a row is a sample. The derivative of each
/// function is stated in its comment, with `g` the upstream gradient of the
/// result. Instantiated for float and double. Errors are nn::Error and name
/// the function, the argument and the shapes.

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
