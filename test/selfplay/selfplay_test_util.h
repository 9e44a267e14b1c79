#pragma once
/// Helpers shared by the selfplay tests. They live here, not as file-local
/// copies, because the unity build (MSP_UNITY) merges the test files of a
/// target into one translation unit, where two file-local definitions of one
/// name clash (CMakeLists.txt, Note [unity build]).

#include <algorithm>
#include <sstream>
#include <vector>

#include "envs/env.h"
#include "selfplay/records.h"

namespace selfplay_test {

/// An Observer that keeps every record and the JSON Lines log they make.
struct Recorder : selfplay::Observer {
  std::vector<selfplay::TargetRecord> target;
  std::vector<selfplay::SelfPlayRecord> selfplay;
  std::vector<selfplay::UpdateRecord> updates;
  std::ostringstream log;
  void on_target(const selfplay::TargetRecord& r) override {
    target.push_back(r);
    log << selfplay::to_json_line(r) << '\n';
  }
  void on_selfplay(const selfplay::SelfPlayRecord& r) override {
    selfplay.push_back(r);
    log << selfplay::to_json_line(r) << '\n';
  }
  void on_update(const selfplay::UpdateRecord& r) override {
    updates.push_back(r);
    log << selfplay::to_json_line(r) << '\n';
  }
};

/// A dense observation holding `v`.
inline envs::Observation dense_obs(const std::vector<double>& v) {
  envs::Observation o(envs::ObsKind::Dense, static_cast<int>(v.size()), 0);
  std::copy(v.begin(), v.end(), o.values().begin());
  return o;
}

}  // namespace selfplay_test
