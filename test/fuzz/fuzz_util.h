#pragma once
// Shared pieces of the libFuzzer targets (test/fuzz/README.md).

#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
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

// Note [input file in memory]
// fuzz_config and fuzz_trace call the loaders by path, the entry points msp
// itself calls, so each input has to be a file. It used to be a regular file
// in the temp folder, truncated and rewritten for every input: on ext4 (the
// development machine's /tmp) a file truncated to zero and rewritten is
// flushed to disk when it is closed (auto_da_alloc), so every input cost a
// disk write and a wait for it, and the two targets ran at a tenth of the
// in-memory targets' speed (docs/reliability.md, "Fuzzing"). The file is now
// a memfd: the same bytes behind a path (/proc/self/fd/N) that open() and
// std::ifstream read like any file, with no disk behind it.

/// A file holding the current input, for loaders whose entry point takes a
/// path (the same entry point `msp` calls). An anonymous in-memory file
/// (memfd_create), one per target process; see Note [input file in memory].
class InputFile {
 public:
  /// `name` only labels the memfd (it shows in /proc/self/fd/N's link).
  explicit InputFile(const char* name) : fd_(::memfd_create(name, MFD_CLOEXEC)) {
    if (fd_ < 0) std::abort();  // the harness itself failed, not the code under test
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~InputFile() { ::close(fd_); }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  /// Replaces the file's content with `data` and returns its path.
  const std::filesystem::path& write(const std::uint8_t* data, std::size_t size) {
    if (::ftruncate(fd_, 0) != 0) std::abort();
    std::size_t done = 0;
    while (done < size) {
      const ::ssize_t n = ::pwrite(fd_, data + done, size - done, static_cast<::off_t>(done));
      if (n <= 0) std::abort();
      done += static_cast<std::size_t>(n);
    }
    return path_;
  }

 private:
  int fd_;
  std::filesystem::path path_;
};

}  // namespace msp_fuzz
