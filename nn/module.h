#pragma once
/// nn::Module: parameters and submodules registered by name (after LibTorch's
/// C++ frontend). `named_parameters()` returns dotted paths such as
/// `actor.weight` or `memory.lstm.weight_ih`; checkpoints and optimizer state
/// are keyed by these names, never by position.

#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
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
  /// Registers a buffer under `name` (torch.nn.Module.register_buffer): state
  /// that is saved and loaded with the parameters (state_dict(), checkpoints,
  /// safetensors files) but is not a parameter, so optimizers never see it
  /// (running statistics, a step counter, a fixed mask). The tensor becomes a
  /// leaf that does not require grad; returns the handle. Same name rules as
  /// parameters, shared namespace with them and the children.
  Tensor& register_buffer(const std::string& name, Tensor tensor);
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
  /// This module's buffers then its children's, depth first, with dotted paths.
  std::vector<std::pair<std::string, Tensor>> named_buffers() const;
  /// The buffer at a dotted path; nn::Error naming the known buffers if none.
  Tensor& buffer(const std::string& path);
  /// Everything a checkpoint holds (PyTorch's state_dict order): for each
  /// module, depth first, its parameters then its buffers. Equal to
  /// named_parameters() for a module without buffers.
  std::vector<std::pair<std::string, Tensor>> state_dict() const;

  /// The parameter at a dotted path; nn::Error naming the path and the known
  /// names if there is none.
  Tensor& parameter(const std::string& path);
  const Tensor& parameter(const std::string& path) const;

  /// Zeroes every parameter's gradient.
  void zero_grad();
  /// Training / evaluation mode (recursively). Of ours only Dropout behaves
  /// differently (evaluation mode passes its input through).
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

  /// Direct children with their names.
  const std::vector<std::pair<std::string, BasicModule*>>& children() const { return children_; }

  /// A deep copy (LibTorch's clone()): a new module of the same kind and
  /// options whose parameters and buffers are copies (new tensors, not
  /// shared), in the same train/eval mode. Built-in modules implement it
  /// (Linear, LayerNorm, Embedding, Dropout with its engine's state, the
  /// activations, LSTM, ModuleList and ModuleDict, deeply); nn::Error for a
  /// module that does not: a user's module gets both by deriving from
  /// nn::Cloneable (below), or overrides to_float() and to_double().
  std::unique_ptr<BasicModule> clone() const;
  /// The deep copy in scalar type U (module.to(torch::kFloat64) in LibTorch,
  /// which converts in place; here the scalar type is the module's type, so
  /// a new module is returned): `auto twin = net.to<float>()`. Values are
  /// converted as static_cast (double -> float rounds to nearest).
  template <typename U>
  std::unique_ptr<BasicModule<U>> to() const {
    if constexpr (std::is_same_v<U, float>) {
      return to_float();
    } else {
      static_assert(std::is_same_v<U, double>, "BasicModule::to: U must be float or double");
      return to_double();
    }
  }
  /// The float and double twins behind clone() and to<U>(); the defaults
  /// throw nn::Error naming the module's type.
  virtual std::unique_ptr<BasicModule<float>> to_float() const;
  virtual std::unique_ptr<BasicModule<double>> to_double() const;

  /// State of this module itself that is neither a parameter nor a buffer
  /// (torch.nn.Module.get_extra_state), as bytes: a Dropout's engine. Only a
  /// deep copy carries it (clone(), to<U>() of an nn::Cloneable module), not
  /// state_dict() or checkpoints. The default has none ("").
  virtual std::string get_extra_state() const { return {}; }
  /// Takes get_extra_state() output of a module of the same kind (either
  /// scalar type); the default accepts only "" (nn::Error otherwise).
  virtual void set_extra_state(const std::string& state);

 private:
  void check_new_name(const std::string& name) const;
  // The parameter (or, with `buffers`, the buffer) at `path` below this
  // module, or null.
  const Tensor* find(const std::string& path, bool buffers = false) const;
  // Appends this module's and its children's parameters and/or buffers.
  void collect(const std::string& prefix, bool params, bool buffers,
               std::vector<std::pair<std::string, Tensor>>& out) const;

  std::vector<std::pair<std::string, Tensor>> params_;
  std::vector<std::pair<std::string, Tensor>> buffers_;
  std::vector<std::pair<std::string, BasicModule*>> children_;
  bool training_ = true;
};

