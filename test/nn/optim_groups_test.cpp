// AdamW, parameter groups and the learning-rate schedulers (StepLR,
// CosineAnnealingLR, LambdaLR) against PyTorch 1.13 step for step (the
// optim_groups_schedulers and schedulers_long cases of
// test/data/reference/torch_golden.json): in double the parameters and the
// rates agree bit for bit (0 ulp) where the update follows PyTorch's order of
// float operations; in float to the golden tolerance. Also AdamW's formula
// written out, the groups' state names and the argument checks.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "autograd/ops.h"
#include "golden.h"
#include "nn/nn.h"

namespace {

using autograd::TensorD;
using MatD = autograd::Matrix<double>;
using nn_test::golden_case;
using nn_test::golden_tol;
using nn_test::json;
using nn_test::mat;
using nn_test::near;

// The distance of two doubles in units in the last place (0 = identical).
std::int64_t groups_ulps_apart(double a, double b) {
  if (a == b) return 0;
  if (std::isnan(a) || std::isnan(b)) return INT64_MAX;
  auto key = [](double x) {
    const auto i = std::bit_cast<std::int64_t>(x);
    return i < 0 ? INT64_MIN - i : i;  // monotone over all doubles
  };
  const std::int64_t d = key(a) - key(b);
  return d < 0 ? -d : d;
}

std::int64_t groups_max_ulps(const MatD& a, const MatD& b) {
  std::int64_t worst = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) worst = std::max(worst, groups_ulps_apart(a.data()[i], b.data()[i]));
  return worst;
}

// Options of a golden run (its defaults, then a group's own entries over
// them), for each optimizer kind.
template <typename O>
O groups_options_from(const json& defaults, const json& own);

template <>
nn::optim::AdamWOptions groups_options_from(const json& defaults, const json& own) {
  nn::optim::AdamWOptions o;
  for (const json* j : {&defaults, &own}) {
    for (const auto& [k, v] : j->items()) {
      if (k == "lr")
        o.lr(v.get<double>());
      else if (k == "weight_decay")
        o.weight_decay(v.get<double>());
      else if (k == "amsgrad")
        o.amsgrad(v.get<bool>());
      else if (k == "betas")
        o.betas(v[0].get<double>(), v[1].get<double>());
      else
        ADD_FAILURE() << "unknown AdamW option " << k;
    }
  }
  return o;
}

template <>
nn::optim::AdamOptions groups_options_from(const json& defaults, const json& own) {
  nn::optim::AdamOptions o;
  for (const json* j : {&defaults, &own}) {
    for (const auto& [k, v] : j->items()) {
      if (k == "lr")
        o.lr(v.get<double>());
      else if (k == "weight_decay")
        o.weight_decay(v.get<double>());
      else
        ADD_FAILURE() << "unknown Adam option " << k;
    }
  }
  return o;
}

template <>
nn::optim::SGDOptions groups_options_from(const json& defaults, const json& own) {
  nn::optim::SGDOptions o(defaults.at("lr").get<double>());
  for (const json* j : {&defaults, &own}) {
    for (const auto& [k, v] : j->items()) {
      if (k == "lr")
        o.lr(v.get<double>());
      else if (k == "momentum")
        o.momentum(v.get<double>());
      else if (k == "nesterov")
        o.nesterov(v.get<bool>());
      else
        ADD_FAILURE() << "unknown SGD option " << k;
    }
  }
  return o;
}

template <>
nn::optim::RMSpropOptions groups_options_from(const json& defaults, const json& own) {
  nn::optim::RMSpropOptions o;
  for (const json* j : {&defaults, &own}) {
    for (const auto& [k, v] : j->items()) {
      if (k == "lr")
        o.lr(v.get<double>());
      else if (k == "momentum")
        o.momentum(v.get<double>());
      else if (k == "centered")
        o.centered(v.get<bool>());
      else
        ADD_FAILURE() << "unknown RMSprop option " << k;
    }
  }
  return o;
}

