// msp._msp.EnvCore: one environment of envs/ behind Python (the C++ half of
// msp.Env, python/msp/envs.py), and the registry functions.

#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <span>

#include "bindings.h"
#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mazebase_lightkey.h"
#include "envs/mountaincar.h"
#include "envs/registry.h"

namespace msp_python {

// ---- Shared helpers (bindings.h) ----

ObsMode parse_obs_mode(const std::string& mode, const envs::EnvInfo& info) {
  if (mode == "dense") return ObsMode::Dense;
  if (mode == "sparse") {
    if (info.obs_kind != envs::ObsKind::SparseBinary) {
      throw envs::InvalidOption(info.name + ": obs_mode 'sparse' needs a sparse environment (mazebase-lightkey); " +
                                info.name + " has dense observations only");
    }
    return ObsMode::Sparse;
  }
  throw envs::InvalidOption(info.name + ": obs_mode '" + mode + "' is neither 'dense' nor 'sparse'");
}

int obs_width(const envs::EnvInfo& info, ObsMode mode) {
  return mode == ObsMode::Sparse ? info.max_obs_nnz : info.obs_dim;
}

py::dtype obs_dtype(const envs::EnvInfo& info, ObsMode mode) {
  if (info.obs_kind == envs::ObsKind::Dense) return py::dtype::of<double>();
  return mode == ObsMode::Sparse ? py::dtype::of<std::int32_t>() : py::dtype::of<std::uint8_t>();
}

envs::EnvOptions to_env_options(const std::map<std::string, std::string>& options) {
  envs::EnvOptions out;
  for (const auto& [k, v] : options) out.set(k, v);
  return out;
}

std::uint64_t to_seed(py::handle seed) {
  PyObject* o = seed.ptr();
  if (PyFloat_Check(o) || !PyIndex_Check(o)) {
    throw py::type_error(std::string("seed must be None or a non-negative integer, got ") + Py_TYPE(o)->tp_name);
  }
  const py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(o));
  if (!index) throw py::error_already_set();
  const unsigned long long v = PyLong_AsUnsignedLongLong(index.ptr());
  if (v == static_cast<unsigned long long>(-1) && PyErr_Occurred()) {
    PyErr_Clear();
    throw py::value_error("seed must be a non-negative integer below 2**64, got " + py::str(index).cast<std::string>());
  }
  return static_cast<std::uint64_t>(v);
}

std::uint64_t entropy_seed() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) | static_cast<std::uint64_t>(device());
}

py::dict info_dict(const envs::EnvInfo& info, const std::string& registry_name, ObsMode mode) {
  py::dict d;
  d["name"] = info.name;
  d["registry_name"] = registry_name;
  d["obs_kind"] = info.obs_kind == envs::ObsKind::Dense ? "dense" : "sparse";
  d["obs_mode"] = mode == ObsMode::Dense ? "dense" : "sparse";
  d["obs_dim"] = info.obs_dim;
  d["obs_width"] = obs_width(info, mode);
  d["max_obs_nnz"] = info.max_obs_nnz;
  d["num_actions"] = info.num_actions;
  d["action_names"] = info.action_names;
  d["max_steps"] = info.max_steps;
  d["obs_low"] = info.obs_low;
  d["obs_high"] = info.obs_high;
  d["obs_low_per_dim"] = info.obs_low_per_dim;
  d["obs_high_per_dim"] = info.obs_high_per_dim;
  d["position_dims"] = info.position_dims;
  return d;
}

namespace {
/// The Python types of bind_errors, for set_python_error.
struct ErrorTypes {
  PyObject* env_error = nullptr;
  PyObject* closed = nullptr;
  PyObject* reset_needed = nullptr;
  PyObject* concurrent = nullptr;
  PyObject* invalid_action = nullptr;
  PyObject* invalid_option = nullptr;
  PyObject* parse_error = nullptr;
};
ErrorTypes error_types;
}  // namespace

