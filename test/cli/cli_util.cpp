#include "cli/cli_util.h"

#include "io/zstd.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace msp_cli_test {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const char* msp_binary() {
  const char* env = std::getenv("MSP_TEST_BINARY");
  return env != nullptr && *env != '\0' ? env : MSP_BINARY;
}

Result run_msp(const std::string& args, const std::string& input) {
  ScratchDir io("io");
  const auto out = io.path() / "out", err = io.path() / "err", in = io.path() / "in";
  {
    std::ofstream f(in, std::ios::binary);
    f << input;
  }
  const std::string cmd = std::string("'") + msp_binary() + "' " + args + " <'" + in.string() + "' >'" + out.string() +
                          "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  Result r;
  if (WIFEXITED(status)) {
    r.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.code = 128 + WTERMSIG(status);
  }
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

namespace {

[[noreturn]] void exec_msp(const std::vector<std::string>& args) {
  std::vector<char*> argv{const_cast<char*>(msp_binary())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(msp_binary(), argv.data());
  ::_exit(127);
}

void redirect(int fd, const std::filesystem::path& p, int flags) {
  const int f = ::open(p.c_str(), flags, 0644);
  if (f >= 0) ::dup2(f, fd);
}

}  // namespace

int spawn_msp(const std::vector<std::string>& args, const std::filesystem::path& out,
              const std::filesystem::path& err) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    redirect(0, "/dev/null", O_RDONLY);
    redirect(1, out, O_WRONLY | O_CREAT | O_TRUNC);
    redirect(2, err, O_WRONLY | O_CREAT | O_TRUNC);
    exec_msp(args);
  }
  return pid;
}

int wait_exit(int pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

Result run_msp_argv(const std::vector<std::string>& args, const std::filesystem::path& cwd) {
  ScratchDir io("io");
  const auto out = io.path() / "out", err = io.path() / "err";
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
    redirect(0, "/dev/null", O_RDONLY);
    redirect(1, out, O_WRONLY | O_CREAT | O_TRUNC);
    redirect(2, err, O_WRONLY | O_CREAT | O_TRUNC);
    exec_msp(args);
  }
  Result r;
  r.code = wait_exit(pid);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

std::filesystem::path source_dir() { return MSP_SOURCE_DIR; }

namespace {

std::string text_of(const std::filesystem::path& plain) {
  const std::filesystem::path zst = plain.string() + ".zst";
  if (std::filesystem::exists(zst)) return io::zstd_decompress(slurp(zst), zst.string());
  return slurp(plain);
}

}  // namespace

std::filesystem::path log_file(const std::filesystem::path& run) {
  return std::filesystem::exists(run / "log.jsonl.zst") ? run / "log.jsonl.zst" : run / "log.jsonl";
}

std::string log_text(const std::filesystem::path& run) { return text_of(run / "log.jsonl"); }

std::string exploration_text(const std::filesystem::path& run) { return text_of(run / "exploration.jsonl"); }

std::map<std::string, ConfigLine> config_lines(const std::string& toml) {
  std::map<std::string, ConfigLine> out;
  std::istringstream in(toml);
  std::string line, table;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.front() == '[') {
      table = line.substr(1, line.size() - 2);
      continue;
    }
    const auto eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    std::string v = line.substr(eq + 3);
    std::string origin;
    if (const auto hash = v.find("  # "); hash != std::string::npos) {
      origin = v.substr(hash + 4);
      v = v.substr(0, hash);
    }
    if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'') && v.back() == v.front()) {
      v = v.substr(1, v.size() - 2);
    }
    out[(table.empty() ? "" : table + ".") + line.substr(0, eq)] = {v, origin};
  }
  return out;
}

std::map<std::string, std::string> config_values(const std::string& toml) {
  std::map<std::string, std::string> out;
  for (const auto& [k, l] : config_lines(toml)) out[k] = l.value;
  return out;
}

}  // namespace msp_cli_test