// The optimizer of a run over p and q: one group [p, q] or groups [p], [q].
template <typename T, typename Opt>
std::unique_ptr<nn::optim::Optimizer<T>> groups_make(const json& run, const autograd::BasicTensor<T>& p,
                                                     const autograd::BasicTensor<T>& q) {
  using Options = std::decay_t<decltype(std::declval<Opt>().options())>;
  const json& groups = run["groups"];
  const Options defaults = groups_options_from<Options>(run["defaults"], json::object());
  if (groups.size() == 1) {
    return std::make_unique<Opt>(std::vector<std::pair<std::string, autograd::BasicTensor<T>>>{{"p", p}, {"q", q}},
                                 groups_options_from<Options>(run["defaults"], groups[0]));
  }
  std::vector<nn::optim::ParamGroup<T, Options>> gs;
  gs.emplace_back(std::vector<std::pair<std::string, autograd::BasicTensor<T>>>{{"p", p}},
                  groups_options_from<Options>(run["defaults"], groups[0]));
  gs.emplace_back(std::vector<std::pair<std::string, autograd::BasicTensor<T>>>{{"q", q}},
                  groups_options_from<Options>(run["defaults"], groups[1]));
  return std::make_unique<Opt>(gs, defaults);
}

template <typename T>
std::unique_ptr<nn::optim::Optimizer<T>> groups_make_any(const json& run, const autograd::BasicTensor<T>& p,
                                                         const autograd::BasicTensor<T>& q) {
  const std::string kind = run["optimizer"].get<std::string>();
  if (kind == "adamw") return groups_make<T, nn::optim::BasicAdamW<T>>(run, p, q);
  if (kind == "adam") return groups_make<T, nn::optim::BasicAdam<T>>(run, p, q);
  if (kind == "sgd") return groups_make<T, nn::optim::BasicSGD<T>>(run, p, q);
  if (kind == "rmsprop") return groups_make<T, nn::optim::BasicRMSprop<T>>(run, p, q);
  ADD_FAILURE() << "unknown optimizer " << kind;
  return nullptr;
}

double groups_lambda(std::int64_t e) { return 1.0 / (1.0 + 0.5 * static_cast<double>(e)); }

std::unique_ptr<nn::optim::LRScheduler> groups_scheduler(const json& spec, nn::optim::OptimizerBase& opt) {
  const std::string kind = spec["kind"].get<std::string>();
  if (kind == "step") {
    return std::make_unique<nn::optim::StepLR>(opt, spec["step_size"].get<std::int64_t>(), spec["gamma"].get<double>());
  }
  if (kind == "cosine") {
    return std::make_unique<nn::optim::CosineAnnealingLR>(opt, spec["T_max"].get<std::int64_t>(),
                                                          spec["eta_min"].get<double>());
  }
  EXPECT_EQ(kind, "lambda");
  EXPECT_EQ(spec["lambda"].get<std::string>(), "1 / (1 + 0.5 e)");
  return std::make_unique<nn::optim::LambdaLR>(opt, groups_lambda);
}

template <typename T>
class OptimGroupsGolden : public ::testing::Test {};
using OptimGroupsPrecisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(OptimGroupsGolden, OptimGroupsPrecisions);

