// The reference-code preset (docs/selfplay.md, Presets) and each of its switches: the loss
// against PyTorch's golden value of the reference code's loss, and every
// quirk on a hand-made episode with hand-computed numbers
// (docs/reference-code.md: Returns and losses, Self-play episode, Target
// episode, Bugs and oddities).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "autograd/autograd.h"
#include "selfplay/agent.h"
#include "selfplay/config.h"
#include "selfplay/kernels.h"
#include "selfplay/loss.h"
#include "selfplay/records.h"
#include "selfplay/trainer.h"
#include "selfplay_test_util.h"
#include "support/reference_data.h"

namespace {

using autograd::TensorD;
using Mat = autograd::Matrix<double>;
using nlohmann::json;
using selfplay::Config;
using selfplay::Preset;

Mat mat(const json& j) {
  Mat m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j.at(0).size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = j.at(r).at(c).get<double>();
  }
  return m;
}

Mat row(const json& j) { return mat(json::array({j})); }

double max_abs_diff(const Mat& a, const Mat& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  if (a.rows() != b.rows() || a.cols() != b.cols()) return 1e300;
  return (a - b).cwiseAbs().maxCoeff();
}

using selfplay_test::dense_obs;

envs::Observation sparse_obs(int dim, const std::vector<std::int32_t>& ones) {
  envs::Observation o(envs::ObsKind::SparseBinary, dim, static_cast<int>(ones.size()));
  std::copy(ones.begin(), ones.end(), o.index_storage().begin());
  o.set_nnz(static_cast<int>(ones.size()));
  return o;
}

// ---------------------------------------------------------------------------
// The preset and its resolution

TEST(ReferencePreset, SetsEveryQuirkPerEnvironment) {
  Config maze;
  maze.env = "mazebase-lightkey";
  selfplay::apply_preset(maze, Preset::ReferenceCode);
  EXPECT_EQ(maze.preset, Preset::ReferenceCode);
  EXPECT_EQ(maze.return_normalization, selfplay::ReturnNorm::Episode);
  EXPECT_TRUE(maze.actor_gamma_weight);
  EXPECT_DOUBLE_EQ(maze.gamma, 0.1);
  EXPECT_DOUBLE_EQ(maze.critic_lambda, 0.1);
  EXPECT_EQ(maze.reward_alignment, selfplay::RewardAlignment::Reference);
  EXPECT_TRUE(maze.dummy_terminal_step);
  EXPECT_EQ(maze.activation, selfplay::Activation::ReluTanh);
  EXPECT_TRUE(maze.duplicate_grid);
  EXPECT_EQ(maze.features, 50);
  EXPECT_EQ(maze.memory, selfplay::MemoryKind::LastK);
  EXPECT_EQ(maze.memory_k, 10);
  EXPECT_NO_THROW(maze.validate());

  Config acro;
  acro.env = "acrobot";
  selfplay::apply_preset(acro, Preset::ReferenceCode);
  EXPECT_EQ(acro.features, 128);
  EXPECT_EQ(acro.activation, selfplay::Activation::Relu);
  EXPECT_FALSE(acro.duplicate_grid);
  EXPECT_DOUBLE_EQ(acro.gamma, 0.1);

  // The paper preset undoes every one of them.
  selfplay::apply_preset(maze, Preset::Paper);
  Config paper;
  paper.env = "mazebase-lightkey";
  EXPECT_EQ(maze.to_key_values(), paper.to_key_values());
}

