#pragma once
/// Replaying the golden traces of test/data/reference/ against our
/// environments: classic control (gym 0.10.5) and MazeBase LightKey layouts.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace envs {

/// One environment's result within a replayed trace file.
struct ReplayEnvResult {
  std::string env;  ///< e.g. "acrobot", "mazebase-lightkey"
  int episodes = 0;
  long long steps = 0;
  double worst_deviation = 0.0;  ///< largest absolute difference seen (0 for exact fields)
  int mismatches = 0;
};

/// What replaying a whole trace file found.
struct ReplayReport {
  std::string layout;  ///< "classic-control" or "mazebase-lightkey"
  std::vector<ReplayEnvResult> envs;
  /// Human-readable descriptions of the first mismatches, each naming the
  /// environment, episode and step.
  std::vector<std::string> mismatches;
  bool ok() const { return mismatches.empty(); }
};

/// Which of the two layouts a parsed trace file has; throws ParseError if neither.
std::string detect_trace_layout(const nlohmann::json& doc);

/// Replays a classic-control trace document (layout: test/data/reference/README.md):
/// one-step checks within 1e-12 and full rollouts within 1e-9 (angles
/// modulo 2 pi), rewards, terminal flags and lengths exact. Throws
/// ParseError on missing or mistyped fields.
ReplayReport replay_classic_control(const nlohmann::json& doc);

/// Replays a MazeBase LightKey trace document (layout:
/// test/data/reference/README.md): map from items and from seed, display, then every step's fields.
ReplayReport replay_mazebase(const nlohmann::json& doc);

/// Reads, parses, detects and replays a trace file. Throws ParseError (with
/// the file name and the reason) when the file cannot be read or parsed.
ReplayReport replay_trace_file(const std::filesystem::path& path);

}  // namespace envs
