#include "autograd/tensor.h"

#include <algorithm>
#include <atomic>

#include "autograd/allocator.h"
#include "autograd/broadcast.h"

namespace autograd {

namespace {
// Note [tuned at start] (allocator.cpp): before main(), in every program that uses tensors.
const AllocatorTuning g_start_tuning = detail::tune_at_start();
thread_local bool t_grad_mode = true;
std::atomic<std::uint64_t> g_sequence{0};
std::atomic<std::uint64_t> g_epoch{0};
}  // namespace

bool grad_mode_enabled() { return t_grad_mode; }

AllocatorTuning allocator_tuning_at_start() { return g_start_tuning; }

NoGradGuard::NoGradGuard() : previous_(t_grad_mode) { t_grad_mode = false; }
NoGradGuard::~NoGradGuard() { t_grad_mode = previous_; }

// ---------------------------------------------------------------------------
// Node

template <typename T>
Node<T>::Node(const char* op_name, std::vector<std::shared_ptr<TensorImpl<T>>> in, std::shared_ptr<Storage<T>> out,
              BackwardFn fn)
    : name(op_name),
      sequence(g_sequence.fetch_add(1, std::memory_order_relaxed)),
      inputs(std::move(in)),
      output(std::move(out)),
      backward(std::move(fn)) {}

// Note [iterative teardown]
// Destroying the last handle to a long chain would otherwise recurse: the
// tensor frees its node, which frees its input tensor, which frees its node...
// A 100 000-op chain overflows the stack that way (LibTorch needed a custom
// deleter for the same reason). Instead, a dying node moves its input edges
// onto a local stack; for every input that this node held last, it steals
// that input's node's edges before letting it go, so each destructor below
// finds empty edges and returns immediately.
template <typename T>
Node<T>::~Node() {
  std::vector<std::shared_ptr<TensorImpl<T>>> stack = std::move(inputs);
  while (!stack.empty()) {
    std::shared_ptr<TensorImpl<T>> impl = std::move(stack.back());
    stack.pop_back();
    if (impl && impl.use_count() == 1 && impl->node && impl->node.use_count() == 1) {
      auto& edges = impl->node->inputs;
      for (auto& e : edges) stack.push_back(std::move(e));
      edges.clear();
    }
  }
}

// ---------------------------------------------------------------------------
// BackwardContext

template <typename T>
const Matrix<T>& BackwardContext<T>::in(std::size_t k) const {
  return node_.inputs[k]->storage->value;
}

template <typename T>
const Matrix<T>& BackwardContext<T>::out() const {
  return node_.output->value;
}

template <typename T>
bool BackwardContext<T>::wants(std::size_t k) const {
  return node_.inputs[k]->requires_grad;
}

template <typename T>
Matrix<T>& BackwardContext<T>::buffer(std::size_t k) {
  TensorImpl<T>& input = *node_.inputs[k];
  const Matrix<T>& v = input.storage->value;
  Matrix<T>* buf;
  bool* has;
  if (input.node) {
    buf = &input.node->grad;
    has = &input.node->has_grad;
  } else {
    buf = &input.grad;
    has = &input.has_grad;
  }
  if (!*has || buf->rows() != v.rows() || buf->cols() != v.cols()) {
    buf->setZero(v.rows(), v.cols());
    *has = true;
  }
  return *buf;
}

template <typename T>
void BackwardContext<T>::accumulate(std::size_t k, const Matrix<T>& g) {
  if (!wants(k)) return;
  const Matrix<T>& v = node_.inputs[k]->storage->value;
  const detail::Shape s{v.rows(), v.cols()};
  TensorImpl<T>& input = *node_.inputs[k];
  Matrix<T>& grad = input.node ? input.node->grad : input.grad;
  bool& has = input.node ? input.node->has_grad : input.has_grad;
  if (!has || grad.rows() != s.rows || grad.cols() != s.cols) {
    grad = detail::sum_to(g, s);
    has = true;
  } else if (g.rows() == s.rows && g.cols() == s.cols) {
    grad += g;
  } else {
    grad += detail::sum_to(g, s);
  }
}

// ---------------------------------------------------------------------------
// BasicTensor

template <typename T>
BasicTensor<T> BasicTensor<T>::leaf(Mat value, bool requires_grad) {
  auto impl = std::make_shared<TensorImpl<T>>();
  impl->storage = std::make_shared<Storage<T>>(Storage<T>{std::move(value)});
  impl->requires_grad = requires_grad;
  return BasicTensor(std::move(impl));
}

template <typename T>
BasicTensor<T> BasicTensor<T>::constant(Mat value) {
  return leaf(std::move(value), false);
}

template <typename T>
BasicTensor<T> BasicTensor<T>::scalar(T value) {
  return constant(Mat::Constant(1, 1, value));
}

template <typename T>
BasicTensor<T> BasicTensor<T>::zeros(Eigen::Index rows, Eigen::Index cols) {
  return constant(Mat::Zero(rows, cols));
}

template <typename T>
const TensorImpl<T>& BasicTensor<T>::checked() const {
  if (!impl_) throw GraphError("tensor: use of an undefined tensor");
  return *impl_;
}

template <typename T>
TensorImpl<T>& BasicTensor<T>::checked() {
  if (!impl_) throw GraphError("tensor: use of an undefined tensor");
  return *impl_;
}

template <typename T>
typename BasicTensor<T>::Mat& BasicTensor<T>::value() {
  return checked().storage->value;
}

template <typename T>
const typename BasicTensor<T>::Mat& BasicTensor<T>::value() const {
  return checked().storage->value;
}

template <typename T>
T BasicTensor<T>::item() const {
  const Mat& v = value();
  if (v.rows() != 1 || v.cols() != 1) {
    throw ShapeError("item: tensor is " + shape_str(v.rows(), v.cols()) + ", expected [1 x 1]");
  }
  return v(0, 0);
}

template <typename T>
const typename BasicTensor<T>::Mat& BasicTensor<T>::grad() const {
  return checked().grad;
}

template <typename T>
typename BasicTensor<T>::Mat& BasicTensor<T>::mutable_grad() {
  // A gradient written by hand must count: size it (zeros) and mark it, so
  // that a later backward accumulates into it instead of replacing it.
  TensorImpl<T>& i = checked();
  const Mat& v = i.storage->value;
  if (!i.has_grad || i.grad.rows() != v.rows() || i.grad.cols() != v.cols()) {
    i.grad.setZero(v.rows(), v.cols());
    i.has_grad = true;
  }
  return i.grad;
}

template <typename T>
bool BasicTensor<T>::has_grad() const {
  return checked().has_grad;
}

template <typename T>
void BasicTensor<T>::zero_grad() {
  TensorImpl<T>& i = checked();
  if (i.has_grad) i.grad.setZero();
}

template <typename T>
bool BasicTensor<T>::requires_grad() const {
  return checked().requires_grad;
}

template <typename T>
void BasicTensor<T>::set_requires_grad(bool requires_grad) {
  TensorImpl<T>& i = checked();
  if (i.node) {
    throw GraphError(std::string("set_requires_grad: only leaves can change requires_grad; this tensor was made by ") +
                     i.node->name);
  }
  i.requires_grad = requires_grad;
}

template <typename T>
bool BasicTensor<T>::is_leaf() const {
  return checked().node == nullptr;
}

template <typename T>
const char* BasicTensor<T>::op_name() const {
  const TensorImpl<T>& i = checked();
  return i.node ? i.node->name : "leaf";
}

template <typename T>
BasicTensor<T> BasicTensor<T>::detach() const {
  auto impl = std::make_shared<TensorImpl<T>>();
  impl->storage = checked().storage;
  return BasicTensor(std::move(impl));
}

template <typename T>
BasicTensor<T> BasicTensor<T>::make_result(const char* op_name, Mat value,
                                           std::initializer_list<const BasicTensor*> inputs,
                                           typename Node<T>::BackwardFn backward) {
  auto impl = std::make_shared<TensorImpl<T>>();
  impl->storage = std::make_shared<Storage<T>>(Storage<T>{std::move(value)});
  if (!t_grad_mode) return BasicTensor(std::move(impl));
  bool any = false;
  for (const BasicTensor* t : inputs) any = any || t->checked().requires_grad;
  if (!any) return BasicTensor(std::move(impl));
  std::vector<std::shared_ptr<TensorImpl<T>>> edges;
  edges.reserve(inputs.size());
  for (const BasicTensor* t : inputs) edges.push_back(t->impl_);
  impl->requires_grad = true;
  impl->node = std::make_shared<Node<T>>(op_name, std::move(edges), impl->storage, std::move(backward));
  return BasicTensor(std::move(impl));
}

template <typename T>
BasicTensor<T> BasicTensor<T>::make_result(const char* op_name, Mat value, const std::vector<BasicTensor>& inputs,
                                           typename Node<T>::BackwardFn backward) {
  auto impl = std::make_shared<TensorImpl<T>>();
  impl->storage = std::make_shared<Storage<T>>(Storage<T>{std::move(value)});
  if (!t_grad_mode) return BasicTensor(std::move(impl));
  bool any = false;
  for (const BasicTensor& t : inputs) any = any || t.checked().requires_grad;
  if (!any) return BasicTensor(std::move(impl));
  std::vector<std::shared_ptr<TensorImpl<T>>> edges;
  edges.reserve(inputs.size());
  for (const BasicTensor& t : inputs) edges.push_back(t.impl_);
  impl->requires_grad = true;
  impl->node = std::make_shared<Node<T>>(op_name, std::move(edges), impl->storage, std::move(backward));
  return BasicTensor(std::move(impl));
}

template <typename T>
void BasicTensor<T>::backward(BackwardOptions options) const {
  const Mat& v = value();
  if (v.rows() != 1 || v.cols() != 1) {
    throw ShapeError("backward: without an upstream gradient the tensor must be [1 x 1], but it is " +
                     shape_str(v.rows(), v.cols()) + "; pass an upstream gradient of that shape");
  }
  backward(Mat::Ones(1, 1), options);
}

// Note [backward order]
// Every node carries the sequence number it was created with. A node's inputs
// were all created before it, so running the reachable nodes in descending
// sequence order visits each node after every node that feeds it a gradient
// (the order LibTorch's engine and Stan's tape use). Nodes are collected with
// an explicit stack: no recursion, whatever the depth of the graph.
template <typename T>
void BasicTensor<T>::backward(const Mat& upstream, BackwardOptions options) const {
  const TensorImpl<T>& root = checked();
  if (!root.requires_grad) {
    throw GraphError(
        "backward: the tensor does not require grad (no input requires grad, or it was "
        "computed under NoGradGuard)");
  }
  const Mat& v = root.storage->value;
  if (upstream.rows() != v.rows() || upstream.cols() != v.cols()) {
    throw ShapeError("backward: upstream gradient is " + shape_str(upstream.rows(), upstream.cols()) +
                     " but the tensor is " + shape_str(v.rows(), v.cols()));
  }
  auto& self = const_cast<TensorImpl<T>&>(root);
  if (!root.node) {  // a leaf: its gradient is the upstream itself
    if (self.has_grad && self.grad.rows() == v.rows() && self.grad.cols() == v.cols()) {
      self.grad += upstream;
    } else {
      self.grad = upstream;
      self.has_grad = true;
    }
    return;
  }

  const std::uint64_t epoch = g_epoch.fetch_add(1, std::memory_order_relaxed) + 1;
  std::vector<Node<T>*> order;
  std::vector<Node<T>*> stack{root.node.get()};
  root.node->visit_epoch = epoch;
  while (!stack.empty()) {
    Node<T>* n = stack.back();
    stack.pop_back();
    if (n->released) {
      throw GraphError(std::string("backward: trying to backward through the graph a second time (op ") + n->name +
                       "); its saved values were freed by the first backward. Pass "
                       "BackwardOptions{.retain_graph = true} to the first call to keep them");
    }
    order.push_back(n);
    for (const auto& in : n->inputs) {
      Node<T>* m = in->node.get();
      if (m != nullptr && in->requires_grad && m->visit_epoch != epoch) {
        m->visit_epoch = epoch;
        stack.push_back(m);
      }
    }
  }
  std::sort(order.begin(), order.end(), [](const Node<T>* a, const Node<T>* b) { return a->sequence > b->sequence; });

  Node<T>& top = *root.node;
  top.grad = upstream;
  top.has_grad = true;
  for (Node<T>* n : order) {
    if (!n->has_grad) continue;
    BackwardContext<T> ctx(*n);
    n->backward(n->grad, ctx);
    n->grad = Mat();
    n->has_grad = false;
    if (!options.retain_graph) {
      n->backward = nullptr;
      n->released = true;
    }
  }
}

template class BasicTensor<float>;
template class BasicTensor<double>;
template struct Node<float>;
template struct Node<double>;
template class BackwardContext<float>;
template class BackwardContext<double>;

}  // namespace autograd