TEST(ReferencePreset, ExplicitKeysOverrideThePresetWhereverTheyAre) {
  // The preset is named after the keys it would overwrite, and env after it.
  const Config c = selfplay::resolve_config({{"loss.gamma", "0.5"},
                                             {"memory.kind", "lstm"},
                                             {"preset", "reference-code"},
                                             {"env", "acrobot"},
                                             {"network.features", "20"}});
  EXPECT_EQ(c.preset, Preset::ReferenceCode);
  EXPECT_DOUBLE_EQ(c.gamma, 0.5);
  EXPECT_EQ(c.memory, selfplay::MemoryKind::Lstm);
  EXPECT_EQ(c.features, 20);
  EXPECT_TRUE(c.dummy_terminal_step);  // from the preset
  // The preset's env-specific values follow the env named anywhere.
  EXPECT_EQ(selfplay::resolve_config({{"preset", "reference-code"}, {"env", "acrobot"}}).features, 128);
  // The last preset named wins; no preset is paper.
  EXPECT_FALSE(selfplay::resolve_config({{"preset", "reference-code"}, {"preset", "paper"}}).dummy_terminal_step);
  EXPECT_EQ(selfplay::resolve_config({}).to_key_values(), Config{}.to_key_values());
  EXPECT_THROW(selfplay::resolve_config({{"preset", "tensorflow"}}), selfplay::ConfigError);
}

TEST(ReferencePreset, ResolvedKeysRoundTrip) {
  Config a = selfplay::resolve_config({{"env", "mazebase-lightkey"}, {"preset", "reference-code"}, {"seed", "7"}});
  Config b = selfplay::resolve_config(a.to_key_values());
  EXPECT_EQ(a.to_key_values(), b.to_key_values());
  // Applied one after another in the printed order, too (preset comes first).
  Config c;
  for (const auto& [k, v] : a.to_key_values()) c.set(k, v);
  EXPECT_EQ(a.to_key_values(), c.to_key_values());
  EXPECT_THROW(c.set("loss.actor_gamma_weight", "yes"), selfplay::ConfigError);
}

// ---------------------------------------------------------------------------
// The trainer's loss against PyTorch

