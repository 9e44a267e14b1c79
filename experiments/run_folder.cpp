#include "experiments/run_folder.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <regex>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <system_error>
#include <thread>

#include <zstd.h>
#include <nlohmann/json.hpp>

#include "experiments/config_file.h"
#include "experiments/run_log.h"
#include "io/file.h"
#include "io/lock.h"
#include "io/zstd.h"
#include "nn/checkpoint.h"
#include "nn/safetensors.h"
#include "selfplay/trainer.h"

namespace experiments {

namespace fs = std::filesystem;

namespace {

// Note [run host]: each process of a run writes one "start" line to
// timing.jsonl with the machine and the build it runs on (the CPU model and
// its hardware threads, the compiler, libzstd, whether FMA is enabled), so that a report can state
// the compute behind its runs (reports: the compute table) and a resumed
// run's wall time is the sum over its processes. Like the rest of
// timing.jsonl it is no part of the run's identity and never compared.
nlohmann::ordered_json run_host_line() {
  nlohmann::ordered_json j;
  j["kind"] = "start";
  std::string cpu = "unknown";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);) {
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos) {
      cpu = line.substr(line.find(':') + 1);
      cpu.erase(0, cpu.find_first_not_of(' '));
      break;
    }
  }
  j["cpu"] = cpu;
  j["hardware_threads"] = std::thread::hardware_concurrency();
#if defined(__clang__)
  j["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  j["compiler"] = std::string("GCC ") + __VERSION__;
#else
  j["compiler"] = "unknown";
#endif
  j["zstd"] = ZSTD_versionString();
  // Whether this build lets Eigen fuse multiply-adds (Note [no fused multiply-add] in CMakeLists.txt): runs of
  // a build with FMA differ from those of one without, so the report can say which kind made them.
#if defined(__FMA__)
  j["fma"] = true;
#else
  j["fma"] = false;
#endif
  return j;
}

// Note [fault injection]
// A testing aid, not a feature: MSP_TEST_POISON=<agent>:<batch> (agent alice
// or bob) sets every value of that agent's first parameter to NaN right
// after batch <batch> was logged, before its checkpoint (if one is due). The
// real checks then have to catch it: the checkpoint guard below, or the
// trainer at the agent's next update (the NaN reaches the loss). Used by the
// non-finite tests of test/cli/reliability_cli_test.cpp; see docs/reliability.md.
struct FaultInjection {
  std::string agent;
  std::int64_t batch = 0;  // 0: off
};

FaultInjection fault_injection_from_env() {
  FaultInjection f;
  const char* v = std::getenv("MSP_TEST_POISON");
  if (v == nullptr || *v == '\0') return f;
  const std::string s(v);
  const auto colon = s.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    f.agent = s.substr(0, colon);
    std::size_t used = 0;
    f.batch = std::stoll(s.substr(colon + 1), &used);
    if (used != s.size() - colon - 1 || f.batch < 1 || (f.agent != "alice" && f.agent != "bob")) {
      throw std::invalid_argument("bad value");
    }
  } catch (const std::exception&) {
    throw ConfigFileError("MSP_TEST_POISON=" + s + ": expected alice:<batch> or bob:<batch> (batch >= 1)");
  }
  return f;
}

void poison(selfplay::Trainer& t, const FaultInjection& f) {
  auto params = (f.agent == "alice" ? t.alice() : t.bob()).named_parameters();
  params.front().second.value().setConstant(std::numeric_limits<float>::quiet_NaN());
}

// Throws NonFiniteError naming the first non-finite parameter of the trainer.
void check_finite_state(selfplay::Trainer& t) {
  const std::pair<const char*, nn::BasicModule<float>*> modules[] = {
      {"alice", &t.alice()}, {"bob", &t.bob()}, {"memory", &t.memory()}};
  for (const auto& [label, m] : modules) {
    for (const auto& [name, p] : m->named_parameters()) {
      if (!p.value().allFinite()) {
        throw selfplay::NonFiniteError("batch " + std::to_string(t.progress().batches) + ": parameter " + label + "." +
                                       name +
                                       " is not finite; the checkpoint was not written, the last good one is kept");
      }
    }
  }
}

