#include "selfplay/memory.h"

#include <algorithm>
#include <string>

#include "autograd/ops.h"
#include "selfplay/kernels.h"

namespace selfplay {

template <typename T>
EpisodicMemory<T>::EpisodicMemory(MemoryKind kind, int features, int k, std::mt19937_64& rng)
    : kind_(kind), features_(kind == MemoryKind::None ? 0 : features), k_(kind == MemoryKind::Last ? 1 : k) {
  if (kind_ != MemoryKind::None && features < 1) throw Error("EpisodicMemory: features must be positive");
  if ((kind_ == MemoryKind::LastK) && k < 1) throw Error("EpisodicMemory: k must be at least 1");
  if (kind_ == MemoryKind::Lstm) {
    lstm_ = std::make_unique<nn::BasicLSTMCell<T>>(features, features, rng);
    this->register_module("lstm", *lstm_);
    gates_.assign(static_cast<std::size_t>(4 * features), T(0));
  }
  clear();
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
      kernels::lstm_step(lstm_->parameter("weight_ih").value(), lstm_->parameter("weight_hh").value(),
                         lstm_->parameter("bias_ih").value(), lstm_->parameter("bias_hh").value(), e,
                         state_.h.data(), state_.c.data(), gates_.data());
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
  if (kind_ == MemoryKind::Lstm && (s.h.rows() != 1 || s.h.cols() != features_ || s.c.rows() != 1 ||
                                    s.c.cols() != features_)) {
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
    throw Error("EpisodicMemory::batch_summaries: encodings must have " + std::to_string(features_) +
                " columns, got " + std::to_string(encodings.cols()));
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

template class EpisodicMemory<float>;
template class EpisodicMemory<double>;

}  // namespace selfplay