TYPED_TEST(OptimGroupsGolden, ParametersAndRatesStepForStep) {
  using T = TypeParam;
  using Tensor = autograd::BasicTensor<T>;
  constexpr bool exact = sizeof(T) == sizeof(double);
  const json& c = golden_case("optim_groups_schedulers");
  ASSERT_EQ(c["objective"].get<std::string>(), "sum(A*p*p) + sum(C*p) + sum(B*q*q) + sum(D*q)");
  const Tensor A = Tensor::constant(mat<T>(c["A"])), C = Tensor::constant(mat<T>(c["C"]));
  const Tensor B = Tensor::constant(mat<T>(c["B"])), D = Tensor::constant(mat<T>(c["D"]));
  const auto steps = c["steps"].get<std::size_t>();
  ASSERT_EQ(c["runs"].size(), 6u);
  for (const auto& [name, run] : c["runs"].items()) {
    SCOPED_TRACE(name);
    Tensor p = Tensor::leaf(mat<T>(c["p0"]), true), q = Tensor::leaf(mat<T>(c["q0"]), true);
    auto opt = groups_make_any<T>(run, p, q);
    ASSERT_NE(opt, nullptr);
    EXPECT_EQ(opt->num_param_groups(), run["groups"].size());
    std::unique_ptr<nn::optim::LRScheduler> sched;
    if (run.contains("scheduler")) sched = groups_scheduler(run["scheduler"], *opt);
    std::int64_t worst = 0;
    for (std::size_t k = 0; k < steps; ++k) {
      SCOPED_TRACE("step " + std::to_string(k + 1));
      // The objective's gradient, 2 A p + C, summed in the order PyTorch's
      // autograd accumulates it, (A p + C) + A p (measured: 2 (A p) + C
      // differs in the last bit in about 1 entry in 10), so that the test
      // compares the optimizers and nothing else.
      opt->zero_grad();
      p.mutable_grad().array() =
          (A.value().array() * p.value().array() + C.value().array()) + A.value().array() * p.value().array();
      q.mutable_grad().array() =
          (B.value().array() * q.value().array() + D.value().array()) + B.value().array() * q.value().array();
      opt->step();
      if (sched) sched->step();
      const MatD ep = mat<double>(run["p_after_each_step"][k]), eq = mat<double>(run["q_after_each_step"][k]);
      const std::vector<double> lrs = run["lrs_after_each_step"][k].template get<std::vector<double>>();
      ASSERT_EQ(lrs.size(), opt->num_param_groups());
      for (std::size_t g = 0; g < lrs.size(); ++g) EXPECT_EQ(opt->lr(g), lrs[g]) << "group " << g;
      if constexpr (exact) {
        worst = std::max({worst, groups_max_ulps(p.value(), ep), groups_max_ulps(q.value(), eq)});
      } else {
        EXPECT_TRUE(near(p.value(), ep, golden_tol<T>()));
        EXPECT_TRUE(near(q.value(), eq, golden_tol<T>()));
      }
    }
    if constexpr (exact) {
      // AdamW follows PyTorch's float operations one by one (Note [AdamW's
      // order]): bit for bit. Adam, SGD and RMSprop keep the arithmetic of
      // msp 0.2 (PyTorch's fused multiply-adds would change the trained
      // agents' checkpoints): a few ulps after 12 steps, docs/nn.md
      // "Exactness".
      if (run["optimizer"].template get<std::string>() == "adamw") {
        EXPECT_EQ(worst, 0) << "largest distance from PyTorch in ulps";
      } else {
        EXPECT_LE(worst, 128) << "largest distance from PyTorch in ulps";
      }
      std::printf("  %s: largest distance from PyTorch %lld ulp\n", name.c_str(), static_cast<long long>(worst));
    }
  }
}

TEST(SchedulerGolden, RatesOverThirtyEpochs) {
  const json& c = golden_case("schedulers_long");
  const std::vector<double> base = c["base_lrs"].get<std::vector<double>>();
  ASSERT_EQ(c["runs"].size(), 3u);
  for (const auto& [name, run] : c["runs"].items()) {
    SCOPED_TRACE(name);
    TensorD a = TensorD::leaf(MatD::Zero(1, 1), true), b = TensorD::leaf(MatD::Zero(1, 1), true);
    std::vector<nn::optim::ParamGroup<double, nn::optim::SGDOptions>> gs;
    gs.emplace_back(std::vector<TensorD>{a}, nn::optim::SGDOptions(base[0]));
    gs.emplace_back(std::vector<TensorD>{b}, nn::optim::SGDOptions(base[1]));
    nn::optim::SGDD opt(gs, nn::optim::SGDOptions(1.0));
    auto sched = groups_scheduler(run, opt);
    EXPECT_EQ(sched->get_last_lr(), run["lr_at_construction"].get<std::vector<double>>());
    EXPECT_EQ(sched->base_lrs(), base);
    const json& lrs = run["lrs"];
    for (std::size_t k = 0; k < lrs.size(); ++k) {
      sched->step();
      EXPECT_EQ(sched->last_epoch(), static_cast<std::int64_t>(k + 1));
      EXPECT_EQ(sched->get_last_lr(), lrs[k].get<std::vector<double>>()) << "epoch " << k + 1;
      EXPECT_EQ(opt.lr(0), lrs[k][0].get<double>());
      EXPECT_EQ(opt.lr(1), lrs[k][1].get<double>());
    }
  }
}