fs::path checkpoint_path(const fs::path& dir, std::int64_t batch) {
  // Note [compressed checkpoints] (nn/checkpoint.h): one zstd frame.
  return dir / "checkpoints" / ("ckpt-" + std::to_string(batch) + ".safetensors.zst");
}

// Note [a resume never extends a log]
// A checkpoint records the log's byte offset when it was written; resume
// truncates the log back to it. A log shorter than that offset (deleted,
// truncated by hand or by a tool, replaced by a folder) cannot be made whole
// again: ftruncate would pad it with NUL bytes and the run would finish
// "done" and corrupt. So the log must reach the offset and have a line end
// just before it; otherwise the run is damaged (DamagedRunError, exit 2),
// and the message says which older checkpoint, if any, still fits.
std::string log_misfit(const fs::path& log, std::int64_t offset) {
  struct stat st {};
  if (::lstat(log.c_str(), &st) != 0) {
    return offset == 0 ? "" : log.filename().string() + " is missing";
  }
  if (S_ISLNK(st.st_mode)) return log.filename().string() + " is a symbolic link, not a file";
  if (!S_ISREG(st.st_mode)) return log.filename().string() + " is not a regular file";
  if (st.st_size < offset) {
    return log.filename().string() + " has " + std::to_string(st.st_size) + " bytes, fewer than the " +
           std::to_string(offset) + " that";
  }
  if (offset > 0 && io::is_zstd_file(log)) {
    // The offset must end a frame: the frames from the start reach it exactly.
    std::ifstream in(log, std::ios::binary);
    std::string head(static_cast<std::size_t>(offset), '\0');
    if (!in.read(head.data(), offset)) throw IoError("cannot read " + log.string() + ": " + io::errno_text(errno));
    if (io::walk_frames(head).complete != offset) {
      return log.filename().string() + " has no frame boundary at byte " + std::to_string(offset) + ", where";
    }
  } else if (offset > 0) {
    std::ifstream in(log, std::ios::binary);
    in.seekg(offset - 1);
    char c = 0;
    if (!in.get(c)) throw IoError("cannot read " + log.string() + ": " + io::errno_text(errno));
    if (c != '\n') return log.filename().string() + " has no line end at byte " + std::to_string(offset) + ", where";
  }
  return "";
}

bool is_link(const fs::path& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

struct CheckpointFile {
  std::int64_t batch = 0;
  fs::path path;
};

// The ckpt-<batch>.safetensors files of a run folder, by batch ascending.
std::vector<CheckpointFile> checkpoint_files(const fs::path& dir) {
  std::vector<CheckpointFile> out;
  std::error_code ec;
  static const std::regex name("ckpt-([0-9]{1,18})\\.safetensors(\\.zst)?");
  for (fs::directory_iterator it(dir / "checkpoints", ec), end; !ec && it != end; it.increment(ec)) {
    std::smatch m;
    const std::string f = it->path().filename().string();
    if (std::regex_match(f, m, name)) out.push_back({std::stoll(m[1]), it->path()});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.batch < b.batch; });
  return out;
}

// Removes what interrupted atomic writes left in the run folder and its
// checkpoints/ (".<name>.tmp.<pid>.<n>", nn::safetensors::write_file_atomically).
// The caller holds the run folder's lock, so no writer of ours is alive.
void remove_temporaries(const fs::path& dir) {
  for (const fs::path& d : {dir, dir / "checkpoints"}) {
    std::error_code ec;
    for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string f = it->path().filename().string();
      if (io::is_atomic_write_temporary(f) && it->is_regular_file(ec)) {
        std::error_code rm;
        fs::remove(it->path(), rm);
      }
    }
  }
}

