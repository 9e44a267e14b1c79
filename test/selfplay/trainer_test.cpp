// The trainer: determinism, the schedule, rewards of self-play, and learning
// that is real (a corridor where reward is to the right).
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <numeric>
#include <sstream>

#include "envs/registry.h"
#include "selfplay/trainer.h"
#include "selfplay_test_util.h"

namespace {

// A corridor of `kLength` cells; the agent starts at 0, moves left/right,
// pays -0.1 per step and gets +1 (ending the episode) on reaching the end.
// Observation: the one-hot position (dense).
class Corridor final : public envs::Env {
 public:
  static constexpr int kLength = 6;
  struct State {
    int pos = 0;
    bool over = false;
  };
  Corridor() {
    info_.name = "test-corridor";
    info_.obs_kind = envs::ObsKind::Dense;
    info_.obs_dim = kLength;
    info_.num_actions = 2;
    info_.action_names = {"left", "right"};
    info_.obs_low = 0;
    info_.obs_high = 1;
  }
  const envs::EnvInfo& info() const override { return info_; }
  void reset(envs::Rng&) override { s_ = State{}; }
  envs::StepResult step(int a) override {
    if (a < 0 || a > 1) throw envs::InvalidAction("test-corridor: bad action");
    if (s_.over) return {};
    s_.pos = std::clamp(s_.pos + (a == 1 ? 1 : -1), 0, kLength - 1);
    if (s_.pos == kLength - 1) {
      s_.over = true;
      return {1.0, true, false};
    }
    return {-0.1, false, false};
  }
  bool done() const override { return s_.over; }
  void observe(envs::Observation& out) const override {
    auto v = out.values();
    std::fill(v.begin(), v.end(), 0.0);
    v[static_cast<std::size_t>(s_.pos)] = 1.0;
  }
  envs::Snapshot snapshot() const override { return envs::Snapshot::of(s_, 77); }
  void restore(const envs::Snapshot& s) override { s_ = s.as<State>(77); }
  std::string render() const override { return std::to_string(s_.pos); }

