#pragma once
/// SHA-256 (FIPS 180-4), for the digests of the logs a report reads and of
/// the files an archive packs (`msp report`'s data of record, `msp archive`).
///
/// Note [own SHA-256]: none of the project's dependencies (Debian packages:
/// zlib, zstd, Eigen, fmt, ...) offers a SHA-256, and the digests must match
/// coreutils' `sha256sum`, so that a reader can check a deposited archive with
/// the tools every system has. It is the standard's algorithm, tested against
/// its published vectors and against `sha256sum`; it is not used for
/// security.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace io {

/// A streaming SHA-256: update() any number of times, then hex() once.
class Sha256 {
 public:
  Sha256();
  /// Adds `bytes` to the message.
  void update(std::string_view bytes);
  /// The digest of everything added, as 64 lower-case hex digits (as
  /// `sha256sum` prints it). Ends the message: call it once.
  std::string hex();

 private:
  void block(const unsigned char* p);
  std::array<std::uint32_t, 8> h_;
  std::array<unsigned char, 64> buf_{};
  std::size_t used_ = 0;
  std::uint64_t bytes_ = 0;
};

/// The SHA-256 of `bytes`, in hex.
std::string sha256_hex(std::string_view bytes);

/// The SHA-256 of the file's bytes, in hex, read in blocks. io::Error when
/// it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace io