[[noreturn]] void throw_damaged(const fs::path& dir, const std::string& misfit, const nn::Checkpoint& newest,
                                const selfplay::Config& config) {
  std::string advice;
  const fs::path newest_path(newest.source());
  std::vector<std::string> newer;
  const auto files = checkpoint_files(dir);
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
    if (it->path.filename() == newest_path.filename()) {
      newer.push_back(it->path.filename().string());
      continue;
    }
    if (newer.empty()) continue;  // newer than the newest valid one: damaged itself
    try {
      selfplay::Trainer probe(config);
      const auto extra = probe.load_checkpoint(it->path);
      const auto off = extra.find("log_bytes");
      if (off != extra.end() && log_misfit(run_log_path(dir), off->second).empty()) {
        std::string list;
        for (const auto& n : newer) list += (list.empty() ? "" : ", ") + n;
        advice = "; or resume from " + it->path.filename().string() +
                 ", whose offset fits: delete the checkpoints after it (" + list +
                 ") and run `msp train --resume` again";
        break;
      }
    } catch (const std::exception&) {
    }
    newer.push_back(it->path.filename().string());
  }
  throw DamagedRunError("run " + dir.string() + " is damaged: " + misfit + " its checkpoint " +
                        newest_path.filename().string() +
                        " accounts for; msp does not resume it (that would invent the missing lines). To recover: "
                        "start the run over (delete its log, timing.jsonl and checkpoints/, keep config.toml)" +
                        advice);
}

// The bytes this process may still allocate: /proc/meminfo's MemAvailable,
// or less under an address-space or data limit (ulimit -v, -d); 0 if
// unknown.
double available_memory_bytes() {
  double have = 0;
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit) {
    if (key == "MemAvailable:") {
      have = kb * 1024.0;
      break;
    }
  }
  for (const int res : {RLIMIT_AS, RLIMIT_DATA}) {
    rlimit rl{};
    if (::getrlimit(res, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
      const double lim = static_cast<double>(rl.rlim_cur);
      have = have > 0 ? std::min(have, lim) : lim;
    }
  }
  return have;
}

std::string gigabytes(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f GB", bytes / 1e9);
  return buf;
}

// Note [memory estimate]: a configuration whose batch, network or reservoir
// cannot fit is refused before anything is allocated, with both figures,
// rather than growing until the kernel or std::bad_alloc stops it.
void check_memory(const selfplay::Config& config) {
  const double need = selfplay::estimate_peak_bytes(config);
  const double have = available_memory_bytes();
  if (have > 0 && need > have) {
    throw ConfigFileError("this configuration needs about " + gigabytes(need) + " of memory (batch_size " +
                          std::to_string(config.batch_size) + " x a step cap of " +
                          std::to_string(std::max(config.target_max_steps, config.t_max)) + ", network.features " +
                          std::to_string(config.features) + ", log.reservoir_size " +
                          std::to_string(config.reservoir_size) + "); this machine has " + gigabytes(have) +
                          " available; lower one of them");
  }
}

// Note [stopping on a signal] (run_folder.h).
std::atomic<int> g_stop_signal{0};
std::atomic<int> g_stop_guards{0};
struct sigaction g_previous_int {
}, g_previous_term{};

extern "C" void on_stop_signal(int sig) {
  if (g_stop_signal.load() != 0) {  // the second one: end now
    ::signal(sig, SIG_DFL);
    ::raise(sig);
    return;
  }
  g_stop_signal.store(sig);
  static const char msg[] = "\nmsp: stopping at the next batch boundary (a second Ctrl-C ends msp at once)\n";
  (void)!::write(2, msg, sizeof msg - 1);
}
}  // namespace

StopOnSignals::StopOnSignals() {
  if (g_stop_guards.fetch_add(1) > 0) return;
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &sa, &g_previous_int);
  ::sigaction(SIGTERM, &sa, &g_previous_term);
}

StopOnSignals::~StopOnSignals() {
  if (g_stop_guards.fetch_sub(1) > 1) return;
  ::sigaction(SIGINT, &g_previous_int, nullptr);
  ::sigaction(SIGTERM, &g_previous_term, nullptr);
}

