#include "io/file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace io {

namespace fs = std::filesystem;

std::string errno_text(int err) {
  char buf[256];
  // GNU strerror_r returns the message (maybe not in buf).
  return ::strerror_r(err, buf, sizeof buf);
}

Fd::~Fd() {
  if (fd_ >= 0) ::close(fd_);
}

Fd& Fd::operator=(Fd&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.release();
  }
  return *this;
}

int Fd::close() {
  const int rc = ::close(fd_);
  fd_ = -1;
  return rc;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + path.string() + ": " + errno_text(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error("cannot read " + path.string() + ": " + errno_text(errno));
  return ss.str();
}

int injected_write_error(const fs::path& path, std::int64_t new_size) {
  struct Rule {
    std::string text;
    std::int64_t bytes = -1;
  };
  static const Rule rule = [] {
    Rule r;
    const char* v = std::getenv("MSP_TEST_FULL_DISK");
    if (v == nullptr || *v == '\0') return r;
    const std::string s(v);
    const auto colon = s.rfind(':');
    try {
      if (colon == std::string::npos || colon == 0) throw std::invalid_argument(s);
      std::size_t used = 0;
      r.bytes = std::stoll(s.substr(colon + 1), &used);
      if (used != s.size() - colon - 1 || r.bytes < 0) throw std::invalid_argument(s);
      r.text = s.substr(0, colon);
    } catch (const std::exception&) {
      std::fprintf(stderr, "msp: warning: MSP_TEST_FULL_DISK=%s is not <text>:<bytes>; ignored\n", s.c_str());
      r.bytes = -1;
    }
    return r;
  }();
  if (rule.bytes < 0 || path.string().find(rule.text) == std::string::npos) return 0;
  return new_size > rule.bytes ? ENOSPC : 0;
}

bool is_atomic_write_temporary(const std::string& name) {
  return name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos;
}

void write_file_atomically(const fs::path& path, std::span<const unsigned char> bytes) {
  const std::string prefix = quoted(path.string()) + ": ";
  const std::string name = path.filename().string();
  if (name.empty() || name == "." || name == "..") throw Error(prefix + "not a file path");
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");

  static std::atomic<unsigned long> counter{0};
  const fs::path tmp =
      dir / ("." + name + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1)));
  const std::string tmp_text = tmp.string();
  auto fail = [&](const std::string& what, int err) {
    ::unlink(tmp_text.c_str());
    return Error(prefix + what + " " + quoted(tmp_text) + ": " + errno_text(err));
  };

  Fd fd(::open(tmp_text.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666));
  if (fd.get() < 0) {
    const int err = errno;  // nothing was created, so nothing to unlink
    throw Error(prefix + "cannot create temporary file " + quoted(tmp_text) + ": " + errno_text(err));
  }
  if (const int err = injected_write_error(path, static_cast<std::int64_t>(bytes.size())); err != 0) {
    throw fail("write failed (0 of " + std::to_string(bytes.size()) + " bytes written) on", err);
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t put = ::write(fd.get(), bytes.data() + done, bytes.size() - done);
    if (put < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      throw fail("write failed (" + std::to_string(done) + " of " + std::to_string(bytes.size()) + " bytes written) on",
                 err);
    }
    done += static_cast<std::size_t>(put);
  }
  if (::fsync(fd.get()) != 0) {
    const int err = errno;
    throw fail("fsync failed on", err);
  }
  if (fd.close() != 0) {
    const int err = errno;
    throw fail("close failed on", err);
  }
  if (::rename(tmp_text.c_str(), path.c_str()) != 0) {
    const int err = errno;
    throw fail("cannot rename over it", err);
  }
  // Make the rename itself durable. Some file systems cannot fsync a
  // directory (EINVAL); the rename is then as durable as they allow.
  Fd dfd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (dfd.get() < 0) {
    const int err = errno;
    throw Error(prefix + "written, but cannot open its directory to fsync it: " + errno_text(err));
  }
  if (::fsync(dfd.get()) != 0) {
    const int err = errno;
    if (err != EINVAL) throw Error(prefix + "written, but fsync of its directory failed: " + errno_text(err));
  }
}

void write_text_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, std::span(reinterpret_cast<const unsigned char*>(text.data()), text.size()));
}

AppendFile::AppendFile(const fs::path& path, std::int64_t truncate_to) : path_(path) {
  // O_NOFOLLOW: a symbolic link in the file's place is never followed (nor
  // truncated through).
  fd_ = Fd(::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644));
  if (fd_.get() < 0) throw Error("cannot open " + path.string() + ": " + errno_text(errno));
  if (::ftruncate(fd_.get(), truncate_to) != 0)
    throw Error("cannot truncate " + path.string() + ": " + errno_text(errno));
  if (::lseek(fd_.get(), truncate_to, SEEK_SET) < 0)
    throw Error("cannot seek " + path.string() + ": " + errno_text(errno));
  size_ = truncate_to;
}

void AppendFile::append(std::span<const char> bytes) {
  if (const int err = injected_write_error(path_, size_ + static_cast<std::int64_t>(bytes.size())); err != 0) {
    throw Error("cannot write " + path_.string() + ": " + errno_text(err));
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      // Roll back to the end of the last whole record (Note [append-only files]).
      if (::ftruncate(fd_.get(), size_) == 0) (void)::lseek(fd_.get(), size_, SEEK_SET);
      throw Error("cannot write " + path_.string() + ": " + errno_text(err));
    }
    done += static_cast<std::size_t>(n);
  }
  size_ += static_cast<std::int64_t>(bytes.size());
}

void AppendFile::sync() {
  if (::fsync(fd_.get()) != 0) throw Error("cannot sync " + path_.string() + ": " + errno_text(errno));
}

std::int64_t complete_lines_size(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return 0;
  in.seekg(0, std::ios::end);
  std::int64_t size = in.tellg();
  while (size > 0) {
    const std::int64_t len = std::min<std::int64_t>(4096, size);
    std::string buf(static_cast<std::size_t>(len), '\0');
    in.seekg(size - len);
    in.read(buf.data(), len);
    if (!in) throw Error("cannot read " + path.string() + ": " + errno_text(errno));
    const auto k = buf.rfind('\n');
    if (k != std::string::npos) return size - len + static_cast<std::int64_t>(k) + 1;
    size -= len;
  }
  return 0;
}

std::string tail(const fs::path& path, std::int64_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::int64_t size = in.tellg();
  if (size <= 0) return "";
  const std::int64_t len = std::min<std::int64_t>(size, max_bytes);
  std::string buf(static_cast<std::size_t>(len), '\0');
  in.seekg(size - len);
  in.read(buf.data(), len);
  if (!in) return "";
  return buf;
}

std::string last_line(const fs::path& path) {
  std::string buf = tail(path, 1 << 16);
  // Only complete lines: drop an unterminated tail.
  const auto end = buf.rfind('\n');
  if (end == std::string::npos) return "";
  buf.resize(end);
  while (!buf.empty()) {
    const auto k = buf.rfind('\n');
    std::string line = k == std::string::npos ? buf : buf.substr(k + 1);
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) return line;
    if (k == std::string::npos) break;
    buf.resize(k);
  }
  return "";
}

}  // namespace io
