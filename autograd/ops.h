#pragma once
/// Differentiable operations on BasicTensor<T>.
///
/// Each op checks shapes, computes its value, and records its backward formula
/// beside it (ops.cpp). The derivative is stated in each doc comment, with `g`
/// the upstream gradient of the result. Elementwise binary ops broadcast a
/// dimension of size 1 (a [1 x N] bias row over a [B x N] batch, a [B x 1]
/// column, a [1 x 1] scalar); their gradients are summed back to each
/// operand's shape. Instantiated for float and double.
///
/// Note [scalar arguments]: a scalar parameter is `std::type_identity_t<T>`,
/// so T comes from the tensor alone and any arithmetic literal converts:
/// `pow(x, 2)`, `clamp(x, 0, 1)` and `mul_scalar(x, 0.5)` compile for a float
/// `Tensor` as for a `TensorD`. Likewise concat_cols / concat_rows take a
/// brace list, `concat_cols({a, b})`, without naming T.

#include <initializer_list>
#include <tuple>
#include <type_traits>
#include <vector>

#include "autograd/tensor.h"

namespace autograd {

// --- elementwise arithmetic ------------------------------------------------

/// a + b (broadcasting). d/da = g, d/db = g.
template <typename T>
BasicTensor<T> add(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// a - b (broadcasting). d/da = g, d/db = -g.
template <typename T>
BasicTensor<T> sub(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// a * b elementwise (broadcasting). d/da = g * b, d/db = g * a.
template <typename T>
BasicTensor<T> mul(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// a / b elementwise (broadcasting). d/da = g / b, d/db = -g * a / b^2.
template <typename T>
BasicTensor<T> div(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// -a. d/da = -g.
template <typename T>
BasicTensor<T> neg(const BasicTensor<T>& a);
/// a + s. d/da = g.
template <typename T>
BasicTensor<T> add_scalar(const BasicTensor<T>& a, std::type_identity_t<T> s);
/// a * s. d/da = s g.
template <typename T>
BasicTensor<T> mul_scalar(const BasicTensor<T>& a, std::type_identity_t<T> s);
/// s / a. d/da = -s g / a^2.
template <typename T>
BasicTensor<T> rdiv_scalar(std::type_identity_t<T> s, const BasicTensor<T>& a);

template <typename T>
BasicTensor<T> operator+(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return add(a, b);
}
template <typename T>
BasicTensor<T> operator-(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return sub(a, b);
}
template <typename T>
BasicTensor<T> operator*(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return mul(a, b);
}
template <typename T>
BasicTensor<T> operator/(const BasicTensor<T>& a, const BasicTensor<T>& b) {
  return div(a, b);
}
template <typename T>
BasicTensor<T> operator-(const BasicTensor<T>& a) {
  return neg(a);
}
template <typename T>
BasicTensor<T> operator+(const BasicTensor<T>& a, T s) {
  return add_scalar(a, s);
}
template <typename T>
BasicTensor<T> operator+(T s, const BasicTensor<T>& a) {
  return add_scalar(a, s);
}
template <typename T>
BasicTensor<T> operator-(const BasicTensor<T>& a, T s) {
  return add_scalar(a, -s);
}
template <typename T>
BasicTensor<T> operator-(T s, const BasicTensor<T>& a) {
  return add_scalar(neg(a), s);
}
template <typename T>
BasicTensor<T> operator*(const BasicTensor<T>& a, T s) {
  return mul_scalar(a, s);
}
template <typename T>
BasicTensor<T> operator*(T s, const BasicTensor<T>& a) {
  return mul_scalar(a, s);
}
template <typename T>
BasicTensor<T> operator/(const BasicTensor<T>& a, T s) {
  return mul_scalar(a, T(1) / s);
}
template <typename T>
BasicTensor<T> operator/(T s, const BasicTensor<T>& a) {
  return rdiv_scalar(s, a);
}

// Non-template overloads so that `x * 2.0` and `0.5f * t` deduce cleanly.
inline TensorD operator*(const TensorD& a, double s) { return mul_scalar(a, s); }
inline TensorD operator*(double s, const TensorD& a) { return mul_scalar(a, s); }
inline TensorD operator+(const TensorD& a, double s) { return add_scalar(a, s); }
inline TensorD operator+(double s, const TensorD& a) { return add_scalar(a, s); }
inline TensorD operator-(const TensorD& a, double s) { return add_scalar(a, -s); }
inline TensorD operator-(double s, const TensorD& a) { return add_scalar(neg(a), s); }
inline TensorD operator/(const TensorD& a, double s) { return mul_scalar(a, 1.0 / s); }
inline TensorD operator/(double s, const TensorD& a) { return rdiv_scalar(s, a); }
inline Tensor operator*(const Tensor& a, float s) { return mul_scalar(a, s); }
inline Tensor operator*(float s, const Tensor& a) { return mul_scalar(a, s); }
inline Tensor operator+(const Tensor& a, float s) { return add_scalar(a, s); }
inline Tensor operator+(float s, const Tensor& a) { return add_scalar(a, s); }
inline Tensor operator-(const Tensor& a, float s) { return add_scalar(a, -s); }
inline Tensor operator-(float s, const Tensor& a) { return add_scalar(neg(a), s); }
inline Tensor operator/(const Tensor& a, float s) { return mul_scalar(a, 1.0f / s); }
inline Tensor operator/(float s, const Tensor& a) { return rdiv_scalar(s, a); }

// --- linear algebra ----------------------------------------------------------

/// a [m x k] times b [k x n] -> [m x n]. d/da = g b^T, d/db = a^T g.
/// ShapeError: `matmul: a is [3 x 5] but b is [4 x 2]; a.cols must equal b.rows`.
template <typename T>
BasicTensor<T> matmul(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// a^T. d/da = g^T.
template <typename T>
BasicTensor<T> transpose(const BasicTensor<T>& a);

// --- reductions -------------------------------------------------------------

/// Sum of all entries -> [1 x 1]. d/da = g (broadcast).
template <typename T>
BasicTensor<T> sum(const BasicTensor<T>& a);
/// Sum over dimension `dim` as in torch.sum(a, dim, keepdim=True):
/// dim 0 sums each column -> [1 x n]; dim 1 sums each row -> [m x 1].
/// d/da = g broadcast back. ValueError for another dim.
template <typename T>
BasicTensor<T> sum(const BasicTensor<T>& a, int dim);
/// Mean of all entries -> [1 x 1]. d/da = g / (m n).
template <typename T>
BasicTensor<T> mean(const BasicTensor<T>& a);
/// Mean over `dim` (0: per column -> [1 x n]; 1: per row -> [m x 1]).
template <typename T>
BasicTensor<T> mean(const BasicTensor<T>& a, int dim);

// --- indices, max and min (PyTorch's argmax, max(dim), ...) -------------------
//
// Note [index tensors]: an index is returned as a constant tensor of T
// holding whole numbers (exact in float up to 2^24), so that it combines with
// the comparisons below: `mean(eq(argmax(logits, 1, true), labels))` is the
// accuracy. Along a dim, keepdim = true gives PyTorch's keepdim shape ([1 x n]
// for dim 0, [m x 1] for dim 1); keepdim = false gives PyTorch's 1-D result as
// a row, msp's convention for 1-D values ([1 x n] for dim 0, [1 x m] for dim 1).
// Ties resolve to the first index and NaN counts as the largest (and the
// smallest) value, as in PyTorch.

/// The flat row-major index of the largest entry -> [1 x 1] (torch.argmax(a)).
/// No gradient. ValueError for an empty tensor.
template <typename T>
BasicTensor<T> argmax(const BasicTensor<T>& a);
/// The index of the largest entry along `dim` (torch.argmax(a, dim, keepdim)):
/// dim 0 -> one row index per column, dim 1 -> one column index per row;
/// shapes as Note [index tensors]. No gradient. ValueError for another dim.
template <typename T>
BasicTensor<T> argmax(const BasicTensor<T>& a, int dim, bool keepdim = false);
/// The flat index of the smallest entry -> [1 x 1] (torch.argmin(a)).
template <typename T>
BasicTensor<T> argmin(const BasicTensor<T>& a);
/// The index of the smallest entry along `dim` (torch.argmin(a, dim, keepdim)).
template <typename T>
BasicTensor<T> argmin(const BasicTensor<T>& a, int dim, bool keepdim = false);
/// The largest entry -> [1 x 1] (torch.max(a)). d/da = g / k at each of the
/// k entries equal to the maximum (PyTorch 1.13 spreads the gradient evenly
/// over ties), 0 elsewhere.
template <typename T>
BasicTensor<T> max(const BasicTensor<T>& a);
/// The smallest entry -> [1 x 1] (torch.min(a)); gradient as max(a).
template <typename T>
BasicTensor<T> min(const BasicTensor<T>& a);
/// (values, indices) of the largest entry along `dim` (torch.max(a, dim,
/// keepdim)): `auto [v, i] = max(x, 1, true);`. values gets the gradient:
/// d/da at the chosen index = g, 0 elsewhere; indices is a constant (Note
/// [index tensors]).
template <typename T>
std::tuple<BasicTensor<T>, BasicTensor<T>> max(const BasicTensor<T>& a, int dim, bool keepdim = false);
/// (values, indices) of the smallest entry along `dim` (torch.min(a, dim, keepdim)).
template <typename T>
std::tuple<BasicTensor<T>, BasicTensor<T>> min(const BasicTensor<T>& a, int dim, bool keepdim = false);

// --- comparisons (masks, no gradient) ------------------------------------------

/// 1 where a == b, else 0 (broadcasting; torch.eq). A constant: no gradient.
template <typename T>
BasicTensor<T> eq(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// 1 where a != b (torch.ne).
template <typename T>
BasicTensor<T> ne(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// 1 where a > b (torch.gt).
template <typename T>
BasicTensor<T> gt(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// 1 where a < b (torch.lt).
template <typename T>
BasicTensor<T> lt(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// 1 where a >= b (torch.ge).
template <typename T>
BasicTensor<T> ge(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// 1 where a <= b (torch.le).
template <typename T>
BasicTensor<T> le(const BasicTensor<T>& a, const BasicTensor<T>& b);
/// The same against a scalar: `gt(x, 0)` (torch.gt(x, 0)).
template <typename T>
BasicTensor<T> eq(const BasicTensor<T>& a, std::type_identity_t<T> s);
template <typename T>
BasicTensor<T> ne(const BasicTensor<T>& a, std::type_identity_t<T> s);
template <typename T>
BasicTensor<T> gt(const BasicTensor<T>& a, std::type_identity_t<T> s);
template <typename T>
BasicTensor<T> lt(const BasicTensor<T>& a, std::type_identity_t<T> s);
template <typename T>
BasicTensor<T> ge(const BasicTensor<T>& a, std::type_identity_t<T> s);
template <typename T>
BasicTensor<T> le(const BasicTensor<T>& a, std::type_identity_t<T> s);

/// a where mask is nonzero, else b (torch.where(mask, a, b)); mask, a and b
/// broadcast together. d/da = g where mask, 0 elsewhere; d/db = g where not
/// mask; both summed back to their shapes. mask gets no gradient.
template <typename T>
BasicTensor<T> where(const BasicTensor<T>& mask, const BasicTensor<T>& a, const BasicTensor<T>& b);

// --- elementwise functions --------------------------------------------------

/// max(a, 0). d/da = g where a > 0, else 0 (PyTorch's choice at 0).
template <typename T>
BasicTensor<T> relu(const BasicTensor<T>& a);
/// tanh(a). d/da = g (1 - y^2).
template <typename T>
BasicTensor<T> tanh(const BasicTensor<T>& a);
/// 1 / (1 + exp(-a)). d/da = g y (1 - y).
template <typename T>
BasicTensor<T> sigmoid(const BasicTensor<T>& a);
/// exp(a). d/da = g y.
template <typename T>
BasicTensor<T> exp(const BasicTensor<T>& a);
/// log(a). d/da = g / a.
template <typename T>
BasicTensor<T> log(const BasicTensor<T>& a);
/// min(max(a, lo), hi). d/da = g where lo <= a <= hi, else 0 (PyTorch).
template <typename T>
BasicTensor<T> clamp(const BasicTensor<T>& a, std::type_identity_t<T> lo, std::type_identity_t<T> hi);
/// a^p for a scalar exponent. d/da = g p a^(p-1).
template <typename T>
BasicTensor<T> pow(const BasicTensor<T>& a, std::type_identity_t<T> p);
/// a^2. d/da = 2 g a.
template <typename T>
BasicTensor<T> square(const BasicTensor<T>& a);
/// |a|. d/da = g sign(a) (0 at 0, as PyTorch).
template <typename T>
BasicTensor<T> abs(const BasicTensor<T>& a);

/// sqrt(a) (torch.sqrt). d/da = g / (2 y) (inf at a = 0, as PyTorch).
template <typename T>
BasicTensor<T> sqrt(const BasicTensor<T>& a);
/// log(1 + a), accurate near 0 (torch.log1p). d/da = g / (1 + a).
template <typename T>
BasicTensor<T> log1p(const BasicTensor<T>& a);
/// exp(a) - 1, accurate near 0 (torch.expm1). d/da = g (y + 1).
template <typename T>
BasicTensor<T> expm1(const BasicTensor<T>& a);
/// log(1 + exp(beta a)) / beta, or a where beta a > threshold
/// (torch.nn.functional.softplus). With z = exp(beta a):
/// d/da = g z / (z + 1), or g where beta a > threshold.
/// ValueError for beta <= 0 (PyTorch would divide by it).
template <typename T>
BasicTensor<T> softplus(const BasicTensor<T>& a, std::type_identity_t<T> beta = 1,
                        std::type_identity_t<T> threshold = 20);
/// The Gaussian error linear unit (torch.nn.functional.gelu).
/// approximate "none": y = a Phi(a) = a (1 + erf(a / sqrt 2)) / 2,
/// d/da = g (Phi(a) + a phi(a)) with phi(a) = exp(-a^2 / 2) / sqrt(2 pi);
/// approximate "tanh": y = a (1 + tanh(u)) / 2 with u = sqrt(2 / pi) (a + 0.044715 a^3),
/// d/da = g ((1 + tanh u) / 2 + a (1 - tanh^2 u) sqrt(2 / pi) (1 + 3 0.044715 a^2) / 2).
/// ValueError for another `approximate`.
template <typename T>
BasicTensor<T> gelu(const BasicTensor<T>& a, const char* approximate = "none");
/// a where a > 0, else negative_slope a (torch.nn.functional.leaky_relu).
/// d/da = g where a > 0, else negative_slope g.
template <typename T>
BasicTensor<T> leaky_relu(const BasicTensor<T>& a, std::type_identity_t<T> negative_slope = T(0.01));
/// a where a > 0, else alpha (exp(a) - 1) (torch.nn.functional.elu).
/// d/da = g where a > 0, else g alpha exp(a).
template <typename T>
BasicTensor<T> elu(const BasicTensor<T>& a, std::type_identity_t<T> alpha = 1);

// --- row-wise softmax ---------------------------------------------------------

/// Softmax of each row, computed as exp(a - rowmax) / sum (stable).
/// d/da = y * (g - rowsum(g * y)).
template <typename T>
BasicTensor<T> softmax(const BasicTensor<T>& a);
/// Log-softmax of each row: a - rowmax - log(sum(exp(a - rowmax))).
/// d/da = g - softmax(a) * rowsum(g).
template <typename T>
BasicTensor<T> log_softmax(const BasicTensor<T>& a);

// --- structure --------------------------------------------------------------

/// Side-by-side concatenation [a | b | ...]; every part has the same rows.
/// d/dpart = the matching column block of g.
template <typename T>
BasicTensor<T> concat_cols(const std::vector<BasicTensor<T>>& parts);
/// Stacked concatenation; every part has the same cols. d/dpart = row block of g.
template <typename T>
BasicTensor<T> concat_rows(const std::vector<BasicTensor<T>>& parts);
/// concat_cols of a brace list: `concat_cols({a, b})`.
template <typename T>
BasicTensor<T> concat_cols(std::initializer_list<BasicTensor<T>> parts) {
  return concat_cols(std::vector<BasicTensor<T>>(parts));
}
/// concat_rows of a brace list: `concat_rows({a, b})`.
template <typename T>
BasicTensor<T> concat_rows(std::initializer_list<BasicTensor<T>> parts) {
  return concat_rows(std::vector<BasicTensor<T>>(parts));
}
/// Columns [start, start + count) of a. d/da = g placed in those columns.
template <typename T>
BasicTensor<T> slice_cols(const BasicTensor<T>& a, Eigen::Index start, Eigen::Index count);
/// Rows [start, start + count) of a. d/da = g placed in those rows.
template <typename T>
BasicTensor<T> slice_rows(const BasicTensor<T>& a, Eigen::Index start, Eigen::Index count);
/// One entry per row: y(i, 0) = a(i, index[i]) -> [B x 1] (the log-probability
/// of each chosen action). d/da(i, index[i]) = g(i, 0), 0 elsewhere.
/// ValueError when index has the wrong length or an entry is out of range.
template <typename T>
BasicTensor<T> pick(const BasicTensor<T>& a, const std::vector<int>& index);

}  // namespace autograd