// torch_golden.json's reinforce_reference_loss: the reference code's loss for
// one episode of a relu network (features relu(W1 x + b1), 4 actions),
// gamma 0.9, lambda 0.5, per-episode normalisation, forward gamma^t actor
// weights. Built here through the trainer's own path: an Agent<double>, a
// StepBuffer, update_loss under the reference-code preset.
TEST(ReferencePreset, LossEqualsTorchGolden) {
  const json golden = json::parse(msp_test::read_file(msp_test::reference_dir() / "torch_golden.json"));
  const json& c = golden.at("cases").at("reinforce_reference_loss");
  Config config = selfplay::resolve_config({{"env", "acrobot"}, {"preset", "reference-code"}, {"batch_size", "1"}});
  config.gamma = c.at("gamma").get<double>();
  config.critic_lambda = c.at("lam").get<double>();
  ASSERT_EQ(config.return_normalization, selfplay::ReturnNorm::Episode);
  ASSERT_TRUE(config.actor_gamma_weight);

  const Mat W1 = mat(c.at("W1")), Wa = mat(c.at("Wa")), Wc = mat(c.at("Wc")), X = mat(c.at("X"));
  const int D = static_cast<int>(X.cols()) / 2;
  selfplay::AgentSpec spec;
  spec.obs_kind = envs::ObsKind::Dense;
  spec.obs_dim = D;
  spec.num_actions = static_cast<int>(Wa.rows());
  spec.features = static_cast<int>(W1.rows());
  spec.activation = config.activation;  // relu: the Acrobot network
  std::mt19937_64 rng(1);
  selfplay::Agent<double> agent(spec, rng);
  agent.features.weight().value() = W1;
  agent.features.bias().value() = row(c.at("b1"));
  agent.actor.weight().value() = Wa;
  agent.actor.bias().value() = row(c.at("ba"));
  agent.critic.weight().value() = Wc;
  agent.critic.bias().value() = row(c.at("bc"));
  agent.refresh();

  const auto actions = c.at("actions").get<std::vector<int>>();
  const auto rewards = c.at("rewards").get<std::vector<double>>();
  ASSERT_EQ(static_cast<std::size_t>(X.rows()), rewards.size());
  selfplay::StepBuffer steps(envs::ObsKind::Dense, D);
  for (Eigen::Index t = 0; t < X.rows(); ++t) {
    std::vector<double> s(static_cast<std::size_t>(D)), g(static_cast<std::size_t>(D));
    for (int j = 0; j < D; ++j) {
      s[static_cast<std::size_t>(j)] = X(t, j);
      g[static_cast<std::size_t>(j)] = X(t, D + j);
    }
    const envs::Observation so = dense_obs(s), go = dense_obs(g);
    steps.add_step(so, &go, actions[static_cast<std::size_t>(t)]);
    steps.add_reward(rewards[static_cast<std::size_t>(t)]);
  }
  steps.end_episode();

  // The returns and their normalisation, as the golden file has them.
  const auto G = selfplay::discounted_returns(steps.rewards(), steps.episode_start(), config.gamma);
  const auto G_hat = selfplay::normalize_episode_returns(G, steps.episode_start());
  for (std::size_t t = 0; t < G.size(); ++t) {
    EXPECT_NEAR(G[t], c.at("returns").at(t).get<double>(), 1e-12);
    EXPECT_NEAR(G_hat[t], c.at("normalized_returns").at(t).get<double>(), 1e-10);
  }

  const auto out = agent.forward_batch(steps, TensorD());
  const selfplay::LossTerms<double> loss = selfplay::update_loss(config, steps, out.logits, out.values);
  EXPECT_NEAR(loss.total.item(), c.at("loss").get<double>(), 1e-10);
  EXPECT_NEAR(loss.actor, c.at("actor_loss").get<double>(), 1e-10);
  EXPECT_NEAR(loss.critic, c.at("critic_loss").get<double>(), 1e-10);
  loss.total.backward();
  EXPECT_LT(max_abs_diff(agent.features.weight().grad(), mat(c.at("grad_W1"))), 1e-10);
  EXPECT_LT(max_abs_diff(agent.features.bias().grad(), row(c.at("grad_b1"))), 1e-10);
  EXPECT_LT(max_abs_diff(agent.actor.weight().grad(), mat(c.at("grad_Wa"))), 1e-10);
  EXPECT_LT(max_abs_diff(agent.actor.bias().grad(), row(c.at("grad_ba"))), 1e-10);
  EXPECT_LT(max_abs_diff(agent.critic.weight().grad(), mat(c.at("grad_Wc"))), 1e-10);
  EXPECT_LT(max_abs_diff(agent.critic.bias().grad(), row(c.at("grad_bc"))), 1e-10);

  // Under the paper preset the same episode gives another loss: the
  // comparison above depends on the switches.
  Config paper = config;
  paper.return_normalization = selfplay::ReturnNorm::None;
  paper.actor_gamma_weight = false;
  const auto out2 = agent.forward_batch(steps, TensorD());
  EXPECT_GT(
      std::abs(selfplay::update_loss(paper, steps, out2.logits, out2.values).total.item() - c.at("loss").get<double>()),
      0.1);
}

// ---------------------------------------------------------------------------
// Quirk 1 + 2 + 3: per-episode normalisation, forward gamma^t, gamma 0.1

// A self-play episode of the reference code: T real actions, then the dummy
// step carrying r (rewards [0, ..., 0, r], L = T + 1). The weighted
// normalised returns G^_t gamma^t of its first steps, from the table of bug
// B1 (docs/reference-code.md, Bugs and oddities).
std::vector<double> weighted_normalised(double gamma, int T, double r) {
  std::vector<double> rewards(static_cast<std::size_t>(T + 1), 0.0);
  rewards.back() = r;
  const std::vector<int> starts{0, T + 1};
  const auto G = selfplay::normalize_episode_returns(selfplay::discounted_returns(rewards, starts, gamma), starts);
  const auto w = selfplay::forward_discount_weights(starts, gamma);
  std::vector<double> out;
  for (std::size_t t = 0; t < G.size(); ++t) out.push_back(G[t] * w[t]);
  return out;
}

