// Tests of envs/env.{h,cpp} (Observation, distance, Snapshot, EnvOptions) and
// envs::Rng against values printed by CPython 3.11's `random` module.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "envs/env.h"
#include "envs/random.h"

namespace {

using envs::Observation;
using envs::ObsKind;

Observation dense(std::initializer_list<double> v) {
  Observation o(ObsKind::Dense, static_cast<int>(v.size()), 0);
  std::size_t i = 0;
  for (double x : v) o.values()[i++] = x;
  return o;
}

Observation sparse(int dim, std::initializer_list<std::int32_t> idx) {
  Observation o(ObsKind::SparseBinary, dim, 8);
  std::size_t i = 0;
  for (std::int32_t x : idx) o.index_storage()[i++] = x;
  o.set_nnz(static_cast<int>(idx.size()));
  return o;
}

TEST(Observation, DenseHasDimZeroedValues) {
  Observation o(ObsKind::Dense, 5, 0);
  EXPECT_EQ(o.kind(), ObsKind::Dense);
  EXPECT_EQ(o.dim(), 5);
  ASSERT_EQ(o.values().size(), 5u);
  for (double v : o.values()) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(o.nnz(), 0);
}

TEST(Observation, SparseCapacityAndNnz) {
  Observation o(ObsKind::SparseBinary, 100, 3);
  EXPECT_EQ(o.index_storage().size(), 3u);
  EXPECT_TRUE(o.values().empty());
  o.index_storage()[0] = 4;
  o.index_storage()[1] = 9;
  o.set_nnz(2);
  ASSERT_EQ(o.indices().size(), 2u);
  EXPECT_EQ(o.indices()[1], 9);
  EXPECT_THROW(o.set_nnz(4), envs::Error);
  EXPECT_THROW(o.set_nnz(-1), envs::Error);
  EXPECT_THROW(Observation(ObsKind::Dense, -1, 0), envs::Error);
}

TEST(Observation, DenseDistanceIsEuclidean) {
  EXPECT_DOUBLE_EQ(envs::distance(dense({0, 0}), dense({3, 4})), 5.0);
  EXPECT_EQ(envs::distance(dense({1, 2, 3}), dense({1, 2, 3})), 0.0);
  EXPECT_TRUE(envs::equal(dense({1, 2, 3}), dense({1, 2, 3})));
  EXPECT_FALSE(envs::equal(dense({1, 2, 3}), dense({1, 2, std::nextafter(3.0, 4.0)})));
}

TEST(Observation, SparseDistanceCountsTheSymmetricDifference) {
  // {1, 4, 7} vs {4, 5}: 1, 7 and 5 differ.
  EXPECT_DOUBLE_EQ(envs::distance(sparse(10, {1, 4, 7}), sparse(10, {4, 5})), std::sqrt(3.0));
  EXPECT_EQ(envs::distance(sparse(10, {2, 3}), sparse(10, {2, 3})), 0.0);
  EXPECT_DOUBLE_EQ(envs::distance(sparse(10, {}), sparse(10, {0, 9})), std::sqrt(2.0));
  EXPECT_TRUE(envs::equal(sparse(10, {2, 3}), sparse(10, {2, 3})));
  EXPECT_FALSE(envs::equal(sparse(10, {2, 3}), sparse(10, {2})));
  EXPECT_FALSE(envs::equal(sparse(10, {2, 3}), sparse(10, {2, 4})));
}

TEST(Observation, MismatchedKindOrSizeThrows) {
  EXPECT_THROW(envs::distance(dense({1, 2}), dense({1, 2, 3})), envs::Error);
  EXPECT_THROW(envs::equal(dense({1, 2}), sparse(2, {0})), envs::Error);
}

struct SmallState {
  double a;
  int b;
};

TEST(Snapshot, RoundTripsAValueType) {
  const envs::Snapshot snap = envs::Snapshot::of(SmallState{2.5, 7}, 42);
  EXPECT_FALSE(snap.empty());
  const envs::Snapshot copy = snap;  // a value: copies are independent
  const SmallState s = copy.as<SmallState>(42);
  EXPECT_EQ(s.a, 2.5);
  EXPECT_EQ(s.b, 7);
  envs::Snapshot assigned;
  EXPECT_TRUE(assigned.empty());
  assigned = snap;
  EXPECT_EQ(assigned.as<SmallState>(42).b, 7);
}

TEST(Snapshot, RejectsAnotherTagOrSize) {
  const envs::Snapshot snap = envs::Snapshot::of(SmallState{1.0, 1}, 42);
  EXPECT_THROW(snap.as<SmallState>(43), envs::Error);
  EXPECT_THROW(snap.as<double>(42), envs::Error);
  EXPECT_THROW(envs::Snapshot().as<SmallState>(0), envs::Error);
}

TEST(EnvOptions, TypedReadsWithDefaults) {
  envs::EnvOptions o{{"n", "12"}, {"x", "0.25"}, {"flag", "true"}};
  EXPECT_EQ(o.get_int("n", 0, 0, 100), 12);
  EXPECT_EQ(o.get_int("missing", 7, 0, 100), 7);
  EXPECT_EQ(o.get_double("x", 0, 0, 1), 0.25);
  EXPECT_TRUE(o.get_bool("flag", false));
  EXPECT_FALSE(o.get_bool("missing", false));
  EXPECT_TRUE(o.has("n"));
  o.set("n", "13");
  EXPECT_EQ(o.get_int("n", 0, 0, 100), 13);
}

TEST(EnvOptions, BadValuesNameTheKey) {
  envs::EnvOptions o{{"n", "12x"}, {"big", "1000"}, {"x", "nan"}, {"flag", "yes"}};
  try {
    o.get_int("n", 0, 0, 100);
    FAIL() << "no exception";
  } catch (const envs::InvalidOption& e) {
    EXPECT_NE(std::string(e.what()).find("n"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("12x"), std::string::npos);
  }
  EXPECT_THROW(o.get_int("big", 0, 0, 100), envs::InvalidOption);
  EXPECT_THROW(o.get_double("x", 0, -1, 1), envs::InvalidOption);
  EXPECT_THROW(o.get_bool("flag", false), envs::InvalidOption);
}

TEST(EnvOptions, CheckKnownNamesTheEnvAndTheKey) {
  envs::EnvOptions o{{"max_stepz", "5"}};
  try {
    o.check_known("acrobot", {"max_steps"});
    FAIL() << "no exception";
  } catch (const envs::InvalidOption& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("acrobot"), std::string::npos) << msg;
    EXPECT_NE(msg.find("max_stepz"), std::string::npos) << msg;
    EXPECT_NE(msg.find("max_steps"), std::string::npos) << msg;
  }
  EXPECT_NO_THROW(envs::EnvOptions({{"max_steps", "5"}}).check_known("acrobot", {"max_steps"}));
}

// Expected values: CPython 3.11, `random.seed(...)` then the calls shown.
TEST(Rng, MatchesCPythonSeed0) {
  envs::Rng rng(0);
  EXPECT_EQ(rng.getrandbits(32), 3626764237u);
  EXPECT_EQ(rng.getrandbits(32), 1654615998u);
  EXPECT_EQ(rng.getrandbits(32), 3255389356u);
  EXPECT_EQ(rng.random(), 0.890243920837131);
}

TEST(Rng, MatchesCPythonSeed42) {
  envs::Rng rng(42);
  EXPECT_EQ(rng.randint(3, 9), 8);
  EXPECT_EQ(rng.getrandbits(40), 26247967103u);
}

TEST(Rng, MatchesCPythonUniformAndRandint) {
  envs::Rng rng(7);  // [random.uniform(-0.1, 0.1) for _ in range(4)]
  EXPECT_EQ(rng.uniform(-0.1, 0.1), -0.03523344703336753);
  EXPECT_EQ(rng.uniform(-0.1, 0.1), -0.06983016521509962);
  EXPECT_EQ(rng.uniform(-0.1, 0.1), 0.03018689460797075);
  EXPECT_EQ(rng.uniform(-0.1, 0.1), -0.08551274266649145);
  envs::Rng r123(123);  // [random.randint(0, 2) for _ in range(10)], getrandbits(64)
  const int expected[10] = {0, 1, 0, 1, 1, 0, 0, 1, 2, 2};
  for (int e : expected) EXPECT_EQ(r123.randint(0, 2), e);
  EXPECT_EQ(r123.getrandbits(64), 6286617673523193993ull);
}

TEST(Rng, SeedsAbove32BitsUseTwoKeyWords) {
  envs::Rng rng((std::uint64_t{1} << 40) + 5);  // random.seed(2**40 + 5)
  EXPECT_EQ(rng.getrandbits(32), 2166296868u);
  EXPECT_EQ(rng.random(), 0.516921470080349);
}

TEST(Rng, StateRoundTripsAndReseedRestarts) {
  envs::Rng a(99);
  a.random();
  const envs::Rng::State s = a.state();
  const double next = a.random();
  envs::Rng b(1);
  b.set_state(s);
  EXPECT_EQ(b.random(), next);
  a.seed(99);
  envs::Rng c(99);
  EXPECT_EQ(a.next_u32(), c.next_u32());
}

TEST(Rng, RejectsBadArguments) {
  envs::Rng rng(0);
  EXPECT_ANY_THROW(rng.getrandbits(0));
  EXPECT_ANY_THROW(rng.getrandbits(65));
  EXPECT_ANY_THROW(rng.randbelow(0));
  EXPECT_ANY_THROW(rng.randint(5, 4));
}

}  // namespace
