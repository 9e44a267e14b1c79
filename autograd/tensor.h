#pragma once
/// autograd::BasicTensor<T>: a 2-D row-major tensor on a reverse-mode tape.
///
/// `autograd::Tensor` (float) is for training, `autograd::TensorD` (double)
/// for gradient checks and exact tests; both are the same template.
///
/// Note [graph ownership]
/// A tensor is a shared handle to a TensorImpl (its value storage, its leaf
/// gradient, and — for the result of an op — the Node that made it). A Node
/// owns shared handles to its input TensorImpls, so the graph lives exactly as
/// long as some tensor computed from it. Nodes never own their output (that
/// would be a cycle); they keep only the output's value storage, which backward
/// formulas such as tanh' = 1 - y^2 read. See docs/architecture.md.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <functional>
#include <memory>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "autograd/error.h"

namespace autograd {

/// The dense matrix type under every tensor: row-major, so a row is a sample.
template <typename T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <typename T>
struct TensorImpl;
template <typename T>
class BasicTensor;

/// The value storage of a tensor, shared by `detach()`ed views.
template <typename T>
struct Storage {
  Matrix<T> value;
};

template <typename T>
struct Node;

/// What a backward formula sees: its inputs' values, its output's value, and
/// the one place that accumulates gradients into the inputs.
template <typename T>
class BackwardContext {
 public:
  explicit BackwardContext(Node<T>& node) : node_(node) {}

  /// Value of input k (as it was at forward time, unless mutated since).
  const Matrix<T>& in(std::size_t k) const;
  /// Value of the op's output.
  const Matrix<T>& out() const;
  /// Whether input k needs a gradient (skip work for constants).
  bool wants(std::size_t k) const;
  /// Adds `g` to input k's gradient. `g` may have the broadcast shape of the
  /// op (e.g. [B x N] for a [1 x N] input): it is summed back to the input's
  /// shape here, the single place broadcasting is undone. Throws ShapeError
  /// if `g` cannot be reduced to the input's shape.
  void accumulate(std::size_t k, const Matrix<T>& g);
  /// The gradient buffer of input k, zero-initialised on first use, for ops
  /// that accumulate sparsely in place (only touched entries).
  Matrix<T>& buffer(std::size_t k);

 private:
  Node<T>& node_;
};

/// A recorded operation: the backward formula and the edges to its inputs.
template <typename T>
struct Node {
  using BackwardFn = std::function<void(const Matrix<T>& grad_out, BackwardContext<T>& ctx)>;

  Node(const char* op_name, std::vector<std::shared_ptr<TensorImpl<T>>> in, std::shared_ptr<Storage<T>> out,
       BackwardFn fn);
  ~Node();  // iterative: see Note [iterative teardown] in tensor.cpp
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  const char* name;
  std::uint64_t sequence;  ///< creation order; backward runs in descending order
  std::vector<std::shared_ptr<TensorImpl<T>>> inputs;
  std::shared_ptr<Storage<T>> output;
  BackwardFn backward;
  Matrix<T> grad;  ///< upstream gradient accumulated during one backward
  bool has_grad = false;
  bool released = false;  ///< backward ran without retain_graph
  std::uint64_t visit_epoch = 0;
};

/// The shared state behind a tensor handle.
template <typename T>
struct TensorImpl {
  std::shared_ptr<Storage<T>> storage;
  Matrix<T> grad;  ///< leaf gradient (accumulates across backward calls)
  bool has_grad = false;
  bool requires_grad = false;
  std::shared_ptr<Node<T>> node;  ///< null for leaves and constants
};

/// Options for backward().
struct BackwardOptions {
  /// Keep the graph's saved state so backward can run through it again.
  bool retain_graph = false;
};

/// Whether operations record a graph on this thread (see NoGradGuard).
bool grad_mode_enabled();

/// Thread-local RAII guard that turns graph recording off in its scope, like
/// LibTorch's torch::NoGradGuard. Ops then return tensors that do not require
/// grad. Guards nest; the previous mode is restored on destruction.
class NoGradGuard {
 public:
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool previous_;
};

template <typename T>
class BasicTensor {
 public:
  using Scalar = T;
  using Mat = Matrix<T>;

