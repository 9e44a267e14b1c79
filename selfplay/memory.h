#pragma once
/// Alice's episodic memory (docs/selfplay.md, Alice's memory).
///
/// After each self-play episode the episode is encoded with Alice's own
/// feature layer, e = act(W1 [s0 ; sT] + b1), and written to the memory. The
/// summary m (width F) enters Alice's heads as z = [h ; m]:
///   last    the last e (zeros before the first episode);
///   last-k  the mean of the last k encodings (zeros when empty);
///   lstm    the hidden state of one LSTMCell(F, F) stepped once per episode.
///
/// The rollout reads `summary()` and writes with `write()` (no graph). For
/// `bptt` the update recomputes the summaries of a batch's episodes on the
/// tape from the state the memory had when the batch began
/// (`batch_summaries`), so Alice's loss reaches the LSTM's weights and the
/// batch's encodings; the carried-in state is a constant (truncated BPTT at
/// batch boundaries).
///
/// With memory.grad = window (Note [the learned memory] in memory.cpp) the
/// memory keeps no running state: the summary of an episode is a function of
/// the encodings of the `window()` self-play episodes before it, re-encoded
/// with the current weights; `window_summary` computes it without a tape
/// (rollout) and `window_summaries` for a whole batch on the tape (update).

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <random>
#include <string>
#include <vector>

#include "autograd/tensor.h"
#include "nn/lstm.h"
#include "nn/module.h"
#include "selfplay/config.h"

namespace selfplay {

template <typename T>
class EpisodicMemory : public nn::BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Mat = autograd::Matrix<T>;

  /// The memory's values at one moment (all plain numbers; checkpointable).
  struct State {
    Mat entries;    ///< last-k: ring buffer [k x F]
    int count = 0;  ///< last-k: entries in use
    int head = 0;   ///< last-k: next slot to write
    Mat h, c;       ///< lstm: [1 x F] each
  };

  /// `kind` None gives an empty memory (width 0). The LSTM's parameters are
  /// drawn from `rng` (PyTorch's LSTMCell default).
  /// `window` is W of memory.grad = window for the LSTM (last and last-k use
  /// 1 and k); Error if below 1.
  EpisodicMemory(MemoryKind kind, int features, int k, std::mt19937_64& rng, int window = 1);

  MemoryKind kind() const { return kind_; }
  int features() const { return features_; }
  bool enabled() const { return kind_ != MemoryKind::None; }

  /// The current summary, F values (null when disabled).
  const T* summary() const { return summary_.data(); }
  /// Writes one episode encoding (F values) and updates the summary.
  void write(const T* encoding);
  /// Forgets everything (zeros; LSTM state zero).
  void clear();

  const State& state() const { return state_; }
  void set_state(const State& s);

  /// The state as checkpoint section bytes (selfplay/state_bytes.h): the
  /// last-k entries, count and head, the LSTM's h and c. The LSTM's weights
  /// are parameters, saved with the module.
  std::string save_state() const;
  /// Restores save_state's bytes; Error naming `section` for a truncated or
  /// garbled blob or one whose sizes do not fit this memory (then the state
  /// is unchanged).
  void load_state(const std::string& bytes, const std::string& section);

  /// The summaries before each of E episodes [E x F], on the tape: row 0 is
  /// the summary of `start`, row e the summary after writing encodings rows
  /// 0..e-1 of `encodings` [E x F] (which may be on the tape).
  Tensor batch_summaries(const State& start, const Tensor& encodings) const;

  /// How many previous episodes a window summary reads: W for lstm, 1 for
  /// last, k for last-k (0 when disabled).
  int window() const { return window_; }
  /// The window summary (F values into `out`) of `n` encodings (0 <= n <=
  /// window(); rows of F values, oldest first, contiguous): lstm, the hidden
  /// state after stepping a zero-state LSTM once per encoding; last / last-k,
  /// the mean of the encodings (zeros when n = 0). No allocation.
  void window_summary(const T* encodings, int n, T* out);
  /// lstm only: the part of an LSTM step that depends on the encoding alone
  /// (4F values into `input_gates`), which window_summary_from_input_gates
  /// continues. An encoding's input gates hold while the weights do, so a
  /// caller that keeps them per window slot computes each once instead of W
  /// times (Note [the window's input gates] in memory.cpp). No allocation.
  void input_gates(const T* encoding, T* input_gates) const;
  /// lstm only: window_summary from the `n` encodings' input gates (pointers,
  /// oldest first), bit for bit. No allocation.
  void window_summary_from_input_gates(const T* const* input_gates, int n, T* out);
  /// The window summaries of E consecutive episodes [E x F], on the tape.
  /// `encodings` [(P + E - 1) x F] or more rows holds the P <= window()
  /// episodes before the first one, then the E - 1 episodes after it (any
  /// further rows are ignored); row e of the result is the window summary of
  /// rows [max(0, P + e - window()), P + e). Equals window_summary row by row.
  Tensor window_summaries(const Tensor& encodings, int preceding, int episodes) const;

  /// The LSTM cell (parameters "lstm.weight_ih" ... ); only for kind lstm.
  nn::BasicLSTMCell<T>& lstm() { return *lstm_; }

  /// Must be called after the LSTM's parameters change (optimizer step,
  /// load): write() and window_summary() read transposed copies of its
  /// weights (Note [transposed weights in lanes] in kernels.h). The
  /// constructor calls it; a no-op for the kinds without weights.
  void refresh();

 private:
  void recompute_summary();

  MemoryKind kind_;
  int features_;
  int k_;
  int window_;
  std::unique_ptr<nn::BasicLSTMCell<T>> lstm_;
  State state_;
  std::vector<T> summary_;
  // The LSTM's weight_ih and weight_hh transposed ([F x 4F] each) and its
  // biases' values, set by refresh().
  Mat w_ih_t_, w_hh_t_;
  const Mat* b_ih_ = nullptr;
  const Mat* b_hh_ = nullptr;
  std::vector<T> gates_;      // LSTM scratch
  std::vector<T> scratch_c_;  // window_summary's cell state
};

extern template class EpisodicMemory<float>;
extern template class EpisodicMemory<double>;

}  // namespace selfplay