TEST(ReferenceQuirks, NormalisedWeightedReturnsMatchTheB1Table) {
  // gamma 0.1, tA = 1: G = (0.1 r, r), normalised (-1, 1): -1.0 on the first step.
  EXPECT_NEAR(weighted_normalised(0.1, 1, 0.5)[0], -1.0, 1e-6);
  // gamma 0.1, tA = 5: -0.506, -0.05, ... the same for rA = 0.5 and 5.0.
  for (double r : {0.5, 5.0}) {
    const auto w = weighted_normalised(0.1, 5, r);
    EXPECT_NEAR(w[0], -0.506, 5e-4) << r;
    EXPECT_NEAR(w[1], -0.05, 1e-3) << r;
  }
  // The same up to the epsilon's share of the std (about 1e-6 relative here).
  EXPECT_NEAR(weighted_normalised(0.1, 5, 0.5)[0], weighted_normalised(0.1, 5, 5.0)[0], 1e-5);
  // gamma 0.1, tA = 20: -0.249, -0.025.
  const auto w20 = weighted_normalised(0.1, 20, 1.0);
  EXPECT_NEAR(w20[0], -0.249, 5e-4);
  EXPECT_NEAR(w20[1], -0.025, 5e-4);
  // gamma 0.99, tA = 5: -1.45, -0.87, -0.29, +0.28.
  const auto w99 = weighted_normalised(0.99, 5, 1.0);
  EXPECT_NEAR(w99[0], -1.45, 5e-3);
  EXPECT_NEAR(w99[1], -0.87, 5e-3);
  EXPECT_NEAR(w99[2], -0.29, 5e-3);
  EXPECT_NEAR(w99[3], 0.28, 5e-3);
  // gamma 1: every return is r, so G^ is 0 (exactly when the mean is exact,
  // else rounding noise over eps).
  for (double v : weighted_normalised(1.0, 5, 1.0)) EXPECT_EQ(v, 0.0);
  for (double v : weighted_normalised(1.0, 5, 0.7)) EXPECT_LT(std::abs(v), 1e-8);
  // Bob (r < 0): the signs flip.
  EXPECT_NEAR(weighted_normalised(0.1, 5, -0.5)[0], 0.506, 5e-4);
}

TEST(ReferenceQuirks, NormalisationIsPerEpisodeWithPopulationStdAndFloatEpsilon) {
  // Two episodes side by side: (1, 3) and (2, 2, 8); a one-step episode (5).
  const std::vector<double> G{1, 3, 2, 2, 8, 5};
  const std::vector<int> starts{0, 2, 5, 6};
  const auto n = selfplay::normalize_episode_returns(G, starts);
  const double eps = std::ldexp(1.0, -23);
  // (1, 3): mean 2, population std 1.
  EXPECT_DOUBLE_EQ(n[0], -1.0 / (1.0 + eps));
  EXPECT_DOUBLE_EQ(n[1], 1.0 / (1.0 + eps));
  // (2, 2, 8): mean 4, population std sqrt(24 / 3) = sqrt(8).
  EXPECT_DOUBLE_EQ(n[2], -2.0 / (std::sqrt(8.0) + eps));
  EXPECT_DOUBLE_EQ(n[4], 4.0 / (std::sqrt(8.0) + eps));
  EXPECT_EQ(n[5], 0.0);  // one step: zero
  EXPECT_THROW(selfplay::normalize_episode_returns(G, {0, 2}), selfplay::Error);
}

