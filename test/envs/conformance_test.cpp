// The generic conformance check over every registered environment, and proof
// that the check catches each kind of broken environment.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <string>

#include "envs/acrobot.h"
#include "envs/conformance.h"
#include "envs/registry.h"

namespace {

// Every name in the registry, so environments registered later (MazeBase
// LightKey) are covered without editing this file. names() is safe to call
// during static initialisation (the registry is a function-local static).
class RegisteredEnv : public ::testing::TestWithParam<std::string> {};

TEST_P(RegisteredEnv, PassesTheConformanceCheck) {
  const envs::ConformanceReport report = envs::check_conformance(GetParam());
  EXPECT_TRUE(report.ok()) << report.summary();
  EXPECT_EQ(report.env, GetParam());
  EXPECT_GE(report.episodes, 8);
  EXPECT_GT(report.steps, 100);
}

TEST_P(RegisteredEnv, PassesWithAShortStepCapAndAnotherSeed) {
  // A cap of 7 makes every episode end by truncation, exercising that path.
  const envs::ConformanceReport report = envs::check_conformance(GetParam(), envs::EnvOptions{{"max_steps", "7"}},
                                                                 envs::ConformanceOptions().seed(99).episodes(4));
  EXPECT_TRUE(report.ok()) << report.summary();
}

INSTANTIATE_TEST_SUITE_P(AllRegistered, RegisteredEnv, ::testing::ValuesIn(envs::names()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           for (char& c : n) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return n;
                         });

TEST(Conformance, CoversTheClassicControlEnvironments) {
  const auto names = envs::names();
  for (const char* n : {"acrobot", "cartpole", "mountaincar"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
}

TEST(Conformance, UnknownNameOrBadOptionsThrowToTheCaller) {
  EXPECT_THROW(envs::check_conformance("no-such-env"), envs::Error);
  EXPECT_THROW(envs::check_conformance("acrobot", envs::EnvOptions{{"bogus", "1"}}), envs::InvalidOption);
}

// ---------------------------------------------------------------------------
// Broken environments: an Acrobot with one defect each. The check must flag
// every one of them.

enum class Fault {
  None,
  AcceptsInvalidActions,
  RestoreIsANoOp,
  ResetIgnoresTheSeed,
  DoneDisagreesWithStep,
  ObservationOutOfRange,
  EntryOutOfItsBounds,
  PerEntryBoundsOfTheWrongSize,
  PerEntryBoundsOutsideTheScalarOnes,
  EmptyRender,
  WrongName,
  SilentInvalidActionMessage,
  TruncatesLate,
};

int g_reset_counter = 0;

class FaultyAcrobot final : public envs::Env {
 public:
  explicit FaultyAcrobot(Fault fault) : fault_(fault), inner_(envs::EnvOptions{{"max_steps", "50"}}) {
    info_ = inner_.info();
    if (fault_ == Fault::ObservationOutOfRange) {
      info_.obs_high = 0.5;  // the scalar bound alone
      info_.obs_low_per_dim.clear();
      info_.obs_high_per_dim.clear();
    }
    // cos(theta1) starts near 1: outside [-1, 0.5] on the first observation.
    if (fault_ == Fault::EntryOutOfItsBounds) info_.obs_high_per_dim[0] = 0.5;
    if (fault_ == Fault::PerEntryBoundsOfTheWrongSize) info_.obs_low_per_dim.pop_back();
    if (fault_ == Fault::PerEntryBoundsOutsideTheScalarOnes) info_.obs_high_per_dim[5] = 2 * info_.obs_high;
    if (fault_ == Fault::WrongName) info_.name = "acrobat";
    if (fault_ == Fault::TruncatesLate) info_.max_steps = 40;
  }
  const envs::EnvInfo& info() const override { return info_; }
  void reset(envs::Rng& rng) override {
    if (fault_ == Fault::ResetIgnoresTheSeed) {
      envs::Rng own(static_cast<std::uint64_t>(++g_reset_counter));
      inner_.reset(own);
    } else {
      inner_.reset(rng);
    }
  }
  envs::StepResult step(int action) override {
    if (fault_ == Fault::AcceptsInvalidActions) action = action < 0 ? 0 : (action > 2 ? 2 : action);
    if (fault_ == Fault::SilentInvalidActionMessage && (action < 0 || action > 2)) {
      throw envs::InvalidAction("bad action");
    }
    return inner_.step(action);
  }
  bool done() const override { return fault_ == Fault::DoneDisagreesWithStep ? false : inner_.done(); }
  void observe(envs::Observation& out) const override { inner_.observe(out); }
  envs::Snapshot snapshot() const override { return inner_.snapshot(); }
  void restore(const envs::Snapshot& snap) override {
    if (fault_ == Fault::RestoreIsANoOp) {
      (void)snap.as<envs::Acrobot::State>(envs::Acrobot::kSnapshotTag);  // still rejects foreign ones
      return;
    }
    inner_.restore(snap);
  }
  std::string render() const override { return fault_ == Fault::EmptyRender ? "" : inner_.render(); }

 private:
  Fault fault_;
  envs::Acrobot inner_;
  envs::EnvInfo info_;
};

envs::ConformanceReport check_faulty(Fault fault) {
  return envs::check_conformance_of(
      "acrobot", [fault] { return std::make_unique<FaultyAcrobot>(fault); }, envs::ConformanceOptions().episodes(3));
}

void expect_flagged(Fault fault, const std::string& phrase) {
  const envs::ConformanceReport report = check_faulty(fault);
  ASSERT_FALSE(report.ok()) << "fault not detected: " << phrase;
  EXPECT_NE(report.summary().find(phrase), std::string::npos) << report.summary();
}

TEST(ConformanceCatches, NothingWhenTheWrapperIsFaithful) {
  const envs::ConformanceReport report = check_faulty(Fault::None);
  EXPECT_TRUE(report.ok()) << report.summary();
}

TEST(ConformanceCatches, AcceptedInvalidActions) { expect_flagged(Fault::AcceptsInvalidActions, "did not throw"); }
TEST(ConformanceCatches, ARestoreThatDoesNothing) { expect_flagged(Fault::RestoreIsANoOp, "after restore differs"); }
TEST(ConformanceCatches, AResetThatIgnoresTheSeed) { expect_flagged(Fault::ResetIgnoresTheSeed, "same seed"); }
TEST(ConformanceCatches, DoneInconsistentWithTheStepResult) {
  expect_flagged(Fault::DoneDisagreesWithStep, "done() is 0");
}
TEST(ConformanceCatches, ObservationsOutsideTheDeclaredBounds) {
  expect_flagged(Fault::ObservationOutOfRange, "is outside");
}
TEST(ConformanceCatches, AnEntryOutsideItsOwnBounds) {
  expect_flagged(Fault::EntryOutOfItsBounds, "value 0 = ");
  expect_flagged(Fault::EntryOutOfItsBounds, "is outside [-1, 0.5]");
}
TEST(ConformanceCatches, PerEntryBoundsOfTheWrongSize) {
  expect_flagged(Fault::PerEntryBoundsOfTheWrongSize, "both must have obs_dim = 6");
}
TEST(ConformanceCatches, PerEntryBoundsOutsideTheScalarOnes) {
  expect_flagged(Fault::PerEntryBoundsOutsideTheScalarOnes, "entry 5's bounds");
}
TEST(ConformanceCatches, AnEmptyRendering) { expect_flagged(Fault::EmptyRender, "render() is empty"); }
TEST(ConformanceCatches, AWrongName) { expect_flagged(Fault::WrongName, "info().name"); }
TEST(ConformanceCatches, AnInvalidActionMessageThatDoesNotNameTheAction) {
  expect_flagged(Fault::SilentInvalidActionMessage, "does not name the action");
}
TEST(ConformanceCatches, AStepCapThatDisagreesWithInfo) { expect_flagged(Fault::TruncatesLate, "truncated is"); }

TEST(ConformanceCatches, AFactoryThatThrows) {
  const envs::ConformanceReport report =
      envs::check_conformance_of("acrobot", []() -> std::unique_ptr<envs::Env> { throw envs::Error("no env today"); });
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.summary().find("no env today"), std::string::npos);
}

}  // namespace
