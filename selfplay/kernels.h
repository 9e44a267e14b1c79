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
#include <cstring>
#include <random>
#include <span>

#include "autograd/simd_blocks.h"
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

namespace detail {

// Note [sparse rows in registers]
// The sparse first layer adds, for each output f, b[f] and then row j of Wt
// for every one j, in the order given. Written as one loop over the ones with
// an inner loop over f, `h` stays in memory: F is a run-time size and `h` may
// alias Wt, so every one loads and stores all of h (about 4,900 instructions
// per call at F = 50 and 40 ones). Here a block of up to 13 SIMD vectors of
// h lives in local accumulators, which the compiler keeps in registers, and
// the ones are walked once per block. Each lane still adds the same values in
// the same order, so h is bit-identical to the plain loop's (the kernels
// test checks it against that loop for F = 1 .. 70). When F is not a multiple
// of the lane count, the row's last vector starts at F - lanes and overlaps
// the one before it: the overlapped lanes compute the same sums again and
// store the same values (autograd/simd_blocks.h holds the vector type and the
// walk in blocks).
using autograd::simd::simd_load;
using autograd::simd::SimdVec;

// Columns [c0, c0 + NV lanes) of h (the last vector at `last` when this block
// ends the row), from the bias and the rows of the ones.
template <typename T, int NV>
void sparse_block(const T* wt, Eigen::Index F, const T* b, std::span<const std::int32_t> first,
                  std::span<const std::int32_t> second, Eigen::Index offset, Eigen::Index c0, Eigen::Index last, T* h) {
  using V = typename SimdVec<T>::type;
  constexpr Eigen::Index L = sizeof(V) / sizeof(T);
  Eigen::Index col[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) col[k] = k + 1 == NV ? last : c0 + k * L;
  V acc[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) acc[k] = simd_load<V>(b + col[k]);
  for (std::int32_t j : first) {
    const T* row = wt + static_cast<Eigen::Index>(j) * F;
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += simd_load<V>(row + col[k]);
  }
  for (std::int32_t j : second) {
    const T* row = wt + (static_cast<Eigen::Index>(j) + offset) * F;
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += simd_load<V>(row + col[k]);
  }
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) std::memcpy(h + col[k], &acc[k], sizeof(V));
}

}  // namespace detail

/// h = act(W x + b) for a 0/1 input given by the sorted indices of its ones,
/// in two parts: `first` (columns as given) and `second` (columns shifted by
/// `offset`). `Wt` is W transposed ([in x F], row-major, so each one reads a
/// contiguous row); `b` has F entries. Each h[f] is b[f] plus the rows in the
/// order of the ones (Note [sparse rows in registers]); `h` must not overlap
/// `Wt` or `b`.
template <typename T>
void sparse_features(const Matrix<T>& Wt, const T* b, std::span<const std::int32_t> first,
                     std::span<const std::int32_t> second, Eigen::Index offset, Activation act, T* h) {
  const Eigen::Index F = Wt.cols();
  constexpr Eigen::Index L = autograd::simd::kSimdLanes<T>;
  if (F < L) {
    for (Eigen::Index f = 0; f < F; ++f) h[f] = b[f];
    for (std::int32_t j : first) {
      const T* row = Wt.data() + static_cast<Eigen::Index>(j) * F;
      for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
    }
    for (std::int32_t j : second) {
      const T* row = Wt.data() + (static_cast<Eigen::Index>(j) + offset) * F;
      for (Eigen::Index f = 0; f < F; ++f) h[f] += row[f];
    }
  } else {
    // One pass over the ones for F <= 52 floats (maze's F = 50), a few for larger F.
    autograd::simd::for_each_simd_block<T>(F, [&]<int NV>(Eigen::Index c0, Eigen::Index last) {
      detail::sparse_block<T, NV>(Wt.data(), F, b, first, second, offset, c0, last, h);
    });
  }
  for (Eigen::Index f = 0; f < F; ++f) h[f] = activate(h[f], act);
}

namespace detail {

// Note [transposed weights in lanes]
// A dense layer y = b + W x with W [out x in] row-major sums each output as
// one sequential dot product, a scalar loop per row (the LSTM's 200 gate
// rows, the actor's 11). With the weight transposed ([in x out], each input's
// weights contiguous), a block of up to 13 SIMD vectors of outputs sits in
// registers, each lane one output, and every input adds its weights times
// x[i] into the block: lane o still computes b[o] (+ b2[o]), then + w[o][0]
// x[0], + w[o][1] x[1], ..., in input order, each product rounded before its
// addition (-ffp-contract=off), so y is bit-identical to the row loop's. A
// second part (W2, x2) continues the same sums (the LSTM's W_hh h after
// W_ih x). The last vector overlaps as in Note [sparse rows in registers].
// Below the lane count (Acrobot's 3 actions) the outputs are scalars in
// registers, at a compile-time width, adding in the same order.
template <typename T, int NV>
void dense_t_block(const T* b, const T* b2, const T* wt, const T* x, Eigen::Index in, const T* wt2, const T* x2,
                   Eigen::Index in2, Eigen::Index out, Eigen::Index c0, Eigen::Index last, T* y) {
  using V = typename SimdVec<T>::type;
  constexpr Eigen::Index L = sizeof(V) / sizeof(T);
  Eigen::Index col[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) col[k] = k + 1 == NV ? last : c0 + k * L;
  V acc[NV];
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) acc[k] = simd_load<V>(b + col[k]);
  if (b2 != nullptr) {
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += simd_load<V>(b2 + col[k]);
  }
  for (Eigen::Index i = 0; i < in; ++i) {
    const T xi = x[i];
    const T* row = wt + i * out;
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += simd_load<V>(row + col[k]) * xi;
  }
  for (Eigen::Index i = 0; i < in2; ++i) {
    const T xi = x2[i];
    const T* row = wt2 + i * out;
#pragma GCC unroll 16
    for (int k = 0; k < NV; ++k) acc[k] += simd_load<V>(row + col[k]) * xi;
  }
#pragma GCC unroll 16
  for (int k = 0; k < NV; ++k) std::memcpy(y + col[k], &acc[k], sizeof(V));
}

