// The Slurm backend: one job array per submission, one task per run, each
// task `msp train --resume RUN_DIR` (docs/cluster.md).
#include <fcntl.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include <fmt/core.h>

#include "experiments/backend.h"
#include "experiments/config_file.h"
#include "experiments/error.h"
#include "experiments/names.h"
#include "experiments/progress.h"
#include "experiments/run_folder.h"
#include "io/file.h"
#include "io/process.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

// Note [the job script]
// One file, DIR/slurm.sbatch, holds everything a submission is: the #SBATCH
// options (the array of unfinished runs, one CPU per task, --sbatch-arg
// lines), the run folders in plan order (task i trains run i) and the msp
// binary. It is kept and readable, so `sbatch DIR/slurm.sbatch` by hand
// submits the same array again; a task whose run is already finished exits
// 0 at once (msp train --resume finds summary.json). Each task appends its
// start and its exit code to RUN_DIR/slurm.log, which is where `status`
// learns a task's exit code on clusters without accounting (sacct), and
// Slurm's own output (msp's stderr, and slurmstepd's "CANCELLED ... DUE TO
// TIME LIMIT") goes to DIR/slurm/<job>_<task>.out.

std::string first_line(const std::string& text) {
  std::stringstream ss(text);
  std::string line, last;
  while (std::getline(ss, line)) {
    if (!line.empty()) return line;
  }
  return "";
}

// "0-3,5,7-8" for sorted indices.
std::string array_spec(const std::vector<std::size_t>& idx) {
  std::string s;
  for (std::size_t k = 0; k < idx.size();) {
    std::size_t j = k;
    while (j + 1 < idx.size() && idx[j + 1] == idx[j] + 1) ++j;
    if (!s.empty()) s += ",";
    s += j == k ? std::to_string(idx[k]) : fmt::format("{}-{}", idx[k], idx[j]);
    k = j + 1;
  }
  return s;
}

std::string user_name() {
  const passwd* pw = ::getpwuid(::geteuid());
  return pw != nullptr ? pw->pw_name : std::to_string(::geteuid());
}

bool has_option(const std::vector<std::string>& args, const std::string& long_name, const std::string& short_name) {
  for (const auto& a : args) {
    if (a == long_name || a.rfind(long_name + "=", 0) == 0) return true;
    if (!short_name.empty() && a.rfind(short_name, 0) == 0) return true;
  }
  return false;
}

// Note [job script quoting]: every value a user chose reaches the script
// escaped for where it lands: #SBATCH words by sbatch_word (sbatch's own
// line parser), file name patterns by slurm_literal_pattern, bash words by
// sh_quote, comments by comment_text; what has no escape (a control
// character in an #SBATCH line) is refused before anything is written.
// Names and labels are already plain (Note [one rule for names], names.h).
// SlurmCli.HostileNamesAndPathsStayInTheirPlaceInTheJobScript parses a
// script written for hostile paths back, line by line.
std::string job_script(const Plan& plan, const std::vector<std::size_t>& todo, const StartOptions& o,
                       const fs::path& msp) {
  const Experiment& e = plan.experiment;
  const fs::path dir = fs::absolute(plan.dir).lexically_normal();
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# msp experiment \"{}\": {} runs, one Slurm array task per run (task i trains run i).\n",
                   comment_text(e.name), e.runs.size());
  s += "# Written by `msp experiment --backend slurm`, which submits it with `sbatch`; submitting it\n";
  s += "# again by hand runs the same array (tasks of finished runs exit at once). Each task holds\n";
  s += "# its run folder's lock: a requeued or duplicated task waits, then resumes or finds it done.\n";
  s += "# Exact resume (msp train --resume) makes preemption, --requeue and time limits safe.\n";
  s += fmt::format("#SBATCH --job-name={}\n", sbatch_word("msp-" + e.name, "experiment.name"));
  std::string array = array_spec(todo);
  if (o.max_parallel > 0) array += fmt::format("%{}", o.max_parallel);
  s += fmt::format("#SBATCH --array={}\n", array);
  s += "#SBATCH --ntasks=1\n";
  if (!has_option(o.sbatch_args, "--cpus-per-task", "-c")) s += "#SBATCH --cpus-per-task=1\n";
  s += fmt::format("#SBATCH --output={}\n",
                   sbatch_word(slurm_literal_pattern((dir / "slurm").string(), "the experiment folder") + "/%A_%a.out",
                               "the experiment folder"));
  s += "#SBATCH --open-mode=append\n";
  s += "#SBATCH --requeue\n";
  check_slurm_inputs(dir, o.sbatch_args);
  // The user's own sbatch options, as written, one line each.
  for (const auto& a : o.sbatch_args) s += "#SBATCH " + a + "\n";
  s += "\nset -u\n";
  s += "msp=" + sh_quote(msp.string()) + "\n";
  s += "experiment=" + sh_quote(dir.string()) + "\n";
  s += "runs=(\n";
  for (std::size_t i = 0; i < e.runs.size(); ++i) s += fmt::format("  {}  # {}\n", sh_quote(e.runs[i].dir.string()), i);
  s += ")\n";
  s += R"SH(task="${SLURM_ARRAY_TASK_ID:?not a Slurm array task}"
