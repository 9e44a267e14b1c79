#pragma once
/// StepBuffer: the steps one agent took in the episodes of one update batch,
/// stored flat so the update can re-evaluate them in one batched pass.
///
/// Inputs are `[s ; g]` rows of width 2D: for sparse (0/1) observations the
/// sorted indices of the ones (g's shifted by D), CSR style; for dense
/// observations the 2D values. Vectors are cleared, never shrunk, so after
/// the first batch a rollout allocates nothing.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <span>
#include <vector>

#include "envs/env.h"

namespace selfplay {

class StepBuffer {
 public:
  StepBuffer() = default;
  /// `obs_dim` D of one observation; inputs are 2D wide.
  StepBuffer(envs::ObsKind kind, int obs_dim) : sparse_(kind == envs::ObsKind::SparseBinary), dim_(obs_dim) { clear(); }

  bool sparse() const { return sparse_; }
  int obs_dim() const { return dim_; }
  int input_dim() const { return 2 * dim_; }

  void clear() {
    indices_.clear();
    row_ptr_.assign(1, 0);
    dense_.clear();
    actions_.clear();
    rewards_.clear();
    episode_start_.assign(1, 0);
  }

  /// Appends one step with input [s ; g] (`g` null: zeros) and its action;
  /// its reward starts at 0 (see add_reward).
  void add_step(const envs::Observation& s, const envs::Observation* g, int action) {
    if (sparse_) {
      for (std::int32_t j : s.indices()) indices_.push_back(j);
      if (g != nullptr) {
        for (std::int32_t j : g->indices()) indices_.push_back(j + dim_);
      }
      row_ptr_.push_back(static_cast<std::int64_t>(indices_.size()));
    } else {
      for (double v : s.values()) dense_.push_back(v);
      if (g != nullptr) {
        for (double v : g->values()) dense_.push_back(v);
      } else {
        dense_.insert(dense_.end(), static_cast<std::size_t>(dim_), 0.0);
      }
    }
    actions_.push_back(action);
    rewards_.push_back(0.0);
  }
  /// Adds `r` to the reward of the most recent step.
  void add_reward(double r) { rewards_.back() += r; }
  /// Closes the current episode (a no-op when it has no steps: an agent that
  /// took no action contributes no episode).
  void end_episode() {
    if (static_cast<int>(actions_.size()) > episode_start_.back()) {
      episode_start_.push_back(static_cast<int>(actions_.size()));
    }
  }
  /// Drops the steps of the open (unfinished) episode.
  void discard_open_episode();

  int steps() const { return static_cast<int>(actions_.size()); }
  int episodes() const { return static_cast<int>(episode_start_.size()) - 1; }
  /// Episode e spans steps [episode_start()[e], episode_start()[e + 1]).
  const std::vector<int>& episode_start() const { return episode_start_; }
  const std::vector<int>& actions() const { return actions_; }
  const std::vector<double>& rewards() const { return rewards_; }
  /// Sparse inputs: the indices of row i are indices()[row_ptr()[i] .. row_ptr()[i+1]).
  const std::vector<std::int32_t>& indices() const { return indices_; }
  const std::vector<std::int64_t>& row_ptr() const { return row_ptr_; }
  /// Dense inputs: row i is dense()[i * 2D .. (i + 1) * 2D).
  const std::vector<double>& dense() const { return dense_; }

 private:
  bool sparse_ = false;
  int dim_ = 0;
  std::vector<std::int32_t> indices_;
  std::vector<std::int64_t> row_ptr_;
  std::vector<double> dense_;
  std::vector<int> actions_;
  std::vector<double> rewards_;
  std::vector<int> episode_start_;
};

inline void StepBuffer::discard_open_episode() {
  const int keep = episode_start_.back();
  actions_.resize(static_cast<std::size_t>(keep));
  rewards_.resize(static_cast<std::size_t>(keep));
  if (sparse_) {
    row_ptr_.resize(static_cast<std::size_t>(keep) + 1);
    indices_.resize(static_cast<std::size_t>(row_ptr_.back()));
  } else {
    dense_.resize(static_cast<std::size_t>(keep) * static_cast<std::size_t>(2 * dim_));
  }
}

}  // namespace selfplay