// y[o] = b[o] (+ b2[o]) + sum_i wt[i][o] x[i] + sum_i wt2[i][o] x2[i], each
// output summed in that order (Note [transposed weights in lanes]). wt is
// [in x out], wt2 [in2 x out] (or null with in2 = 0), b2 may be null; y must
// not overlap the inputs.
template <typename T>
void dense_transposed(const T* b, const T* b2, const T* wt, const T* x, Eigen::Index in, const T* wt2, const T* x2,
                      Eigen::Index in2, Eigen::Index out, T* y) {
  constexpr Eigen::Index L = autograd::simd::kSimdLanes<T>;
  if (out < L) {
    // A compile-time width, so that the O sums stay in registers.
    auto narrow = [&]<int O>() {
      if (out != O) return;
      T acc[O];
      for (int o = 0; o < O; ++o) acc[o] = b2 != nullptr ? b[o] + b2[o] : b[o];
      for (Eigen::Index i = 0; i < in; ++i) {
        for (int o = 0; o < O; ++o) acc[o] += wt[i * O + o] * x[i];
      }
      for (Eigen::Index i = 0; i < in2; ++i) {
        for (int o = 0; o < O; ++o) acc[o] += wt2[i * O + o] * x2[i];
      }
      for (int o = 0; o < O; ++o) y[o] = acc[o];
    };
    narrow.template operator()<1>();
    if constexpr (L > 2) {
      narrow.template operator()<2>();
      narrow.template operator()<3>();
    }
    return;
  }
  autograd::simd::for_each_simd_block<T>(out, [&]<int NV>(Eigen::Index c0, Eigen::Index last) {
    dense_t_block<T, NV>(b, b2, wt, x, in, wt2, x2, in2, out, c0, last, y);
  });
}

}  // namespace detail

namespace detail {

// Note [dense inputs of fixed width]
// Acrobot's first layer is 10 rows of 6 (or 12) weights, so the generic loop
// spends most of its instructions around the multiplications: converting the
// same double inputs to T once per row, the run-time trip counts, and the
// activation's switch inside the row loop. For the environments' widths (up
// to 8) this version converts the inputs once and unrolls the rows at a
// compile-time width; the activation runs after the sums, once the switch is
// hoisted. Each h[f] is still b[f] + w0 x0 + w1 x1 + ... in input order with
// the same conversions, so it is bit-identical to the generic loop (checked
// in the kernels test).
template <typename T, int N>
void dense_features_fixed(const Matrix<T>& W, const T* b, const double* x1, const double* x2, Activation act, T* h) {
  T x[2 * N];
  for (int i = 0; i < N; ++i) x[i] = static_cast<T>(x1[i]);
  if (x2 != nullptr) {
    for (int i = 0; i < N; ++i) x[N + i] = static_cast<T>(x2[i]);
  }
  const Eigen::Index F = W.rows(), stride = W.cols();
  for (Eigen::Index f = 0; f < F; ++f) {
    const T* row = W.data() + f * stride;
    T acc = b[f];
    for (int i = 0; i < N; ++i) acc += row[i] * x[i];
    if (x2 != nullptr) {
      for (int i = 0; i < N; ++i) acc += row[N + i] * x[N + i];
    }
    h[f] = acc;
  }
  switch (act) {
    case Activation::Relu:
      for (Eigen::Index f = 0; f < F; ++f) h[f] = activate(h[f], Activation::Relu);
      break;
    case Activation::Tanh:
    case Activation::ReluTanh:
      for (Eigen::Index f = 0; f < F; ++f) h[f] = activate(h[f], act);
      break;
  }
}

}  // namespace detail