void bind_errors(py::module_& m) {
  // pybind11 tries the most recently registered translator first, so the
  // base class envs::Error comes first and its subclasses after it.
  auto& env_error = py::register_exception<envs::Error>(m, "EnvError", PyExc_RuntimeError);
  error_types.env_error = env_error.ptr();
  error_types.closed = py::register_exception<ClosedEnv>(m, "ClosedEnvError", env_error).ptr();
  error_types.reset_needed = py::register_exception<ResetNeeded>(m, "ResetNeeded", env_error).ptr();
  error_types.concurrent = py::register_exception<ConcurrentUse>(m, "ConcurrentUseError", env_error).ptr();
  error_types.invalid_action = py::register_exception<envs::InvalidAction>(m, "InvalidAction", PyExc_ValueError).ptr();
  error_types.invalid_option = py::register_exception<envs::InvalidOption>(m, "InvalidOption", PyExc_ValueError).ptr();
  error_types.parse_error = py::register_exception<envs::ParseError>(m, "ParseError", PyExc_ValueError).ptr();
}

void set_python_error(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (py::error_already_set& e) {
    e.restore();
  } catch (const py::builtin_exception& e) {
    e.set_error();
  } catch (const ClosedEnv& e) {
    PyErr_SetString(error_types.closed, e.what());
  } catch (const ResetNeeded& e) {
    PyErr_SetString(error_types.reset_needed, e.what());
  } catch (const ConcurrentUse& e) {
    PyErr_SetString(error_types.concurrent, e.what());
  } catch (const envs::InvalidAction& e) {
    PyErr_SetString(error_types.invalid_action, e.what());
  } catch (const envs::InvalidOption& e) {
    PyErr_SetString(error_types.invalid_option, e.what());
  } catch (const envs::ParseError& e) {
    PyErr_SetString(error_types.parse_error, e.what());
  } catch (const envs::Error& e) {
    PyErr_SetString(error_types.env_error, e.what());
  } catch (const std::bad_alloc&) {
    PyErr_NoMemory();
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  } catch (...) {
    PyErr_SetString(PyExc_RuntimeError, "unknown C++ exception");
  }
}

PyObject* new_vector(const py::dtype& dtype, py::ssize_t n) {
  auto& api = py::detail::npy_api::get();
  Py_intptr_t dim = n;
  Py_INCREF(dtype.ptr());  // PyArray_NewFromDescr steals the descriptor
  PyObject* out = api.PyArray_NewFromDescr_(api.PyArray_Type_, dtype.ptr(), 1, &dim, nullptr, nullptr, 0, nullptr);
  if (out == nullptr) throw py::error_already_set();
  return out;
}

