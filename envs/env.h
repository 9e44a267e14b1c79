#pragma once
/// The environment interface (after OpenSpiel and EnvPool).
///
/// An environment is reset with the caller's RNG, stepped with an integer
/// action, and writes its observation into a caller-owned `Observation`
/// buffer: dense values for classic control, the sorted indices of the ones
/// for MazeBase (so a network can take it as a sparse row). Snapshots are
/// value types with inline storage: taking or restoring one never touches the
/// heap.

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "envs/random.h"

namespace envs {

/// Root of the envs exception hierarchy.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
/// An action index outside [0, num_actions).
class InvalidAction : public Error {
 public:
  using Error::Error;
};
/// An unknown option key or a value out of range or of the wrong type.
class InvalidOption : public Error {
 public:
  using Error::Error;
};
/// Malformed input: a map item list, a trace file.
class ParseError : public Error {
 public:
  using Error::Error;
};

/// What `Env::step` returns.
struct StepResult {
  double reward = 0.0;
  /// The environment's own termination (goal reached, pole fallen).
  bool terminal = false;
  /// The step cap was reached (gym's TimeLimit); the episode is over too.
  bool truncated = false;
  bool done() const { return terminal || truncated; }
};

enum class ObsKind { Dense, SparseBinary };

/// A caller-owned observation buffer, sized once by `Env::make_observation()`.
/// Dense: `values()` has `dim` entries. SparseBinary: `indices()` holds the
/// sorted positions of the ones of a `dim`-wide 0/1 vector.
class Observation {
 public:
  Observation() = default;
  Observation(ObsKind kind, int dim, int capacity);

  ObsKind kind() const { return kind_; }
  int dim() const { return dim_; }

  std::span<double> values() { return {dense_.data(), dense_.size()}; }
  std::span<const double> values() const { return {dense_.data(), dense_.size()}; }

  std::span<const std::int32_t> indices() const { return {sparse_.data(), static_cast<std::size_t>(nnz_)}; }
  /// The full sparse storage (capacity entries); write then `set_nnz`.
  std::span<std::int32_t> index_storage() { return {sparse_.data(), sparse_.size()}; }
  void set_nnz(int nnz);
  int nnz() const { return nnz_; }

 private:
  ObsKind kind_ = ObsKind::Dense;
  int dim_ = 0;
  std::vector<double> dense_;
  std::vector<std::int32_t> sparse_;
  int nnz_ = 0;
};

/// Euclidean distance between two observations of the same kind and size.
/// For sparse 0/1 observations that is sqrt(|symmetric difference|).
/// Throws Error on a kind or size mismatch.
double distance(const Observation& a, const Observation& b);
/// Exact equality (distance zero), without computing a square root.
bool equal(const Observation& a, const Observation& b);

/// A value-type snapshot of an environment's state with inline storage.
/// Holds any trivially copyable state of at most kCapacity bytes.
class Snapshot {
 public:
  static constexpr std::size_t kCapacity = 4096;

  Snapshot() = default;
  Snapshot(const Snapshot& o) : tag_(o.tag_), size_(o.size_) { std::memcpy(bytes_.data(), o.bytes_.data(), size_); }
  Snapshot& operator=(const Snapshot& o) {
    tag_ = o.tag_;
    size_ = o.size_;
    std::memcpy(bytes_.data(), o.bytes_.data(), size_);
    return *this;
  }

  /// Wraps a state; `tag` identifies the environment type that made it.
  template <class State>
  static Snapshot of(const State& s, std::uint32_t tag) {
    static_assert(std::is_trivially_copyable_v<State>, "snapshot state must be trivially copyable");
    static_assert(sizeof(State) <= kCapacity, "snapshot state too large");
    Snapshot snap;
    snap.tag_ = tag;
    snap.size_ = sizeof(State);
    std::memcpy(snap.bytes_.data(), &s, sizeof(State));
    return snap;
  }
  /// Unwraps a state; throws Error if the snapshot came from another type.
  template <class State>
  State as(std::uint32_t tag) const {
    if (tag != tag_ || size_ != sizeof(State)) {
      throw Error("Snapshot::restore: snapshot was taken from a different environment");
    }
    State s;
    std::memcpy(&s, bytes_.data(), sizeof(State));
    return s;
  }
  bool empty() const { return size_ == 0; }

