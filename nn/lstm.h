#pragma once
/// nn::LSTMCell and nn::LSTM (one layer), as torch.nn.LSTMCell / nn.LSTM:
/// parameters "weight_ih" [4H x in], "weight_hh" [4H x H], "bias_ih" and
/// "bias_hh" [1 x 4H], gate blocks in the order i, f, g, o:
///
///   gates = x W_ih^T + b_ih + h W_hh^T + b_hh          [B x 4H]
///   i = sigmoid(gates[:, 0:H])     f = sigmoid(gates[:, H:2H])
///   g = tanh(gates[:, 2H:3H])      o = sigmoid(gates[:, 3H:4H])
///   c' = f * c + i * g             h' = o * tanh(c')
///
/// Every parameter starts U(-1/sqrt(H), 1/sqrt(H)), drawn in the order above
/// (PyTorch's reset_parameters()).

#include <memory>
#include <random>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// The recurrent state: hidden h and cell c, each [B x H].
template <typename T>
struct BasicLSTMState {
  autograd::BasicTensor<T> h;
  autograd::BasicTensor<T> c;
};

using LSTMState = BasicLSTMState<float>;
using LSTMStateD = BasicLSTMState<double>;

/// Options of an LSTMCell or LSTM: sizes and whether it has biases (default true).
class LSTMOptions {
 public:
  /// nn::Error unless both sizes are positive.
  LSTMOptions(Eigen::Index input_size, Eigen::Index hidden_size);
  LSTMOptions& bias(bool on) {
    bias_ = on;
    return *this;
  }
  bool bias() const { return bias_; }
  Eigen::Index input_size() const { return input_; }
  Eigen::Index hidden_size() const { return hidden_; }

 private:
  Eigen::Index input_;
  Eigen::Index hidden_;
  bool bias_ = true;
};

namespace functional {

/// One LSTM step (the formula at the top of this file) from x [B x in] and
/// state {h, c} [B x H]; biases may be undefined (no bias). Built from
/// autograd ops, so its derivative is theirs composed.
/// nn::Error on mismatched shapes.
template <typename T>
BasicLSTMState<T> lstm_cell(const autograd::BasicTensor<T>& x, const BasicLSTMState<T>& state,
                            const autograd::BasicTensor<T>& weight_ih, const autograd::BasicTensor<T>& weight_hh,
                            const autograd::BasicTensor<T>& bias_ih, const autograd::BasicTensor<T>& bias_hh);

}  // namespace functional

/// One LSTM step as a module (torch.nn.LSTMCell). Constructors without a
/// generator draw from the default generator (nn/init.h).
template <typename T>
class BasicLSTMCell : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  using State = BasicLSTMState<T>;

  BasicLSTMCell(Eigen::Index input_size, Eigen::Index hidden_size);
  BasicLSTMCell(Eigen::Index input_size, Eigen::Index hidden_size, std::mt19937_64& rng);
  explicit BasicLSTMCell(const LSTMOptions& options);
  BasicLSTMCell(const LSTMOptions& options, std::mt19937_64& rng);

  /// Re-draws every parameter U(-1/sqrt(H), 1/sqrt(H)).
  void reset_parameters(std::mt19937_64& rng);

  /// x [B x in], state {h, c} [B x H] -> the next state.
  State forward(const Tensor& x, const State& state) const;
  /// From the zero state (PyTorch's hx=None).
  State forward(const Tensor& x) const;
  /// Zero h and c, [batch x H], constants.
  State initial_state(Eigen::Index batch) const;

  const LSTMOptions& options() const { return options_; }

 private:
  LSTMOptions options_;
};

/// The result of running an LSTM over a sequence.
template <typename T>
struct BasicLSTMOutput {
  /// outputs[t] = h_t [B x H], one per input step (PyTorch's `output`).
  std::vector<autograd::BasicTensor<T>> outputs;
  /// The state after the last step (PyTorch's (h_n, c_n)).
  BasicLSTMState<T> last;
};

using LSTMOutput = BasicLSTMOutput<float>;
using LSTMOutputD = BasicLSTMOutput<double>;

/// A one-layer unidirectional LSTM over a sequence (torch.nn.LSTM with
/// num_layers=1). Its parameters are named like LSTMCell's; PyTorch's nn.LSTM
/// calls them weight_ih_l0, ... (see docs/nn.md).
template <typename T>
class BasicLSTM : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  /// Deep copies in float / double (BasicModule::clone, to<U>).
  std::unique_ptr<BasicModule<float>> to_float() const override;
  std::unique_ptr<BasicModule<double>> to_double() const override;
  using State = BasicLSTMState<T>;
  using Output = BasicLSTMOutput<T>;

  BasicLSTM(Eigen::Index input_size, Eigen::Index hidden_size);
  BasicLSTM(Eigen::Index input_size, Eigen::Index hidden_size, std::mt19937_64& rng);
  explicit BasicLSTM(const LSTMOptions& options);
  BasicLSTM(const LSTMOptions& options, std::mt19937_64& rng);

  /// Re-draws every parameter U(-1/sqrt(H), 1/sqrt(H)).
  void reset_parameters(std::mt19937_64& rng);

  /// Runs the steps xs[0..T-1], each [B x in], from `initial`.
  /// nn::Error for an empty sequence or mismatched shapes.
  Output forward(const std::vector<Tensor>& xs, const State& initial) const;
  /// From the zero state.
  Output forward(const std::vector<Tensor>& xs) const;
  /// Zero h and c, [batch x H], constants.
  State initial_state(Eigen::Index batch) const;

  const LSTMOptions& options() const { return options_; }

 private:
  LSTMOptions options_;
};

using LSTMCell = BasicLSTMCell<float>;
using LSTMCellD = BasicLSTMCell<double>;
using LSTM = BasicLSTM<float>;
using LSTMD = BasicLSTM<double>;

extern template class BasicLSTMCell<float>;
extern template class BasicLSTMCell<double>;
extern template class BasicLSTM<float>;
extern template class BasicLSTM<double>;

}  // namespace nn