namespace {

// ---- Actions ----

/// The integer value of a Python action: int, bool, numpy integer or 0-d
/// integer array (anything with __index__ but float). Values beyond the
/// range of long long saturate (they are invalid actions either way).
long long action_value(py::handle action, const std::string& env) {
  PyObject* o = action.ptr();
  py::object index;
  if (!PyLong_Check(o)) {
    // numpy's bool_ still converts through __index__ (deprecated); like
    // gymnasium's Discrete.contains, it is not an action.
    static PyObject* numpy_bool = py::object(py::module_::import("numpy").attr("bool_")).release().ptr();
    if (PyFloat_Check(o) || !PyIndex_Check(o) || PyObject_TypeCheck(o, reinterpret_cast<PyTypeObject*>(numpy_bool))) {
      throw py::type_error(env + ": step: the action must be an integer (int or a numpy integer), got " +
                           Py_TYPE(o)->tp_name);
    }
    index = py::reinterpret_steal<py::object>(PyNumber_Index(o));
    if (!index) throw py::error_already_set();
    o = index.ptr();
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(o, &overflow);
  if (overflow != 0) return overflow > 0 ? LLONG_MAX : LLONG_MIN;
  if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
  return v;
}

[[noreturn]] void throw_invalid_action(const envs::EnvInfo& info, long long action, const std::string& where) {
  std::string names;
  for (std::size_t i = 0; i < info.action_names.size(); ++i) {
    names += (i == 0 ? "" : ", ") + std::to_string(i) + " = " + info.action_names[i];
  }
  throw envs::InvalidAction(info.name + ": " + where + "invalid action " + std::to_string(action) +
                            "; valid actions are 0.." + std::to_string(info.num_actions - 1) + " (" + names + ")");
}

// ---- Classic-control states (gym 0.10.5's env.state) ----

// Every classic environment is a ClassicControlEnv (envs/classic_control.h,
// Note [classic-control plumbing]): its state as gym's values, both ways.
template <class E>
struct StateTraits {
  static constexpr int kDim = E::kStateDim;
  static void get(const E& e, double* v) {
    const std::array<double, kDim> values = E::values_of(e.state());
    std::copy(values.begin(), values.end(), v);
  }
  static void set(E& e, const double* v) {
    e.set_state(E::state_of(std::span<const double, kDim>(v, static_cast<std::size_t>(kDim))));
  }
};

nlohmann::json item_json(const envs::MazeItemSpec& s) {
  nlohmann::json j = {{"type", envs::mazebase_type_name(s.type)}, {"x", s.x}, {"y", s.y}};
  switch (s.type) {
    case envs::MazeItemType::Switch:
      j["state"] = s.state;
      j["nstates"] = s.nstates;
      break;
    case envs::MazeItemType::Door:
      j["state"] = s.state;
      if (s.isopen) j["isopen"] = *s.isopen;
      break;
    case envs::MazeItemType::Goal:
      j["goal_id"] = s.goal_id;
      break;
    default:
      break;
  }
  return j;
}

/// One environment object: the C++ side of msp.Env.
class EnvCore {
 public:
  EnvCore(const std::string& name, const std::map<std::string, std::string>& options, const std::string& obs_mode)
      : name_(name), env_(envs::make(name, to_env_options(options))), info_(env_->info()) {
    mode_ = parse_obs_mode(obs_mode, info_);
    width_ = obs_width(info_, mode_);
    dtype_ = obs_dtype(info_, mode_);
    obs_ = env_->make_observation();
  }

  /// (obs, reward, terminated, truncated, info) as a new reference.
  PyObject* step(PyObject* action) {
    BusyGuard guard(busy_, "step");
    const long long a = action_value(action, info_.name);
    envs::Env& e = env("step");
    if (!ready_) throw ResetNeeded(info_.name + ": step() before reset(); call reset() first");
    if (a < 0 || a >= info_.num_actions) throw_invalid_action(info_, a, "step: ");
    const envs::StepResult r = e.step(static_cast<int>(a));
    py::object obs = observe_unlocked(e);
    py::object reward = py::reinterpret_steal<py::object>(PyFloat_FromDouble(r.reward));
    py::object info = py::reinterpret_steal<py::object>(PyDict_New());
    if (!reward || !info) throw py::error_already_set();
    PyObject* out = PyTuple_New(5);
    if (out == nullptr) throw py::error_already_set();
    PyTuple_SET_ITEM(out, 0, obs.release().ptr());
    PyTuple_SET_ITEM(out, 1, reward.release().ptr());
    PyTuple_SET_ITEM(out, 2, py::bool_(r.terminal).release().ptr());
    PyTuple_SET_ITEM(out, 3, py::bool_(r.truncated).release().ptr());
    PyTuple_SET_ITEM(out, 4, info.release().ptr());
    return out;
  }

  py::object reset(py::handle seed) {
    BusyGuard guard(busy_, "reset");
    envs::Env& e = env("reset");
    if (!seed.is_none()) {
      rng_.seed(to_seed(seed));
      seeded_ = true;
    } else if (!seeded_) {
      rng_.seed(entropy_seed());
      seeded_ = true;
    }
    e.reset(rng_);
    ready_ = true;
    return observe_unlocked(e);
  }

  py::object observe() {
    BusyGuard guard(busy_, "observe");
    envs::Env& e = env("observe");
    if (!ready_) throw ResetNeeded(info_.name + ": no observation before reset(); call reset() first");
    return observe_unlocked(e);
  }

  void close() {
    BusyGuard guard(busy_, "close");
    env_.reset();
  }
  bool closed() const { return env_ == nullptr; }

  std::string render() {
    BusyGuard guard(busy_, "render");
    envs::Env& e = env("render");
    if (!ready_) throw ResetNeeded(info_.name + ": nothing to render before reset(); call reset() first");
    return e.render();
  }

  py::dict info() const {
    py::dict d = info_dict(info_, name_, mode_);
    d["has_state"] = classic_dim() > 0;
    d["is_mazebase"] = dynamic_cast<const envs::MazeBaseLightKey*>(env_.get()) != nullptr;
    return d;
  }

  // -- classic control: env.unwrapped.state --

  py::array_t<double> get_state() {
    BusyGuard guard(busy_, "state");
    envs::Env& e = env("state");
    py::array_t<double> out(classic_dim_or_throw());
    double* v = out.mutable_data();
    if (auto* a = dynamic_cast<envs::Acrobot*>(&e)) StateTraits<envs::Acrobot>::get(*a, v);
    if (auto* c = dynamic_cast<envs::CartPole*>(&e)) StateTraits<envs::CartPole>::get(*c, v);
    if (auto* m = dynamic_cast<envs::MountainCar*>(&e)) StateTraits<envs::MountainCar>::get(*m, v);
    return out;
  }

  void set_state(py::handle value) {
    BusyGuard guard(busy_, "state");
    envs::Env& e = env("state");
    const int dim = classic_dim_or_throw();
    auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
    if (!arr) {
      throw py::type_error(info_.name + ": state must be " + std::to_string(dim) + " numbers, got " +
                           Py_TYPE(value.ptr())->tp_name);
    }
    if (arr.ndim() != 1 || arr.shape(0) != dim) {
      std::string shape;
      for (py::ssize_t i = 0; i < arr.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(arr.shape(i));
      throw py::value_error(info_.name + ": state must have shape (" + std::to_string(dim) + ",), got (" + shape + ")");
    }
    const double* v = arr.data();
    for (int i = 0; i < dim; ++i) {
      if (!std::isfinite(v[i])) {
        throw py::value_error(info_.name + ": state[" + std::to_string(i) + "] is " + std::to_string(v[i]) +
                              "; state values must be finite");
      }
    }
    if (auto* a = dynamic_cast<envs::Acrobot*>(&e)) StateTraits<envs::Acrobot>::set(*a, v);
    if (auto* c = dynamic_cast<envs::CartPole*>(&e)) StateTraits<envs::CartPole>::set(*c, v);
    if (auto* m = dynamic_cast<envs::MountainCar*>(&e)) StateTraits<envs::MountainCar>::set(*m, v);
    ready_ = true;
  }

  // -- MazeBase: explicit maps and the game's fields --

  void load_items(const std::string& items_json, double last_reward) {
    BusyGuard guard(busy_, "load_items");
    envs::MazeBaseLightKey& mb = maze("load_items");
    nlohmann::json items;
    try {
      items = nlohmann::json::parse(items_json);
    } catch (const nlohmann::json::exception& err) {
      throw envs::ParseError(std::string("load_items: not valid JSON: ") + err.what());
    }
    mb.load_items(items, last_reward);
    ready_ = true;
  }

  std::string items() {
    BusyGuard guard(busy_, "items");
    const envs::MazeBaseLightKey& mb = maze("items");
    nlohmann::json out = nlohmann::json::array();
    for (const envs::MazeItemSpec& s : mb.items()) out.push_back(item_json(s));
    return out.dump();
  }

  py::dict maze_state() {
    BusyGuard guard(busy_, "maze_state");
    const envs::MazeBaseLightKey& mb = maze("maze_state");
    py::dict d;
    d["width"] = mb.width();
    d["height"] = mb.height();
    d["agent"] = py::make_tuple(mb.agent_x(), mb.agent_y());
    d["goal"] = py::make_tuple(mb.goal_x(), mb.goal_y());
    d["switch"] = py::make_tuple(mb.switch_x(), mb.switch_y());
    d["door"] = py::make_tuple(mb.door_x(), mb.door_y());
    d["switch_state"] = mb.switch_state();
    d["door_open"] = mb.door_open();
    d["is_over"] = mb.is_over();
    d["reward"] = mb.reward();
    d["reward_so_far"] = mb.reward_so_far();
    d["steps"] = mb.steps_taken();
    d["generation_attempts"] = mb.generation_attempts();
    const envs::MazeGeneration& g = mb.last_generation();
    d["wall"] =
        py::dict(py::arg("dim") = g.wall_dim, py::arg("line") = g.wall_line, py::arg("opening") = g.wall_opening);
    d["side"] = g.side;
    return d;
  }

  std::string display() {
    BusyGuard guard(busy_, "display");
    return maze("display").display();
  }

 private:
  envs::Env& env(const char* fn) {
    if (!env_) throw ClosedEnv(info_.name + ": " + fn + "() on a closed environment");
    return *env_;
  }

  envs::MazeBaseLightKey& maze(const char* fn) {
    auto* mb = dynamic_cast<envs::MazeBaseLightKey*>(&env(fn));
    if (mb == nullptr) throw py::type_error(info_.name + ": " + fn + "() is for mazebase-lightkey only");
    return *mb;
  }

  int classic_dim() const {
    const envs::Env* e = env_.get();
    if (dynamic_cast<const envs::Acrobot*>(e) != nullptr) return StateTraits<envs::Acrobot>::kDim;
    if (dynamic_cast<const envs::CartPole*>(e) != nullptr) return StateTraits<envs::CartPole>::kDim;
    if (dynamic_cast<const envs::MountainCar*>(e) != nullptr) return StateTraits<envs::MountainCar>::kDim;
    return 0;
  }
  int classic_dim_or_throw() const {
    const int dim = classic_dim();
    if (dim == 0) {
      throw py::attribute_error(info_.name + ": has no gym-style state vector (only acrobot, cartpole, mountaincar)");
    }
    return dim;
  }

  py::object observe_unlocked(const envs::Env& e) {
    e.observe(obs_);
    auto out = py::reinterpret_steal<py::array>(new_vector(dtype_, width_));
    write_row(obs_, mode_, width_, out.mutable_data());
    return out;
  }

  std::string name_;
  std::unique_ptr<envs::Env> env_;
  envs::EnvInfo info_;  // a copy: still readable after close()
  ObsMode mode_ = ObsMode::Dense;
  int width_ = 0;
  py::dtype dtype_;
  envs::Observation obs_;
  envs::Rng rng_;
  bool seeded_ = false;
  bool ready_ = false;
  std::atomic<bool> busy_{false};
};

// Note [raw step]: step() is the call a Python loop makes millions of times,
// so it is a plain METH_O method of the class (PyDescr_NewMethod) rather
// than a pybind11 function: pybind11's dispatcher (overload records,
// argument loaders, the return caster) costs about as much as the
// environment's step itself. Everything else goes through pybind11.
//
// The C++ object is read from pybind11's instance record when it has the
// simple layout (one pybind11 base, as msp.Env's classes have): the method
// descriptor has already checked that self is an EnvCore, and py::cast's
// type lookup would hash the type's name on every call. Anything else takes
// py::cast.
EnvCore& env_core_of(PyObject* self) {
  auto* inst = reinterpret_cast<py::detail::instance*>(self);
  if (inst->simple_layout && inst->simple_holder_constructed && inst->simple_value_holder[0] != nullptr) {
    return *static_cast<EnvCore*>(inst->simple_value_holder[0]);
  }
  return py::cast<EnvCore&>(py::handle(self));
}

PyObject* env_step_entry(PyObject* self, PyObject* action) {
  try {
    return env_core_of(self).step(action);
  } catch (...) {
    set_python_error(std::current_exception());
    return nullptr;
  }
}

PyMethodDef env_step_def = {
    "step", env_step_entry, METH_O,
    "step(action) -> (observation, reward, terminated, truncated, info): applies one action (an integer)."};

}  // namespace

void bind_envs(py::module_& m) {
  m.def("env_names", &envs::names, "The registered environment names (msp env list), sorted.");
  m.def("env_description", &envs::description, py::arg("name"), "The one-line description of an environment.");
  m.def("env_options_help", &envs::options_help, py::arg("name"), "The one-line summary of an environment's options.");
  m.def("mazebase_vocabulary", &envs::MazeBaseLightKey::vocabulary, "The 78 MazeBase feature words in channel order.");

  py::class_<EnvCore> core(m, "EnvCore", "The C++ half of msp.Env (python/msp/envs.py); use msp.make.");
  core.def(py::init<const std::string&, const std::map<std::string, std::string>&, const std::string&>(),
           py::arg("name"), py::arg("options"), py::arg("obs_mode") = "dense")
      .def("_reset", &EnvCore::reset, py::arg("seed"))
      .def("_observe", &EnvCore::observe)
      .def("_close", &EnvCore::close)
      .def_property_readonly("closed", &EnvCore::closed)
      .def("_render", &EnvCore::render)
      .def("_info", &EnvCore::info)
      .def("_get_state", &EnvCore::get_state)
      .def("_set_state", &EnvCore::set_state, py::arg("state"))
      .def("_load_items", &EnvCore::load_items, py::arg("items_json"), py::arg("last_reward"))
      .def("_items", &EnvCore::items)
      .def("_maze_state", &EnvCore::maze_state)
      .def("_display", &EnvCore::display);
  // Note [raw step]
  PyObject* step = PyDescr_NewMethod(reinterpret_cast<PyTypeObject*>(core.ptr()), &env_step_def);
  if (step == nullptr) throw py::error_already_set();
  core.attr("step") = py::reinterpret_steal<py::object>(step);
}

}  // namespace msp_python