TEST(ReferenceQuirks, ActorGammaWeightScalesEachStepsActorTerm) {
  // Two actions with equal logits (log pi = log 1/2), values 0, returns
  // (1, 2) in one episode. Unweighted actor = -log(1/2) (1 + 2) = 3 ln 2;
  // with gamma = 0.5 weights (1, 0.5): -log(1/2) (1 + 1) = 2 ln 2. The
  // critic term does not change.
  selfplay::StepBuffer steps(envs::ObsKind::Dense, 1);
  const envs::Observation o = dense_obs({0.0});
  steps.add_step(o, nullptr, 0);
  steps.add_step(o, nullptr, 1);
  steps.add_reward(2.0);  // G = (0.5 * 2, 2) with gamma 0.5
  steps.end_episode();
  const TensorD logits = TensorD::leaf(Mat::Zero(2, 2), true);
  const TensorD values = TensorD::leaf(Mat::Zero(2, 1), true);
  Config c;
  c.gamma = 0.5;
  c.batch_size = 1;
  c.critic_lambda = 0.0;
  const double plain = selfplay::update_loss(c, steps, logits, values).actor;
  EXPECT_NEAR(plain, -std::log(0.5) * (1.0 + 2.0), 1e-12);
  c.actor_gamma_weight = true;
  EXPECT_NEAR(selfplay::update_loss(c, steps, logits, values).actor, -std::log(0.5) * (1.0 + 0.5 * 2.0), 1e-12);
  // The weights restart at 1 in every episode.
  EXPECT_EQ(selfplay::forward_discount_weights({0, 3, 5}, 0.5), (std::vector<double>{1, 0.5, 0.25, 1, 0.5}));
}

// ---------------------------------------------------------------------------
// Quirk 4: reward alignment in target episodes (B2)

TEST(ReferenceQuirks, ReferenceAlignmentShiftsRewardsByOneAndDropsTheLast) {
  // A MazeBase-like episode: -0.1, -0.1, then +1 at the goal; the previous
  // episode ended on the goal too, so the environment still holds +1.
  const std::vector<double> env_rewards{-0.1, -0.1, 1.0};
  auto credited = [&](selfplay::RewardAlignment a, double at_reset) {
    selfplay::RewardCredit credit(a, at_reset);
    std::vector<double> out;
    for (double r : env_rewards) out.push_back(credit.next(r));
    return out;
  };
  EXPECT_EQ(credited(selfplay::RewardAlignment::Aligned, 1.0), env_rewards);
  EXPECT_EQ(credited(selfplay::RewardAlignment::Reference, 1.0), (std::vector<double>{1.0, -0.1, -0.1}));
  EXPECT_EQ(credited(selfplay::RewardAlignment::Reference, 0.0), (std::vector<double>{0.0, -0.1, -0.1}));
  // With gamma 0.9 the first action's return: aligned -0.1 - 0.09 + 0.81 =
  // 0.62; reference 1 - 0.09 - 0.081 = 0.829 (the goal never counts).
  const auto g = [](const std::vector<double>& r) { return selfplay::discounted_returns(r, {0, 3}, 0.9)[0]; };
  EXPECT_NEAR(g(credited(selfplay::RewardAlignment::Aligned, 1.0)), 0.62, 1e-12);
  EXPECT_NEAR(g(credited(selfplay::RewardAlignment::Reference, 1.0)), 0.829, 1e-12);
}

// ---------------------------------------------------------------------------
// Quirk 6: relu(tanh(.)) features, tanh memory encodings (B5)

