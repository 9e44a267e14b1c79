#include "selfplay/memory.h"

#include <algorithm>
#include <string>

#include "autograd/ops.h"
#include "selfplay/kernels.h"
#include "selfplay/state_bytes.h"

namespace selfplay {

template <typename T>
EpisodicMemory<T>::EpisodicMemory(MemoryKind kind, int features, int k, std::mt19937_64& rng, int window)
    : kind_(kind), features_(kind == MemoryKind::None ? 0 : features), k_(kind == MemoryKind::Last ? 1 : k) {
  if (kind_ != MemoryKind::None && features < 1) throw Error("EpisodicMemory: features must be positive");
  if ((kind_ == MemoryKind::LastK) && k < 1) throw Error("EpisodicMemory: k must be at least 1");
  if (window < 1) throw Error("EpisodicMemory: window must be at least 1");
  window_ = kind_ == MemoryKind::None ? 0 : kind_ == MemoryKind::Lstm ? window : k_;
  if (kind_ == MemoryKind::Lstm) {
    lstm_ = std::make_unique<nn::BasicLSTMCell<T>>(features, features, rng);
    this->register_module("lstm", *lstm_);
    gates_.assign(4 * static_cast<std::size_t>(features), T(0));
    scratch_c_.assign(static_cast<std::size_t>(features), T(0));
  }
  refresh();
  clear();
}

template <typename T>
void EpisodicMemory<T>::refresh() {
  if (kind_ != MemoryKind::Lstm) return;
  w_ih_t_ = lstm_->parameter("weight_ih").value().transpose();
  w_hh_t_ = lstm_->parameter("weight_hh").value().transpose();
  b_ih_ = &lstm_->parameter("bias_ih").value();
  b_hh_ = &lstm_->parameter("bias_hh").value();
}

template <typename T>
void EpisodicMemory<T>::clear() {
  state_ = State{};
  if (kind_ == MemoryKind::Last || kind_ == MemoryKind::LastK) state_.entries = Mat::Zero(k_, features_);
  if (kind_ == MemoryKind::Lstm) {
    state_.h = Mat::Zero(1, features_);
    state_.c = Mat::Zero(1, features_);
  }
  summary_.assign(static_cast<std::size_t>(features_), T(0));
}

template <typename T>
void EpisodicMemory<T>::recompute_summary() {
  std::fill(summary_.begin(), summary_.end(), T(0));
  if (kind_ == MemoryKind::Lstm) {
    for (int f = 0; f < features_; ++f) summary_[static_cast<std::size_t>(f)] = state_.h(0, f);
  } else if (state_.count > 0) {
    // Sum in chronological order (oldest first), as batch_summaries does.
    for (int i = 0; i < state_.count; ++i) {
      const int slot = (state_.head - state_.count + i + k_) % k_;
      for (int f = 0; f < features_; ++f) summary_[static_cast<std::size_t>(f)] += state_.entries(slot, f);
    }
    for (auto& v : summary_) v /= static_cast<T>(state_.count);
  }
}

template <typename T>
void EpisodicMemory<T>::write(const T* e) {
  switch (kind_) {
    case MemoryKind::None:
      return;
    case MemoryKind::Last:
    case MemoryKind::LastK:
      for (int f = 0; f < features_; ++f) state_.entries(state_.head, f) = e[f];
      state_.head = (state_.head + 1) % k_;
      state_.count = std::min(state_.count + 1, k_);
      break;
    case MemoryKind::Lstm:
      kernels::lstm_step(w_ih_t_, w_hh_t_, *b_ih_, *b_hh_, e, state_.h.data(), state_.c.data(), gates_.data());
      break;
  }
  recompute_summary();
}

template <typename T>
void EpisodicMemory<T>::set_state(const State& s) {
  if (kind_ == MemoryKind::Last || kind_ == MemoryKind::LastK) {
    if (s.entries.rows() != k_ || s.entries.cols() != features_ || s.count < 0 || s.count > k_ || s.head < 0 ||
        s.head >= k_) {
      throw Error("EpisodicMemory::set_state: state does not fit a last-k memory with k = " + std::to_string(k_) +
                  " and F = " + std::to_string(features_));
    }
  }
  if (kind_ == MemoryKind::Lstm &&
      (s.h.rows() != 1 || s.h.cols() != features_ || s.c.rows() != 1 || s.c.cols() != features_)) {
    throw Error("EpisodicMemory::set_state: LSTM state must be [1 x " + std::to_string(features_) + "]");
  }
  state_ = s;
  recompute_summary();
}

template <typename T>
typename EpisodicMemory<T>::Tensor EpisodicMemory<T>::batch_summaries(const State& start,
                                                                      const Tensor& encodings) const {
  const Eigen::Index E = encodings.rows();
  if (encodings.cols() != features_) {
    throw Error("EpisodicMemory::batch_summaries: encodings must have " + std::to_string(features_) + " columns, got " +
                std::to_string(encodings.cols()));
  }
  if (kind_ == MemoryKind::None) throw Error("EpisodicMemory::batch_summaries: the memory is disabled");
  if (kind_ == MemoryKind::Lstm) {
    nn::BasicLSTMState<T> s{Tensor::constant(start.h), Tensor::constant(start.c)};
    std::vector<Tensor> rows;
    rows.reserve(static_cast<std::size_t>(E));
    for (Eigen::Index e = 0; e < E; ++e) {
      rows.push_back(s.h);
      if (e + 1 < E) s = lstm_->forward(autograd::slice_rows(encodings, e, 1), s);
    }
    return autograd::concat_rows(rows);
  }
  // last-k: row e = (sum of the last n items of start ++ encodings[0..e)) / n,
  // n = min(k, start.count + e); as  Wsel * encodings + C  in one matmul.
  Mat wsel = Mat::Zero(E, E);
  Mat c = Mat::Zero(E, features_);
  for (Eigen::Index e = 0; e < E; ++e) {
    const int avail = start.count + static_cast<int>(e);
    const int n = std::min(k_, avail);
    if (n == 0) continue;
    const int from_enc = std::min<int>(n, static_cast<int>(e));
    for (Eigen::Index j = e - from_enc; j < e; ++j) wsel(e, j) = T(1) / static_cast<T>(n);
    const int from_start = n - from_enc;  // the newest `from_start` entries of start
    for (int i = start.count - from_start; i < start.count; ++i) {
      const int slot = (start.head - start.count + i + k_) % k_;
      c.row(e) += start.entries.row(slot) / static_cast<T>(n);
    }
  }
  return autograd::matmul(Tensor::constant(wsel), encodings) + Tensor::constant(c);
}

// Note [the learned memory]
// memory.grad = window trains the memory and Alice's encoder through the
// memory by truncated back-propagation over a sliding window of W episodes.
// The summary Alice reads in self-play episode i is
//   m_i = LSTM unrolled from a zero state over e_{i-W} .. e_{i-1},
//   e_j = act(W1 [s0_j ; sT_j] + b1) with Alice's *current* weights,
// re-encoded from the stored raw tuples; so m_i depends on the W tuples and
// the weights only, never on where an update batch begins or ends, and the
// gradient of Alice's loss reaches back exactly W episodes whatever the batch
// size (bptt reaches back to the batch start only: nothing at batch 1).
// Zero start state, not a stored detached one: a stored state would be the
// LSTM's state after episode i-W-1 computed with older weights, i.e. a
// function of the whole history and of the update schedule again, and the
// rollout and the update could no longer share one closed-form definition.
// The zero start also makes m_i checkpointable as the W tuples alone.
// last / last-k have no weights of their own; under window their summary is
// the mean of the k (1) re-encoded predecessors, so the encoder learns
// through them. The rollout evaluates m_i with kernels (window_summary; W
// LSTM steps per episode, no tape), the update evaluates all of a batch's
// summaries at once on the tape (window_summaries: W batched LSTM steps of
// E rows), both from the same encodings, so they agree to float rounding.

template <typename T>
void EpisodicMemory<T>::window_summary(const T* enc, int n, T* out) {
  if (n < 0 || n > window_) {
    throw Error("EpisodicMemory::window_summary: n = " + std::to_string(n) + " is outside [0, " +
                std::to_string(window_) + "]");
  }
  const auto F = static_cast<std::size_t>(features_);
  std::fill(out, out + F, T(0));
  if (kind_ == MemoryKind::None || n == 0) return;
  if (kind_ == MemoryKind::Lstm) {
    std::fill(scratch_c_.begin(), scratch_c_.end(), T(0));
    for (int j = 0; j < n; ++j) {
      kernels::lstm_step(w_ih_t_, w_hh_t_, *b_ih_, *b_hh_, enc + static_cast<std::size_t>(j) * F, out,
                         scratch_c_.data(), gates_.data());
    }
    return;
  }
  // Oldest first, as recompute_summary and the tape's matmul sum.
  for (int j = 0; j < n; ++j) {
    for (std::size_t f = 0; f < F; ++f) out[f] += enc[static_cast<std::size_t>(j) * F + f];
  }
  for (std::size_t f = 0; f < F; ++f) out[f] /= static_cast<T>(n);
}

// Note [the window's input gates]
// An LSTM step's gate row r is one running sum, b_ih[r] + b_hh[r], then
// W_ih x in input order, then W_hh h (kernels::lstm_step). Its first part
// depends on the encoding x and the weights only, so an encoding's "input
// gates" can be kept for as long as the weights are: every window that holds
// the episode reuses them, and each of the window's W LSTM steps adds only
// W_hh h to its entry's sums. Kept as floats, continued with the same
// additions in the same order, the sums are lstm_step's bit for bit
// (kernels test; the trainer's logs with memory.grad = window are unchanged),
// and the rollout's window summary costs one input product per episode
// instead of W.

template <typename T>
void EpisodicMemory<T>::input_gates(const T* encoding, T* gates_in) const {
  if (kind_ != MemoryKind::Lstm) throw Error("EpisodicMemory::input_gates: only the lstm memory has gates");
  kernels::lstm_input_gates(w_ih_t_, *b_ih_, *b_hh_, encoding, gates_in);
}

template <typename T>
void EpisodicMemory<T>::window_summary_from_input_gates(const T* const* gates_in, int n, T* out) {
  if (kind_ != MemoryKind::Lstm) {
    throw Error("EpisodicMemory::window_summary_from_input_gates: only the lstm memory has gates");
  }
  if (n < 0 || n > window_) {
    throw Error("EpisodicMemory::window_summary_from_input_gates: n = " + std::to_string(n) + " is outside [0, " +
                std::to_string(window_) + "]");
  }
  std::fill(out, out + features_, T(0));
  std::fill(scratch_c_.begin(), scratch_c_.end(), T(0));
  for (int j = 0; j < n; ++j)
    kernels::lstm_step_from_input_gates(w_hh_t_, gates_in[j], out, scratch_c_.data(), gates_.data());
}

template <typename T>
typename EpisodicMemory<T>::Tensor EpisodicMemory<T>::window_summaries(const Tensor& encodings, int preceding,
                                                                       int episodes) const {
  const int P = preceding, E = episodes, W = window_;
  if (kind_ == MemoryKind::None) throw Error("EpisodicMemory::window_summaries: the memory is disabled");
  if (P < 0 || P > W || E < 1 || encodings.rows() < P + E - 1 || encodings.cols() != features_) {
    throw Error("EpisodicMemory::window_summaries: encodings [" + std::to_string(encodings.rows()) + " x " +
                std::to_string(encodings.cols()) + "] do not hold P = " + std::to_string(P) +
                " (<= " + std::to_string(W) + ") and E - 1 = " + std::to_string(E - 1) + " rows of width " +
                std::to_string(features_));
  }
  if (kind_ == MemoryKind::Lstm) {
    // Step t (0..W-1) of episode e reads row P + e - W + t of `encodings`;
    // rows before 0 do not exist (fewer than W predecessors) and leave the
    // zero state as it is. Left-padded with W - P zero rows, step t reads
    // rows [t, t + E) of the padded matrix, one batched LSTM step; the
    // missing steps come first, so masking the new state to zero there is
    // the same as skipping them.
    const int pad = W - P;
    Tensor padded = encodings.rows() == P + E - 1 ? encodings : autograd::slice_rows(encodings, 0, P + E - 1);
    if (pad > 0)
      padded = autograd::concat_rows(std::vector<Tensor>{Tensor::constant(Mat::Zero(pad, features_)), padded});
    nn::BasicLSTMState<T> s{Tensor::constant(Mat::Zero(E, features_)), Tensor::constant(Mat::Zero(E, features_))};
    for (int t = 0; t < W; ++t) {
      // Padded row e + t exists iff e + t >= pad; the first E rows never
      // cover the last (E + t rows hold P + E - 1 + pad = W + E - 1 rows).
      nn::BasicLSTMState<T> next = lstm_->forward(autograd::slice_rows(padded, t, E), s);
      const int invalid = std::clamp(pad - t, 0, E);  // rows e < pad - t are before the history
      if (invalid > 0) {
        Mat mask = Mat::Ones(E, features_);
        mask.topRows(invalid).setZero();
        const Tensor m = Tensor::constant(mask);
        next.h = next.h * m;
        next.c = next.c * m;
      }
      s = next;
    }
    return s.h;
  }
  // last / last-k: row e = mean of rows [max(0, P + e - k), P + e), one matmul.
  const int rows = P + E - 1;
  if (rows == 0) return Tensor::constant(Mat::Zero(E, features_));
  Mat wsel = Mat::Zero(E, rows);
  for (int e = 0; e < E; ++e) {
    const int from = std::max(0, P + e - W), to = P + e;
    for (int j = from; j < to; ++j) wsel(e, j) = T(1) / static_cast<T>(to - from);
  }
  const Tensor used = encodings.rows() == rows ? encodings : autograd::slice_rows(encodings, 0, rows);
  return autograd::matmul(Tensor::constant(wsel), used);
}

template <typename T>
std::string EpisodicMemory<T>::save_state() const {
  ByteWriter w;
  w.put_span(state_.entries.data(), static_cast<std::size_t>(state_.entries.size()));
  w.put<std::int32_t>(state_.count);
  w.put<std::int32_t>(state_.head);
  w.put_span(state_.h.data(), static_cast<std::size_t>(state_.h.size()));
  w.put_span(state_.c.data(), static_cast<std::size_t>(state_.c.size()));
  return w.take();
}

template <typename T>
void EpisodicMemory<T>::load_state(const std::string& bytes, const std::string& section) {
  ByteReader r(bytes, section);
  State st = state_;
  std::vector<T> entries, h, c;
  r.get_vector(entries);
  st.count = r.get<std::int32_t>();
  st.head = r.get<std::int32_t>();
  r.get_vector(h);
  r.get_vector(c);
  r.finish();
  if (entries.size() != static_cast<std::size_t>(st.entries.size()) ||
      h.size() != static_cast<std::size_t>(st.h.size()) || c.size() != static_cast<std::size_t>(st.c.size())) {
    r.fail("sizes do not match the configured memory");
  }
  std::copy(entries.begin(), entries.end(), st.entries.data());
  std::copy(h.begin(), h.end(), st.h.data());
  std::copy(c.begin(), c.end(), st.c.data());
  set_state(st);
}

template class EpisodicMemory<float>;
template class EpisodicMemory<double>;

}  // namespace selfplay