TEST(AdamW, DecoupledDecayFormulaAndDefaults) {
  EXPECT_EQ(nn::optim::AdamWOptions().weight_decay(), 1e-2);
  EXPECT_EQ(nn::optim::AdamWOptions().lr(), 1e-3);
  const MatD p0{{0.5, -1.5}}, g{{0.25, 2.0}};
  TensorD p = TensorD::leaf(p0, true);
  nn::optim::AdamWD opt({{"p", p}}, nn::optim::AdamWOptions().lr(0.1).weight_decay(0.2));
  MatD m = MatD::Zero(1, 2), v = MatD::Zero(1, 2), want = p0;
  for (int t = 1; t <= 3; ++t) {
    p.mutable_grad() = g;
    opt.step();
    want *= 1.0 - 0.1 * 0.2;
    m = 0.9 * m + 0.1 * g;
    v = (0.999 * v.array() + 0.001 * g.array().square()).matrix();
    const double bc1 = 1.0 - std::pow(0.9, t), bc2 = 1.0 - std::pow(0.999, t);
    want.array() -= (0.1 / bc1) * m.array() / (v.array().sqrt() / std::sqrt(bc2) + 1e-8);
    EXPECT_TRUE(near(p.value(), want, 1e-15)) << "step " << t;
  }
  // A parameter with a zero gradient still decays (unlike Adam's L2 decay,
  // which only adds to the gradient): the decay is the update's own term.
  TensorD z = TensorD::leaf(MatD{{2.0}}, true);
  nn::optim::AdamWD zero_grad({{"z", z}}, nn::optim::AdamWOptions().lr(0.5).weight_decay(0.1));
  z.mutable_grad() = MatD::Zero(1, 1);
  zero_grad.step();
  EXPECT_EQ(z.value()(0, 0), 2.0 * (1.0 - 0.05));
}

TEST(ParamGroups, OwnOptionsStateNamesAndChecks) {
  TensorD a = TensorD::leaf(MatD::Ones(1, 2), true), b = TensorD::leaf(MatD::Ones(2, 1), true);
  using Group = nn::optim::ParamGroup<double, nn::optim::SGDOptions>;
  std::vector<Group> gs;
  gs.emplace_back(std::vector<TensorD>{a});
  gs.emplace_back(std::vector<TensorD>{b}, nn::optim::SGDOptions(0.5).momentum(0.9));
  nn::optim::SGDD opt(gs, nn::optim::SGDOptions(0.1));
  EXPECT_EQ(opt.num_param_groups(), 2u);
  EXPECT_EQ(opt.lr(0), 0.1);
  EXPECT_EQ(opt.lr(1), 0.5);
  EXPECT_EQ(opt.lr(), 0.1);
  EXPECT_EQ(opt.options(1).momentum(), 0.9);
  EXPECT_EQ(opt.group_params(1).at(0).first, "1");  // named by position over all groups
  a.mutable_grad() = MatD::Ones(1, 2);
  b.mutable_grad() = MatD::Ones(2, 1);
  opt.step();
  EXPECT_EQ(a.value(), MatD::Constant(1, 2, 0.9));
  EXPECT_EQ(b.value(), MatD::Constant(2, 1, 0.5));
  // Each parameter has the slots of its own group: only "1" has a momentum buffer.
  std::set<std::string> names;
  for (const auto& [n, m] : opt.state()) names.insert(n);
  EXPECT_EQ(names, (std::set<std::string>{"0.step", "1.step", "1.momentum_buffer"}));
  // The state round-trips through a fresh optimizer with the same groups.
  nn::optim::SGDD again(gs, nn::optim::SGDOptions(0.1));
  again.load_state(opt.state());
  EXPECT_EQ(again.state(), opt.state());

  opt.set_lr(1, 0.25);
  EXPECT_EQ(opt.lr(1), 0.25);
  EXPECT_EQ(opt.lr(0), 0.1);
  opt.set_lr(0.3);  // every group
  EXPECT_EQ(opt.lr(1), 0.3);
  EXPECT_THROW(opt.set_lr(2, 0.1), nn::Error);
  EXPECT_THROW(opt.set_lr(0, -0.1), nn::Error);
  EXPECT_THROW(static_cast<void>(opt.lr(2)), nn::Error);
  EXPECT_THROW(nn::optim::SGDD(std::vector<Group>{}, nn::optim::SGDOptions(0.1)), nn::Error);
  EXPECT_THROW(nn::optim::SGDD(std::vector<Group>{Group(std::vector<TensorD>{})}, nn::optim::SGDOptions(0.1)),
               nn::Error);
  // The same tensor in two groups would be updated twice.
  EXPECT_THROW(nn::optim::SGDD(std::vector<Group>{Group(std::vector<TensorD>{a}), Group(std::vector<TensorD>{a})},
                               nn::optim::SGDOptions(0.1)),
               nn::Error);
  // A group's invalid options are refused.
  EXPECT_THROW(nn::optim::AdamWD(std::vector<nn::optim::ParamGroup<double, nn::optim::AdamWOptions>>{
                   {std::vector<TensorD>{a}, nn::optim::AdamWOptions().betas(1.0, 0.9)}}),
               nn::Error);
}

