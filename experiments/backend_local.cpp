// The local backend: runs on this machine's cores, a pool of threads each
// taking the next run (the runner `msp experiment` always had).
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <iostream>
#include <mutex>
#include <thread>

#include <fmt/core.h>

#include "experiments/backend.h"
#include "experiments/progress.h"
#include "experiments/run_folder.h"

namespace experiments {

namespace {

class LocalBackend : public Backend {
 public:
  const char* name() const override { return "local"; }

  void start(const Plan& plan, const std::vector<std::size_t>& todo, const StartOptions& o) override {
    const Experiment& e = plan.experiment;
    const int jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    ProgressPrinter printer(o.quiet);
    std::atomic<std::size_t> next{0};
    std::atomic<int> done{0};
    std::mutex error_mu;
    std::exception_ptr first_error;
    const std::size_t n = o.selected > 0 ? o.selected : e.runs.size();
    const std::size_t skipped = n - todo.size();
    write_local_runs(plan, todo);  // Note [local experiment liveness] (backend.h)

    auto worker = [&] {
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= todo.size()) return;
        {
          std::lock_guard<std::mutex> l(error_mu);
          if (first_error || stop_requested() != 0) return;
        }
        const ExperimentRun& r = e.runs[todo[k]];
        RunOptions opts;
        opts.label = r.name;
        opts.on_progress = [&](const RunProgress& p) {
          printer.set_overall(fmt::format("[{}/{} runs done]", skipped + static_cast<std::size_t>(done.load()), n));
          printer.update(p);
        };
        try {
          run_in_dir(plan.run_dir(todo[k]), r.config, opts);
          ++done;
        } catch (...) {
          std::lock_guard<std::mutex> l(error_mu);
          if (!first_error) first_error = std::current_exception();
          return;
        }
      }
    };
    std::vector<std::thread> threads;
    for (int t = 0; t < std::min<int>(jobs, static_cast<int>(todo.size())); ++t) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
    printer.finish();
    if (const int sig = stop_requested(); sig != 0) {
      throw Interrupted(sig, std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + ": experiment " + e.name +
                                 " stopped, each unfinished run at a batch boundary with its checkpoint; `msp "
                                 "experiment` on " +
                                 plan.dir.string() + " again resumes them exactly");
    }
    if (first_error) std::rethrow_exception(first_error);
    if (!o.quiet) {
      std::cerr << fmt::format("msp: experiment {} finished: {} runs{} ({} already done) in {}\n", e.name, n,
                               o.selected > 0 ? fmt::format(" of {} (--only)", e.runs.size()) : "", skipped,
                               plan.dir.string());
    }
  }

  std::vector<RunState> states(const Plan& plan) override {
    // Note [local experiment liveness] (backend.h).
    const std::vector<std::string> live = live_local_runs(plan);
    std::vector<RunState> out;
    for (std::size_t i = 0; i < plan.experiment.runs.size(); ++i) {
      RunState s = folder_state(plan, i);
      const bool pending = s.kind == RunStateKind::Unstarted || s.kind == RunStateKind::Failed;
      if (pending && std::find(live.begin(), live.end(), plan.experiment.runs[i].name) != live.end()) {
        s.kind = RunStateKind::Queued;
        s.detail = "waiting for a core of the running msp experiment";
      }
      out.push_back(std::move(s));
    }
    return out;
  }
};

}  // namespace

std::unique_ptr<Backend> make_local_backend() { return std::make_unique<LocalBackend>(); }

}  // namespace experiments