 private:
  envs::EnvInfo info_;
  State s_;
};

void register_corridor() {
  static std::once_flag once;
  std::call_once(once, [] {
    envs::register_env("test-corridor", "a 6-cell corridor (tests only)", [](const envs::EnvOptions& o) {
      o.check_known("test-corridor", {"max_steps"});
      return std::make_unique<Corridor>();
    });
  });
}

using selfplay_test::Recorder;

selfplay::Config corridor_config() {
  register_corridor();
  selfplay::Config c;
  c.env = "test-corridor";
  c.features = 16;
  c.t_max = 12;
  c.target_max_steps = 20;
  c.batch_size = 8;
  c.target_ratio = 2;
  c.target_episodes = 400;
  c.setting = selfplay::Setting::SelfPlay;
  c.alice_optim.lr = 1e-2;
  c.bob_optim.lr = 1e-2;
  c.reservoir_size = 50;
  return c;
}

selfplay::Config maze_config(selfplay::Setting setting) {
  selfplay::Config c;
  c.env = "mazebase-lightkey";
  c.setting = setting;
  c.features = 12;
  c.batch_size = 16;
  c.target_episodes = 96;
  c.memory = selfplay::MemoryKind::Lstm;
  return c;
}

TEST(Trainer, SameSeedSameBytes) {
  for (auto setting : {selfplay::Setting::NoSelfPlay, selfplay::Setting::SelfPlay, selfplay::Setting::Memory}) {
    selfplay::Config c = maze_config(setting);
    Recorder a, b;
    selfplay::Trainer(c).run(a);
    selfplay::Trainer(c).run(b);
    EXPECT_EQ(a.log.str(), b.log.str()) << selfplay::to_string(setting);
    EXPECT_EQ(static_cast<int>(a.target.size()), 96);
    c.seed = 2;
    Recorder d;
    selfplay::Trainer(c).run(d);
    EXPECT_NE(a.log.str(), d.log.str()) << "another seed gave the same run";
  }
}

TEST(Trainer, AlternateScheduleOrder) {
  selfplay::Config c = corridor_config();
  c.target_episodes = 2 * c.batch_size * c.target_ratio;  // two epochs
  Recorder r;
  selfplay::Trainer t(c);
  t.run(r);
  // Per epoch: 8 self-play episodes, alice + bob updates, then 2 x 8 target
  // episodes each followed by a bob update.
  EXPECT_EQ(r.selfplay.size(), 16u);
  EXPECT_EQ(r.target.size(), 32u);
  ASSERT_EQ(r.updates.size(), 2u * (2 + 2));
  EXPECT_EQ(r.updates[0].agent, "alice");
  EXPECT_EQ(r.updates[1].agent, "bob");
  EXPECT_EQ(r.updates[1].target_episodes, 0);
  EXPECT_EQ(r.updates[2].agent, "bob");
  EXPECT_EQ(r.updates[2].target_episodes, 8);
  EXPECT_EQ(r.updates[3].target_episodes, 16);
  EXPECT_EQ(t.progress().alice_updates, 2);
  EXPECT_EQ(t.progress().bob_updates, 6);
  EXPECT_EQ(t.reservoir().pairs().size(), 16u);
}

TEST(Trainer, SelfPlayRewardsFollowTheFormulas) {
  selfplay::Config c = corridor_config();
  c.target_episodes = 16;
  Recorder r;
  selfplay::Trainer(c).run(r);
  ASSERT_FALSE(r.selfplay.empty());
  for (const auto& e : r.selfplay) {
    EXPECT_GE(e.tA, 1);
    EXPECT_LE(e.tA + e.tB, c.t_max);
    EXPECT_DOUBLE_EQ(e.rA, c.reward_scale * std::max(0, e.tB - e.tA));
    EXPECT_DOUBLE_EQ(e.rB, -c.reward_scale * e.tB);
    // Bob fails only when he ran out of budget.
    if (!e.success) {
      EXPECT_EQ(e.tA + e.tB, c.t_max);
    }
  }
}

TEST(Trainer, MixedScheduleSharesBatches) {
  selfplay::Config c = corridor_config();
  c.schedule = selfplay::Schedule::Mixed;
  c.mixed_target_prob = 0.5;
  c.target_episodes = 40;
  Recorder r;
  selfplay::Trainer(c).run(r);
  EXPECT_EQ(r.target.size(), 40u);
  EXPECT_GT(r.selfplay.size(), 10u);
  // Bob's batches mix both kinds: every episode he acted in is in exactly one
  // update, and no update holds more than batch_size episodes.
  int bob_episodes = 0;
  for (const auto& u : r.updates) {
    EXPECT_LE(u.episodes, c.batch_size);
    if (u.agent == "bob") bob_episodes += u.episodes;
  }
  const auto acted = std::count_if(r.selfplay.begin(), r.selfplay.end(), [](const auto& e) { return e.tB > 0; });
  const auto nonempty = std::count_if(r.target.begin(), r.target.end(), [](const auto& e) { return e.steps > 0; });
  EXPECT_EQ(bob_episodes, acted + nonempty);
}

double mean_reward(const std::vector<selfplay::TargetRecord>& v, std::size_t from, std::size_t to) {
  double s = 0;
  for (std::size_t i = from; i < to; ++i) s += v[i].reward;
  return s / static_cast<double>(to - from);
}

TEST(Trainer, BobLearnsTheCorridor) {
  selfplay::Config c = corridor_config();
  c.target_episodes = 1200;
  Recorder r;
  selfplay::Trainer(c).run(r);
  const double early = mean_reward(r.target, 0, 200);
  const double late = mean_reward(r.target, 1000, 1200);
  // The optimum is +0.6 (5 steps); a random walk rarely gets there in 20 steps.
  std::printf("corridor: early %.3f late %.3f\n", early, late);
  EXPECT_GT(late, early + 0.5) << "early " << early << " late " << late;
  EXPECT_GT(late, 0.4);
}

TEST(Trainer, AliceCurriculumMoves) {
  selfplay::Config c = corridor_config();
  c.target_episodes = 1200;
  Recorder r;
  selfplay::Trainer(c).run(r);
  ASSERT_GE(r.selfplay.size(), 400u);
  auto mean_ta = [&](std::size_t from, std::size_t to) {
    double s = 0;
    for (std::size_t i = from; i < to; ++i) s += r.selfplay[i].tA;
    return s / static_cast<double>(to - from);
  };
  const std::size_t n = r.selfplay.size();
  const double early = mean_ta(0, 100), late = mean_ta(n - 100, n);
  std::printf("alice tA: early %.2f late %.2f\n", early, late);
  EXPECT_GT(std::abs(late - early), 0.5) << "Alice's mean tA did not change: " << early << " -> " << late;
}

// Stopping after any batch, checkpointing and resuming in a fresh trainer
// writes exactly the records the uninterrupted run writes.
TEST(Trainer, ResumeFromCheckpointIsExact) {
  for (auto setting : {selfplay::Setting::SelfPlay, selfplay::Setting::Memory}) {
    for (auto grad : {selfplay::MemoryGrad::Detach, selfplay::MemoryGrad::Bptt, selfplay::MemoryGrad::Window}) {
      selfplay::Config c = maze_config(setting);
      c.memory_grad = grad;
      c.target_ratio = 2;
      c.reservoir_size = 5;
      Recorder whole;
      selfplay::Trainer(c).run(whole);

      const auto dir = std::filesystem::temp_directory_path() / ("msp_resume_" + std::to_string(::getpid()));
      std::filesystem::create_directories(dir);
      const auto ck = dir / "ck.safetensors";
      Recorder first;
      {
        selfplay::Trainer t(c);
        t.run(first, [&](selfplay::Trainer& tr) {
          if (tr.progress().batches == 4) {
            tr.save_checkpoint(ck);
            return false;
          }
          return true;
        });
      }
      Recorder second;
      selfplay::Trainer resumed(c);
      resumed.load_checkpoint(ck);
      EXPECT_EQ(resumed.progress().batches, 4);
      resumed.run(second);
      EXPECT_EQ(first.log.str() + second.log.str(), whole.log.str())
          << selfplay::to_string(setting) << " " << selfplay::to_string(grad);
      std::filesystem::remove_all(dir);
    }
  }
}

// env_step_budget ends a run within one episode of the budget, in every
// schedule, and changes nothing before the batch in which it ends.
TEST(Trainer, StepBudgetEndsTheRunWithinOneEpisode) {
  for (auto setting : {selfplay::Setting::NoSelfPlay, selfplay::Setting::SelfPlay}) {
    for (auto schedule : {selfplay::Schedule::Alternate, selfplay::Schedule::Mixed}) {
      selfplay::Config c = corridor_config();
      c.setting = setting;
      c.schedule = schedule;
      c.mixed_target_prob = 0.5;
      c.target_episodes = 100000;
      c.env_step_budget = 700;
      Recorder budget;
      selfplay::Trainer t(c);
      t.run(budget);
      const std::string what = selfplay::to_string(setting) + " " + selfplay::to_string(schedule);
      EXPECT_TRUE(t.finished()) << what;
      EXPECT_GE(t.progress().env_steps, c.env_step_budget) << what;
      EXPECT_LT(t.progress().env_steps, c.env_step_budget + std::max(c.t_max, c.target_max_steps)) << what;
      EXPECT_LT(t.progress().target_episodes, c.target_episodes) << what;
      // The same seed without a budget plays the same episodes up to the last batch.
      selfplay::Config open = c;
      open.env_step_budget = 0;
      open.target_episodes = t.progress().target_episodes + 4 * c.batch_size;
      Recorder whole;
      selfplay::Trainer(open).run(whole);
      ASSERT_GE(budget.target.size(), static_cast<std::size_t>(c.batch_size)) << what;
      for (std::size_t i = 0; i + c.batch_size < budget.target.size(); ++i) {
        EXPECT_EQ(budget.target[i].reward, whole.target[i].reward) << what << " target episode " << i;
        EXPECT_EQ(budget.target[i].steps, whole.target[i].steps) << what << " target episode " << i;
      }
    }
  }
}

// The budget, like target_episodes, may grow on a resume.
TEST(Trainer, ResumesUnderALargerStepBudget) {
  selfplay::Config c = corridor_config();
  c.target_episodes = 100000;
  c.env_step_budget = 400;
  const auto dir = std::filesystem::temp_directory_path() / ("msp_budget_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto ck = dir / "ck.safetensors";
  Recorder first;
  selfplay::Trainer t(c);
  t.run(first);
  t.save_checkpoint(ck);
  c.env_step_budget = 900;
  selfplay::Trainer more(c);
  more.load_checkpoint(ck);
  EXPECT_FALSE(more.finished());
  Recorder second;
  more.run(second);
  EXPECT_GE(more.progress().env_steps, 900);
  EXPECT_GT(second.target.size(), 0u);
  std::filesystem::remove_all(dir);
}

TEST(Trainer, RefusesCheckpointOfAnotherConfig) {
  selfplay::Config c = maze_config(selfplay::Setting::Memory);
  c.target_episodes = 16;
  const auto ck = std::filesystem::temp_directory_path() / ("msp_ckcfg_" + std::to_string(::getpid()) + ".safetensors");
  {
    selfplay::Trainer t(c);
    Recorder r;
    t.run(r);
    t.save_checkpoint(ck);
  }
  c.gamma = 0.5;
  selfplay::Trainer other(c);
  EXPECT_THROW(other.load_checkpoint(ck), selfplay::Error);
  std::filesystem::remove(ck);
}

// The reservoir section must hold min(seen, capacity) pairs (algorithm R):
// a checkpoint whose count of episodes seen was damaged is refused, naming
// the section, instead of resuming a reservoir that samples wrongly.
TEST(Trainer, RefusesAReservoirWhosePairCountDoesNotMatchTheEpisodesSeen) {
  selfplay::Config c = maze_config(selfplay::Setting::SelfPlay);
  c.target_episodes = 16;
  c.reservoir_size = 1000;  // not full: it holds every episode seen
  selfplay::Trainer t(c);
  Recorder r;
  t.run(r);
  const std::int64_t seen = t.reservoir().seen();
  ASSERT_GT(seen, 0);
  ASSERT_EQ(static_cast<std::int64_t>(t.reservoir().pairs().size()), seen);
  const auto path =
      std::filesystem::temp_directory_path() / ("msp_ckres_" + std::to_string(::getpid()) + ".safetensors");
  t.save_checkpoint(path);
  const nn::Checkpoint good = nn::Checkpoint::load(path.string());
  std::filesystem::remove(path);
  {
    selfplay::Trainer back(c);
    EXPECT_NO_THROW(back.load_checkpoint(good));
    EXPECT_EQ(back.reservoir().seen(), seen);
  }
  for (const std::int64_t bad : {seen + 1, seen - 1, std::int64_t{-1}}) {
    nn::Checkpoint ck = nn::Checkpoint::from_bytes(good.to_bytes(), "copy");
    std::string blob = ck.blob("reservoir");
    ASSERT_GE(blob.size(), sizeof(bad));
    std::int64_t was = 0;
    std::memcpy(&was, blob.data(), sizeof(was));
    ASSERT_EQ(was, seen) << "the section starts with the count of episodes seen";
    std::memcpy(blob.data(), &bad, sizeof(bad));
    ck.set_blob("reservoir", blob);
    selfplay::Trainer back(c);
    try {
      back.load_checkpoint(ck);
      ADD_FAILURE() << "seen = " << bad << " was accepted";
    } catch (const selfplay::Error& e) {
      EXPECT_NE(std::string(e.what()).find("section reservoir is malformed"), std::string::npos) << e.what();
    }
  }
}

TEST(Trainer, RejectsInvalidConfig) {
  selfplay::Config c = corridor_config();
  c.batch_size = 0;
  EXPECT_THROW(selfplay::Trainer{c}, selfplay::ConfigError);
  c = corridor_config();
  c.env = "no-such-env";
  EXPECT_THROW(selfplay::Trainer{c}, envs::Error);
  c = corridor_config();
  c.env_options = "bogus";
  EXPECT_THROW(selfplay::Trainer{c}, selfplay::ConfigError);
  c = corridor_config();
  c.env_step_budget = -1;
  try {
    selfplay::Trainer{c};
    ADD_FAILURE() << "a negative env_step_budget was accepted";
  } catch (const selfplay::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("env_step_budget"), std::string::npos) << e.what();
  }
}

}  // namespace