int stop_requested() { return g_stop_signal.load(); }

std::string run_config_mismatch(const fs::path& dir, const selfplay::Config& config) {
  const fs::path config_path = dir / "config.toml";
  std::error_code ec;
  const auto st = fs::symlink_status(config_path, ec);
  if (ec || !fs::exists(st)) return "it has no config.toml";
  if (!fs::is_regular_file(st)) return "its config.toml is not a regular file";
  // The text differs also when the folder was written by an older msp
  // that lacked keys added since (each at its default, which reproduces
  // the older behaviour); what must match is the configuration it means.
  try {
    if (io::read_file(config_path) == to_toml(config)) return "";
    if (load_config_file(config_path).identity_key_values() == config.identity_key_values()) return "";
  } catch (const std::exception& e) {
    return std::string("its config.toml does not read back (") + e.what() + ")";
  }
  return "its config.toml holds a different configuration";
}

void prepare_run_dir(const fs::path& dir, const selfplay::Config& config) {
  {
    std::error_code ec;
    fs::create_directories(dir / "checkpoints", ec);
    if (ec) throw IoError("cannot create the run folder " + (dir / "checkpoints").string() + ": " + ec.message());
  }
  const fs::path config_path = dir / "config.toml";
  std::error_code ec;
  if (fs::exists(fs::symlink_status(config_path, ec))) {
    const std::string why = run_config_mismatch(dir, config);
    if (!why.empty()) {
      throw ConfigFileError(dir.string() + " holds a run with a different configuration (" + why +
                            "); use another --out folder or delete it");
    }
    // The same run, recorded otherwise (Note [run identity]): config.toml
    // takes the new log.* and checkpoint.keep, which apply from now on, but
    // the log format the folder keeps (a folder never changes format).
    selfplay::Config kept = config;
    kept.log_format = run_log_format(dir, config.log_format);
    const std::string text = to_toml(kept);
    if (io::read_file(config_path) != text && load_config_file(config_path).to_key_values() != kept.to_key_values()) {
      io::write_text_atomically(config_path, text);
    }
  } else {
    io::write_text_atomically(config_path, to_toml(config));
  }
}

std::string checkpoint_damage(const fs::path& dir, const selfplay::Config& config) {
  std::error_code ec;
  const auto st = fs::symlink_status(dir / "checkpoints", ec);
  if (!fs::exists(st)) return "";
  if (!fs::is_directory(st)) return "checkpoints is not a folder";
  nn::LatestCheckpoint latest;
  try {
    latest = nn::find_latest_checkpoint((dir / "checkpoints").string());
  } catch (const std::exception& e) {
    return std::string("its checkpoints cannot be read (") + e.what() + ")";
  }
  if (!latest.checkpoint) return "";
  std::map<std::string, std::int64_t> extra;
  try {
    selfplay::Trainer probe(config);
    extra = probe.load_checkpoint(*latest.checkpoint);
  } catch (const std::exception& e) {
    return std::string("its newest valid checkpoint does not resume its configuration (") + e.what() + ")";
  }
  const auto it = extra.find("log_bytes");
  if (it == extra.end()) return "its newest valid checkpoint has no log offset";
  const std::string misfit = log_misfit(run_log_path(dir), it->second);
  if (misfit.empty()) return "";
  return misfit + " its checkpoint " + fs::path(latest.checkpoint->source()).filename().string() +
         " accounts for; `msp train --resume " + dir.string() + "` says how to recover";
}

std::int64_t logged_target_episodes(const fs::path& dir) {
  if (run_finished(dir)) {
    if (const auto n = summary_target_episodes(dir)) return *n;
  }
  return log_target_episodes(dir);
}

bool run_locked(const fs::path& dir) { return io::is_locked(dir / ".lock"); }

void remove_stale_temporaries(const fs::path& dir) { remove_temporaries(dir); }

