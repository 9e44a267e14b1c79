#include "nn/optim/grouped.h"

#include "nn/optim/adam.h"
#include "nn/optim/adamw.h"
#include "nn/optim/rmsprop.h"
#include "nn/optim/sgd.h"

namespace nn::optim {

using autograd::Matrix;

template <typename T, typename Options>
std::vector<std::pair<std::string, autograd::BasicTensor<T>>> GroupedOptimizer<T, Options>::flatten(
    const std::vector<Group>& groups) {
  std::vector<std::pair<std::string, Tensor>> out;
  for (const Group& g : groups) {
    for (const auto& named : g.params) out.push_back(named);
    // Unnamed parameters are named by their position among all parameters.
    for (const Tensor& t : g.tensors) out.emplace_back(std::to_string(out.size()), t);
  }
  return out;
}

template <typename T, typename Options>
GroupedOptimizer<T, Options>::GroupedOptimizer(const char* name,
                                               std::vector<std::pair<std::string, Tensor>> named_params,
                                               const Options& options)
    : Optimizer<T>(std::move(named_params)), name_(name), options_{options}, group_begin_{0, this->params_.size()} {
  options.validate();
  state_.resize(this->params_.size());
}

template <typename T, typename Options>
GroupedOptimizer<T, Options>::GroupedOptimizer(const char* name, const std::vector<Tensor>& params,
                                               const Options& options)
    : Optimizer<T>(params), name_(name), options_{options}, group_begin_{0, this->params_.size()} {
  options.validate();
  state_.resize(this->params_.size());
}

template <typename T, typename Options>
GroupedOptimizer<T, Options>::GroupedOptimizer(const char* name, const std::vector<Group>& groups,
                                               const Options& defaults)
    : Optimizer<T>(flatten(groups)), name_(name) {
  detail::require(!groups.empty(), name, "got no parameter groups");
  group_begin_.push_back(0);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::size_t n = groups[g].params.size() + groups[g].tensors.size();
    detail::require(n > 0, name, "parameter group " + std::to_string(g) + " has no parameters");
    group_begin_.push_back(group_begin_.back() + n);
    options_.push_back(groups[g].options.value_or(defaults));
    options_.back().validate();
  }
  state_.resize(this->params_.size());
}

template <typename T, typename Options>
std::size_t GroupedOptimizer<T, Options>::group_of(std::size_t param) const {
  std::size_t g = 0;
  while (param >= group_begin_[g + 1]) ++g;
  return g;
}

template <typename T, typename Options>
const Options& GroupedOptimizer<T, Options>::options(std::size_t group) const {
  detail::require(group < options_.size(), name_.c_str(),
                  "no parameter group " + std::to_string(group) + " (it has " + std::to_string(options_.size()) + ")");
  return options_[group];
}

template <typename T, typename Options>
std::vector<std::pair<std::string, autograd::BasicTensor<T>>> GroupedOptimizer<T, Options>::group_params(
    std::size_t group) const {
  options(group);  // checks the index
  return {this->params_.begin() + static_cast<std::ptrdiff_t>(group_begin_[group]),
          this->params_.begin() + static_cast<std::ptrdiff_t>(group_begin_[group + 1])};
}

template <typename T, typename Options>
void GroupedOptimizer<T, Options>::set_lr(std::size_t group, double lr) {
  const std::string who = name_ + "::set_lr";
  options(group);
  detail::require(lr >= 0.0, who.c_str(), "invalid learning rate " + std::to_string(lr) + " (must be >= 0)");
  options_[group].lr(lr);
}

template <typename T, typename Options>
void GroupedOptimizer<T, Options>::set_lr(double lr) {
  const std::string who = name_ + "::set_lr";
  detail::require(lr >= 0.0, who.c_str(), "invalid learning rate " + std::to_string(lr) + " (must be >= 0)");
  for (Options& o : options_) o.lr(lr);
}

template <typename T, typename Options>
void GroupedOptimizer<T, Options>::step() {
  // Made on the first step, not on every one.
  if (step_who_.empty()) {
    step_who_ = name_ + "::step";
    for (const Options& o : options_) num_slots_.push_back(slot_names(o).size());
  }
  const std::string& who = step_who_;
  for (std::size_t g = 0; g < options_.size(); ++g) {
    const Options& o = options_[g];
    const std::size_t num_slots = num_slots_[g];
    for (std::size_t i = group_begin_[g]; i < group_begin_[g + 1]; ++i) {
      auto& [name, param] = this->params_[i];
      const Matrix<T>* grad = detail::usable_grad(who.c_str(), name, param);
      if (grad == nullptr) continue;
      Matrix<T>& p = param.value();
      detail::ParamState<T>& s = state_[i];
      detail::prepare_slots(who.c_str(), name, p, num_slots, s);
      s.step += 1;
      update(o, p, *grad, s);
    }
  }
}

template <typename T, typename Options>
std::vector<std::vector<std::string>> GroupedOptimizer<T, Options>::slots_per_param() const {
  std::vector<std::vector<std::string>> out(this->params_.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = slot_names(options_[group_of(i)]);
  return out;
}

template <typename T, typename Options>
NamedMatrices<T> GroupedOptimizer<T, Options>::state() const {
  return detail::export_state(this->params_, state_, slots_per_param());
}

template <typename T, typename Options>
void GroupedOptimizer<T, Options>::load_state(const NamedMatrices<T>& state) {
  const std::string who = name_ + "::load_state";
  detail::import_state(who.c_str(), this->params_, slots_per_param(), state, state_);
}

template class GroupedOptimizer<float, AdamOptions>;
template class GroupedOptimizer<double, AdamOptions>;
template class GroupedOptimizer<float, AdamWOptions>;
template class GroupedOptimizer<double, AdamWOptions>;
template class GroupedOptimizer<float, RMSpropOptions>;
template class GroupedOptimizer<double, RMSpropOptions>;
template class GroupedOptimizer<float, SGDOptions>;
template class GroupedOptimizer<double, SGDOptions>;

}  // namespace nn::optim
