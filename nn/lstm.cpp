#include "nn/lstm.h"

#include <memory>
#include <random>
#include <string>

#include "autograd/ops.h"
#include "nn/functional.h"
#include "nn/init.h"

namespace nn {

using autograd::BasicTensor;
using autograd::shape_str;

LSTMOptions::LSTMOptions(Eigen::Index input_size, Eigen::Index hidden_size) : input_(input_size), hidden_(hidden_size) {
  if (input_size <= 0 || hidden_size <= 0) {
    throw Error("LSTM: input_size (" + std::to_string(input_size) + ") and hidden_size (" +
                std::to_string(hidden_size) + ") must be positive");
  }
}

namespace {

template <typename T>
std::string shape_of(const BasicTensor<T>& t) {
  return shape_str(t.rows(), t.cols());
}

// Registers the four (or two) parameters in PyTorch's order, zero-filled.
template <typename T>
void register_lstm_parameters(BasicModule<T>& m, const LSTMOptions& o) {
  const Eigen::Index h4 = 4 * o.hidden_size();
  m.register_parameter("weight_ih", BasicTensor<T>::zeros(h4, o.input_size()));
  m.register_parameter("weight_hh", BasicTensor<T>::zeros(h4, o.hidden_size()));
  if (o.bias()) {
    m.register_parameter("bias_ih", BasicTensor<T>::zeros(1, h4));
    m.register_parameter("bias_hh", BasicTensor<T>::zeros(1, h4));
  }
}

template <typename T>
void reset_lstm_parameters(BasicModule<T>& m, const LSTMOptions& o, std::mt19937_64& rng) {
  if (o.bias()) {
    init::lstm_default_<T>(
        o.hidden_size(),
        {&m.parameter("weight_ih"), &m.parameter("weight_hh"), &m.parameter("bias_ih"), &m.parameter("bias_hh")}, rng);
  } else {
    init::lstm_default_<T>(o.hidden_size(), {&m.parameter("weight_ih"), &m.parameter("weight_hh")}, rng);
  }
}

// One step with the module's own parameters.
template <typename T>
BasicLSTMState<T> step(const BasicModule<T>& m, const LSTMOptions& o, const BasicTensor<T>& x,
                       const BasicLSTMState<T>& s) {
  const BasicTensor<T> none;
  return functional::lstm_cell(x, s, m.parameter("weight_ih"), m.parameter("weight_hh"),
                               o.bias() ? m.parameter("bias_ih") : none, o.bias() ? m.parameter("bias_hh") : none);
}

template <typename T>
BasicLSTMState<T> zero_state(const LSTMOptions& o, Eigen::Index batch) {
  if (batch <= 0) throw Error("LSTM::initial_state: batch must be positive, got " + std::to_string(batch));
  return {BasicTensor<T>::zeros(batch, o.hidden_size()), BasicTensor<T>::zeros(batch, o.hidden_size())};
}

}  // namespace

namespace functional {

template <typename T>
BasicLSTMState<T> lstm_cell(const BasicTensor<T>& x, const BasicLSTMState<T>& state, const BasicTensor<T>& weight_ih,
                            const BasicTensor<T>& weight_hh, const BasicTensor<T>& bias_ih,
                            const BasicTensor<T>& bias_hh) {
  if (!x.defined() || !state.h.defined() || !state.c.defined() || !weight_ih.defined() || !weight_hh.defined()) {
    throw Error("lstm_cell: x, state.h, state.c, weight_ih and weight_hh must all be defined");
  }
  const Eigen::Index H = weight_hh.cols();
  if (weight_hh.rows() != 4 * H) {
    throw Error("lstm_cell: weight_hh is " + shape_of(weight_hh) + "; it must be [4H x H]");
  }
  if (weight_ih.rows() != 4 * H) {
    throw Error("lstm_cell: weight_ih is " + shape_of(weight_ih) + " but weight_hh is " + shape_of(weight_hh) +
                "; weight_ih must be [4H x input_size] with H = " + std::to_string(H));
  }
  if (x.cols() != weight_ih.cols()) {
    throw Error("lstm_cell: x is " + shape_of(x) + " but weight_ih is " + shape_of(weight_ih) +
                "; x.cols must equal input_size");
  }
  const Eigen::Index B = x.rows();
  if (state.h.rows() != B || state.h.cols() != H || state.c.rows() != B || state.c.cols() != H) {
    throw Error("lstm_cell: x is " + shape_of(x) + ", state.h is " + shape_of(state.h) + " and state.c is " +
                shape_of(state.c) + "; h and c must be [" + std::to_string(B) + " x " + std::to_string(H) + "]");
  }
  if (bias_ih.defined() != bias_hh.defined()) {
    throw Error("lstm_cell: bias_ih and bias_hh must both be given or both be undefined");
  }
  // linear() checks the bias shapes ([1 x 4H]).
  const BasicTensor<T> gates = autograd::add(linear(x, weight_ih, bias_ih), linear(state.h, weight_hh, bias_hh));
  const BasicTensor<T> i = autograd::sigmoid(autograd::slice_cols(gates, 0, H));
  const BasicTensor<T> f = autograd::sigmoid(autograd::slice_cols(gates, H, H));
  const BasicTensor<T> g = autograd::tanh(autograd::slice_cols(gates, 2 * H, H));
  const BasicTensor<T> o = autograd::sigmoid(autograd::slice_cols(gates, 3 * H, H));
  BasicTensor<T> c = autograd::add(autograd::mul(f, state.c), autograd::mul(i, g));
  BasicTensor<T> h = autograd::mul(o, autograd::tanh(c));
  return {std::move(h), std::move(c)};
}

}  // namespace functional

// --- LSTMCell -------------------------------------------------------------

template <typename T>
BasicLSTMCell<T>::BasicLSTMCell(Eigen::Index input_size, Eigen::Index hidden_size)
    : BasicLSTMCell(LSTMOptions(input_size, hidden_size)) {}

template <typename T>
BasicLSTMCell<T>::BasicLSTMCell(Eigen::Index input_size, Eigen::Index hidden_size, std::mt19937_64& rng)
    : BasicLSTMCell(LSTMOptions(input_size, hidden_size), rng) {}

template <typename T>
BasicLSTMCell<T>::BasicLSTMCell(const LSTMOptions& options) : options_(options) {
  register_lstm_parameters(*this, options_);
  init::with_default_generator([this](std::mt19937_64& g) { reset_parameters(g); });
}

template <typename T>
BasicLSTMCell<T>::BasicLSTMCell(const LSTMOptions& options, std::mt19937_64& rng) : options_(options) {
  register_lstm_parameters(*this, options_);
  reset_parameters(rng);
}

template <typename T>
void BasicLSTMCell<T>::reset_parameters(std::mt19937_64& rng) {
  reset_lstm_parameters(*this, options_, rng);
}

template <typename T>
typename BasicLSTMCell<T>::State BasicLSTMCell<T>::forward(const Tensor& x, const State& state) const {
  return step(*this, options_, x, state);
}

template <typename T>
typename BasicLSTMCell<T>::State BasicLSTMCell<T>::forward(const Tensor& x) const {
  if (!x.defined()) throw Error("LSTMCell::forward: x is an undefined tensor");
  return step(*this, options_, x, zero_state<T>(options_, x.rows()));
}

template <typename T>
typename BasicLSTMCell<T>::State BasicLSTMCell<T>::initial_state(Eigen::Index batch) const {
  return zero_state<T>(options_, batch);
}

// --- LSTM -------------------------------------------------------------------

template <typename T>
BasicLSTM<T>::BasicLSTM(Eigen::Index input_size, Eigen::Index hidden_size)
    : BasicLSTM(LSTMOptions(input_size, hidden_size)) {}

template <typename T>
BasicLSTM<T>::BasicLSTM(Eigen::Index input_size, Eigen::Index hidden_size, std::mt19937_64& rng)
    : BasicLSTM(LSTMOptions(input_size, hidden_size), rng) {}

template <typename T>
BasicLSTM<T>::BasicLSTM(const LSTMOptions& options) : options_(options) {
  register_lstm_parameters(*this, options_);
  init::with_default_generator([this](std::mt19937_64& g) { reset_parameters(g); });
}

template <typename T>
BasicLSTM<T>::BasicLSTM(const LSTMOptions& options, std::mt19937_64& rng) : options_(options) {
  register_lstm_parameters(*this, options_);
  reset_parameters(rng);
}

template <typename T>
void BasicLSTM<T>::reset_parameters(std::mt19937_64& rng) {
  reset_lstm_parameters(*this, options_, rng);
}

template <typename T>
typename BasicLSTM<T>::Output BasicLSTM<T>::forward(const std::vector<Tensor>& xs, const State& initial) const {
  if (xs.empty()) throw Error("LSTM::forward: the input sequence is empty");
  Output out;
  out.outputs.reserve(xs.size());
  State s = initial;
  for (std::size_t t = 0; t < xs.size(); ++t) {
    if (!xs[t].defined()) throw Error("LSTM::forward: xs[" + std::to_string(t) + "] is an undefined tensor");
    if (t > 0 && xs[t].rows() != xs[0].rows()) {
      throw Error("LSTM::forward: xs[0] is " + shape_of(xs[0]) + " but xs[" + std::to_string(t) + "] is " +
                  shape_of(xs[t]) + "; every step must have the same batch size");
    }
    s = step(*this, options_, xs[t], s);
    out.outputs.push_back(s.h);
  }
  out.last = std::move(s);
  return out;
}

template <typename T>
typename BasicLSTM<T>::Output BasicLSTM<T>::forward(const std::vector<Tensor>& xs) const {
  if (xs.empty()) throw Error("LSTM::forward: the input sequence is empty");
  if (!xs[0].defined()) throw Error("LSTM::forward: xs[0] is an undefined tensor");
  return forward(xs, zero_state<T>(options_, xs[0].rows()));
}

template <typename T>
typename BasicLSTM<T>::State BasicLSTM<T>::initial_state(Eigen::Index batch) const {
  return zero_state<T>(options_, batch);
}

template BasicLSTMState<float> functional::lstm_cell(const BasicTensor<float>&, const BasicLSTMState<float>&,
                                                     const BasicTensor<float>&, const BasicTensor<float>&,
                                                     const BasicTensor<float>&, const BasicTensor<float>&);
template BasicLSTMState<double> functional::lstm_cell(const BasicTensor<double>&, const BasicLSTMState<double>&,
                                                      const BasicTensor<double>&, const BasicTensor<double>&,
                                                      const BasicTensor<double>&, const BasicTensor<double>&);
template <typename T>
std::unique_ptr<BasicModule<float>> BasicLSTMCell<T>::to_float() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLSTMCell<float>>(options(), unused));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicLSTMCell<T>::to_double() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLSTMCell<double>>(options(), unused));
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicLSTM<T>::to_float() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLSTM<float>>(options(), unused));
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicLSTM<T>::to_double() const {
  std::mt19937_64 unused(0);  // its draws are overwritten by copy_state
  return detail::finish_twin(*this, std::make_unique<BasicLSTM<double>>(options(), unused));
}

template class BasicLSTMCell<float>;
template class BasicLSTMCell<double>;
template class BasicLSTM<float>;
template class BasicLSTM<double>;

}  // namespace nn