TEST(ReferenceQuirks, ReluTanhFeaturesAndTanhEncodings) {
  using selfplay::Activation;
  EXPECT_DOUBLE_EQ(selfplay::kernels::activate(0.5, Activation::ReluTanh), std::tanh(0.5));
  EXPECT_EQ(selfplay::kernels::activate(-0.5, Activation::ReluTanh), 0.0);
  EXPECT_EQ(selfplay::kernels::encoding_activation(Activation::ReluTanh), Activation::Tanh);
  EXPECT_EQ(selfplay::kernels::encoding_activation(Activation::Relu), Activation::Relu);

  // One-value observations, F = 2: W1 = [[1, 0], [-1, 0]], b1 = 0, input
  // [s ; g] = [0.5 ; 0]: pre-activation (0.5, -0.5), features
  // (tanh 0.5, 0), encodings (tanh 0.5, -tanh 0.5).
  selfplay::AgentSpec spec;
  spec.obs_dim = 1;
  spec.num_actions = 2;
  spec.features = 2;
  spec.activation = Activation::ReluTanh;
  std::mt19937_64 rng(3);
  selfplay::Agent<double> agent(spec, rng);
  agent.features.weight().value() = (Mat(2, 2) << 1, 0, -1, 0).finished();
  agent.features.bias().value() = Mat::Zero(1, 2);
  agent.refresh();
  const envs::Observation s = dense_obs({0.5}), g = dense_obs({0.0});
  selfplay::StepBuffer steps(envs::ObsKind::Dense, 1);
  steps.add_step(s, &g, 0);
  const double t = std::tanh(0.5);
  EXPECT_LT(max_abs_diff(agent.features_batch(steps).value(), (Mat(1, 2) << t, 0).finished()), 1e-15);
  EXPECT_LT(max_abs_diff(agent.encodings_batch(steps).value(), (Mat(1, 2) << t, -t).finished()), 1e-15);
  double e[2];
  agent.encode(s, g, e);  // the rollout's memory write
  EXPECT_DOUBLE_EQ(e[0], t);
  EXPECT_DOUBLE_EQ(e[1], -t);
}

// ---------------------------------------------------------------------------
// Quirk 7: the duplicated MazeBase grid (B9)

TEST(ReferenceQuirks, DuplicatedGridDoublesTheInput) {
  // D = 3 sparse observations, F = 2, W1[f][c] = (f + 1) * c / 100, b1 = 0.
  // s = {0, 2}, g = {1}: the input [s ; s ; g ; g] has ones at columns
  // 0, 2, 3, 5, 7, 10, so h_f = (f + 1) * 27 / 100 = (0.27, 0.54).
  selfplay::AgentSpec spec;
  spec.obs_kind = envs::ObsKind::SparseBinary;
  spec.obs_dim = 3;
  spec.num_actions = 2;
  spec.features = 2;
  spec.duplicate_obs = true;
  std::mt19937_64 rng(5);
  selfplay::Agent<double> agent(spec, rng);
  ASSERT_EQ(agent.features.weight().value().cols(), 12);
  Mat w(2, 12);
  for (int f = 0; f < 2; ++f) {
    for (int col = 0; col < 12; ++col) w(f, col) = (f + 1) * col / 100.0;
  }
  agent.features.weight().value() = w;
  agent.features.bias().value() = Mat::Zero(1, 2);
  agent.refresh();
  const envs::Observation s = sparse_obs(3, {0, 2}), g = sparse_obs(3, {1});
  selfplay::StepBuffer steps(envs::ObsKind::SparseBinary, 3);
  steps.add_step(s, &g, 0);
  steps.add_step(s, nullptr, 1);  // a target step: g = zeros
  const Mat x = Mat(selfplay::sparse_inputs<double>(steps, true));
  Mat expect = Mat::Zero(2, 12);
  for (int col : {0, 2, 3, 5, 7, 10}) expect(0, col) = 1;
  for (int col : {0, 2, 3, 5}) expect(1, col) = 1;
  EXPECT_EQ(x, expect);
  const Mat h = agent.features_batch(steps).value();
  EXPECT_LT(max_abs_diff(h, (Mat(2, 2) << 0.27, 0.54, 0.10, 0.20).finished()), 1e-14);
  double e[2];
  agent.encode(s, g, e);  // the rollout path reads the folded weights
  EXPECT_NEAR(e[0], 0.27, 1e-14);
  EXPECT_NEAR(e[1], 0.54, 1e-14);
  // Dense observations cannot be duplicated.
  spec.obs_kind = envs::ObsKind::Dense;
  EXPECT_THROW(selfplay::Agent<double>(spec, rng), selfplay::Error);
}

// ---------------------------------------------------------------------------
// Quirk 5: the dummy terminal step (B3), and the whole preset in the trainer

