#pragma once
/// nn::Checkpoint: one file holding everything a training run needs to resume
/// — module weights, optimizer state, RNG states, progress counters and
/// free-form metadata — written atomically and protected by a CRC-32.
///
/// The file is a safetensors file (nn/safetensors.h), so any safetensors
/// reader opens it; the layout and the `__metadata__` keys are pinned in
/// docs/checkpoints.md:
///   tensors   module/<module>/<parameter path>    module weights (biases 1-D)
///             optim/<optimizer>/<state name>      Optimizer::state(), 2-D
///   metadata  msp.crc32 (first key), msp.format, msp.version,
///             module.<m>, optimizer.<o>, lr.<o>, lrs.<o> (several parameter
///             groups only), scheduler.<s>, counter.<c>, blob.<b>, meta.<k>
///
/// ```
/// Checkpoint ck;
/// ck.add_module("bob", bob);
/// ck.add_optimizer("bob", adam);
/// ck.set_counter("episode", 1234);
/// ck.set_blob("rng.env", rng_bytes);
/// ck.set_meta("config", toml_text);
/// ck.save("run/ckpt-000001234.safetensors");
///
/// Checkpoint back = Checkpoint::load("run/ckpt-000001234.safetensors");
/// back.restore_module("bob", bob);
/// back.restore_optimizer("bob", adam);
/// // ck.add_scheduler("bob", sched) / back.restore_scheduler("bob", sched)
/// std::int64_t episode = back.counter("episode");
/// ```

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nn/module.h"
#include "nn/optim/optimizer.h"
#include "nn/optim/scheduler.h"
#include "nn/safetensors.h"

namespace nn {

/// A checkpoint that cannot be written, read, or applied: truncated or
/// corrupted files, unsupported format versions, names, shapes or dtypes that
/// do not match the module or optimizer. The message names the file (or
/// "<memory>" for a checkpoint not loaded from one) and what is wrong.
class CheckpointError : public Error {
 public:
  using Error::Error;
};

class Checkpoint {
 public:
  /// The format version this build writes and reads.
  static constexpr int kVersion = 1;
  /// The value of the `msp.format` metadata key.
  static constexpr const char* kFormat = "msp-checkpoint";

  /// An empty checkpoint.
  Checkpoint() = default;

  /// Copies the module's current parameter values under `name` (non-empty,
  /// no '/'). CheckpointError for a bad or already added name.
  template <typename T>
  void add_module(const std::string& name, const BasicModule<T>& module);
  /// Copies the optimizer's state() and lr() under `name` (same rules), and
  /// every group's rate when it has several parameter groups.
  template <typename T>
  void add_optimizer(const std::string& name, const optim::Optimizer<T>& optimizer);
  /// Copies the scheduler's state_dict() under `name` (same rules as
  /// add_optimizer's), in the metadata key scheduler.<name>.
  void add_scheduler(const std::string& name, const optim::LRScheduler& scheduler);
  /// Sets (or replaces) a progress counter; `name` must be non-empty.
  void set_counter(const std::string& name, std::int64_t value);
  /// Sets (or replaces) an opaque byte string, e.g. an RNG state written with
  /// `operator<<` or its raw words; any bytes, NUL included.
  void set_blob(const std::string& name, std::string bytes);
  /// Sets (or replaces) a free-form text (e.g. the resolved config); must be
  /// valid UTF-8 (checked on save).
  void set_meta(const std::string& name, std::string text);

  /// The zstd level of a checkpoint saved to a path ending in ".zst": 1,
  /// within 1.3% of level 3's size on msp's checkpoints (mostly float32
  /// weights, whose random bits do not compress at any level) for two thirds
  /// of its CPU time; a run writes dozens (docs/performance.md, "Compressed
  /// logs").
  static constexpr int kCompressionLevel = 1;
  /// Writes the checkpoint atomically (nn::safetensors::write_file_atomically):
  /// `path` holds either its old content or the complete new file. A path
  /// ending in ".zst" gets the file as one zstd frame (Note [compressed
  /// checkpoints]: `zstd -d` turns it into the safetensors file, which any
  /// safetensors reader, PyTorch's included, opens); load() reads both.
  void save(const std::string& path) const;
  /// The file's bytes (what save() writes).
  std::vector<unsigned char> to_bytes() const;

  /// Reads and fully verifies a checkpoint: safetensors structure, format
  /// name and version, CRC-32 over the whole file, and every key and tensor
  /// name. CheckpointError naming the file otherwise.
  static Checkpoint load(const std::string& path);
  /// load() on bytes in memory; `source` names them in errors.
  static Checkpoint from_bytes(std::span<const unsigned char> bytes, const std::string& source);

