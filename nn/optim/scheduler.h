#pragma once
/// nn::optim learning-rate schedulers: torch.optim.lr_scheduler's StepLR,
/// CosineAnnealingLR and LambdaLR of PyTorch 1.13, step for step, over every
/// parameter group of a float or double optimizer.
///
/// As in PyTorch, constructing a scheduler takes its first step (epoch 0)
/// and `step()` is called after each `optimizer.step()`:
///
///     nn::optim::AdamW opt(model.named_parameters(), AdamWOptions().lr(1e-2));
///     nn::optim::StepLR sched(opt, /*step_size=*/30, /*gamma=*/0.1);
///     for (epoch ...) { ...; opt.step(); sched.step(); }
///
/// A resumed run continues the schedule: save `sched.state_dict()` beside the
/// optimizer (Checkpoint::add_scheduler), then load it into a scheduler made
/// afresh over the restored optimizer (Checkpoint::restore_scheduler, or
/// `load_state_dict`).

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "nn/optim/optimizer.h"

namespace nn::optim {

/// A scheduler's state, as PyTorch's `scheduler.state_dict()` holds it:
/// the epoch, the base rates, the rates the last step set, and the
/// scheduler's own options by PyTorch's names (StepLR: step_size, gamma;
/// CosineAnnealingLR: T_max, eta_min; LambdaLR: none, its functions are
/// code and stay those it was made with, as PyTorch keeps plain functions out
/// of its state_dict).
struct SchedulerState {
  std::int64_t last_epoch = -1;
  std::vector<double> base_lrs;
  std::vector<double> last_lr;
  std::vector<std::pair<std::string, double>> options;
  bool operator==(const SchedulerState&) const = default;
};

/// The base of the schedulers (torch.optim.lr_scheduler._LRScheduler). It
/// records every group's learning rate at construction as the base rates
/// (PyTorch's initial_lr) and, on each step, sets the rates a subclass
/// computes for the new epoch. The optimizer must outlive the scheduler.
class LRScheduler {
 public:
  explicit LRScheduler(OptimizerBase& optimizer);
  virtual ~LRScheduler() = default;
  LRScheduler(const LRScheduler&) = delete;
  LRScheduler& operator=(const LRScheduler&) = delete;

  /// Advances one epoch and sets every group's learning rate; nn::Error if
  /// a rate comes out negative (from a LambdaLR's function).
  void step();
  /// The epoch of the last step: 0 after construction.
  std::int64_t last_epoch() const { return last_epoch_; }
  /// The groups' learning rates when the scheduler was made.
  const std::vector<double>& base_lrs() const { return base_lrs_; }
  /// The rates the last step set (PyTorch's get_last_lr()).
  const std::vector<double>& get_last_lr() const { return last_lrs_; }

  /// The scheduler's state (PyTorch's state_dict()); the optimizer's rates
  /// are the optimizer's own state (Checkpoint saves them with it).
  SchedulerState state_dict() const;
  /// Restores `state_dict()` output, options included (as PyTorch's
  /// load_state_dict), so that the next `step()` continues the saved
  /// schedule. As in PyTorch it leaves the optimizer alone: the recursive
  /// forms read the optimizer's rates, so restore those too (the optimizer
  /// saved at the same epoch). nn::Error naming what is wrong, the scheduler
  /// unchanged, when the rates are not one per group, the epoch is below 0,
  /// or the options are not this scheduler's (another kind) or out of range.
  void load_state_dict(const SchedulerState& state);

 protected:
  /// The groups' rates for epoch last_epoch() (already advanced). The
  /// recursive forms of PyTorch (StepLR, CosineAnnealingLR) read the rates
  /// now in the optimizer, so a rate changed by hand carries on.
  virtual std::vector<double> compute_lrs() const = 0;
  /// The scheduler's own options by PyTorch's names (none by default).
  virtual std::vector<std::pair<std::string, double>> options() const { return {}; }
  /// Checks options named as `options()` returns them; nn::Error naming the
  /// bad one. `load_options` sets them after every check has passed.
  virtual void check_options(const std::vector<std::pair<std::string, double>>& options) const;
  virtual void load_options(const std::vector<std::pair<std::string, double>>& /*options*/) {}
  const OptimizerBase& optimizer() const { return optimizer_; }

 private:
  OptimizerBase& optimizer_;
  std::int64_t last_epoch_ = -1;
  std::vector<double> base_lrs_;
  std::vector<double> last_lrs_;
};

/// lr_{e} = gamma lr_{e-1} when e is a positive multiple of step_size, else
/// lr_{e-1} (torch.optim.lr_scheduler.StepLR): base_lr gamma^floor(e / step_size).
/// nn::Error unless step_size >= 1.
class StepLR : public LRScheduler {
 public:
  StepLR(OptimizerBase& optimizer, std::int64_t step_size, double gamma = 0.1);

 protected:
  std::vector<double> compute_lrs() const override;
  std::vector<std::pair<std::string, double>> options() const override;
  void check_options(const std::vector<std::pair<std::string, double>>& options) const override;
  void load_options(const std::vector<std::pair<std::string, double>>& options) override;

 private:
  std::int64_t step_size_;
  double gamma_;
};

/// Cosine annealing (torch.optim.lr_scheduler.CosineAnnealingLR), in
/// PyTorch's recursive form, with e the epoch and T = T_max:
///   e = 0:                        lr_0 (the base rate)
///   (e - 1 - T) mod 2T = 0:       lr_{e-1} + (base - eta_min)(1 - cos(pi / T)) / 2
///   otherwise:                    eta_min + (lr_{e-1} - eta_min)
///                                  (1 + cos(pi e / T)) / (1 + cos(pi (e - 1) / T))
/// which is eta_min + (base - eta_min)(1 + cos(pi e / T)) / 2 for e <= T and
/// rises again after T (PyTorch's behaviour, not a restart). nn::Error unless
/// T_max >= 1.
class CosineAnnealingLR : public LRScheduler {
 public:
  CosineAnnealingLR(OptimizerBase& optimizer, std::int64_t t_max, double eta_min = 0.0);

 protected:
  std::vector<double> compute_lrs() const override;
  std::vector<std::pair<std::string, double>> options() const override;
  void check_options(const std::vector<std::pair<std::string, double>>& options) const override;
  void load_options(const std::vector<std::pair<std::string, double>>& options) override;

 private:
  std::int64_t t_max_;
  double eta_min_;
};

/// lr_e = base_lr lambda(e) (torch.optim.lr_scheduler.LambdaLR), one
/// function for every group or one per group.
class LambdaLR : public LRScheduler {
 public:
  using Lambda = std::function<double(std::int64_t epoch)>;
  /// One function for every group; nn::Error for an empty function.
  LambdaLR(OptimizerBase& optimizer, const Lambda& lr_lambda);
  /// One function per group; nn::Error for a count other than the groups'.
  LambdaLR(OptimizerBase& optimizer, std::vector<Lambda> lr_lambdas);

 protected:
  std::vector<double> compute_lrs() const override;

 private:
  std::vector<Lambda> lambdas_;
};

}  // namespace nn::optim
