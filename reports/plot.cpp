#include "bin/plot.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

namespace msp_cli {

namespace fs = std::filesystem;

namespace {

const char* kInstallHint =
    "install gnuplot (Debian: apt-get install gnuplot-nox, or scripts/install-deps.sh), pass --gnuplot PATH, "
    "or use --no-figures to write the report without drawing";

bool executable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

// Closes a file descriptor once.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Frees posix_spawn's attribute objects on every exit path.
struct SpawnActions {
  posix_spawn_file_actions_t a;
  SpawnActions() { posix_spawn_file_actions_init(&a); }
  ~SpawnActions() { posix_spawn_file_actions_destroy(&a); }
  SpawnActions(const SpawnActions&) = delete;
  SpawnActions& operator=(const SpawnActions&) = delete;
};

}  // namespace

fs::path find_gnuplot(const std::string& program) {
  if (program.empty()) throw PlotError(std::string("no gnuplot program given; ") + kInstallHint);
  if (program.find('/') != std::string::npos) {
    fs::path p = fs::absolute(program);
    if (!executable(p)) throw PlotError("gnuplot: " + p.string() + " is not an executable file; " + kInstallHint);
    return p;
  }
  const char* path = std::getenv("PATH");
  std::stringstream ss(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    fs::path p = fs::absolute(fs::path(dir) / program);
    if (executable(p)) return p;
  }
  throw PlotError("gnuplot: '" + program + "' was not found on PATH; " + kInstallHint);
}

// Note [running gnuplot]
// posix_spawn rather than system(): no shell parses the paths, the child's
// working directory is set by a file action (glibc's addchdir_np) instead of
// a chdir() in this process, and gnuplot's stderr comes back through a pipe
// so a failing script is reported with gnuplot's own message.
void run_gnuplot(const fs::path& gnuplot, const fs::path& dir, const std::string& script) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw PlotError(std::string("gnuplot: pipe failed: ") + std::strerror(errno));
  Fd read_end{fds[0]}, write_end{fds[1]};
  SpawnActions actions;
  posix_spawn_file_actions_addchdir_np(&actions.a, dir.c_str());
  posix_spawn_file_actions_addopen(&actions.a, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions.a, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions.a, write_end.fd, STDERR_FILENO);
  std::string prog = gnuplot.string(), arg = script;
  std::vector<char*> argv{prog.data(), arg.data(), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, prog.c_str(), &actions.a, nullptr, argv.data(), environ);
  ::close(write_end.fd);
  write_end.fd = -1;
  if (rc != 0) throw PlotError("gnuplot: cannot start " + prog + ": " + std::strerror(rc) + "; " + kInstallHint);
  std::string err;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(read_end.fd, buf, sizeof buf);
    if (n > 0) {
      if (err.size() < 16384) err.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError(std::string("gnuplot: waitpid failed: ") + std::strerror(errno));
  }
  while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
  const std::string where = (dir / script).string();
  if (WIFSIGNALED(status)) {
    throw PlotError("gnuplot was killed by signal " + std::to_string(WTERMSIG(status)) + " on " + where);
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw PlotError("gnuplot failed (exit " + std::to_string(WEXITSTATUS(status)) + ") on " + where +
                    (err.empty() ? std::string() : ":\n" + err));
  }
}

std::string gp_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'')
      out += "''";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

}  // namespace msp_cli
