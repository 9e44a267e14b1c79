#pragma once
/// nn::Module: parameters and submodules registered by name (after LibTorch's
/// C++ frontend). `named_parameters()` returns dotted paths such as
/// `actor.weight` or `memory.lstm.weight_ih`; checkpoints and optimizer state
/// are keyed by these names, never by position.

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "autograd/tensor.h"

namespace nn {

/// Root of the nn exception hierarchy.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A module of scalar type T (float for training, double for exact tests).
template <typename T>
class BasicModule {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Mat = autograd::Matrix<T>;

  BasicModule() = default;
  virtual ~BasicModule();
  // Parameters are shared handles: copying a module would silently alias
  // its weights, so modules are not copyable.
  BasicModule(const BasicModule&) = delete;
  BasicModule& operator=(const BasicModule&) = delete;
  /// Moves the parameters (the same tensors: an optimizer built on them keeps
  /// working) and the children. Children that are members of the moved
  /// module follow it (Note [moving modules]); children on the heap (a
  /// Sequential's, a ModuleList's, a std::unique_ptr member's) stay where
  /// they are. So `std::vector<nn::Linear>` and a vector of user modules
  /// work. The moved-from module has no parameters and no children. Not
  /// assignable.
  // Not noexcept: it records a relocation, which allocates.
  BasicModule(BasicModule&& other);  // NOLINT(performance-noexcept-move-constructor)
  BasicModule& operator=(BasicModule&&) = delete;

  /// Registers a leaf tensor as a trainable parameter under `name` and returns
  /// the handle (sets requires_grad). Throws nn::Error for an empty, dotted or
  /// duplicate name.
  Tensor& register_parameter(const std::string& name, Tensor tensor, bool requires_grad = true);
  /// Registers a child module (not owned; it must outlive this module, e.g. a
  /// member). Same name rules as parameters, shared namespace with them.
  template <class M>
  M& register_module(const std::string& name, M& module) {
    check_new_name(name);
    children_.emplace_back(name, &module);
    return module;
  }

  /// This module's parameters then its children's, depth first, in
  /// registration order.
  std::vector<Tensor> parameters() const;
  /// Same order, with dotted paths.
  std::vector<std::pair<std::string, Tensor>> named_parameters() const;
  /// The parameter at a dotted path; nn::Error naming the path and the known
  /// names if there is none.
  Tensor& parameter(const std::string& path);
  const Tensor& parameter(const std::string& path) const;

  /// Zeroes every parameter's gradient.
  void zero_grad();
  /// Training / evaluation mode (recursively). No module of ours behaves
  /// differently yet; kept for parity with PyTorch and for user modules.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

  /// Direct children with their names.
  const std::vector<std::pair<std::string, BasicModule*>>& children() const { return children_; }

 private:
  void check_new_name(const std::string& name) const;
  // The parameter at `path` below this module, or null.
  const Tensor* find(const std::string& path) const;
  void collect(const std::string& prefix, std::vector<std::pair<std::string, Tensor>>& out) const;

  std::vector<std::pair<std::string, Tensor>> params_;
  std::vector<std::pair<std::string, BasicModule*>> children_;
  bool training_ = true;
};

using Module = BasicModule<float>;
using ModuleD = BasicModule<double>;

extern template class BasicModule<float>;
extern template class BasicModule<double>;

}  // namespace nn
