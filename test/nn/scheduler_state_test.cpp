// The learning-rate schedulers' state (nn/optim/scheduler.h, PyTorch's
// scheduler.state_dict()): saved mid-schedule and loaded into a fresh
// scheduler, directly and through a Checkpoint, the next rates are those of
// the run that was never interrupted, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "nn/nn.h"

namespace {

using MatD = autograd::Matrix<double>;
using TensorD = autograd::TensorD;
using Group = nn::optim::ParamGroup<double, nn::optim::AdamWOptions>;
using MakeScheduler = std::function<std::unique_ptr<nn::optim::LRScheduler>(nn::optim::OptimizerBase&)>;

// A two-group AdamW (rates 0.1 and 0.5) over fresh parameters.
struct SchedulerStateRun {
  TensorD a = TensorD::leaf(MatD::Ones(1, 2), true);
  TensorD b = TensorD::leaf(MatD::Ones(2, 1), true);
  nn::optim::AdamWD opt{std::vector<Group>{Group({{"a", a}}), Group({{"b", b}}, nn::optim::AdamWOptions().lr(0.5))},
                        nn::optim::AdamWOptions().lr(0.1)};
  std::unique_ptr<nn::optim::LRScheduler> sched;

  explicit SchedulerStateRun(const MakeScheduler& make) : sched(make(opt)) {}
  // One epoch: a gradient, the optimizer's step, the scheduler's; the rates set.
  std::vector<double> epoch() {
    a.mutable_grad() = MatD::Constant(1, 2, 0.25);
    b.mutable_grad() = MatD::Constant(2, 1, -0.5);
    opt.step();
    sched->step();
    return {opt.lr(0), opt.lr(1)};
  }
};

struct SchedulerCase {
  const char* name;
  MakeScheduler make;        // the run's scheduler
  MakeScheduler make_other;  // the fresh one loaded into: same kind, other options
};

std::vector<SchedulerCase> scheduler_cases() {
  using nn::optim::OptimizerBase;
  auto lambda = [](std::int64_t e) { return 1.0 / (1.0 + 0.3 * static_cast<double>(e)); };
  return {
      {"StepLR", [](OptimizerBase& o) { return std::make_unique<nn::optim::StepLR>(o, 3, 0.5); },
       [](OptimizerBase& o) { return std::make_unique<nn::optim::StepLR>(o, 100, 0.9); }},
      {"CosineAnnealingLR",
       [](OptimizerBase& o) { return std::make_unique<nn::optim::CosineAnnealingLR>(o, 10, 0.001); },
       [](OptimizerBase& o) { return std::make_unique<nn::optim::CosineAnnealingLR>(o, 4, 0.0); }},
      {"LambdaLR", [lambda](OptimizerBase& o) { return std::make_unique<nn::optim::LambdaLR>(o, lambda); },
       [lambda](OptimizerBase& o) { return std::make_unique<nn::optim::LambdaLR>(o, lambda); }},
  };
}

constexpr int kSaveAt = 7;   // epochs before the interruption
constexpr int kEpochs = 30;  // past T_max = 10, where the cosine rises again

// The uninterrupted run's rates, epochs kSaveAt+1 .. kEpochs.
std::vector<std::vector<double>> uninterrupted_rates(const SchedulerCase& c) {
  SchedulerStateRun run(c.make);
  std::vector<std::vector<double>> out;
  for (int e = 1; e <= kEpochs; ++e) {
    const std::vector<double> lrs = run.epoch();
    if (e > kSaveAt) out.push_back(lrs);
  }
  return out;
}

TEST(SchedulerState, LoadedIntoAFreshSchedulerTheNextRatesEqualTheUninterruptedOnes) {
  for (const SchedulerCase& c : scheduler_cases()) {
    const std::vector<std::vector<double>> want = uninterrupted_rates(c);
    SchedulerStateRun first(c.make);
    for (int e = 1; e <= kSaveAt; ++e) first.epoch();
    const nn::optim::SchedulerState saved = first.sched->state_dict();
    EXPECT_EQ(saved.last_epoch, kSaveAt) << c.name;
    EXPECT_EQ(saved.base_lrs, (std::vector<double>{0.1, 0.5})) << c.name;
    EXPECT_EQ(saved.last_lr, first.sched->get_last_lr()) << c.name;

    // A fresh run: the optimizer's state and rates restored, then the scheduler's.
    SchedulerStateRun resumed(c.make_other);
    resumed.opt.load_state(first.opt.state());
    for (std::size_t g = 0; g < 2; ++g) resumed.opt.set_lr(g, first.opt.lr(g));
    resumed.sched->load_state_dict(saved);
    EXPECT_EQ(resumed.sched->state_dict(), saved) << c.name;
    for (int e = kSaveAt + 1; e <= kEpochs; ++e) {
      EXPECT_EQ(resumed.epoch(), want[static_cast<std::size_t>(e - kSaveAt - 1)]) << c.name << " epoch " << e;
    }
  }
}

TEST(SchedulerState, ThroughACheckpointFile) {
  for (const SchedulerCase& c : scheduler_cases()) {
    const std::vector<std::vector<double>> want = uninterrupted_rates(c);
    SchedulerStateRun first(c.make);
    for (int e = 1; e <= kSaveAt; ++e) first.epoch();
    const std::string path = ::testing::TempDir() + "/msp_scheduler_state.safetensors";
    nn::Checkpoint ck;
    ck.add_optimizer("opt", first.opt);
    ck.add_scheduler("opt", *first.sched);
    EXPECT_THROW(ck.add_scheduler("opt", *first.sched), nn::CheckpointError);
    ck.save(path);

    SchedulerStateRun resumed(c.make_other);
    const nn::Checkpoint back = nn::Checkpoint::load(path);
    ASSERT_TRUE(back.has_scheduler("opt")) << c.name;
    back.restore_optimizer("opt", resumed.opt);
    back.restore_scheduler("opt", *resumed.sched);
    EXPECT_EQ(resumed.sched->state_dict(), first.sched->state_dict()) << c.name;
    for (int e = kSaveAt + 1; e <= kEpochs; ++e) {
      EXPECT_EQ(resumed.epoch(), want[static_cast<std::size_t>(e - kSaveAt - 1)]) << c.name << " epoch " << e;
    }
    std::remove(path.c_str());
  }
}

// Without the scheduler's state, the fresh scheduler starts its schedule
// over: what the state is for.
TEST(SchedulerState, WithoutItTheScheduleStartsOver) {
  const SchedulerCase c = scheduler_cases()[0];
  const std::vector<std::vector<double>> want = uninterrupted_rates(c);
  SchedulerStateRun first(c.make);
  for (int e = 1; e <= kSaveAt; ++e) first.epoch();
  SchedulerStateRun resumed(c.make);
  resumed.opt.load_state(first.opt.state());
  for (std::size_t g = 0; g < 2; ++g) resumed.opt.set_lr(g, first.opt.lr(g));
  std::vector<std::vector<double>> got;
  for (int e = kSaveAt + 1; e <= kEpochs; ++e) got.push_back(resumed.epoch());
  EXPECT_NE(got, want);
}

TEST(SchedulerState, MismatchesAreRefusedAndChangeNothing) {
  SchedulerStateRun step_run(scheduler_cases()[0].make);
  for (int e = 0; e < 4; ++e) step_run.epoch();
  const nn::optim::SchedulerState step_state = step_run.sched->state_dict();
  ASSERT_EQ(step_state.options.size(), 2u);
  EXPECT_EQ(step_state.options[0].first, "step_size");
  EXPECT_EQ(step_state.options[1].first, "gamma");

  SchedulerStateRun cosine(scheduler_cases()[1].make);
  const nn::optim::SchedulerState before = cosine.sched->state_dict();
  EXPECT_THROW(cosine.sched->load_state_dict(step_state), nn::Error);  // another kind
  nn::optim::SchedulerState bad = before;
  bad.base_lrs.pop_back();
  EXPECT_THROW(cosine.sched->load_state_dict(bad), nn::Error);  // another number of groups
  bad = before;
  bad.last_epoch = -1;
  EXPECT_THROW(cosine.sched->load_state_dict(bad), nn::Error);
  bad = before;
  bad.last_lr[1] = NAN;
  EXPECT_THROW(cosine.sched->load_state_dict(bad), nn::Error);
  bad = before;
  bad.options[0].second = 2.5;  // T_max not an integer
  EXPECT_THROW(cosine.sched->load_state_dict(bad), nn::Error);
  EXPECT_EQ(cosine.sched->state_dict(), before);

  // Through a checkpoint: the error names the file and the scheduler.
  nn::Checkpoint ck;
  ck.add_scheduler("s", *step_run.sched);
  const std::vector<unsigned char> bytes = ck.to_bytes();
  const nn::Checkpoint back = nn::Checkpoint::from_bytes(bytes, "ck.safetensors");
  try {
    back.restore_scheduler("s", *cosine.sched);
    ADD_FAILURE() << "a StepLR state loaded into a CosineAnnealingLR";
  } catch (const nn::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("ck.safetensors"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("scheduler"), std::string::npos) << e.what();
  }
  EXPECT_THROW(back.restore_scheduler("t", *cosine.sched), nn::CheckpointError);
  EXPECT_EQ(cosine.sched->state_dict(), before);
}

}  // namespace
