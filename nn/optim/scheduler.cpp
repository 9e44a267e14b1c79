#include "nn/optim/scheduler.h"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

namespace nn::optim {

LRScheduler::LRScheduler(OptimizerBase& optimizer) : optimizer_(optimizer) {
  for (std::size_t g = 0; g < optimizer_.num_param_groups(); ++g) base_lrs_.push_back(optimizer_.lr(g));
}

void LRScheduler::step() {
  ++last_epoch_;
  const std::vector<double> lrs = compute_lrs();
  for (std::size_t g = 0; g < lrs.size(); ++g) optimizer_.set_lr(g, lrs[g]);
  last_lrs_ = lrs;
}

SchedulerState LRScheduler::state_dict() const { return SchedulerState{last_epoch_, base_lrs_, last_lrs_, options()}; }

void LRScheduler::load_state_dict(const SchedulerState& state) {
  const std::size_t groups = base_lrs_.size();
  if (state.base_lrs.size() != groups || state.last_lr.size() != groups) {
    throw Error("LRScheduler::load_state_dict: the state has " + std::to_string(state.base_lrs.size()) +
                " base rates and " + std::to_string(state.last_lr.size()) + " last rates for " +
                std::to_string(groups) + " parameter groups; need one per group");
  }
  if (state.last_epoch < 0) {
    throw Error("LRScheduler::load_state_dict: last_epoch is " + std::to_string(state.last_epoch) +
                "; a scheduler's state has last_epoch >= 0 (its construction is epoch 0)");
  }
  for (std::size_t g = 0; g < groups; ++g) {
    if (!(std::isfinite(state.base_lrs[g]) && state.base_lrs[g] >= 0 && std::isfinite(state.last_lr[g]) &&
          state.last_lr[g] >= 0)) {
      throw Error("LRScheduler::load_state_dict: group " + std::to_string(g) + "'s rates must be finite and >= 0");
    }
  }
  check_options(state.options);
  last_epoch_ = state.last_epoch;
  base_lrs_ = state.base_lrs;
  last_lrs_ = state.last_lr;
  load_options(state.options);
}

void LRScheduler::check_options(const std::vector<std::pair<std::string, double>>& options) const {
  const std::vector<std::pair<std::string, double>> mine = this->options();
  std::string want;
  for (const auto& [name, value] : mine) want += (want.empty() ? "" : ", ") + name;
  std::string got;
  for (const auto& [name, value] : options) got += (got.empty() ? "" : ", ") + name;
  if (want != got) {
    throw Error("LRScheduler::load_state_dict: the state's options are (" + got + ") but this scheduler's are (" +
                want + "); a state loads only into the kind of scheduler that saved it");
  }
}

StepLR::StepLR(OptimizerBase& optimizer, std::int64_t step_size, double gamma)
    : LRScheduler(optimizer), step_size_(step_size), gamma_(gamma) {
  if (step_size < 1) throw Error("StepLR: step_size must be >= 1, got " + std::to_string(step_size));
  step();  // PyTorch's _initial_step: epoch 0
}

std::vector<double> StepLR::compute_lrs() const {
  std::vector<double> lrs;
  const bool decay = last_epoch() != 0 && last_epoch() % step_size_ == 0;
  for (std::size_t g = 0; g < base_lrs().size(); ++g) {
    const double lr = optimizer().lr(g);
    lrs.push_back(decay ? lr * gamma_ : lr);
  }
  return lrs;
}

std::vector<std::pair<std::string, double>> StepLR::options() const {
  return {{"step_size", static_cast<double>(step_size_)}, {"gamma", gamma_}};
}

void StepLR::check_options(const std::vector<std::pair<std::string, double>>& options) const {
  LRScheduler::check_options(options);
  const double step_size = options[0].second;
  if (!(step_size >= 1 && step_size <= 9.0e15 && std::floor(step_size) == step_size)) {
    throw Error("StepLR::load_state_dict: step_size must be an integer >= 1, got " + std::to_string(step_size));
  }
}

void StepLR::load_options(const std::vector<std::pair<std::string, double>>& options) {
  step_size_ = static_cast<std::int64_t>(options[0].second);
  gamma_ = options[1].second;
}

CosineAnnealingLR::CosineAnnealingLR(OptimizerBase& optimizer, std::int64_t t_max, double eta_min)
    : LRScheduler(optimizer), t_max_(t_max), eta_min_(eta_min) {
  if (t_max < 1) throw Error("CosineAnnealingLR: T_max must be >= 1, got " + std::to_string(t_max));
  step();
}

// Note [cosine in PyTorch's order]: each rate is computed with the operands
// in the order of PyTorch 1.13's get_lr (Python floats are doubles and
// math.cos is the C library's cos), so the rates agree bit for bit.
std::vector<double> CosineAnnealingLR::compute_lrs() const {
  const double pi = std::numbers::pi;
  const auto e = last_epoch();
  const auto t = static_cast<double>(t_max_);
  std::vector<double> lrs;
  for (std::size_t g = 0; g < base_lrs().size(); ++g) {
    const double lr = optimizer().lr(g);
    if (e == 0) {
      lrs.push_back(lr);
    } else if ((e - 1 - t_max_) % (2 * t_max_) == 0) {
      lrs.push_back(lr + (base_lrs()[g] - eta_min_) * (1 - std::cos(pi / t)) / 2);
    } else {
      const auto ed = static_cast<double>(e);
      lrs.push_back((1 + std::cos(pi * ed / t)) / (1 + std::cos(pi * (ed - 1) / t)) * (lr - eta_min_) + eta_min_);
    }
  }
  return lrs;
}

std::vector<std::pair<std::string, double>> CosineAnnealingLR::options() const {
  return {{"T_max", static_cast<double>(t_max_)}, {"eta_min", eta_min_}};
}

void CosineAnnealingLR::check_options(const std::vector<std::pair<std::string, double>>& options) const {
  LRScheduler::check_options(options);
  const double t_max = options[0].second;
  if (!(t_max >= 1 && t_max <= 9.0e15 && std::floor(t_max) == t_max)) {
    throw Error("CosineAnnealingLR::load_state_dict: T_max must be an integer >= 1, got " + std::to_string(t_max));
  }
}

void CosineAnnealingLR::load_options(const std::vector<std::pair<std::string, double>>& options) {
  t_max_ = static_cast<std::int64_t>(options[0].second);
  eta_min_ = options[1].second;
}

LambdaLR::LambdaLR(OptimizerBase& optimizer, const Lambda& lr_lambda) : LRScheduler(optimizer) {
  if (!lr_lambda) throw Error("LambdaLR: lr_lambda is an empty function");
  lambdas_.assign(base_lrs().size(), lr_lambda);
  step();
}

LambdaLR::LambdaLR(OptimizerBase& optimizer, std::vector<Lambda> lr_lambdas)
    : LRScheduler(optimizer), lambdas_(std::move(lr_lambdas)) {
  if (lambdas_.size() != base_lrs().size()) {
    throw Error("LambdaLR: " + std::to_string(lambdas_.size()) + " functions for " + std::to_string(base_lrs().size()) +
                " parameter groups; need one per group");
  }
  for (const Lambda& f : lambdas_) {
    if (!f) throw Error("LambdaLR: an lr_lambda is an empty function");
  }
  step();
}

std::vector<double> LambdaLR::compute_lrs() const {
  std::vector<double> lrs;
  for (std::size_t g = 0; g < base_lrs().size(); ++g) lrs.push_back(base_lrs()[g] * lambdas_[g](last_epoch()));
  return lrs;
}

}  // namespace nn::optim
