#include "reports/plot.h"

#include <unistd.h>

#include <vector>

#include "io/process.h"

namespace reports {

namespace fs = std::filesystem;

namespace {

const char* kInstallHint =
    "install gnuplot (Debian: apt-get install gnuplot-nox, or scripts/install-deps.sh), pass --gnuplot PATH, "
    "or use --no-figures to write the report without drawing";

bool executable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

}  // namespace

fs::path find_gnuplot(const std::string& program) {
  if (program.empty()) throw PlotError(std::string("no gnuplot program given; ") + kInstallHint);
  if (program.find('/') != std::string::npos) {
    fs::path p = fs::absolute(program);
    if (!executable(p)) throw PlotError("gnuplot: " + p.string() + " is not an executable file; " + kInstallHint);
    return p;
  }
  fs::path p = io::find_on_path(program);  // not const: returned by move
  if (!p.empty()) return p;
  throw PlotError("gnuplot: '" + program + "' was not found on PATH; " + kInstallHint);
}

// Through the one child-process runner (Note [running a command],
// io/process.h): no shell parses the paths, the working directory is set for
// the child alone, and gnuplot's stderr comes back so that a failing script
// is reported with gnuplot's own message.
void run_gnuplot(const fs::path& gnuplot, const fs::path& dir, const std::string& script) {
  io::CommandOptions options;
  options.cwd = dir;
  options.keep_stdout = false;
  const io::CommandResult r = io::run_command({gnuplot.string(), script}, options);
  if (!r.started) throw PlotError("gnuplot: cannot start " + gnuplot.string() + ": " + r.error + "; " + kInstallHint);
  std::string err = r.err.substr(0, 16384);
  while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
  const std::string where = (dir / script).string();
  if (r.signal != 0) throw PlotError("gnuplot was killed by signal " + std::to_string(r.signal) + " on " + where);
  if (r.exit_code != 0) {
    throw PlotError("gnuplot failed (exit " + std::to_string(r.exit_code) + ") on " + where +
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

}  // namespace reports
