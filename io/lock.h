#pragma once
/// Advisory locks between processes: an flock(2) on a lock file.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <filesystem>

#include "io/file.h"

namespace io {

/// An exclusive flock(2) on a lock file, held for the object's lifetime; the
/// kernel drops it when the holder dies, even by SIGKILL.
class FileLock {
 public:
  /// Takes the lock on `path` (created if missing). `wait`: block until it is
  /// free; otherwise return with held() false if another process has it.
  /// io::Error if the file cannot be opened or locked.
  FileLock(const std::filesystem::path& path, bool wait);
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  /// Whether this object holds the lock.
  bool held() const { return held_; }

 private:
  Fd fd_;
  bool held_ = false;
};

/// Whether some process holds an flock on `path` (false when the file does
/// not exist).
bool is_locked(const std::filesystem::path& path);

}  // namespace io
