// The trainer stops at the update that produced a non-finite value and names
// the agent, the update and the quantity (Trainer::run, docs/reliability.md).
#include <gtest/gtest.h>

#include <string>

#include "selfplay/trainer.h"

namespace {

selfplay::Config tiny(const std::string& optimizer, const std::string& lr) {
  selfplay::Config c;
  c.set("env", "acrobot");
  c.set("setting", "no-selfplay");
  c.set("target_episodes", "40");
  c.set("target_max_steps", "20");
  c.set("batch_size", "4");
  c.set("network.features", "8");
  c.set("bob.optim.kind", optimizer);
  c.set("bob.optim.lr", lr);
  return c;
}

std::string stop_message(const selfplay::Config& c) {
  selfplay::Trainer trainer(c);
  selfplay::Observer none;
  try {
    trainer.run(none);
  } catch (const selfplay::NonFiniteError& e) {
    return e.what();
  }
  return "(the run finished)";
}

TEST(NonFinite, AParameterOverflowStopsAtThatUpdate) {
  // RMSprop's first step is lr / sqrt(1 - alpha) = 10 lr per weight: 1e38
  // becomes inf in float at Bob's first update.
  const std::string m = stop_message(tiny("rmsprop", "1e38"));
  EXPECT_NE(m.find("bob update 1: parameter "), std::string::npos) << m;
  EXPECT_NE(m.find("is not finite"), std::string::npos) << m;
}

TEST(NonFinite, ALossOverflowStopsAtThatUpdate) {
  // Adam's first step moves each weight by lr: finite 1e30 weights, whose
  // products overflow the next forward pass, so update 2's loss is not finite.
  const std::string m = stop_message(tiny("adam", "1e30"));
  EXPECT_NE(m.find("bob update 2: the loss is not finite"), std::string::npos) << m;
}

TEST(NonFinite, AGradientOverflowUnderAFiniteLossStopsAtThatUpdate) {
  // Hidden units of 1e38 (zero first-layer weights, bias 1e38) under zero
  // heads: logits and value are 0, so the loss is finite, but the heads'
  // weight gradients (advantage x hidden unit) overflow float. Only the
  // gradient-norm check can catch this; it must do so before the step.
  selfplay::Trainer trainer(tiny("adam", "1e-3"));
  for (auto& [name, p] : trainer.bob().named_parameters()) {
    p.value().setConstant(name == "features.bias" ? 1e38F : 0.0F);
  }
  selfplay::Observer none;
  std::string m = "(the run finished)";
  try {
    trainer.run(none);
  } catch (const selfplay::NonFiniteError& e) {
    m = e.what();
  }
  EXPECT_NE(m.find("bob update 1: the gradient norm is not finite"), std::string::npos) << m;
}

TEST(NonFinite, ANormalLearningRateFinishes) { EXPECT_EQ(stop_message(tiny("adam", "1e-3")), "(the run finished)"); }

}  // namespace
