#include "nn/optim/optimizer.h"

#include <unordered_set>

namespace nn::optim {

namespace {

template <typename T>
std::vector<std::pair<std::string, autograd::BasicTensor<T>>> name_by_position(
    const std::vector<autograd::BasicTensor<T>>& params) {
  std::vector<std::pair<std::string, autograd::BasicTensor<T>>> out;
  out.reserve(params.size());
  for (std::size_t i = 0; i < params.size(); ++i) out.emplace_back(std::to_string(i), params[i]);
  return out;
}

}  // namespace

double OptimizerBase::lr(std::size_t group) const {
  if (group != 0) throw Error("Optimizer::lr: no parameter group " + std::to_string(group) + " (it has 1)");
  return lr();
}

void OptimizerBase::set_lr(std::size_t group, double lr) {
  if (group != 0) throw Error("Optimizer::set_lr: no parameter group " + std::to_string(group) + " (it has 1)");
  set_lr(lr);
}

template <typename T>
Optimizer<T>::Optimizer(std::vector<std::pair<std::string, Tensor>> named_params) : params_(std::move(named_params)) {
  // PyTorch: "optimizer got an empty parameter list".
  if (params_.empty()) throw Error("Optimizer: got an empty parameter list");
  std::unordered_set<std::string> names;
  std::unordered_set<const void*> tensors;
  for (const auto& [name, p] : params_) {
    if (name.empty()) throw Error("Optimizer: a parameter name is empty");
    if (!names.insert(name).second) throw Error("Optimizer: parameter name '" + name + "' appears more than once");
    if (!p.defined()) throw Error("Optimizer: parameter '" + name + "' is an undefined tensor");
    if (!p.is_leaf()) {
      throw Error("Optimizer: parameter '" + name + "' is not a leaf (it was made by " + std::string(p.op_name()) +
                  "); only leaves can be optimized");
    }
    // The same tensor under two names would be updated twice per step.
    if (!tensors.insert(p.impl().get()).second) {
      throw Error("Optimizer: parameter '" + name + "' is the same tensor as an earlier parameter");
    }
  }
}

template <typename T>
Optimizer<T>::Optimizer(const std::vector<Tensor>& params) : Optimizer(name_by_position(params)) {}

template <typename T>
void Optimizer<T>::zero_grad() {
  for (auto& [name, p] : params_) p.zero_grad();
}

template class Optimizer<float>;
template class Optimizer<double>;

}  // namespace nn::optim
