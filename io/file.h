#pragma once
/// Files: reading whole, writing atomically, appending whole lines, and
/// reading the end of a text file. Every failure is an io::Error naming the
/// path and the system's reason.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "io/error.h"

namespace io {

/// A file descriptor, closed on destruction.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd();
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  Fd(Fd&& o) noexcept : fd_(o.release()) {}
  Fd& operator=(Fd&& o) noexcept;
  int get() const { return fd_; }
  /// Gives up ownership.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  /// Closes now and returns close()'s result, which for a written file can
  /// be the first report of a failed write-back.
  int close();

 private:
  int fd_;
};

/// The whole content of the file at `path`. io::Error if it cannot be read.
std::string read_file(const std::filesystem::path& path);

/// Note [atomic writes]: `bytes` go to a temporary of their own in the same
/// folder (".NAME.tmp.PID.N", created with O_EXCL), which is fsync'ed,
/// renamed over `path`, and the folder fsync'ed: `path` holds its old
/// content or the new, complete and durable, and two writers never share a
/// temporary. On failure the temporary is removed and io::Error says which
/// step failed ("'PATH': write failed (K of N bytes written) on 'TMP': No
/// space left on device"). The one atomic writer of msp: checkpoints, text
/// files, reports.
void write_file_atomically(const std::filesystem::path& path, std::span<const unsigned char> bytes);
/// The same for text.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

/// Whether `name` is the name of a temporary write_file_atomically leaves
/// behind when its process dies midway.
bool is_atomic_write_temporary(const std::string& name);

/// Note [append-only files]: a file appended in whole records (lines, or
/// frames of a compressed log), each by one write(2), after a truncation to
/// a known size on open. A write that fails midway (full disk, file size
/// limit) is rolled back to the previous record's end before io::Error is
/// thrown, so the file never keeps a torn record.
class AppendFile {
 public:
  /// Opens (creating it if missing; never through a symbolic link) and
  /// truncates to `truncate_to` bytes.
  AppendFile(const std::filesystem::path& path, std::int64_t truncate_to);
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;
  /// Appends `bytes` whole, or rolls back and throws.
  void append(std::span<const char> bytes);
  void append(const std::string& bytes) { append(std::span<const char>(bytes.data(), bytes.size())); }
  /// fsync(2).
  void sync();
  /// The size after the last successful append.
  std::int64_t size() const { return size_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  Fd fd_;
  std::int64_t size_ = 0;
};

/// Note [write fault injection]: a testing aid, not a feature. With
/// MSP_TEST_FULL_DISK=<text>:<bytes> in the environment, every write of this
/// layer (AppendFile, write_file_atomically) to a path containing <text>
/// fails with ENOSPC, as a full disk would, once that file would grow beyond
/// <bytes>. Tests use it to fill a "disk" at a chosen write of a chosen file
/// (docs/reliability.md); a malformed value is ignored with one warning.
/// Returns the errno a write of `path` to `new_size` bytes must fail with
/// (0: none).
int injected_write_error(const std::filesystem::path& path, std::int64_t new_size);

/// The size of a text file up to the end of its last complete line (0 if it
/// does not exist), so that an append never continues a torn line.
std::int64_t complete_lines_size(const std::filesystem::path& path);

/// The last `max_bytes` (or fewer) bytes of a file; "" if it cannot be read.
std::string tail(const std::filesystem::path& path, std::int64_t max_bytes);

/// The last complete, non-empty line of a text file ("" if none), read from
/// its last 64 KiB; trailing spaces and a '\r' are dropped.
std::string last_line(const std::filesystem::path& path);

}  // namespace io
