#pragma once
/// Shared pieces of the `msp._msp` extension (docs/python.md).
///
/// The extension is defined topic by topic: `bind_errors`, `bind_envs`
/// (envs.cpp: one environment), `bind_vector` (vector.cpp: a batch of
/// them) and `bind_experiments` (experiments.cpp: training and the run
/// readers) each add their part to the module in module.cpp.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <string>

#include "envs/env.h"

namespace msp_python {

namespace py = pybind11;

/// The object was closed (`close()`); raised as msp.ClosedEnvError.
class ClosedEnv : public envs::Error {
 public:
  using envs::Error::Error;
};
/// `step` before the first `reset`; raised as msp.ResetNeeded.
class ResetNeeded : public envs::Error {
 public:
  using envs::Error::Error;
};
/// A second call entered an object that is in use; raised as msp.ConcurrentUseError.
class ConcurrentUse : public envs::Error {
 public:
  using envs::Error::Error;
};

/// Registers the exception types on `m` (msp.EnvError and the rest).
void bind_errors(py::module_& m);
/// msp._msp.EnvCore and the registry functions (envs.cpp).
void bind_envs(py::module_& m);
/// msp._msp.VectorCore (vector.cpp).
void bind_vector(py::module_& m);
/// msp.train, the run and experiment folder readers and their exception
/// types (experiments.cpp); only when the module links the experiments and
/// reports libraries (Note [python experiments], python/CMakeLists.txt).
void bind_experiments(py::module_& m);

// Note [busy flag]: every entry point of an environment object (step, reset,
// close, the state accessors) holds its busy flag for the whole call. A
// second thread calling in while the first is inside (the vector step runs
// with the GIL released), or a callback reached from inside a call (an
// action object whose __index__ or __array__ steps the same environment),
// gets ConcurrentUse at once instead of racing on the environment's state.
// The flag is an atomic exchange, a few nanoseconds.
class BusyGuard {
 public:
  BusyGuard(std::atomic<bool>& flag, const char* what) : flag_(flag) {
    if (flag_.exchange(true, std::memory_order_acquire)) {
      throw ConcurrentUse(std::string(what) +
                          ": this environment is already in use by another call (another thread, or a callback "
                          "from inside a call); an environment object serves one call at a time");
    }
  }
  ~BusyGuard() { flag_.store(false, std::memory_order_release); }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  std::atomic<bool>& flag_;
};

/// Sets the Python error for a C++ exception the way the module's pybind11
/// translators do (bind_errors), for entry points outside pybind11.
void set_python_error(const std::exception_ptr& error);

/// A new 1-D numpy array of `n` entries of `dtype` (a new reference).
PyObject* new_vector(const py::dtype& dtype, py::ssize_t n);

/// How an environment's observation reaches Python.
enum class ObsMode {
  Dense,   ///< classic control: float64 values; MazeBase: the uint8 0/1 grid, W*H*78 wide
  Sparse,  ///< MazeBase only: the sorted int32 indices of the ones, padded with -1 to max_obs_nnz
};

/// Parses "dense" / "sparse" for environment `env`; throws InvalidOption
/// otherwise, and for "sparse" on a dense environment.
ObsMode parse_obs_mode(const std::string& mode, const envs::EnvInfo& info);

/// The width of one observation row in `mode` (obs_dim, or max_obs_nnz).
int obs_width(const envs::EnvInfo& info, ObsMode mode);

/// The numpy dtype of one observation entry in `mode`.
py::dtype obs_dtype(const envs::EnvInfo& info, ObsMode mode);

/// Writes one observation row of `width` entries (obs_width) in `mode`.
/// Dense environments: the float64 values. Sparse ones: the uint8 0/1 grid
/// (Dense) or the int32 indices then -1 padding (Sparse).
inline void write_row(const envs::Observation& obs, ObsMode mode, int width, void* out) {
  if (obs.kind() == envs::ObsKind::Dense) {
    const auto v = obs.values();
    std::memcpy(out, v.data(), v.size() * sizeof(double));
    return;
  }
  const auto idx = obs.indices();
  if (mode == ObsMode::Dense) {
    auto* row = static_cast<std::uint8_t*>(out);
    std::memset(row, 0, static_cast<std::size_t>(width));
    for (const std::int32_t i : idx) row[i] = 1;
  } else {
    auto* row = static_cast<std::int32_t*>(out);
    std::memcpy(row, idx.data(), idx.size() * sizeof(std::int32_t));
    for (std::size_t i = idx.size(); i < static_cast<std::size_t>(width); ++i) row[i] = -1;
  }
}

/// The static facts of an environment as a dict (msp.Env builds its spaces
/// from it): name, obs_kind, obs_mode, obs_dim, obs_width, max_obs_nnz,
/// num_actions, action_names, max_steps, the bounds, position_dims.
py::dict info_dict(const envs::EnvInfo& info, const std::string& registry_name, ObsMode mode);

/// Builds the EnvOptions of a {key: value} map of strings.
envs::EnvOptions to_env_options(const std::map<std::string, std::string>& options);

/// The environment seed a Python caller passed: a non-negative int below
/// 2^64 (numpy integers too); throws ValueError / TypeError otherwise.
std::uint64_t to_seed(py::handle seed);

/// A seed from the operating system's entropy (gymnasium seeds an unseeded
/// environment the same way).
std::uint64_t entropy_seed();

}  // namespace msp_python