bool run_finished(const fs::path& dir) { return fs::exists(dir / "summary.json"); }

selfplay::Config read_run_config(const fs::path& dir) { return load_config_file(dir / "config.toml"); }

namespace {

// The recent window of target rewards as a checkpoint keeps it: raw doubles.
std::string encode_recent(const std::deque<double>& recent) {
  std::string out(recent.size() * sizeof(double), '\0');
  std::size_t k = 0;
  for (double r : recent) {
    std::memcpy(out.data() + k, &r, sizeof r);
    k += sizeof r;
  }
  return out;
}

std::deque<double> decode_recent(const std::string& bytes) {
  if (bytes.size() % sizeof(double) != 0 || bytes.size() / sizeof(double) > kRecentWindow) {
    throw InputError("checkpoint: run.recent_rewards holds " + std::to_string(bytes.size()) + " bytes, not up to " +
                     std::to_string(kRecentWindow) + " doubles");
  }
  std::deque<double> out;
  for (std::size_t k = 0; k < bytes.size(); k += sizeof(double)) {
    double r = 0;
    std::memcpy(&r, bytes.data() + k, sizeof r);
    out.push_back(r);
  }
  return out;
}

// Note [run sessions]: one process's turn at a run folder, from taking its
// lock to the summary: resume (the newest valid checkpoint, the log cut back
// to its offset and checked, older checkpoints pruned), the batches with
// their log and checkpoints, and the end (Alice's pairs, the summary).
class RunSession {
 public:
  RunSession(const fs::path& dir, const selfplay::Config& config, const RunOptions& options)
      : dir_(dir), config_(config), options_(options), trainer_(config) {}

  void resume();
  void train();
  void finish();