struct Counter : selfplay::Observer {
  std::vector<selfplay::SelfPlayRecord> selfplay;
  std::vector<selfplay::UpdateRecord> updates;
  std::vector<selfplay::TargetRecord> target;
  std::string log;
  void on_target(const selfplay::TargetRecord& r) override {
    target.push_back(r);
    log += selfplay::to_json_line(r) + "\n";
  }
  void on_selfplay(const selfplay::SelfPlayRecord& r) override {
    selfplay.push_back(r);
    log += selfplay::to_json_line(r) + "\n";
  }
  void on_update(const selfplay::UpdateRecord& r) override {
    updates.push_back(r);
    log += selfplay::to_json_line(r) + "\n";
  }
};

Config tiny_maze(bool dummy) {
  Config c;
  c.env = "mazebase-lightkey";
  c.setting = selfplay::Setting::SelfPlay;
  c.features = 8;
  c.batch_size = 8;
  c.target_ratio = 1;
  c.target_episodes = 8;
  c.dummy_terminal_step = dummy;
  return c;
}

TEST(ReferenceQuirks, DummyTerminalStepAddsOneStepPerAgentAndEpisode) {
  for (bool dummy : {false, true}) {
    Counter rec;
    selfplay::Trainer(tiny_maze(dummy)).run(rec);
    ASSERT_EQ(rec.selfplay.size(), 8u);
    int tA = 0, tB = 0, bob_episodes = 0;
    for (const auto& r : rec.selfplay) {
      tA += r.tA;
      tB += r.tB;
      bob_episodes += r.tB > 0 ? 1 : 0;
    }
    // The first updates are the self-play batch's: Alice's, then Bob's.
    ASSERT_GE(rec.updates.size(), 2u);
    const auto& alice = rec.updates[0];
    const auto& bob = rec.updates[1];
    ASSERT_EQ(alice.agent, "alice");
    ASSERT_EQ(bob.agent, "bob");
    EXPECT_EQ(alice.episodes, 8);
    EXPECT_EQ(alice.steps, tA + (dummy ? 8 : 0)) << dummy;
    // With the dummy step Bob has an episode even when he took no action.
    EXPECT_EQ(bob.episodes, dummy ? 8 : bob_episodes) << dummy;
    EXPECT_EQ(bob.steps, tB + (dummy ? 8 : 0)) << dummy;
  }
}

TEST(ReferencePreset, TrainsOnMazeBaseAndResumesExactly) {
  // Every switch at once, with memory (last-10) and bptt through the
  // duplicated, tanh-encoded episodes; then a resume mid-run writes what the
  // uninterrupted run writes (the stale target reward is checkpointed).
  Config c = selfplay::resolve_config({{"env", "mazebase-lightkey"},
                                       {"preset", "reference-code"},
                                       {"setting", "memory"},
                                       {"memory.grad", "bptt"},
                                       {"network.features", "8"},
                                       {"batch_size", "8"},
                                       {"schedule.target_ratio", "2"},
                                       {"target_episodes", "48"}});
  c.validate();
  Counter full;
  selfplay::Trainer(c).run(full);
  ASSERT_EQ(full.target.size(), 48u);
  for (const auto& u : full.updates) EXPECT_TRUE(std::isfinite(u.loss));

  const auto dir = std::filesystem::temp_directory_path() / ("msp_ref_resume_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto ck = dir / "ck.safetensors";
  Counter first, second;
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
  selfplay::Trainer resumed(c);
  resumed.load_checkpoint(ck);
  resumed.run(second);
  std::filesystem::remove_all(dir);
  EXPECT_FALSE(second.target.empty());
  EXPECT_EQ(first.log + second.log, full.log);
}

TEST(ReferencePreset, DuplicateGridNeedsASparseEnvironment) {
  Config c;
  c.env = "acrobot";
  c.duplicate_grid = true;
  EXPECT_THROW(selfplay::Trainer{c}, selfplay::ConfigError);
}

}  // namespace