/// Copies every parameter and buffer of `from` into the same-named one of
/// `to` (its state_dict()), converting the scalar type: how a module of one
/// precision gets the weights of another (`copy_state(net_d, net_f)`), or
/// any module its twin's. Names and shapes must match exactly; everything is
/// checked first, so on error `to` is unchanged (nn::Error listing the
/// missing and unexpected names, or naming the first shape mismatch). The
/// values are copied, not shared.
template <typename T, typename U>
void copy_state(const BasicModule<T>& from, BasicModule<U>& to);

namespace detail {

/// The end of every deep copy (a built-in module's to_float()/to_double(),
/// nn::Cloneable's): `to`, built with the same options, takes `from`'s
/// state_dict() (copy_state: names and shapes must match), and each of its
/// submodules, depth first, its original's train/eval mode and extra state
/// (so a child in eval mode stays so in the copy of a parent in training
/// mode). nn::Error naming the path where the two differ in their children.
template <typename T, typename U>
void copy_into_twin(const BasicModule<T>& from, BasicModule<U>& to);

/// copy_into_twin(from, *twin), returning `twin`.
template <typename T, class Twin>
std::unique_ptr<Twin> finish_twin(const BasicModule<T>& from, std::unique_ptr<Twin> twin) {
  copy_into_twin(from, *twin);
  return twin;
}

template <class X>
inline constexpr bool is_tuple_v = false;
template <class... Xs>
inline constexpr bool is_tuple_v<std::tuple<Xs...>> = true;

}  // namespace detail

/// Note [cloneable user modules]: what a user's module needs for clone() and
/// to<float>() / to<double>(), made as little as we could (LibTorch's
/// Cloneable<Derived> asks for a reset() that re-creates every parameter):
/// 1. be a class template of its scalar type, `template <typename T> struct
///    Net`, deriving from `nn::Cloneable<Net, T>` instead of
///    `nn::BasicModule<T>`;
/// 2. be constructible from what its `options()` returns (a value, or a
///    std::tuple of the constructor's arguments), or, without an
///    `options()`, by default.
/// The copy is built by that constructor (so it registers the same children,
/// parameters and buffers), then takes the original's values (copy_state),
/// each submodule's train/eval mode and extra state (a Dropout's engine):
/// what the constructor initialised is overwritten, so an initialisation that
/// draws from a generator may draw from a throwaway one. Nothing else is
/// written by hand: members, containers (ModuleList, Sequential) and nested
/// Cloneable modules are copied deeply. A constructor that builds another
/// structure than the original (options() out of date) is refused by name.
/// Example (test/nn/user_module_clone_test.cpp):
///
///     template <typename T>
///     struct Mlp : nn::Cloneable<Mlp, T> {
///       nn::BasicLinear<T> fc1, fc2;
///       Mlp(int in, int hidden) : fc1(in, hidden), fc2(hidden, 1), in_(in), hidden_(hidden) {
///         this->register_module("fc1", fc1);
///         this->register_module("fc2", fc2);
///       }
///       auto options() const { return std::tuple(in_, hidden_); }
///       int in_, hidden_;
///     };
///     Mlp<double> net(2, 8);
///     std::unique_ptr<nn::ModuleD> copy = net.clone();
///     std::unique_ptr<nn::Module> f = net.to<float>();   // an Mlp<float>
template <template <typename> class M, typename T>
class Cloneable : public BasicModule<T> {
 public:
  std::unique_ptr<BasicModule<float>> to_float() const override { return twin<float>(); }
  std::unique_ptr<BasicModule<double>> to_double() const override { return twin<double>(); }

 private:
  template <typename U>
  std::unique_ptr<BasicModule<U>> twin() const {
    static_assert(std::is_base_of_v<Cloneable, M<T>>, "nn::Cloneable<M, T> must be a base of M<T>");
    const M<T>& self = static_cast<const M<T>&>(*this);
    std::unique_ptr<M<U>> out;
    if constexpr (requires { self.options(); }) {
      if constexpr (detail::is_tuple_v<std::decay_t<decltype(self.options())>>) {
        out = std::apply([](const auto&... args) { return std::make_unique<M<U>>(args...); }, self.options());
      } else {
        out = std::make_unique<M<U>>(self.options());
      }
    } else {
      static_assert(std::is_default_constructible_v<M<U>>,
                    "nn::Cloneable<M, T>: M needs an options() const returning its constructor's argument (or a "
                    "std::tuple of them), or a default constructor (Note [cloneable user modules])");
      out = std::make_unique<M<U>>();
    }
    detail::copy_into_twin(*this, *out);
    return out;
  }
};

using Module = BasicModule<float>;
using ModuleD = BasicModule<double>;

extern template class BasicModule<float>;
extern template class BasicModule<double>;

}  // namespace nn