 private:
  void prune_older(const nn::LatestCheckpoint& latest);
  void checkpoint(bool scheduled);
  void progress_line();
  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  fs::path dir_;
  const selfplay::Config& config_;
  const RunOptions& options_;
  selfplay::Trainer trainer_;
  selfplay::LogFormat format_ = selfplay::LogFormat::Zstd;
  std::optional<LogWriter> log_;
  std::optional<io::AppendFile> timing_;
  std::optional<BatchLog> batch_log_;
  std::deque<fs::path> kept_;
  std::int64_t last_checkpoint_update_ = 0;
  std::int64_t session_start_steps_ = 0;  ///< env steps when this session's training began
  bool asked_to_stop_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void RunSession::resume() {
  format_ = run_log_format(dir_, config_.log_format);
  const fs::path log_path = log_file(dir_, format_);
  std::int64_t offset = 0;
  std::string pending;
  std::optional<std::deque<double>> recent;
  const nn::LatestCheckpoint latest = nn::find_latest_checkpoint((dir_ / "checkpoints").string());
  for (const auto& skipped : latest.skipped) {
    std::cerr << "msp: warning: skipping damaged checkpoint " << skipped.path << ": " << skipped.reason << "\n";
  }
  if (latest.checkpoint) {
    const auto extra = trainer_.load_checkpoint(*latest.checkpoint);
    const auto it = extra.find("log_bytes");
    if (it == extra.end()) throw InputError("checkpoint " + latest.checkpoint->source() + " has no log offset");
    offset = it->second;
    // Note [a resume never extends a log].
    const std::string misfit = log_misfit(log_path, offset);
    if (!misfit.empty()) throw_damaged(dir_, misfit, *latest.checkpoint, config_);
    if (latest.checkpoint->has_blob("run.log_pending")) pending = latest.checkpoint->blob("run.log_pending");
    if (latest.checkpoint->has_blob("run.recent_rewards")) {
      recent = decode_recent(latest.checkpoint->blob("run.recent_rewards"));
    }
  } else if (is_link(log_path)) {
    throw DamagedRunError("run " + dir_.string() + " is damaged: " + log_path.filename().string() +
                          " is a symbolic link, not a file; msp writes no log through a link (delete it to start "
                          "the run)");
  }
  prune_older(latest);
  log_.emplace(log_path, format_, offset, std::move(pending));
  timing_.emplace(dir_ / "timing.jsonl", io::complete_lines_size(dir_ / "timing.jsonl"));
  timing_->append(run_host_line().dump() + "\n");
  // A checkpoint keeps the recent rewards; one written before it did reads
  // them back from its (plain) log.
  batch_log_.emplace(recent ? *recent : last_target_rewards(log_path, offset, kRecentWindow), config_.log_update_every,
                     config_.log_selfplay_every);
  last_checkpoint_update_ = trainer_.progress().bob_updates;
  session_start_steps_ = trainer_.progress().env_steps;
}

// Checkpoints of earlier sessions count towards checkpoint.keep: the valid
// one resumed from and the newest before it stay; older ones go.
void RunSession::prune_older(const nn::LatestCheckpoint& latest) {
  if (!latest.checkpoint) return;
  const std::string resumed = fs::path(latest.checkpoint->source()).filename().string();
  std::vector<fs::path> older;  // up to and including the one resumed from
  for (const auto& f : checkpoint_files(dir_)) {
    older.push_back(f.path);
    if (f.path.filename() == resumed) break;
  }
  while (static_cast<int>(older.size()) > std::max(1, config_.checkpoint_keep)) {
    std::error_code ec;
    fs::remove(older.front(), ec);
    older.erase(older.begin());
  }
  kept_.assign(older.begin(), older.end());
}

// A scheduled checkpoint (or the last) ends a frame of the log; a stop
// between them keeps the text pending in the checkpoint instead (Note
// [compressed logs], run_log.h).
void RunSession::checkpoint(bool scheduled) {
  log_->add(batch_log_->take());
  if (scheduled) {
    log_->flush_and_sync();
  } else {
    log_->sync();
  }
  const fs::path p = checkpoint_path(dir_, trainer_.progress().batches);
  // Note [no poisoned checkpoint]: the trainer stops at the update that
  // produced a non-finite value, so this should never fire; it is the last
  // guard that keeps a bad state from replacing the last good checkpoint.
  check_finite_state(trainer_);
  std::map<std::string, std::string> blobs{{"recent_rewards", encode_recent(batch_log_->recent())},
                                           {"log_format", selfplay::to_string(format_)}};
  if (!log_->pending().empty()) blobs["log_pending"] = log_->pending();
  try {
    trainer_.save_checkpoint(p, {{"log_bytes", log_->offset()}}, blobs);
  } catch (const nn::Error& e) {
    throw IoError(e.what());
  }
  nlohmann::ordered_json j;
  j["kind"] = "checkpoint";
  j["batches"] = trainer_.progress().batches;
  j["target_episodes"] = trainer_.progress().target_episodes;
  j["env_steps"] = trainer_.progress().env_steps;
  j["elapsed_s"] = elapsed();
  timing_->append(j.dump() + "\n");
  kept_.erase(std::remove(kept_.begin(), kept_.end(), p), kept_.end());  // re-written after a resume
  kept_.push_back(p);
  while (static_cast<int>(kept_.size()) > config_.checkpoint_keep) {
    std::error_code ec;
    fs::remove(kept_.front(), ec);
    kept_.pop_front();
  }
  last_checkpoint_update_ = trainer_.progress().bob_updates;
}

void RunSession::progress_line() {
  if (!options_.on_progress) return;
  RunProgress p;
  p.label = options_.label;
  p.target_episodes = trainer_.progress().target_episodes;
  p.total_episodes = trainer_.config().target_episodes;
  p.env_steps = trainer_.progress().env_steps;
  p.env_step_budget = trainer_.config().env_step_budget;
  p.env_steps_this_session = p.env_steps - session_start_steps_;
  p.recent_reward = batch_log_->recent_mean();
  p.elapsed_s = elapsed();
  p.episodes_this_session = batch_log_->session_episodes();
  options_.on_progress(p);
}

void RunSession::train() {
  const FaultInjection fault = fault_injection_from_env();
  const std::int64_t every =
      config_.checkpoint_every > 0 ? config_.checkpoint_every : options_.default_checkpoint_every;
  trainer_.run(*batch_log_, [&](selfplay::Trainer& t) {
    log_->add(batch_log_->take());
    if (fault.batch > 0 && t.progress().batches == fault.batch) poison(t, fault);
    // On multiples of `every` Bob updates: the same checkpoints (and so the
    // same frame boundaries) whichever checkpoint a run resumed from.
    if (t.progress().bob_updates / every > last_checkpoint_update_ / every) checkpoint(true);
    progress_line();
    if (options_.should_stop && options_.should_stop()) asked_to_stop_ = true;
    return stop_requested() == 0 && !asked_to_stop_;
  });
  const int sig = asked_to_stop_ ? SIGINT : stop_requested();
  const bool stopped = sig != 0 && !trainer_.finished();
  checkpoint(!stopped);
  progress_line();
  if (stopped) {
    timing_->sync();
    throw Interrupted(sig, std::string(sig == SIGINT ? "SIGINT" : "SIGTERM") + ": " + dir_.string() +
                               " stopped at batch " + std::to_string(trainer_.progress().batches) + " (" +
                               std::to_string(trainer_.progress().target_episodes) +
                               " target episodes), its checkpoint written; `msp train --resume " + dir_.string() +
                               "` continues it exactly");
  }
}

// Alice's (s0, sT) reservoir for the exploration analysis (docs/selfplay.md,
// Exploration analysis), then the summary, written last.
void RunSession::finish() {
  std::string lines;
  for (const auto& pr : trainer_.reservoir().pairs()) {
    nlohmann::ordered_json j;
    j["episode"] = pr.episode;
    if (!pr.start.empty()) {
      j["start"] = pr.start;
      j["end"] = pr.end;
    } else {
      j["start_indices"] = pr.start_idx;
      j["end_indices"] = pr.end_idx;
    }
    lines += j.dump() + "\n";
  }
  io::write_text_atomically(exploration_file(dir_, format_), encode_log_text(lines, format_));
  nlohmann::ordered_json summary;
  summary["target_episodes"] = trainer_.progress().target_episodes;
  summary["selfplay_episodes"] = trainer_.progress().selfplay_episodes;
  summary["env_steps"] = trainer_.progress().env_steps;
  summary["alice_updates"] = trainer_.progress().alice_updates;
  summary["bob_updates"] = trainer_.progress().bob_updates;
  summary["final_recent_reward"] = batch_log_->exact_recent_mean();
  io::write_text_atomically(dir_ / "summary.json", summary.dump(2) + "\n");
  nlohmann::ordered_json j;
  j["kind"] = "finished";
  j["elapsed_s"] = elapsed();
  timing_->append(j.dump() + "\n");
  timing_->sync();
}

}  // namespace

RunStatus run_in_dir(const fs::path& dir, const selfplay::Config& config, const RunOptions& options) {
  config.validate();
  {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw IoError("cannot create the run folder " + dir.string() + ": " + ec.message());
  }
  // Note [run folder lock] (run_folder.h).
  std::optional<io::FileLock> lock(std::in_place, dir / ".lock", false);
  if (!lock->held()) {
    if (!options.wait_for_lock) {
      throw ConfigFileError(dir.string() + " is in use by another msp (lock " + (dir / ".lock").string() + " is held)");
    }
    std::cerr << "msp: " << dir.string() << " is in use by another msp; waiting for its lock\n";
    lock.reset();
    lock.emplace(dir / ".lock", true);
  }
  prepare_run_dir(dir, config);
  if (run_finished(dir)) return RunStatus::AlreadyFinished;
  remove_stale_temporaries(dir);
  check_memory(config);
  RunSession session(dir, config, options);
  session.resume();
  session.train();
  session.finish();
  return RunStatus::Finished;
}

}  // namespace experiments
