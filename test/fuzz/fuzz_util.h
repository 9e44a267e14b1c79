#pragma once
// Shared pieces of the libFuzzer targets (test/fuzz/README.md).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "selfplay/config.h"

namespace msp_fuzz {

/// The configuration of the seed checkpoint (fuzz_seeds writes it, fuzz_checkpoint
/// restores into a Trainer built from it): small, and with an LSTM memory so
/// that every checkpoint section (memory module and state, reservoir) exists.
inline selfplay::Config checkpoint_config() {
  selfplay::Config c;
  c.set("env", "acrobot");
  c.set("setting", "memory");
  c.set("memory.kind", "lstm");
  c.set("network.features", "4");
  c.set("batch_size", "4");
  c.set("target_episodes", "40");
  c.set("target_max_steps", "8");
  c.set("selfplay.t_max", "8");
  c.validate();
  return c;
}

/// A file holding the current input, for loaders whose entry point takes a
/// path (the same entry point `msp` calls). One per process, in the temp folder.
class InputFile {
 public:
  explicit InputFile(const std::string& suffix)
      : path_(std::filesystem::temp_directory_path() /
              ("msp_fuzz_" + std::to_string(::getpid()) + suffix)) {}
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) std::abort();  // the harness itself failed, not the code under test
    return path_;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace msp_fuzz
