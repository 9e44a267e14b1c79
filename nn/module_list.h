#pragma once
/// nn::ModuleList: an owning list of modules of any kind (torch.nn.ModuleList),
/// for a variable number of layers. Each is registered as a child named by its
/// position ("0", "1", ...), so parameters are "0.weight", "1.bias", ...,
/// exactly as PyTorch's state_dict names a ModuleList's. It has no forward:
/// the owner iterates, as with torch.nn.ModuleList.
///
/// The modules live on the heap and never move, so a ModuleList may grow after
/// its parent registered it, and references returned by push_back stay valid.

#include <concepts>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nn/module.h"

namespace nn {

template <typename T>
class BasicModuleList : public BasicModule<T> {
 public:
  BasicModuleList() = default;

  /// Deep copies: every module's own to_float()/to_double(), in order.
  std::unique_ptr<BasicModule<float>> to_float() const override { return twin<float>(); }
  std::unique_ptr<BasicModule<double>> to_double() const override { return twin<double>(); }

  /// Constructs an M from `args` at the end, named by its position, and
  /// returns it: `layers.emplace_back<nn::LinearD>(64, 64, rng)`.
  template <class M, class... Args>
  requires std::derived_from<M, BasicModule<T>> M& emplace_back(Args&&... args) {
    return push_back(std::make_unique<M>(std::forward<Args>(args)...));
  }
  /// Appends an owned module named by its position; nn::Error for a null one.
  template <class M>
  requires std::derived_from<M, BasicModule<T>> M& push_back(std::unique_ptr<M> module) {
    if (!module) throw Error("ModuleList::push_back: module " + std::to_string(modules_.size()) + " is null");
    modules_.reserve(modules_.size() + 1);  // so that nothing throws after registration
    M& ref = this->register_module(std::to_string(modules_.size()), *module);
    modules_.push_back(std::move(module));
    return ref;
  }

  std::size_t size() const { return modules_.size(); }
  bool empty() const { return modules_.empty(); }
  /// The module at `index`; nn::Error when out of range.
  BasicModule<T>& operator[](std::size_t index) const {
    if (index >= modules_.size()) {
      throw Error("ModuleList: index " + std::to_string(index) + " is out of range for " +
                  std::to_string(modules_.size()) + " modules");
    }
    return *modules_[index];
  }
  /// The module at `index` as an M (`layers.at<nn::LinearD>(2).forward(x)`);
  /// nn::Error when out of range or not an M.
  template <class M>
  M& at(std::size_t index) const {
    M* m = dynamic_cast<M*>(&(*this)[index]);
    if (m == nullptr) throw Error("ModuleList::at: module " + std::to_string(index) + " is not of the requested type");
    return *m;
  }

 private:
  template <typename U>
  std::unique_ptr<BasicModule<U>> twin() const {
    auto out = std::make_unique<BasicModuleList<U>>();
    for (const auto& m : modules_) out->push_back(m->template to<U>());
    return detail::finish_twin(*this, std::move(out));
  }

  std::vector<std::unique_ptr<BasicModule<T>>> modules_;
};

using ModuleList = BasicModuleList<float>;
using ModuleListD = BasicModuleList<double>;

}  // namespace nn
