#pragma once
/// The rollout's inference kernels: tiny dense/sparse layers evaluated on raw
/// parameter values into caller-owned buffers, with no graph, no allocation
/// and no virtual call.
///
/// Note [rollout without a tape]
/// Parameters change only at update time, so a rollout needs only each step's
/// action (docs/selfplay.md, Batches and schedule). Recording a graph per step would allocate a node per op;
/// instead these kernels read the parameter matrices directly, and the update
/// re-evaluates the whole batch on the tape in one batched pass. The two paths
/// compute the same function; a test checks the batched loss and gradients
/// against a step-by-step tape evaluation.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cmath>
#include <cstdint>
#include <random>
#include <span>

#include "autograd/tensor.h"
#include "nn/init.h"
#include "selfplay/config.h"

namespace selfplay::kernels {

template <typename T>
using Matrix = autograd::Matrix<T>;

template <typename T>
inline T activate(T v, Activation act) {
  switch (act) {
    case Activation::Relu:
      return v > T(0) ? v : T(0);
    case Activation::Tanh:
      return std::tanh(v);
    case Activation::ReluTanh: {
      const T t = std::tanh(v);
      return t > T(0) ? t : T(0);
    }
  }
  return v;
}

/// The activation of Alice's memory encodings for a network whose features
/// use `act`: the same, except relu-tanh, whose encodings are tanh only
/// (the reference code's memory path skips the outer relu; B5).
inline Activation encoding_activation(Activation act) { return act == Activation::ReluTanh ? Activation::Tanh : act; }

/// h = act(W x + b) for a 0/1 input given by the sorted indices of its ones,
/// in two parts: `first` (columns as given) and `second` (columns shifted by
/// `offset`). `Wt` is W transposed ([in x F], row-major, so each one reads a
/// contiguous row); `b` has F entries.
template <typename T>
void sparse_features(const Matrix<T>& Wt, const T* b, std::span<const std::int32_t> first,
                     std::span<const std::int32_t> second, Eigen::Index offset, Activation act, T* h) {
  const Eigen::Index F = Wt.cols();
  for (Eigen::Index f = 0; f < F; ++f) h[f] = b[f];
  for (std::int32_t j : first) {
    const T* row = Wt.data() + static_cast<Eigen::Index>(j) * F;
    for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
  }
  for (std::int32_t j : second) {
    const T* row = Wt.data() + (static_cast<Eigen::Index>(j) + offset) * F;
    for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
  }
  for (Eigen::Index f = 0; f < F; ++f) h[f] = activate(h[f], act);
}

/// h = act(W [x1 ; x2] + b) for dense parts x1 (n1 values) and x2 (n2 values,
/// or none when `x2` is null: zeros). W is [F x in] row-major.
template <typename T>
void dense_features(const Matrix<T>& W, const T* b, const double* x1, Eigen::Index n1, const double* x2,
                    Eigen::Index n2, Activation act, T* h) {
  const Eigen::Index F = W.rows();
  for (Eigen::Index f = 0; f < F; ++f) {
    const T* row = W.data() + f * W.cols();
    T acc = b[f];
    for (Eigen::Index i = 0; i < n1; ++i) acc += row[i] * static_cast<T>(x1[i]);
    if (x2 != nullptr) {
      for (Eigen::Index i = 0; i < n2; ++i) acc += row[n1 + i] * static_cast<T>(x2[i]);
    }
    h[f] = activate(acc, act);
  }
}

/// y = W x + b for W [out x in] row-major.
template <typename T>
void linear(const Matrix<T>& W, const T* b, const T* x, T* y) {
  const Eigen::Index out = W.rows(), in = W.cols();
  for (Eigen::Index o = 0; o < out; ++o) {
    const T* row = W.data() + o * in;
    T acc = b[o];
    for (Eigen::Index i = 0; i < in; ++i) acc += row[i] * x[i];
    y[o] = acc;
  }
}

/// The largest action count the rollout kernels handle (checked by the agent).
inline constexpr int kMaxActions = 64;

/// Samples an index from softmax(logits[0..n)) by inverse CDF (in double, with
/// the max subtracted for stability), 1 <= n <= kMaxActions. Never returns an
/// index of probability 0.
template <typename T>
int sample_softmax(const T* logits, int n, std::mt19937_64& rng);

/// The unnormalised probabilities sample_softmax draws from, exp(logit -
/// max) in double, into `probs` (n entries); returns their sum. Their ratios
/// are softmax(logits); the rollout-equals-tape test compares them.
template <typename T>
double softmax_weights(const T* logits, int n, double* probs) {
  double mx = static_cast<double>(logits[0]);
  for (int i = 1; i < n; ++i) mx = std::max(mx, static_cast<double>(logits[i]));
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    probs[i] = std::exp(static_cast<double>(logits[i]) - mx);
    total += probs[i];
  }
  return total;
}

template <typename T>
int sample_softmax(const T* logits, int n, std::mt19937_64& rng) {
  double probs[kMaxActions];
  const double total = softmax_weights(logits, n, probs);
  const double u = nn::init::uniform01(rng) * total;
  double acc = 0.0;
  for (int i = 0; i < n; ++i) {
    acc += probs[i];
    if (u < acc) return i;
  }
  for (int i = n - 1; i >= 0; --i) {
    if (probs[i] > 0) return i;
  }
  return n - 1;
}

/// One LSTMCell step in PyTorch's layout (gates i, f, g, o stacked in rows of
/// W_ih [4H x in] and W_hh [4H x H]; biases [1 x 4H]), in place on h and c.
/// `gates` is scratch of 4H entries.
template <typename T>
void lstm_step(const Matrix<T>& W_ih, const Matrix<T>& W_hh, const Matrix<T>& b_ih, const Matrix<T>& b_hh, const T* x,
               T* h, T* c, T* gates) {
  const Eigen::Index H = W_hh.cols(), in = W_ih.cols();
  for (Eigen::Index r = 0; r < 4 * H; ++r) {
    T acc = b_ih(0, r) + b_hh(0, r);
    const T* wi = W_ih.data() + r * in;
    for (Eigen::Index k = 0; k < in; ++k) acc += wi[k] * x[k];
    const T* wh = W_hh.data() + r * H;
    for (Eigen::Index k = 0; k < H; ++k) acc += wh[k] * h[k];
    gates[r] = acc;
  }
  auto sig = [](T v) { return T(1) / (T(1) + std::exp(-v)); };
  for (Eigen::Index k = 0; k < H; ++k) {
    const T i = sig(gates[k]);
    const T f = sig(gates[H + k]);
    const T g = std::tanh(gates[2 * H + k]);
    const T o = sig(gates[3 * H + k]);
    c[k] = f * c[k] + i * g;
    h[k] = o * std::tanh(c[k]);
  }
}

}  // namespace selfplay::kernels
