#pragma once
/// Files of concatenated zstd frames (RFC 8878: concatenated frames decode to
/// the concatenated content), the format of msp's compressed logs.
///
/// Note [framed zstd files]: a writer compresses whole records (lines) into
/// one frame at a time, content checksum and content size on, and appends
/// each frame with one write(2) (io::AppendFile). A crash can leave at most
/// a torn last frame; the readers here never return the text of a frame
/// that did not end (or whose checksum fails), and say where the complete
/// frames end so that a writer can cut the rest off. A single-frame file
/// made by the `zstd` command line reads the same way.

#include "io/cxx20.h"  // first: a consumer built as C++17 stops there

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace io {

/// The zstd magic number that starts every frame, as the file's first bytes.
bool starts_like_zstd(std::string_view bytes);
/// Whether the file at `path` starts with the zstd magic number.
bool is_zstd_file(const std::filesystem::path& path);

/// `text` as one zstd frame (checksum and content size on) at `level`.
std::string zstd_frame(std::string_view text, int level);

/// The whole decompressed content of `bytes` (any number of frames).
/// io::Error naming `what` for a corrupt, torn or checksum-failing frame.
std::string zstd_decompress(std::string_view bytes, const std::string& what);

/// One frame of a framed file.
struct FrameSpan {
  std::int64_t offset = 0;  ///< where it starts
  std::int64_t size = 0;    ///< its compressed bytes
};

/// The complete frames at the start of `bytes`, found from their headers and
/// block headers alone (nothing is decompressed, checksums are not checked):
/// `complete` bytes are covered by them; what follows (if anything) is not a
/// whole frame, and `stop` says why.
struct FrameWalk {
  std::vector<FrameSpan> frames;
  std::int64_t complete = 0;
  std::string stop;  ///< empty when the frames end exactly at the end
};
FrameWalk walk_frames(std::string_view bytes);

/// Reads a file of concatenated zstd frames as a stream of text, frame by
/// frame: read() hands out the text of complete, checksum-verified frames
/// only (Note [framed zstd files]); a torn last frame is not handed out
/// (torn() then says so). Frames larger than 1 MiB of text (a single-frame
/// file made by the `zstd` tool) are handed out as they decompress, and a
/// torn one of those is an io::Error, since part of it was already read.
class ZstdFileReader {
 public:
  /// io::Error if the file cannot be opened.
  explicit ZstdFileReader(const std::filesystem::path& path);
  ~ZstdFileReader();
  ZstdFileReader(const ZstdFileReader&) = delete;
  ZstdFileReader& operator=(const ZstdFileReader&) = delete;
  /// Appends the next piece of text to `out`; false at the end of the
  /// complete frames. io::Error for a corrupt frame or a failed checksum,
  /// naming the file and the frame's byte offset.
  bool read(std::string& out);
  /// Whether bytes after the last complete frame were left unread.
  bool torn() const { return torn_; }
  /// The byte offset where the complete frames read so far end.
  std::int64_t complete_bytes() const { return complete_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool torn_ = false;
  std::int64_t complete_ = 0;
};

/// The end of a framed file's text, for reading the end of a compressed log
/// without decompressing it all: the text of its last complete frame and of
/// the frames before it until at least `min_bytes` are there ("" when it has
/// no complete frame). A file whose frames cannot be found from its end (one
/// large frame, made by the `zstd` tool) is decompressed whole and its last
/// `min_bytes` or more returned, starting at a line start.
std::string zstd_tail_text(const std::filesystem::path& path, std::size_t min_bytes);

}  // namespace io
