#include "io/process.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <sstream>

#include "io/error.h"
#include "io/file.h"

// POSIX has the program declare it; glibc's <unistd.h> does too, but only
// under _GNU_SOURCE, which g++ happens to define.
extern char** environ;  // NOLINT(readability-redundant-declaration)

namespace io {

namespace fs = std::filesystem;

namespace {

// An unlinked temporary file: its descriptor stays valid, its name is gone.
Fd anonymous_file() {
  char name[] = "/tmp/msp-cmd.XXXXXX";
  Fd fd(::mkostemp(name, O_CLOEXEC));
  if (fd.get() < 0) throw Error(std::string("cannot create a temporary file in /tmp: ") + errno_text(errno));
  ::unlink(name);
  return fd;
}

std::string read_all(int fd) {
  std::string s;
  char buf[4096];
  ::lseek(fd, 0, SEEK_SET);
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    s.append(buf, static_cast<std::size_t>(n));
  }
  return s;
}

struct SpawnActions {
  posix_spawn_file_actions_t a{};
  SpawnActions() { posix_spawn_file_actions_init(&a); }
  ~SpawnActions() { posix_spawn_file_actions_destroy(&a); }
  SpawnActions(const SpawnActions&) = delete;
  SpawnActions& operator=(const SpawnActions&) = delete;
};

}  // namespace

CommandResult run_command(const std::vector<std::string>& argv, const CommandOptions& options) {
  CommandResult r;
  if (argv.empty()) {
    r.error = "no program";
    return r;
  }
  Fd out = anonymous_file();
  Fd err = anonymous_file();
  SpawnActions actions;
  if (!options.cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions.a, options.cwd.c_str());
  posix_spawn_file_actions_addopen(&actions.a, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  if (options.keep_stdout) {
    posix_spawn_file_actions_adddup2(&actions.a, out.get(), STDOUT_FILENO);
  } else {
    posix_spawn_file_actions_addopen(&actions.a, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  }
  posix_spawn_file_actions_adddup2(&actions.a, err.get(), STDERR_FILENO);
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  cargs.reserve(args.size() + 1);
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, args[0].c_str(), &actions.a, nullptr, cargs.data(), environ);
  if (rc != 0) {
    r.error = errno_text(rc);
    return r;
  }
  r.started = true;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      r.error = std::string("waitpid failed: ") + errno_text(errno);
      return r;
    }
  }
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.out = read_all(out.get());
  r.err = read_all(err.get());
  return r;
}

fs::path find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    fs::path p = fs::absolute(fs::path(dir) / name);  // not const: returned by move
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

fs::path self_executable() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("cannot find this program's path (/proc/self/exe): " + ec.message());
  return p;
}

}  // namespace io