  /// An undefined tensor; most calls on it throw GraphError.
  BasicTensor() = default;

  /// A leaf: a value that backward accumulates a gradient into when
  /// `requires_grad` is true.
  static BasicTensor leaf(Mat value, bool requires_grad = false);
  /// A constant: never requires grad.
  static BasicTensor constant(Mat value);
  /// A 1x1 constant.
  static BasicTensor scalar(T value);
  static BasicTensor zeros(Eigen::Index rows, Eigen::Index cols);

  bool defined() const { return impl_ != nullptr; }
  /// The value. Mutating it is allowed (initialisation, optimizer steps), but
  /// not while a graph that used it is still to be backpropagated.
  Mat& value();
  const Mat& value() const;
  Eigen::Index rows() const { return value().rows(); }
  Eigen::Index cols() const { return value().cols(); }
  /// The single element of a 1x1 tensor; ShapeError otherwise.
  T item() const;

  /// Accumulated gradient of a leaf; an empty (0 x 0) matrix before any
  /// backward reached it or for tensors that are not leaves.
  const Mat& grad() const;
  /// Mutable gradient (optimizers, clipping, hand-written gradients). If
  /// there is none yet it becomes zeros of the value's shape and counts as a
  /// gradient from then on (backward accumulates into it).
  Mat& mutable_grad();
  bool has_grad() const;
  /// Sets the gradient to zero (keeping its shape), or leaves it empty.
  void zero_grad();

  bool requires_grad() const;
  /// Leaves only: turn gradient accumulation on or off.
  void set_requires_grad(bool requires_grad);
  /// True for leaves and constants (tensors no op produced in grad mode).
  bool is_leaf() const;

  /// Backpropagates from a 1x1 tensor (upstream gradient 1).
  void backward(BackwardOptions options = {}) const;
  /// Backpropagates with an explicit upstream gradient of this tensor's shape.
  void backward(const Mat& upstream, BackwardOptions options = {}) const;

  /// A tensor sharing this value that records nothing and requires no grad.
  BasicTensor detach() const;

  /// This tensor's values in scalar type U, float or double (torch's
  /// .to(dtype)): `x.to<float>()`. For U = T, the tensor itself, as PyTorch
  /// returns self. Otherwise a new constant (a copy, static_cast per entry)
  /// that records nothing: a graph holds one scalar type, so no gradient
  /// flows back across the conversion. Convert the data, or a module with
  /// nn::BasicModule::to<U>(). GraphError for an undefined tensor.
  template <typename U>
  BasicTensor<U> to() const {
    static_assert(std::is_same_v<U, float> || std::is_same_v<U, double>, "BasicTensor::to: U must be float or double");
    if constexpr (std::is_same_v<U, T>) {
      return *this;
    } else {
      return BasicTensor<U>::constant(value().template cast<U>());
    }
  }

  /// The op that produced this tensor ("leaf" for leaves and constants).
  const char* op_name() const;

  const std::shared_ptr<TensorImpl<T>>& impl() const { return impl_; }

  /// Builds an op's result. Records a Node only when grad mode is on and some
  /// input requires grad; `backward` must capture evaluated matrices, never
  /// Eigen expressions or tensor handles.
  static BasicTensor make_result(const char* op_name, Mat value, std::initializer_list<const BasicTensor*> inputs,
                                 typename Node<T>::BackwardFn backward);
  static BasicTensor make_result(const char* op_name, Mat value, const std::vector<BasicTensor>& inputs,
                                 typename Node<T>::BackwardFn backward);

 private:
  explicit BasicTensor(std::shared_ptr<TensorImpl<T>> impl) : impl_(std::move(impl)) {}
  const TensorImpl<T>& checked() const;
  TensorImpl<T>& checked();

  std::shared_ptr<TensorImpl<T>> impl_;
};

using Tensor = BasicTensor<float>;
using TensorD = BasicTensor<double>;

extern template class BasicTensor<float>;
extern template class BasicTensor<double>;
extern template struct Node<float>;
extern template struct Node<double>;
extern template class BackwardContext<float>;
extern template class BackwardContext<double>;

}  // namespace autograd