if [ "$task" -ge "${#runs[@]}" ]; then
  echo "msp: array task $task but the experiment has ${#runs[@]} runs" >&2
  exit 2
fi
run="$experiment/${runs[$task]}"
# One CPU per task: keep every library that might start threads at one.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
id="${SLURM_ARRAY_JOB_ID}_${task}"
echo "$(date -u +%Y-%m-%dT%H:%M:%SZ) task $id started on $(hostname) (restart ${SLURM_RESTART_COUNT:-0})" >>"$run/slurm.log"
"$msp" train --quiet --resume "$run" --wait-for-lock
rc=$?
echo "$(date -u +%Y-%m-%dT%H:%M:%SZ) task $id exit $rc" >>"$run/slurm.log"
exit "$rc"
)SH";
  return s;
}

// One array task as squeue lists it.
struct QueueEntry {
  std::string job;  // the array job id
  std::size_t task = 0;
  std::string state;  // PENDING, RUNNING, COMPLETED, TIMEOUT, ...
  std::string reason;
  int exit_status = 0;  // wait(2) status
};

bool active_state(const std::string& st) {
  return st == "PENDING" || st == "RUNNING" || st == "COMPLETING" || st == "CONFIGURING" || st == "REQUEUED" ||
         st == "REQUEUE_HOLD" || st == "REQUEUE_FED" || st == "RESIZING" || st == "SUSPENDED" || st == "STOPPED" ||
         st == "SIGNALING" || st == "STAGE_OUT";
}

bool running_state(const std::string& st) {
  return st == "RUNNING" || st == "COMPLETING" || st == "CONFIGURING" || st == "SIGNALING" || st == "STAGE_OUT";
}

