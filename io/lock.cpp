#include "io/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>

namespace io {

FileLock::FileLock(const std::filesystem::path& path, bool wait) {
  fd_ = Fd(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
  if (fd_.get() < 0) throw Error("cannot open " + path.string() + ": " + errno_text(errno));
  for (;;) {
    if (::flock(fd_.get(), LOCK_EX | (wait ? 0 : LOCK_NB)) == 0) {
      held_ = true;
      return;
    }
    if (errno == EINTR) continue;
    if (errno == EWOULDBLOCK) return;
    throw Error("cannot lock " + path.string() + ": " + errno_text(errno));
  }
}

bool is_locked(const std::filesystem::path& path) {
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return false;
  return ::flock(fd.get(), LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
}

}  // namespace io
