#include "io/zstd.h"

#define ZSTD_STATIC_LINKING_ONLY  // ZSTD_FRAMEHEADERSIZE_MIN
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "io/error.h"
#include "io/file.h"

namespace io {

namespace fs = std::filesystem;

namespace {

constexpr unsigned char kMagic[4] = {0x28, 0xB5, 0x2F, 0xFD};  // ZSTD_MAGICNUMBER, little-endian

std::string zstd_error(std::size_t code) { return ZSTD_getErrorName(code); }

struct CCtxFree {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxFree {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

}  // namespace

bool starts_like_zstd(std::string_view bytes) { return bytes.size() >= 4 && std::memcmp(bytes.data(), kMagic, 4) == 0; }

bool is_zstd_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char head[4] = {0, 0, 0, 0};
  in.read(head, 4);
  return in.gcount() == 4 && starts_like_zstd(std::string_view(head, 4));
}

std::string zstd_frame(std::string_view text, int level) {
  // One context per thread, reused: a frame per flush of a log is small, and
  // creating a context costs more than compressing 32 KiB at a low level.
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxFree> cctx(ZSTD_createCCtx());
  ZSTD_CCtx* c = cctx.get();
  ZSTD_CCtx_reset(c, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(c, ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 1);
  std::string out(ZSTD_compressBound(text.size()), '\0');
  const std::size_t n = ZSTD_compress2(c, out.data(), out.size(), text.data(), text.size());
  if (ZSTD_isError(n)) throw Error("zstd: cannot compress " + std::to_string(text.size()) + " bytes: " + zstd_error(n));
  out.resize(n);
  return out;
}

FrameWalk walk_frames(std::string_view bytes) {
  FrameWalk w;
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::size_t n = ZSTD_findFrameCompressedSize(bytes.data() + at, bytes.size() - at);
    if (ZSTD_isError(n)) {
      w.stop = zstd_error(n);
      break;
    }
    w.frames.push_back({static_cast<std::int64_t>(at), static_cast<std::int64_t>(n)});
    at += n;
  }
  w.complete = static_cast<std::int64_t>(at);
  return w;
}

std::string zstd_decompress(std::string_view bytes, const std::string& what) {
  std::unique_ptr<ZSTD_DCtx, DCtxFree> d(ZSTD_createDCtx());
  std::string out;
  std::string buf(ZSTD_DStreamOutSize(), '\0');
  ZSTD_inBuffer in{bytes.data(), bytes.size(), 0};
  std::size_t ret = 0;
  bool full = false;  // the last call filled the output: it may hold more
  while (in.pos < in.size || full) {
    ZSTD_outBuffer o{buf.data(), buf.size(), 0};
    ret = ZSTD_decompressStream(d.get(), &o, &in);
    if (ZSTD_isError(ret)) throw Error(what + ": " + zstd_error(ret) + " (near byte " + std::to_string(in.pos) + ")");
    out.append(buf.data(), o.pos);
    full = o.pos == o.size;
  }
  if (ret != 0) throw Error(what + ": its last zstd frame is incomplete (a torn or truncated file)");
  return out;
}

// ---------------------------------------------------------------------------

struct ZstdFileReader::Impl {
  fs::path path;
  std::ifstream file;
  std::unique_ptr<ZSTD_DCtx, DCtxFree> dctx{ZSTD_createDCtx()};
  std::string in_buf;
  ZSTD_inBuffer in{nullptr, 0, 0};
  std::int64_t in_base = 0;  ///< file offset of in_buf[0]
  std::string frame_text;    ///< the current frame's text, until it ends
  bool streaming = false;    ///< the current frame outgrew the buffer: handed out as it comes
  bool eof = false;
  std::string out_buf = std::string(ZSTD_DStreamOutSize(), '\0');
};

ZstdFileReader::ZstdFileReader(const fs::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->file.open(path, std::ios::binary);
  if (!impl_->file) throw Error("cannot read " + path.string() + ": " + errno_text(errno));
}

ZstdFileReader::~ZstdFileReader() = default;

bool ZstdFileReader::read(std::string& out) {
  constexpr std::size_t kStreamAbove = 1 << 20;
  Impl& m = *impl_;
  for (;;) {
    if (m.in.pos == m.in.size) {
      if (m.eof) break;
      m.in_base += static_cast<std::int64_t>(m.in.size);
      m.in_buf.resize(1 << 17);
      m.file.read(m.in_buf.data(), static_cast<std::streamsize>(m.in_buf.size()));
      m.in_buf.resize(static_cast<std::size_t>(m.file.gcount()));
      m.in = ZSTD_inBuffer{m.in_buf.data(), m.in_buf.size(), 0};
      if (m.in_buf.empty()) {
        m.eof = true;
        break;
      }
    }
    ZSTD_outBuffer o{m.out_buf.data(), m.out_buf.size(), 0};
    const std::size_t ret = ZSTD_decompressStream(m.dctx.get(), &o, &m.in);
    if (ZSTD_isError(ret)) {
      throw Error(m.path.string() + ": the zstd frame after byte " + std::to_string(complete_) +
                  " is corrupt: " + zstd_error(ret));
    }
    m.frame_text.append(m.out_buf.data(), o.pos);
    if (ret == 0) {  // the frame ended, its checksum verified
      complete_ = m.in_base + static_cast<std::int64_t>(m.in.pos);
      m.streaming = false;
      out += m.frame_text;
      m.frame_text.clear();
      return true;
    }
    if (m.frame_text.size() >= kStreamAbove) {
      m.streaming = true;
      out += m.frame_text;
      m.frame_text.clear();
      return true;
    }
  }
  // The end of the file: inside a frame if bytes followed the last complete one.
  const std::int64_t size = m.in_base + static_cast<std::int64_t>(m.in.size);
  if (size > complete_) {
    if (m.streaming) {
      throw Error(m.path.string() + ": its last zstd frame (from byte " + std::to_string(complete_) +
                  ") is truncated, after part of it was read");
    }
    torn_ = true;
  }
  return false;
}

// ---------------------------------------------------------------------------

std::string zstd_tail_text(const fs::path& path, std::size_t min_bytes) {
  constexpr std::int64_t kWindow = 4 << 20;
  const std::string bytes = tail(path, kWindow);
  std::string best;
  bool found = false;
  // Frame starts, from the end: the first candidate whose frames decode is
  // the last complete frame; earlier ones give more text.
  for (std::size_t p = bytes.size() < 4 ? 0 : bytes.size() - 4 + 1; p-- > 0;) {
    if (std::memcmp(bytes.data() + p, kMagic, 4) != 0) continue;
    const std::string_view rest(bytes.data() + p, bytes.size() - p);
    const FrameWalk w = walk_frames(rest);
    if (w.frames.empty()) continue;
    std::string text;
    try {
      text = zstd_decompress(rest.substr(0, static_cast<std::size_t>(w.complete)), path.string());
    } catch (const Error&) {
      continue;  // magic bytes inside compressed data, not a frame start
    }
    best = std::move(text);
    found = true;
    if (best.size() >= min_bytes) return best;
  }
  if (found) return best;
  // No frame start in the window (one large frame): decompress it all,
  // keeping the end, cut at a line start.
  ZstdFileReader reader(path);
  std::string all, piece;
  while (reader.read(piece)) {
    all += piece;
    piece.clear();
    if (all.size() > 8 * min_bytes + (1 << 20)) all.erase(0, all.size() - 4 * min_bytes);
  }
  if (all.size() <= min_bytes) return all;
  const std::size_t nl = all.rfind('\n', all.size() - min_bytes);
  return nl == std::string::npos ? all : all.substr(nl + 1);
}

}  // namespace io
