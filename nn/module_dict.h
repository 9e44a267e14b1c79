#pragma once
/// nn::ModuleDict: an owning map from names to modules of any kind
/// (torch.nn.ModuleDict), in insertion order. Each module is registered as a
/// child under its key, so parameters are "<key>.weight", ..., as PyTorch's
/// state_dict names a ModuleDict's. It has no forward: the owner looks
/// modules up, as with torch.nn.ModuleDict.
///
/// The modules live on the heap and never move, so references returned by
/// insert stay valid and the dict may grow after its parent registered it.

#include <concepts>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nn/module.h"

namespace nn {

template <typename T>
class BasicModuleDict : public BasicModule<T> {
 public:
  BasicModuleDict() = default;

  /// Deep copies: every module's own to_float()/to_double(), keys in order.
  std::unique_ptr<BasicModule<float>> to_float() const override { return twin<float>(); }
  std::unique_ptr<BasicModule<double>> to_double() const override { return twin<double>(); }

  /// Constructs an M from `args` under `key` and returns it:
  /// `heads.emplace<nn::LinearD>("actor", 64, 4, rng)`. nn::Error for a key
  /// that is empty, dotted or already there.
  template <class M, class... Args>
  requires std::derived_from<M, BasicModule<T>> M& emplace(const std::string& key, Args&&... args) {
    return insert(key, std::make_unique<M>(std::forward<Args>(args)...));
  }
  /// Adds an owned module under `key`; nn::Error for a null module or a bad key.
  template <class M>
  requires std::derived_from<M, BasicModule<T>> M& insert(const std::string& key, std::unique_ptr<M> module) {
    if (!module) throw Error("ModuleDict::insert: module '" + key + "' is null");
    entries_.reserve(entries_.size() + 1);  // so that nothing throws after registration
    M& ref = this->register_module(key, *module);
    entries_.emplace_back(key, std::move(module));
    return ref;
  }

  std::size_t size() const { return entries_.size(); }
  bool empty() const { return entries_.empty(); }
  bool contains(const std::string& key) const { return find(key) != nullptr; }
  /// The keys in insertion order.
  std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (const auto& [k, m] : entries_) out.push_back(k);
    return out;
  }
  /// The module under `key`; nn::Error naming the known keys when absent.
  BasicModule<T>& operator[](const std::string& key) const {
    if (BasicModule<T>* m = find(key)) return *m;
    std::string known;
    for (const auto& [k, m] : entries_) known += (known.empty() ? "" : ", ") + k;
    throw Error("ModuleDict: no module '" + key + "' (keys: " + known + ")");
  }
  /// The module under `key` as an M; nn::Error when absent or not an M.
  template <class M>
  M& at(const std::string& key) const {
    M* m = dynamic_cast<M*>(&(*this)[key]);
    if (m == nullptr) throw Error("ModuleDict::at: module '" + key + "' is not of the requested type");
    return *m;
  }

 private:
  template <typename U>
  std::unique_ptr<BasicModule<U>> twin() const {
    auto out = std::make_unique<BasicModuleDict<U>>();
    for (const auto& [k, m] : entries_) out->insert(k, m->template to<U>());
    return detail::finish_twin(*this, std::move(out));
  }

  BasicModule<T>* find(const std::string& key) const {
    for (const auto& [k, m] : entries_) {
      if (k == key) return m.get();
    }
    return nullptr;
  }

  std::vector<std::pair<std::string, std::unique_ptr<BasicModule<T>>>> entries_;
};

using ModuleDict = BasicModuleDict<float>;
using ModuleDictD = BasicModuleDict<double>;

}  // namespace nn
