// Note [component state] (selfplay/trainer.cpp): each component that owns
// state saves and loads its own checkpoint section. Per component: a round
// trip restores what the component does next, and a truncated or garbled
// section is refused with an Error naming it and what is wrong.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "envs/random.h"
#include "envs/registry.h"
#include "selfplay/memory.h"
#include "selfplay/reservoir.h"
#include "selfplay/state_bytes.h"
#include "selfplay/window.h"

namespace {

using selfplay::Error;

// Runs `f`, which must throw selfplay::Error with `part` in its message.
template <class F>
void expect_refused(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one with: " << part;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

std::string without_last_byte(std::string s) {
  s.pop_back();
  return s;
}

TEST(ByteSections, ReadBackWhatWasWrittenAndNothingElse) {
  selfplay::ByteWriter w;
  w.put<std::int32_t>(-7);
  const std::vector<double> v = {1.5, -2.25};
  w.put_span(v.data(), v.size());
  const std::string bytes = w.take();
  EXPECT_EQ(bytes.size(), 4u + 8u + 16u);

  selfplay::ByteReader r(bytes, "demo");
  EXPECT_EQ(r.get<std::int32_t>(), -7);
  std::vector<double> back;
  r.get_vector(back);
  EXPECT_EQ(back, v);
  EXPECT_NO_THROW(r.finish());

  const std::string cut = without_last_byte(bytes);
  expect_refused(
      [&] {
        selfplay::ByteReader t(cut, "demo");
        (void)t.get<std::int32_t>();
        t.get_vector(back);
      },
      "section demo is malformed: a length runs past the end");
  const std::string two_bytes = bytes.substr(0, 2);
  expect_refused(
      [&] {
        selfplay::ByteReader t(two_bytes, "demo");
        (void)t.get<std::int32_t>();
      },
      "section demo is malformed: truncated");
  const std::string longer = bytes + "x";  // the reader holds a reference: no temporaries
  expect_refused(
      [&] {
        selfplay::ByteReader t(longer, "demo");
        (void)t.get<std::int32_t>();
        t.get_vector(back);
        t.finish();
      },
      "section demo is malformed: unexpected trailing bytes");
}

TEST(RngSections, BothGeneratorsContinueTheirStreamAfterARoundTrip) {
  std::mt19937_64 mt(11);
  for (int i = 0; i < 5; ++i) mt();
  std::mt19937_64 mt_back(99);
  selfplay::load_rng_state(mt_back, selfplay::save_rng_state(mt), "alice");
  for (int i = 0; i < 10; ++i) EXPECT_EQ(mt_back(), mt());

  envs::Rng py(12);
  for (int i = 0; i < 700; ++i) py.random();  // past one refill of the state
  envs::Rng py_back(0);
  selfplay::load_rng_state(py_back, selfplay::save_rng_state(py), "rng.target_env");
  for (int i = 0; i < 10; ++i) EXPECT_EQ(py_back.getrandbits(32), py.getrandbits(32));
}

TEST(RngSections, GarbledStatesAreRefusedAndLeaveTheGeneratorAlone) {
  std::mt19937_64 mt(5);
  const std::mt19937_64 before = mt;
  expect_refused([&] { selfplay::load_rng_state(mt, "12 not a state", "bob"); }, "the bob random state is malformed");
  EXPECT_TRUE(mt == before);

  envs::Rng py(3);
  const std::string bytes = selfplay::save_rng_state(py);
  expect_refused([&] { selfplay::load_rng_state(py, without_last_byte(bytes), "rng.selfplay_env"); },
                 "section rng.selfplay_env is malformed: truncated");
  selfplay::ByteWriter w;  // 623 words instead of 624
  const std::vector<std::uint32_t> words(envs::Rng::kStateWords - 1, 1u);
  w.put_span(words.data(), words.size());
  w.put<std::uint32_t>(0);
  expect_refused([&] { selfplay::load_rng_state(py, w.take(), "rng.selfplay_env"); }, "expected 624 state words");
  std::string far = bytes;  // the position, last 4 bytes, past the state
  const std::uint32_t index = envs::Rng::kStateWords + 1;
  far.replace(far.size() - 4, 4, reinterpret_cast<const char*>(&index), 4);
  expect_refused([&] { selfplay::load_rng_state(py, far, "rng.selfplay_env"); }, "state index out of range");
}

TEST(MemorySection, RoundTripGivesTheSameSummaryAndTheSameNextWrite) {
  for (const auto kind : {selfplay::MemoryKind::LastK, selfplay::MemoryKind::Lstm}) {
    const int F = 3;
    std::mt19937_64 rng(1);
    selfplay::EpisodicMemory<float> memory(kind, F, 2, rng);
    const float e1[F] = {0.5f, -1.0f, 2.0f}, e2[F] = {1.0f, 0.25f, -0.5f};
    memory.write(e1);
    memory.write(e2);
    memory.write(e1);
    std::mt19937_64 same_weights(1);
    selfplay::EpisodicMemory<float> back(kind, F, 2, same_weights);
    back.load_state(memory.save_state(), "memory.state");
    for (int f = 0; f < F; ++f) EXPECT_EQ(back.summary()[f], memory.summary()[f]);
    memory.write(e2);
    back.write(e2);
    for (int f = 0; f < F; ++f) EXPECT_EQ(back.summary()[f], memory.summary()[f]);
  }
}

TEST(MemorySection, TruncatedOrMisfitStatesAreRefused) {
  std::mt19937_64 rng(1);
  selfplay::EpisodicMemory<float> memory(selfplay::MemoryKind::Lstm, 3, 1, rng);
  const std::string bytes = memory.save_state();
  expect_refused([&] { memory.load_state(without_last_byte(bytes), "memory.state"); },
                 "section memory.state is malformed");
  std::mt19937_64 rng4(1);
  selfplay::EpisodicMemory<float> wider(selfplay::MemoryKind::Lstm, 4, 1, rng4);
  expect_refused([&] { wider.load_state(bytes, "memory.state"); }, "sizes do not match the configured memory");
}

envs::Observation sparse_obs(const envs::Env& env, std::initializer_list<int> ones) {
  envs::Observation o = env.make_observation();
  int n = 0;
  for (const int i : ones) o.index_storage()[static_cast<std::size_t>(n++)] = i;
  o.set_nnz(n);
  return o;
}

TEST(ReservoirSection, RoundTripKeepsTheSampleAndTheCount) {
  auto env = envs::make("mazebase-lightkey");
  selfplay::Reservoir r(2, 5);
  for (int e = 1; e <= 5; ++e) r.offer(e, sparse_obs(*env, {e, 10 + e}), sparse_obs(*env, {20 + e}));
  selfplay::Reservoir back(2, 5);
  back.load_state(r.save_state(), "reservoir");
  EXPECT_EQ(back.seen(), 5);
  ASSERT_EQ(back.pairs().size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.pairs()[i].episode, r.pairs()[i].episode);
    EXPECT_EQ(back.pairs()[i].start_idx, r.pairs()[i].start_idx);
    EXPECT_EQ(back.pairs()[i].end_idx, r.pairs()[i].end_idx);
  }
  EXPECT_EQ(back.save_state(), r.save_state());
}

TEST(ReservoirSection, TruncatedOrImpossibleSamplesAreRefused) {
  auto env = envs::make("mazebase-lightkey");
  selfplay::Reservoir r(2, 5);
  r.offer(1, sparse_obs(*env, {1}), sparse_obs(*env, {2}));
  const std::string bytes = r.save_state();
  selfplay::Reservoir back(2, 5);
  expect_refused([&] { back.load_state(without_last_byte(bytes), "reservoir"); }, "section reservoir is malformed");
  EXPECT_EQ(back.seen(), 0);  // unchanged
  selfplay::ByteWriter w;     // 1 pair after 3 episodes: algorithm R would keep 2
  w.put<std::int64_t>(3);
  w.put<std::uint64_t>(1);
  expect_refused([&] { back.load_state(w.take(), "reservoir"); }, "holds 1 pairs after 3 episodes seen");
  selfplay::Reservoir small(1, 5);
  selfplay::Reservoir two(2, 5);
  two.offer(1, sparse_obs(*env, {1}), sparse_obs(*env, {2}));
  two.offer(2, sparse_obs(*env, {1}), sparse_obs(*env, {2}));
  expect_refused([&] { small.load_state(two.save_state(), "reservoir"); }, "more pairs than the reservoir holds");
}

TEST(WindowSection, RoundTripGivesTheTuplesOldestFirst) {
  for (const char* name : {"mazebase-lightkey", "acrobot"}) {
    auto env = envs::make(name);
    envs::Rng rng(4);
    selfplay::TupleWindow w(3, *env);
    std::vector<std::pair<envs::Observation, envs::Observation>> seen;
    for (int e = 0; e < 5; ++e) {  // wraps the ring
      env->reset(rng);
      envs::Observation s0 = env->make_observation(), sT = env->make_observation();
      env->observe(s0);
      env->step(e % env->info().num_actions);
      env->observe(sT);
      w.push(s0, sT);
      seen.emplace_back(s0, sT);
    }
    selfplay::TupleWindow back(3, *env);
    back.load_state(w.save_state(), "memory.window");
    ASSERT_EQ(back.count(), 3) << name;
    EXPECT_EQ(back.head(), 0) << name;
    for (int i = 0; i < 3; ++i) {
      const auto& [s0, sT] = seen[static_cast<std::size_t>(2 + i)];
      EXPECT_TRUE(envs::equal(back.at(back.slot_of(i), 0), s0)) << name << " tuple " << i;
      EXPECT_TRUE(envs::equal(back.at(back.slot_of(i), 1), sT)) << name << " tuple " << i;
    }
    EXPECT_EQ(back.save_state(), w.save_state()) << name;
  }
}

TEST(WindowSection, TruncatedOrGarbledTuplesAreRefused) {
  auto env = envs::make("mazebase-lightkey");
  selfplay::TupleWindow w(2, *env);
  w.push(sparse_obs(*env, {1, 5}), sparse_obs(*env, {2}));
  const std::string bytes = w.save_state();
  selfplay::TupleWindow back(2, *env);
  expect_refused([&] { back.load_state(without_last_byte(bytes), "memory.window"); },
                 "section memory.window is malformed");
  EXPECT_EQ(back.count(), 0);  // unchanged
  selfplay::TupleWindow one(1, *env);
  selfplay::TupleWindow full(2, *env);
  full.push(sparse_obs(*env, {1}), sparse_obs(*env, {2}));
  full.push(sparse_obs(*env, {1}), sparse_obs(*env, {2}));
  expect_refused([&] { one.load_state(full.save_state(), "memory.window"); }, "more tuples than the window holds");
  selfplay::ByteWriter unsorted;
  unsorted.put<std::int32_t>(1);
  const std::vector<std::int32_t> down = {5, 1}, ok = {2};
  unsorted.put_span(down.data(), down.size());
  unsorted.put_span(ok.data(), ok.size());
  expect_refused([&] { back.load_state(unsorted.take(), "memory.window"); }, "indices are not sorted positions");
  auto dense = envs::make("acrobot");
  selfplay::TupleWindow dw(1, *dense);
  selfplay::ByteWriter short_obs;
  short_obs.put<std::int32_t>(1);
  const std::vector<double> three = {0.0, 1.0, 2.0};
  short_obs.put_span(three.data(), three.size());
  short_obs.put_span(three.data(), three.size());
  expect_refused([&] { dw.load_state(short_obs.take(), "memory.window"); }, "an observation has the wrong size");
}

}  // namespace
