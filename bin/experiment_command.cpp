// `msp experiment FILE.toml`: a grid of settings x seeds, in parallel,
// resumable, one run folder each.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <span>
#include <sstream>
#include <thread>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "bin/commands.h"
#include "bin/config_file.h"
#include "bin/experiment.h"
#include "bin/progress.h"
#include "bin/run_dir.h"
#include "nn/safetensors.h"

namespace msp_cli {

namespace fs = std::filesystem;

namespace {

struct ExperimentArgs {
  std::string file;
  std::string out;
  int jobs = 0;
  bool quiet = false;
};

// Note [experiment lock]
// Two `msp experiment` processes writing the same runs would interleave their
// logs. The first takes an exclusive flock(2) on DIR/.lock for its lifetime;
// the kernel releases it when the process dies, even by SIGKILL, so a crash
// never leaves a stale lock behind.
class FolderLock {
 public:
  explicit FolderLock(const fs::path& dir) {
    const fs::path p = dir / ".lock";
    fd_ = ::open(p.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd_ < 0) throw IoError("cannot open " + p.string() + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw Exit{kBadInput, "experiment: " + dir.string() +
                                " is in use by another msp experiment (lock " + p.string() + " is held)"};
    }
  }
  ~FolderLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// fsync'ed temporary + rename (nn's atomic writer): a kill or power cut leaves
// the old content or the new, never a half-written file that a restart would
// take for "another experiment".
void write_atomically(const fs::path& p, const std::string& text) {
  try {
    nn::safetensors::write_file_atomically(
        p.string(), std::span(reinterpret_cast<const unsigned char*>(text.data()), text.size()));
  } catch (const nn::Error& e) {
    throw IoError(e.what());
  }
}

// Whether two experiments have the same runs: names, folders and resolved
// configurations (Note [experiment identity]).
bool same_runs(const Experiment& a, const Experiment& b) {
  if (a.runs.size() != b.runs.size()) return false;
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    const ExperimentRun& x = a.runs[i];
    const ExperimentRun& y = b.runs[i];
    if (x.name != y.name || x.dir != y.dir || x.config.to_key_values() != y.config.to_key_values()) return false;
  }
  return true;
}

void write_manifest(const fs::path& dir, const Experiment& e) {
  nlohmann::ordered_json j;
  j["name"] = e.name;
  j["runs"] = nlohmann::json::array();
  for (const auto& r : e.runs) {
    nlohmann::ordered_json x;
    x["name"] = r.name;
    x["setting"] = r.setting;
    x["seed"] = r.seed;
    x["dir"] = r.dir.string();
    j["runs"].push_back(x);
  }
  write_atomically(dir / "experiment.json", j.dump(2) + "\n");
}

void run_experiment(const ExperimentArgs& a) {
  const Experiment e = load_experiment(a.file);
  const fs::path dir = a.out.empty() ? fs::path("runs") / e.name : fs::path(a.out);
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the experiment folder " + dir.string() + ": " + ec.message());
  }
  FolderLock lock(dir);
  const fs::path copy = dir / "experiment.toml";
  if (fs::exists(copy)) {
    std::ifstream in(copy, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    if (ss.str() != e.text) {
      // Note [experiment identity]: what must match is the runs the file
      // means (their names and resolved configurations), not its text: a
      // file that lost keys now set by environment defaults, or gained a
      // comment, still resumes its folder. The copy is then replaced by the
      // current file, whose [report] table `msp report` reads.
      if (!same_runs(load_experiment(copy), e)) {
        throw Exit{kBadInput, "experiment: " + dir.string() + " holds another experiment (" + copy.string() +
                                  " resolves to other runs than " + a.file + "); use another --out folder"};
      }
      write_atomically(copy, e.text);
    }
  } else {
    write_atomically(copy, e.text);
  }
  write_manifest(dir, e);

  const int jobs = a.jobs > 0 ? a.jobs : std::max(1u, std::thread::hardware_concurrency());
  ProgressPrinter printer(a.quiet);
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0}, skipped{0};
  std::mutex error_mu;
  std::exception_ptr first_error;
  const std::size_t n = e.runs.size();

  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      {
        std::lock_guard<std::mutex> l(error_mu);
        if (first_error) return;
      }
      const ExperimentRun& r = e.runs[i];
      RunOptions opts;
      opts.label = r.name;
      opts.on_progress = [&](const RunProgress& p) {
        printer.set_overall(fmt::format("[{}/{} runs done]", done.load(), n));
        printer.update(p);
      };
      try {
        if (run_in_dir(dir / r.dir, r.config, opts) == RunStatus::AlreadyFinished) ++skipped;
        ++done;
      } catch (...) {
        std::lock_guard<std::mutex> l(error_mu);
        if (!first_error) first_error = std::current_exception();
        return;
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(n)); ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  printer.finish();
  if (first_error) std::rethrow_exception(first_error);
  if (!a.quiet) {
    std::cerr << fmt::format("msp: experiment {} finished: {} runs ({} already done) in {}\n", e.name, n,
                             skipped.load(), dir.string());
  }
}

}  // namespace

void add_experiment_command(CLI::App& app) {
  auto args = std::make_shared<ExperimentArgs>();
  auto* cmd = app.add_subcommand("experiment", "Run a grid of settings x seeds, in parallel and resumable");
  cmd->add_option("file", args->file, "Experiment TOML file (see configs/)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", args->out, "Experiment folder (default: runs/<experiment name>)");
  cmd->add_option("--jobs,-j", args->jobs, "Runs in parallel (default: all cores)");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress display");
  cmd->footer(
      "Examples:\n"
      "  msp experiment configs/demo.toml --out runs/demo\n"
      "  msp experiment configs/paper-mazebase.toml -j 2\n"
      "  msp report runs/demo\n"
      "Started again on the same folder, it skips finished runs and resumes unfinished ones exactly.\n"
      "Exit codes: 0 done, 2 bad input (or the folder is in use), 3 non-finite loss/gradient/parameter,\n"
      "4 an output could not be written (unwritable folder, full disk).");
  cmd->callback([args] { run_experiment(*args); });
}

}  // namespace msp_cli
