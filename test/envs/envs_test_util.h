#pragma once
// Helpers shared by the envs tests: substring checks, a MazeBase observation
// as a list of indices, and a temporary file.

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "envs/mazebase_lightkey.h"

namespace envs_test {

inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// The sparse observation of `env`: its nonzero indices.
inline std::vector<std::int32_t> obs_of(const envs::MazeBaseLightKey& env) {
  envs::Observation o = env.make_observation();
  env.observe(o);
  return {o.indices().begin(), o.indices().end()};
}

/// A temporary file with the given contents, removed at scope exit. The name
/// is unique per process and per file: CTest runs tests in parallel processes.
class TempFile {
 public:
  explicit TempFile(const std::string& contents)
      : path_(std::filesystem::temp_directory_path() /
              ("msp_envs_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".json")) {
    std::ofstream(path_, std::ios::binary) << contents;
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

}  // namespace envs_test
