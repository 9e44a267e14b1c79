#pragma once
/// Internal to nn::optim: the per-parameter state every optimizer keeps (a
/// step count and named slot matrices), and its export to and import from
/// named tensors ("<param>.step", "<param>.<slot>").

#include <cstdint>
#include <string>
#include <vector>

#include "nn/optim/optimizer.h"

namespace nn::optim::detail {

/// One parameter's state. The slots are allocated (zero, parameter-shaped) on
/// the parameter's first step, as PyTorch initialises its state lazily.
template <typename T>
struct ParamState {
  std::int64_t step = 0;
  std::vector<autograd::Matrix<T>> slots;
};

/// The gradient to apply to parameter `name`, or nullptr when it has none
/// (skipped, as PyTorch skips grad None). nn::Error naming `who` and the
/// parameter when the gradient's shape differs from the value's.
template <typename T>
const autograd::Matrix<T>* usable_grad(const char* who, const std::string& name, const autograd::BasicTensor<T>& param);

/// Prepares `state` for a step of a parameter of shape `value`: on the first
/// step the slots become zero matrices of that shape; afterwards a slot of
/// another shape is an nn::Error (the parameter was resized).
template <typename T>
void prepare_slots(const char* who, const std::string& name, const autograd::Matrix<T>& value, std::size_t num_slots,
                   ParamState<T>& state);

/// The state as named tensors, parameter by parameter: "<name>.step" [1 x 1]
/// then "<name>.<slot>" for each of that parameter's slot names
/// (slot_names[i] for parameter i; zeros before the first step).
template <typename T>
NamedMatrices<T> export_state(const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>& params,
                              const std::vector<ParamState<T>>& state,
                              const std::vector<std::vector<std::string>>& slot_names);

/// Replaces `state` by the named tensors `in` after checking all of them
/// (so a failure changes nothing): every expected name present once, no
/// other names, steps non-negative integers, slots parameter-shaped.
/// nn::Error naming `who` and the entry otherwise.
template <typename T>
void import_state(const char* who, const std::vector<std::pair<std::string, autograd::BasicTensor<T>>>& params,
                  const std::vector<std::vector<std::string>>& slot_names, const NamedMatrices<T>& in,
                  std::vector<ParamState<T>>& state);

/// nn::Error naming `who` and `what` unless `ok`.
void require(bool ok, const char* who, const std::string& what);

}  // namespace nn::optim::detail
