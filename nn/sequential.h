#pragma once
/// nn::Sequential: a chain of modules applied in order (torch.nn.Sequential).
/// It owns its modules; each is registered as a child named by its position
/// ("0", "1", ...) unless given a name, so parameters are "0.weight",
/// "2.bias", ... exactly as in PyTorch's state_dict.

#include <concepts>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "autograd/tensor.h"
#include "nn/module.h"

namespace nn {

/// A module that maps one tensor to one tensor: derived from BasicModule<T>
/// with `forward(const BasicTensor<T>&)` returning a BasicTensor<T>.
template <class M, typename T>
concept UnaryModule = std::derived_from<M, BasicModule<T>> && requires(M& m, const autograd::BasicTensor<T>& x) {
  { m.forward(x) } -> std::convertible_to<autograd::BasicTensor<T>>;
};

template <typename T>
class BasicSequential : public BasicModule<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;

  BasicSequential() = default;

  /// Constructs an M from `args` at the end of the chain, named by its
  /// position, and returns it. Example: `seq.emplace_back<nn::LinearD>(5, 4, rng)`.
  template <class M, class... Args>
  requires UnaryModule<M, T> M& emplace_back(Args&&... args) {
    return push_back(std::to_string(entries_.size()), std::make_unique<M>(std::forward<Args>(args)...));
  }

  /// Appends an owned module named by its position.
  template <class M>
  requires UnaryModule<M, T> M& push_back(std::unique_ptr<M> module) {
    return push_back(std::to_string(entries_.size()), std::move(module));
  }

  /// Appends an owned module under `name` (the register_module rules: nn::Error
  /// for an empty, dotted or duplicate name, or a null module).
  template <class M>
  requires UnaryModule<M, T> M& push_back(const std::string& name, std::unique_ptr<M> module) {
    if (!module) throw Error("Sequential::push_back: module '" + name + "' is null");
    entries_.reserve(entries_.size() + 1);  // so that nothing throws after registration
    M& ref = this->register_module(name, *module);
    M* raw = module.get();
    entries_.push_back(Entry{std::move(module), [raw](const Tensor& x) { return Tensor(raw->forward(x)); }});
    return ref;
  }

  /// Applies every module in order; an empty Sequential returns x.
  Tensor forward(const Tensor& x) const;

  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  /// The module at `index`; nn::Error when out of range.
  BasicModule<T>& operator[](std::size_t index) const;
  /// The module at `index` as an M; nn::Error when out of range or not an M.
  template <class M>
  M& at(std::size_t index) const {
    M* m = dynamic_cast<M*>(&(*this)[index]);
    if (m == nullptr) throw Error("Sequential::at: module " + std::to_string(index) + " is not of the requested type");
    return *m;
  }

 private:
  struct Entry {
    std::unique_ptr<BasicModule<T>> module;
    std::function<Tensor(const Tensor&)> forward;
  };
  std::vector<Entry> entries_;
};

using Sequential = BasicSequential<float>;
using SequentialD = BasicSequential<double>;

extern template class BasicSequential<float>;
extern template class BasicSequential<double>;

}  // namespace nn