 private:
  std::uint32_t tag_ = 0;
  std::uint32_t size_ = 0;
  alignas(std::max_align_t) std::array<std::byte, kCapacity> bytes_;
};

/// Static facts about an environment instance.
struct EnvInfo {
  std::string name;
  ObsKind obs_kind = ObsKind::Dense;
  int obs_dim = 0;      ///< dense length, or width of the sparse 0/1 vector
  int max_obs_nnz = 0;  ///< sparse only: upper bound on the ones
  int num_actions = 0;
  std::vector<std::string> action_names;
  int max_steps = 0;      ///< step cap (0 = none)
  double obs_low = 0.0;   ///< lower bound of every dense observation entry
  double obs_high = 0.0;  ///< upper bound of every dense observation entry
  /// Dense only: each entry's own bounds (gym's `observation_space.low` /
  /// `.high`), obs_dim values each, inside [obs_low, obs_high]; an entry
  /// without a bound holds std::numeric_limits<double>::lowest() / max().
  /// Empty (sparse environments, or a dense one that declares none): every
  /// entry has only the scalar bounds above. Self-play's `normalized`
  /// success test divides each entry's difference by high - low.
  std::vector<double> obs_low_per_dim;
  std::vector<double> obs_high_per_dim;  ///< see obs_low_per_dim
  /// Dense only: the entries that give the configuration (positions,
  /// angles), not its rates of change, ascending; empty when the
  /// environment declares none. Self-play's `positions` success test.
  std::vector<int> position_dims;
};

/// The environment interface.
class Env {
 public:
  virtual ~Env() = default;

  virtual const EnvInfo& info() const = 0;
  /// Starts a new episode, drawing randomness from `rng`.
  virtual void reset(Rng& rng) = 0;
  /// Applies `action`; throws InvalidAction outside [0, num_actions).
  virtual StepResult step(int action) = 0;
  /// Whether the episode has ended (terminal or truncated).
  virtual bool done() const = 0;
  /// Writes the current observation into `out` (from make_observation()).
  virtual void observe(Observation& out) const = 0;
  virtual Snapshot snapshot() const = 0;
  /// Restores a snapshot taken from an environment of the same type and
  /// options; throws Error otherwise.
  virtual void restore(const Snapshot& snap) = 0;
  /// A human-readable rendering of the current state (may contain ANSI codes).
  virtual std::string render() const = 0;

  /// A buffer of the right kind and size for `observe`.
  Observation make_observation() const;
  int num_actions() const { return info().num_actions; }
  const std::vector<std::string>& action_names() const { return info().action_names; }
};

/// Options for `make`: string key/value pairs, parsed and range-checked by
/// each environment; an unknown key is an InvalidOption error.
class EnvOptions {
 public:
  EnvOptions() = default;
  EnvOptions(std::initializer_list<std::pair<const std::string, std::string>> kv) : values_(kv) {}
  EnvOptions& set(const std::string& key, const std::string& value) {
    values_[key] = value;
    return *this;
  }
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  const std::map<std::string, std::string>& values() const { return values_; }

  /// Typed reads with a default; throw InvalidOption naming the key when the
  /// value does not parse or lies outside [lo, hi].
  long long get_int(const std::string& key, long long def, long long lo, long long hi) const;
  double get_double(const std::string& key, double def, double lo, double hi) const;
  bool get_bool(const std::string& key, bool def) const;
  /// Throws InvalidOption if any key is not in `known` (naming the env).
  void check_known(const std::string& env, const std::vector<std::string>& known) const;

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace envs