// The array tasks of this experiment's job script that Slurm still knows
// (queued, running, or ended within its MinJobAge), or nullopt when squeue
// is missing or fails (`why` then says so).
std::optional<std::vector<QueueEntry>> query_queue(const fs::path& script, std::string* why) {
  const fs::path squeue = io::find_on_path("squeue");
  if (squeue.empty()) {
    *why = "no squeue on PATH";
    return std::nullopt;
  }
  const io::CommandResult r =
      io::run_command({squeue.string(), "--noheader", "--array", "--states=all", "--user=" + user_name(),
                       "--Format=ArrayJobID:|,ArrayTaskID:|,State:|,Reason:|,exit_code:|,Command:|"});
  if (r.code() != 0) {
    *why = "squeue failed: " + first_line(r.err + r.out);
    return std::nullopt;
  }
  const std::string want = fs::absolute(script).lexically_normal().string();
  std::vector<QueueEntry> out;
  std::stringstream ss(r.out);
  std::string line;
  while (std::getline(ss, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    std::string x;
    while (std::getline(ls, x, '|')) {
      while (!x.empty() && x.back() == ' ') x.pop_back();
      while (!x.empty() && x.front() == ' ') x.erase(0, 1);
      f.push_back(x);
    }
    if (f.size() < 6 || f[5] != want) continue;
    QueueEntry q;
    q.job = f[0];
    if (q.job.empty() || !std::all_of(q.job.begin(), q.job.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    try {
      q.task = std::stoul(f[1]);
      q.exit_status = std::stoi(f[4]);
    } catch (const std::exception&) {
      continue;  // not an array task ("N/A")
    }
    q.state = f[2];
    q.reason = f[3] == "None" ? "" : f[3];
    out.push_back(std::move(q));
  }
  return out;
}

// The last "task <id> ..." line of RUN_DIR/slurm.log: the task id and, if
// it ended, its exit code.
struct TaskRecord {
  std::string id;
  std::optional<int> exit_code;
};

std::optional<TaskRecord> last_task(const fs::path& run_dir) {
  const std::string line = io::last_line(run_dir / "slurm.log");
  std::stringstream ss(line);
  std::string when, word, id, what;
  if (!(ss >> when >> word >> id >> what) || word != "task") return std::nullopt;
  TaskRecord t;
  t.id = id;
  int code = 0;
  if (what == "exit" && (ss >> code)) t.exit_code = code;
  return t;
}

class SlurmBackend : public Backend {
 public:
  const char* name() const override { return "slurm"; }

  void check_ready() const override {
    if (io::find_on_path("sbatch").empty()) {
      throw InputError(
          "experiment: no sbatch on PATH: --backend slurm needs Slurm's client commands (or use --backend local)");
    }
  }

  void start(const Plan& plan, const std::vector<std::size_t>& todo, const StartOptions& o) override {
    if (!todo.empty()) submit(plan, todo, o, plan.dir / "slurm.sbatch");
  }

  std::vector<RunState> states(const Plan& plan) override {
    const fs::path script = plan.dir / "slurm.sbatch";
    std::string why;
    const auto queue = query_queue(script, &why);
    if (!queue)
      std::cerr << "msp: note: Slurm's queue is not reachable (" << why << "); states are from the run folders\n";
    std::vector<RunState> out;
    for (std::size_t i = 0; i < plan.experiment.runs.size(); ++i) {
      RunState s = folder_state(plan, i);
      const fs::path run = plan.run_dir(i);
      const auto rec = last_task(run);
      if (rec) {
        s.job = rec->id;
        s.exit_code = rec->exit_code;
        const std::string out_line = io::last_line(plan.dir / "slurm" / (rec->id + ".out"));
        if (!out_line.empty()) s.last_line = out_line;
      }
      if (s.kind == RunStateKind::Done || !queue) {
        out.push_back(std::move(s));
        continue;
      }
      // The most telling entry for this task: an active one, else the newest.
      const QueueEntry* best = nullptr;
      for (const auto& q : *queue) {
        if (q.task != i) continue;
        if (best == nullptr || (active_state(q.state) && !active_state(best->state)) ||
            (active_state(q.state) == active_state(best->state) && std::stoull(q.job) > std::stoull(best->job))) {
          best = &q;
        }
      }
      if (best != nullptr) {
        const std::string id = best->job + "_" + std::to_string(i);
        if (active_state(best->state)) {
          s.kind = running_state(best->state) ? RunStateKind::Running : RunStateKind::Queued;
          s.job = id;
          s.detail = best->state + (best->reason.empty() ? "" : " (" + best->reason + ")");
          if (s.kind == RunStateKind::Queued) s.exit_code.reset();
        } else if (s.kind != RunStateKind::Running) {
          s.kind = RunStateKind::Failed;
          s.detail = best->state + (best->reason.empty() ? "" : " (" + best->reason + ")");
          if (id == s.job || s.job.empty()) {
            s.job = id;
            const bool killed =
                best->state == "CANCELLED" || best->state == "TIMEOUT" || (best->exit_status & 0x7f) != 0;
            if (!s.exit_code && !killed) s.exit_code = (best->exit_status >> 8) & 0xff;
            if (best->state == "TIMEOUT" || best->state == "CANCELLED") {
              s.detail += ": resubmit to resume it";
            }
          }
        }
      } else if (s.kind == RunStateKind::Failed && rec && !rec->exit_code) {
        s.detail = "its task " + rec->id + " ended without an exit line (killed: time limit, scancel or node failure)";
      }
      out.push_back(std::move(s));
    }
    return out;
  }

 private:
  void submit(const Plan& plan, const std::vector<std::size_t>& todo, const StartOptions& o, const fs::path& script) {
    const fs::path sbatch = io::find_on_path("sbatch");
    if (sbatch.empty()) {
      throw InputError(
          "experiment: no sbatch on PATH: --backend slurm needs Slurm's client commands (or use --backend local)");
    }
    {
      std::error_code ec;
      fs::create_directories(plan.dir / "slurm", ec);
      if (ec) throw IoError("cannot create " + (plan.dir / "slurm").string() + ": " + ec.message());
    }
    io::write_text_atomically(script, job_script(plan, todo, o, io::self_executable()));
    fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
    const auto t0 = std::chrono::steady_clock::now();
    const io::CommandResult r =
        io::run_command({sbatch.string(), "--parsable", fs::absolute(script).lexically_normal().string()});
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r.code() != 0) {
      const std::string why = first_line(r.err + r.out);
      throw InputError("experiment: sbatch refused " + script.string() + ": " +
                       (why.empty() ? fmt::format("exit {}", r.code()) : why));
    }
    std::string job = first_line(r.out);
    if (const auto semi = job.find(';'); semi != std::string::npos) job.resize(semi);  // "id;cluster"
    if (job.empty() || !std::all_of(job.begin(), job.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      throw InputError("experiment: sbatch printed no job id for " + script.string() + ": '" + first_line(r.out) + "'");
    }
    {
      std::ofstream jobs(plan.dir / "slurm" / "jobs.txt", std::ios::app);
      jobs << job << " " << array_spec(todo) << "\n";
      if (!jobs) throw IoError("cannot write " + (plan.dir / "slurm" / "jobs.txt").string());
    }
    std::cout << job << "\n" << std::flush;
    if (!o.quiet) {
      std::cerr << fmt::format("msp: submitted {} of {} runs of {} as Slurm job array {} ({}; sbatch took {:.2f} s)\n",
                               todo.size(), plan.experiment.runs.size(), plan.experiment.name, job, script.string(),
                               took);
    }
  }

  int wait(const Plan& plan, const StartOptions& o) override {
    const fs::path script = plan.dir / "slurm.sbatch";
    ProgressPrinter printer(o.quiet);
    const auto t0 = std::chrono::steady_clock::now();
    std::int64_t start_episodes = -1;
    int failures = 0;
    for (;;) {
      std::string why;
      const auto queue = query_queue(script, &why);
      if (!queue) {
        if (++failures >= 30) throw InputError("experiment: --wait: " + why);
      } else {
        failures = 0;
      }
      bool active = false;
      if (queue) {
        for (const auto& q : *queue) active = active || active_state(q.state);
      }
      // The usual progress line, summed over the runs (read from their folders).
      std::int64_t episodes = 0, total = 0;
      int done = 0, running = 0;
      for (std::size_t i = 0; i < plan.experiment.runs.size(); ++i) {
        const fs::path run = plan.run_dir(i);
        episodes += logged_target_episodes(run);
        total += plan.experiment.runs[i].config.target_episodes;
        if (run_finished(run))
          ++done;
        else if (run_locked(run))
          ++running;
      }
      if (start_episodes < 0) start_episodes = episodes;
      RunProgress p;
      p.label = "all runs";
      p.recent_reward = std::nan("");
      p.target_episodes = episodes;
      p.total_episodes = total;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      p.episodes_this_session = episodes - start_episodes;
      printer.set_overall(fmt::format("[{}/{} runs done, {} running]", done, plan.experiment.runs.size(), running));
      printer.update(p);
      if (queue && !active) break;
      std::this_thread::sleep_for(std::chrono::seconds(2));
    }
    printer.finish();
    const auto st = states(plan);
    const int code = status_exit_code(st);
    if (!o.quiet || code != 0) {
      int done = 0;
      for (const auto& s : st) done += s.kind == RunStateKind::Done;
      std::cerr << fmt::format("msp: the Slurm array ended: {} of {} runs done{}\n", done, st.size(),
                               code == 0 ? "" : "; see `msp experiment status " + plan.dir.string() + "`");
    }
    return code;
  }
};

}  // namespace

void check_slurm_inputs(const fs::path& dir, const std::vector<std::string>& sbatch_args) {
  const fs::path abs = fs::absolute(dir).lexically_normal();
  (void)sbatch_word(slurm_literal_pattern((abs / "slurm").string(), "--out"), "--out");
  for (const auto& a : sbatch_args) {
    for (char c : a) {
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
        throw ConfigFileError("--sbatch-arg '" + excerpt(a, 60) +
                              "' holds a control character, which an #SBATCH line cannot carry");
      }
    }
  }
}

std::unique_ptr<Backend> make_slurm_backend() { return std::make_unique<SlurmBackend>(); }

}  // namespace experiments