TEST(ParamGroups, CheckpointKeepsEveryGroupsRate) {
  TensorD a = TensorD::leaf(MatD::Ones(1, 2), true), b = TensorD::leaf(MatD::Ones(2, 1), true);
  using Group = nn::optim::ParamGroup<double, nn::optim::AdamWOptions>;
  auto make = [&] {
    return nn::optim::AdamWD(
        std::vector<Group>{Group({{"a", a}}), Group({{"b", b}}, nn::optim::AdamWOptions().lr(0.5))},
        nn::optim::AdamWOptions().lr(0.1));
  };
  nn::optim::AdamWD opt = make();
  a.mutable_grad() = MatD::Ones(1, 2);
  b.mutable_grad() = MatD::Ones(2, 1);
  opt.step();
  nn::optim::StepLR sched(opt, 1, 0.5);
  sched.step();  // 0.05 and 0.25
  const std::string path = ::testing::TempDir() + "/msp_groups_ckpt.safetensors";
  nn::Checkpoint ck;
  ck.add_optimizer("opt", opt);
  ck.save(path);
  nn::optim::AdamWD back = make();
  nn::Checkpoint::load(path).restore_optimizer("opt", back);
  EXPECT_EQ(back.lr(0), 0.05);
  EXPECT_EQ(back.lr(1), 0.25);
  EXPECT_EQ(back.state(), opt.state());
  // Another number of groups is refused, and nothing changes.
  nn::optim::AdamWD one(std::vector<std::pair<std::string, TensorD>>{{"a", a}, {"b", b}},
                        nn::optim::AdamWOptions().lr(0.3));
  EXPECT_THROW(nn::Checkpoint::load(path).restore_optimizer("opt", one), nn::CheckpointError);
  EXPECT_EQ(one.lr(), 0.3);
  // A one-group optimizer's file has no lrs entry (the files of before).
  nn::Checkpoint single;
  single.add_optimizer("opt", one);
  single.save(path);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(bytes.find("\"lr.opt\""), std::string::npos);
  EXPECT_EQ(bytes.find("\"lrs.opt\""), std::string::npos);
  std::remove(path.c_str());
}

TEST(Schedulers, ArgumentChecksAndHandChangedRates) {
  TensorD a = TensorD::leaf(MatD::Ones(1, 1), true);
  nn::optim::SGDD opt(std::vector<TensorD>{a}, nn::optim::SGDOptions(1.0));
  EXPECT_THROW(nn::optim::StepLR(opt, 0), nn::Error);
  EXPECT_THROW(nn::optim::CosineAnnealingLR(opt, 0), nn::Error);
  EXPECT_THROW(nn::optim::LambdaLR(opt, nn::optim::LambdaLR::Lambda()), nn::Error);
  EXPECT_THROW(nn::optim::LambdaLR(opt, std::vector<nn::optim::LambdaLR::Lambda>{groups_lambda, groups_lambda}),
               nn::Error);
  // A negative rate from the function is refused by the optimizer.
  EXPECT_THROW(nn::optim::LambdaLR(opt, [](std::int64_t) { return -1.0; }), nn::Error);
  // StepLR's recursive form: a rate set by hand is what the next decay scales.
  nn::optim::SGDD opt2(std::vector<TensorD>{a}, nn::optim::SGDOptions(1.0));
  nn::optim::StepLR step(opt2, 2, 0.5);
  step.step();
  opt2.set_lr(0.8);
  step.step();  // epoch 2: 0.8 * 0.5
  EXPECT_EQ(opt2.lr(), 0.4);
}

}  // namespace
