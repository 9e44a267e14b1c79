#pragma once
// A fresh folder under the system temp directory for one test, removed with
// everything in it when the test's ScratchDir goes out of scope. Shared by
// the test binaries that write files (cli, experiments, io).

#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>
#include <system_error>

namespace msp::test {

class ScratchDir {
 public:
  /// The folder is msp_TAG_PID_RANDOM, so that parallel tests (ctest -j) never share one.
  explicit ScratchDir(const std::string& tag) {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("msp_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace msp::test