/// h = act(W [x1 ; x2] + b) for dense parts x1 (n1 values) and x2 (n2 values,
/// or none when `x2` is null: zeros). W is [F x in] row-major; `h` must not
/// overlap W or b. Each h[f] sums b[f], then the products in input order
/// (Note [dense inputs of fixed width] for the widths up to 8).
template <typename T>
void dense_features(const Matrix<T>& W, const T* b, const double* x1, Eigen::Index n1, const double* x2,
                    Eigen::Index n2, Activation act, T* h) {
  if (n1 >= 1 && n1 <= 8 && (x2 == nullptr || n2 == n1)) {
    auto fixed = [&]<int N>() {
      if (n1 != N) return false;
      detail::dense_features_fixed<T, N>(W, b, x1, x2, act, h);
      return true;
    };
    if (fixed.template operator()<1>() || fixed.template operator()<2>() || fixed.template operator()<3>() ||
        fixed.template operator()<4>() || fixed.template operator()<5>() || fixed.template operator()<6>() ||
        fixed.template operator()<7>() || fixed.template operator()<8>()) {
      return;
    }
  }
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

/// y = W x + b from W transposed, `Wt` [in x out] row-major: each y[o] sums
/// b[o], then W[o][i] x[i] in input order, as `linear` does, so the results
/// are bit-identical (Note [transposed weights in lanes]). `y` must not
/// overlap the inputs.
template <typename T>
void linear_transposed(const Matrix<T>& Wt, const T* b, const T* x, T* y) {
  detail::dense_transposed<T>(b, nullptr, Wt.data(), x, Wt.rows(), nullptr, nullptr, 0, Wt.cols(), y);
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
///
/// Note [the largest logit's weight]: exp(+-0) is exactly 1 (C11 F.10.3.1,
/// and glibc's exp returns it), so an entry whose difference from the max is
/// zero (the max itself, and any tie) gets 1.0 without calling exp: one call
/// fewer per step, the same bits (RolloutKernels.SoftmaxWeightsBitIdentical...
/// compares with the plain loop, infinities and NaN included). The test is on
/// the difference, not on logit == max: inf - inf is NaN, whose exp is NaN.
template <typename T>
double softmax_weights(const T* logits, int n, double* probs) {
  double mx = static_cast<double>(logits[0]);
  for (int i = 1; i < n; ++i) mx = std::max(mx, static_cast<double>(logits[i]));
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = static_cast<double>(logits[i]) - mx;
    probs[i] = d == 0.0 ? 1.0 : std::exp(d);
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

namespace detail {

// The LSTM cell's gate nonlinearities (i, f, g, o) on the 4H gate sums, in place on h and c.
template <typename T>
void lstm_apply_gates(const T* gates, Eigen::Index H, T* h, T* c) {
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

}  // namespace detail

/// One LSTMCell step in PyTorch's layout (gates i, f, g, o), in place on h
/// and c, from the weights transposed: `W_ih_t` [in x 4H] and `W_hh_t`
/// [H x 4H] are W_ih [4H x in] and W_hh [4H x H] transposed (each input's
/// weights contiguous), the biases [1 x 4H]. Gate row r sums b_ih[r] +
/// b_hh[r], then W_ih x in input order, then W_hh h (Note [transposed weights
/// in lanes]). `gates` is scratch of 4H entries; x must not overlap h, c or
/// `gates`.
template <typename T>
void lstm_step(const Matrix<T>& W_ih_t, const Matrix<T>& W_hh_t, const Matrix<T>& b_ih, const Matrix<T>& b_hh,
               const T* x, T* h, T* c, T* gates) {
  const Eigen::Index H = W_hh_t.rows(), in = W_ih_t.rows();
  detail::dense_transposed<T>(b_ih.data(), b_hh.data(), W_ih_t.data(), x, in, W_hh_t.data(), h, H, 4 * H, gates);
  detail::lstm_apply_gates(gates, H, h, c);
}

/// lstm_step in two parts, for inputs whose first part is reused: the gate
/// rows' sums up to and including W_ih x, b_ih[r] + b_hh[r] + W_ih x in
/// input order (`input_gates`, 4H entries), and the step that continues those
/// sums with W_hh h and applies the gates. Each gate row adds the same terms
/// in the same order as lstm_step's one sum, so the two parts give its h and
/// c bit for bit (Note [the window's input gates], selfplay/memory.cpp).
template <typename T>
void lstm_input_gates(const Matrix<T>& W_ih_t, const Matrix<T>& b_ih, const Matrix<T>& b_hh, const T* x,
                      T* input_gates) {
  const Eigen::Index in = W_ih_t.rows(), G = W_ih_t.cols();
  detail::dense_transposed<T>(b_ih.data(), b_hh.data(), W_ih_t.data(), x, in, nullptr, nullptr, 0, G, input_gates);
}

/// The rest of lstm_step from `input_gates` (lstm_input_gates' sums), in
/// place on h and c. `gates` is scratch of 4H entries; `input_gates` must not
/// overlap h, c or `gates`.
template <typename T>
void lstm_step_from_input_gates(const Matrix<T>& W_hh_t, const T* input_gates, T* h, T* c, T* gates) {
  const Eigen::Index H = W_hh_t.rows();
  detail::dense_transposed<T>(input_gates, nullptr, W_hh_t.data(), h, H, nullptr, nullptr, 0, 4 * H, gates);
  detail::lstm_apply_gates(gates, H, h, c);
}

}  // namespace selfplay::kernels
