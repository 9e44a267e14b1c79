#pragma once
/// nn::Sequential: a chain of modules applied in order (torch.nn.Sequential).
/// It owns its modules; each is registered as a child named by its position
/// ("0", "1", ...) unless given a name, so parameters are "0.weight",
/// "2.bias", ... exactly as in PyTorch's state_dict.

#include <concepts>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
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

namespace detail {

/// The same module template in scalar type U (BasicLinear<double> ->
/// BasicLinear<float>); no `type` for a module that is not a template of its
/// scalar type (a user's struct), which therefore has no twin.
template <class M, typename U>
struct rebind_scalar {};
template <template <typename> class Tmpl, typename X, typename U>
struct rebind_scalar<Tmpl<X>, U> {
  using type = Tmpl<U>;
};

}  // namespace detail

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
    entries_.push_back(
        Entry{std::move(module), [raw](const Tensor& x) { return Tensor(raw->forward(x)); }, name, {}, {}});
    if constexpr (requires { typename detail::rebind_scalar<M, float>::type; }) {
      entries_.back().append_float = twin_appender<M, float>(raw, name);
      entries_.back().append_double = twin_appender<M, double>(raw, name);
    }
    return ref;
  }

  /// Deep copies: each module's own twin (to<U>()), appended under its name
  /// as the same module template in U, so the copy's forward is the same
  /// chain. nn::Error for a module that is not a template of its scalar type
  /// (a user's struct) or has no twin.
  std::unique_ptr<BasicModule<float>> to_float() const override { return twin<float>(); }
  std::unique_ptr<BasicModule<double>> to_double() const override { return twin<double>(); }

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
  template <typename>
  friend class BasicSequential;

  // Appends module `raw`'s twin in U, typed as M's template in U, to a
  // Sequential of U.
  template <class M, typename U>
  static std::function<void(BasicSequential<U>&)> twin_appender(const M* raw, const std::string& name) {
    return [raw, name](BasicSequential<U>& out) {
      using Twin = typename detail::rebind_scalar<M, U>::type;
      std::unique_ptr<BasicModule<U>> twin = raw->template to<U>();
      if (dynamic_cast<Twin*>(twin.get()) == nullptr) {
        throw Error("Sequential: the twin of module '" + name + "' is not of the expected type");
      }
      out.push_back(name, std::unique_ptr<Twin>(static_cast<Twin*>(twin.release())));
    };
  }

  template <typename U>
  std::unique_ptr<BasicModule<U>> twin() const {
    auto out = std::make_unique<BasicSequential<U>>();
    for (const Entry& e : entries_) {
      const std::function<void(BasicSequential<U>&)>* append = nullptr;
      if constexpr (std::is_same_v<U, float>) {
        append = &e.append_float;
      } else {
        append = &e.append_double;
      }
      if (!*append) {
        throw Error("Sequential: module '" + e.name +
                    "' is not a template of its scalar type, so it has no float/double twin; build the copy and "
                    "nn::copy_state into it");
      }
      (*append)(*out);
    }
    return detail::finish_twin(*this, std::move(out));
  }

  struct Entry {
    std::unique_ptr<BasicModule<T>> module;
    std::function<Tensor(const Tensor&)> forward;
    std::string name;
    std::function<void(BasicSequential<float>&)> append_float;
    std::function<void(BasicSequential<double>&)> append_double;
  };
  std::vector<Entry> entries_;
};

using Sequential = BasicSequential<float>;
using SequentialD = BasicSequential<double>;

extern template class BasicSequential<float>;
extern template class BasicSequential<double>;

}  // namespace nn
