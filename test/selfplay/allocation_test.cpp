// No heap allocation per environment step in the rollout loop: after a few
// warm-up batches (buffers at capacity), playing an episode — environment
// reset and steps, observations, action sampling, recording — allocates
// nothing. Counted with a replaced global operator new (this binary only).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "selfplay/trainer.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

// Counts allocations between consecutive episodes of the same batch (no
// update in between), after `warmup` batches.
struct GapCounter : selfplay::Observer {
  long warmup_updates;
  long updates = 0;
  long mark = -1;
  long gaps = 0;
  long allocating_gaps = 0;
  long worst = 0;
  explicit GapCounter(long w) : warmup_updates(w) {}
  void episode_end() {
    const long now = g_allocations.load();
    if (mark >= 0 && updates >= warmup_updates) {
      ++gaps;
      const long d = now - mark;
      if (d > 0) ++allocating_gaps;
      worst = std::max(worst, d);
    }
    mark = g_allocations.load();
  }
  void on_target(const selfplay::TargetRecord&) override { episode_end(); }
  void on_selfplay(const selfplay::SelfPlayRecord&) override { episode_end(); }
  void on_update(const selfplay::UpdateRecord&) override {
    ++updates;
    mark = -1;  // an update lies between these episodes
  }
};

void expect_no_rollout_allocation(selfplay::Config c) {
  GapCounter counter(12);
  selfplay::Trainer t(c);
  t.run(counter);
  EXPECT_GT(counter.gaps, 100);
  EXPECT_EQ(counter.allocating_gaps, 0) << "worst gap allocated " << counter.worst << " times";
}

TEST(Rollout, MazeBaseMemoryRunAllocatesNothingPerEpisode) {
  selfplay::Config c;
  c.env = "mazebase-lightkey";
  c.setting = selfplay::Setting::Memory;
  c.memory = selfplay::MemoryKind::Lstm;
  c.features = 16;
  c.batch_size = 32;
  c.target_episodes = 32 * 4 * 8;
  c.reservoir_size = 0;  // the reservoir copies observations by design
  expect_no_rollout_allocation(c);
}

// The learned memory (memory.grad = window): W re-encodings and LSTM steps
// per episode, all into buffers sized once.
TEST(Rollout, MazeBaseLearnedMemoryRunAllocatesNothingPerEpisode) {
  for (auto kind : {selfplay::MemoryKind::Lstm, selfplay::MemoryKind::LastK}) {
    selfplay::Config c;
    c.env = "mazebase-lightkey";
    c.setting = selfplay::Setting::Memory;
    c.memory = kind;
    c.memory_grad = selfplay::MemoryGrad::Window;
    c.memory_window = 5;
    c.features = 16;
    c.batch_size = 32;
    c.target_episodes = 32 * 4 * 8;
    c.reservoir_size = 0;
    expect_no_rollout_allocation(c);
  }
}

TEST(Rollout, AcrobotRunAllocatesNothingPerEpisode) {
  selfplay::Config c;
  c.env = "acrobot";
  c.setting = selfplay::Setting::SelfPlay;
  c.features = 10;
  c.batch_size = 4;
  c.target_ratio = 4;
  c.t_max = 200;
  c.target_max_steps = 100;
  c.target_episodes = 4 * 4 * 12;
  c.reservoir_size = 0;
  expect_no_rollout_allocation(c);
}

}  // namespace