  /// Copies the weights saved under `name` into `module`. Parameter names and
  /// shapes must match exactly and the dtype must be T's (no casting: a run
  /// resumes in the precision it was saved in). Checked before anything is
  /// written, so on error the module is unchanged.
  template <typename T>
  void restore_module(const std::string& name, BasicModule<T>& module) const;
  /// Restores the optimizer state and learning rate saved under `name` via
  /// Optimizer::load_state and set_lr (each group's own rate when several
  /// were saved); its errors (missing, unexpected or mis-shaped state
  /// entries, another number of parameter groups) come back as
  /// CheckpointError naming the file.
  template <typename T>
  void restore_optimizer(const std::string& name, optim::Optimizer<T>& optimizer) const;

  /// Loads the scheduler state saved under `name` into `scheduler`
  /// (LRScheduler::load_state_dict: restore the optimizer saved with it too,
  /// whose rates the schedule continues from); its errors (another kind of
  /// scheduler, another number of parameter groups) come back as
  /// CheckpointError naming the file, the scheduler unchanged.
  void restore_scheduler(const std::string& name, optim::LRScheduler& scheduler) const;

  /// A counter, blob or meta entry; CheckpointError listing the known names
  /// if absent.
  std::int64_t counter(const std::string& name) const;
  const std::string& blob(const std::string& name) const;
  const std::string& meta(const std::string& name) const;

  /// Whether a part or entry of that name is present.
  bool has_module(const std::string& name) const { return modules_.count(name) != 0; }
  bool has_optimizer(const std::string& name) const { return optimizers_.count(name) != 0; }
  bool has_scheduler(const std::string& name) const { return schedulers_.count(name) != 0; }
  bool has_counter(const std::string& name) const { return counters_.count(name) != 0; }
  bool has_blob(const std::string& name) const { return blobs_.count(name) != 0; }
  bool has_meta(const std::string& name) const { return meta_.count(name) != 0; }
  /// The module / optimizer names, sorted.
  std::vector<std::string> module_names() const;
  std::vector<std::string> optimizer_names() const;

  /// The file this checkpoint was loaded from, or "<memory>".
  const std::string& source() const { return source_; }

 private:
  struct OptimizerState {
    safetensors::NamedTensors state;
    double lr = 0;
    // Every group's rate when there are several (key lrs.<o>); empty for one.
    std::vector<double> group_lrs;
  };

  [[noreturn]] void fail(const std::string& what) const;
  // from_bytes' steps, in order (checkpoint.cpp).
  struct PartCounts {  // tensor counts per module and optimizer, lr (and group lrs) per optimizer
    std::map<std::string, std::uint64_t> modules, optimizers;
    std::map<std::string, double> lrs;
    std::map<std::string, std::vector<double>> group_lrs;
  };
  void verify_checksum(std::span<const unsigned char> bytes, const std::map<std::string, std::string>& md) const;
  void check_format(const std::map<std::string, std::string>& md) const;
  void read_metadata_entry(const std::string& key, const std::string& value, PartCounts& parts);
  std::vector<double> read_group_lrs(const std::string& what, const std::string& value) const;
  optim::SchedulerState read_scheduler_state(const std::string& what, const std::string& value) const;
  PartCounts read_metadata(const safetensors::Metadata& metadata);
  void read_tensors(safetensors::NamedTensors& tensors, const PartCounts& parts);
  // to_bytes(), naming `target` in errors.
  std::vector<unsigned char> serialize_for(const std::string& target) const;

  std::string source_ = "<memory>";
  std::map<std::string, safetensors::NamedTensors> modules_;
  std::map<std::string, OptimizerState> optimizers_;
  std::map<std::string, optim::SchedulerState> schedulers_;
  std::map<std::string, std::int64_t> counters_;
  std::map<std::string, std::string> blobs_;
  std::map<std::string, std::string> meta_;
};

/// A file find_latest_checkpoint() passed over, and why.
struct SkippedCheckpoint {
  std::string path;
  std::string reason;  ///< the CheckpointError message
};

/// The result of find_latest_checkpoint().
struct LatestCheckpoint {
  /// The newest checkpoint that loaded and verified; empty if none did.
  std::optional<Checkpoint> checkpoint;
  /// Newer candidates that failed to load, newest first.
  std::vector<SkippedCheckpoint> skipped;
};

/// Finds the newest valid checkpoint among the regular files in `dir` whose
/// names end in `suffix` or `suffix` + ".zst" (hidden files, such as the temporaries of
/// interrupted writes, are ignored). "Newest" is the greatest file name in
/// natural order — digit runs compare as numbers, so `ckpt-10` follows
/// `ckpt-9` — so name checkpoints by step or episode. Candidates are tried
/// newest first; one that fails Checkpoint::load (truncated by a power cut,
/// corrupted) is reported in `skipped` and the next older one is tried.
/// CheckpointError if `dir` cannot be listed.
LatestCheckpoint find_latest_checkpoint(const std::string& dir, const std::string& suffix = ".safetensors");

/// The ordering find_latest_checkpoint() uses: true if `a` sorts before `b`
/// in natural order.
bool natural_less(const std::string& a, const std::string& b);

}  // namespace nn
