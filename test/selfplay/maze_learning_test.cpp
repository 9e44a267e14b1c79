// A seeded MazeBase run whose budget fits well under a minute (Release)
// raises Bob's target reward clearly above a uniformly random policy's,
// measured on the same maps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "envs/registry.h"
#include "selfplay/streams.h"
#include "selfplay/trainer.h"

namespace {

constexpr std::int64_t kEpisodes = 40000;
constexpr std::int64_t kWindow = 5000;

struct Rewards : selfplay::Observer {
  std::vector<double> r;
  void on_target(const selfplay::TargetRecord& t) override { r.push_back(t.reward); }
};

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

double stddev(const std::vector<double>& v, std::size_t from, std::size_t to) {
  const double m = mean(v, from, to);
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += (v[i] - m) * (v[i] - m);
  return std::sqrt(s / static_cast<double>(to - from - 1));
}

TEST(MazeLearning, TargetRewardRisesAboveRandomPolicy) {
  selfplay::Config c;
  c.env = "mazebase-lightkey";
  c.setting = selfplay::Setting::NoSelfPlay;
  c.features = 50;
  c.batch_size = 16;
  c.bob_optim.lr = 1e-3;
  // Batch-normalised advantages make the slow MazeBase signal visible within
  // this budget; the paper preset (no normalisation) needs far more episodes.
  c.normalize_advantage = selfplay::AdvantageNorm::Batch;
  c.target_episodes = kEpisodes;
  c.seed = 3;
  Rewards trained;
  selfplay::Trainer(c).run(trained);
  ASSERT_EQ(trained.r.size(), static_cast<std::size_t>(kEpisodes));

  // The same maps (the target environment's stream does not depend on the
  // policy), played with uniformly random actions under the same step cap.
  envs::EnvOptions o;
  o.set("max_steps", "0");
  auto env = envs::make("mazebase-lightkey", o);
  envs::Rng maps(selfplay::stream_seed(c.seed, selfplay::Stream::TargetEnv));
  std::mt19937_64 act(99);
  std::vector<double> random;
  for (std::int64_t i = 0; i < kEpisodes; ++i) {
    env->reset(maps);
    if (i < kEpisodes - kWindow) continue;
    double total = 0;
    for (int t = 0; t < c.target_max_steps && !env->done(); ++t) {
      total += env->step(static_cast<int>(act() % static_cast<std::uint64_t>(env->num_actions()))).reward;
    }
    random.push_back(total);
  }
  const std::size_t n = trained.r.size();
  const double late = mean(trained.r, n - kWindow, n);
  const double rand = mean(random, 0, random.size());
  // Standard error of the difference of two means of kWindow episodes.
  const double se = std::sqrt(std::pow(stddev(trained.r, n - kWindow, n), 2) / kWindow +
                              std::pow(stddev(random, 0, random.size()), 2) / kWindow);
  std::printf("maze learning: random policy %.3f, trained (last %lld) %.3f, first %lld %.3f, se %.3f\n", rand,
              static_cast<long long>(kWindow), late, static_cast<long long>(kWindow), mean(trained.r, 0, kWindow), se);
  EXPECT_GT(late - rand, 5 * se) << "random " << rand << " trained " << late;
  EXPECT_GT(late - mean(trained.r, 0, kWindow), 5 * se);
}

}  // namespace
