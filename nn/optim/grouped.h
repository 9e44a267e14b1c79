#pragma once
/// nn::optim::GroupedOptimizer: what Adam, AdamW, RMSprop and SGD share,
/// parameter groups with their own options (PyTorch's param_groups), the
/// loop of a step over every parameter with a gradient, and the named
/// state. A subclass states its slots and the update of one parameter.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "nn/optim/optimizer.h"
#include "nn/optim/param_state.h"

namespace nn::optim {

// Note [parameter groups]: the groups' parameters are held in one flat list
// (Optimizer::params_, group after group) so that names, zero_grad and the
// state's layout stay those of one group; group g is the range
// [group_begin_[g], group_begin_[g + 1]). A step visits the groups in order
// and each parameter with its group's options, as PyTorch's step does. The
// state keeps one name space over all groups ("<param>.<slot>"), each
// parameter with the slots of its own group's options.
template <typename T, typename Options>
class GroupedOptimizer : public Optimizer<T> {
 public:
  using Tensor = autograd::BasicTensor<T>;
  using Group = ParamGroup<T, Options>;

  void step() override;
  NamedMatrices<T> state() const override;
  void load_state(const NamedMatrices<T>& state) override;

  std::size_t num_param_groups() const override { return options_.size(); }
  /// Group 0's learning rate.
  double lr() const override { return options_[0].lr(); }
  /// Sets every group's learning rate; nn::Error for a negative one.
  void set_lr(double lr) override;
  double lr(std::size_t group) const override { return options(group).lr(); }
  void set_lr(std::size_t group, double lr) override;
  /// Group `group`'s options (group 0 by default); nn::Error for a group that
  /// does not exist.
  const Options& options(std::size_t group = 0) const;
  /// The named parameters of group `group`.
  std::vector<std::pair<std::string, Tensor>> group_params(std::size_t group) const;

 protected:
  /// One group of named parameters; `name` ("Adam") begins error messages.
  GroupedOptimizer(const char* name, std::vector<std::pair<std::string, Tensor>> named_params, const Options& options);
  /// One group of unnamed parameters ("0", "1", ...).
  GroupedOptimizer(const char* name, const std::vector<Tensor>& params, const Options& options);
  /// Groups, each with its own options or `defaults`. nn::Error for no group,
  /// an empty group, or what Optimizer rejects.
  GroupedOptimizer(const char* name, const std::vector<Group>& groups, const Options& defaults);

  /// The state slots of a parameter in a group with `options`, in order.
  virtual std::vector<std::string> slot_names(const Options& options) const = 0;
  /// Updates parameter value `p` from its gradient `grad` with its group's
  /// options; `state.step` already counts this step and its slots exist.
  virtual void update(const Options& options, autograd::Matrix<T>& p, const autograd::Matrix<T>& grad,
                      detail::ParamState<T>& state) const = 0;

 private:
  static std::vector<std::pair<std::string, Tensor>> flatten(const std::vector<Group>& groups);
  std::size_t group_of(std::size_t param) const;
  std::vector<std::vector<std::string>> slots_per_param() const;

  std::string name_;
  std::vector<Options> options_;
  std::vector<std::size_t> group_begin_;  // options_.size() + 1 entries
  std::vector<detail::ParamState<T>> state_;
  // Set by the first step: its error-message prefix and each group's number
  // of slots (the options that decide them never change).
  std::string step_who_;
  std::vector<std::size_t> num_slots_;
};

// Instantiated in grouped.cpp for float and double with the options of
// Adam, AdamW, RMSprop and SGD.

}  // namespace nn::optim
