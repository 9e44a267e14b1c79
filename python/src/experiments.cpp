// msp.train and the run-folder readers, the C++ half of msp.experiments
// (python/msp/experiments.py): a configuration built and checked as `msp
// train` builds it, the run trained by the experiments library with the GIL
// released, and run folders and experiment folders read by the library's own
// readers (Note [one log reader], experiments/run_log.h).

#include <pybind11/stl.h>

#include <toml++/toml.h>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "autograd/allocator.h"
#include "bindings.h"
#include "experiments/backend.h"
#include "experiments/config_file.h"
#include "experiments/error.h"
#include "experiments/experiment.h"
#include "experiments/progress.h"
#include "experiments/run_folder.h"
#include "experiments/run_log.h"
#include "experiments/runner.h"
#include "io/error.h"
#include "reports/error.h"
#include "reports/report.h"
#include "selfplay/config.h"

namespace msp_python {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// ---- Errors ----

/// A run folder that is not what the call needs (not a run folder, another
/// run's, unfinished where a summary is asked for); raised as
/// msp.RunFolderError.
class RunFolderProblem : public experiments::InputError {
 public:
  using experiments::InputError::InputError;
};

/// The Python types of bind_experiment_errors.
struct ExperimentErrorTypes {
  PyObject* error = nullptr;        // msp.ExperimentError(RuntimeError): experiments::Error
  PyObject* input = nullptr;        // msp.InputError(ExperimentError, ValueError): InputError
  PyObject* config = nullptr;       // msp.ConfigError(InputError): ConfigFileError, selfplay::ConfigError
  PyObject* run_folder = nullptr;   // msp.RunFolderError(InputError)
  PyObject* damaged = nullptr;      // msp.DamagedRunError(RunFolderError): DamagedRunError
  PyObject* log = nullptr;          // msp.LogError(InputError): LogError
  PyObject* report = nullptr;       // msp.ReportError(InputError): reports::Error
  PyObject* output = nullptr;       // msp.OutputError(ExperimentError, OSError): IoError, io::Error
  PyObject* non_finite = nullptr;   // msp.NonFiniteError(ExperimentError, ArithmeticError)
  PyObject* interrupted = nullptr;  // msp.Interrupted(ExperimentError): a signal msp itself caught
  PyObject* training = nullptr;     // msp.TrainingError(ExperimentError): other selfplay::Error
};
ExperimentErrorTypes error_types;

PyObject* new_error(py::module_& m, const char* name, std::initializer_list<PyObject*> bases, const char* doc) {
  py::tuple t(bases.size());
  std::size_t i = 0;
  for (PyObject* b : bases) t[i++] = py::reinterpret_borrow<py::object>(b);
  const std::string qualified = std::string("msp._msp.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, t.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.add_object(name, py::reinterpret_borrow<py::object>(type));
  return type;  // the module keeps a reference for the process's life
}

// Note [experiment errors]: experiments/error.h's hierarchy, as Python
// classes that also derive from the built-in exception a Python caller
// expects: a bad configuration or folder is a ValueError, an unwritable
// output an OSError, a non-finite loss an ArithmeticError. The message is the
// C++ one, unchanged.
void bind_experiment_errors(py::module_& m) {
  auto& t = error_types;
  t.error = new_error(m, "ExperimentError", {PyExc_RuntimeError}, "The root of msp's experiment errors.");
  t.input = new_error(m, "InputError", {t.error, PyExc_ValueError},
                      "Bad input: a configuration, a run or experiment folder, a log.");
  t.config =
      new_error(m, "ConfigError", {t.input}, "A configuration key or value that `msp train --set` would refuse.");
  t.run_folder =
      new_error(m, "RunFolderError", {t.input}, "A run folder that is not what the call needs (another run's, ...).");
  t.damaged = new_error(m, "DamagedRunError", {t.run_folder},
                        "A run folder whose files disagree with its checkpoint: resuming it is refused.");
  t.log = new_error(m, "LogError", {t.input}, "A log or exploration line that does not read back (file:line).");
  t.report = new_error(m, "ReportError", {t.input}, "An experiment folder that cannot be reported.");
  t.output = new_error(m, "OutputError", {t.error, PyExc_OSError}, "An output file could not be written.");
  t.non_finite = new_error(m, "NonFiniteError", {t.error, PyExc_ArithmeticError},
                           "Training met a non-finite loss, gradient or parameter (msp train exits 3).");
  t.interrupted = new_error(m, "Interrupted", {t.error}, "SIGINT or SIGTERM caught by msp stopped a run.");
  t.training = new_error(m, "TrainingError", {t.error}, "Another error of the self-play layer.");
  // pybind11's translator type takes the exception_ptr by value
  py::register_exception_translator([](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
    try {
      if (p) std::rethrow_exception(p);
    } catch (const reports::Error& e) {
      PyErr_SetString(error_types.report, e.what());
    } catch (const RunFolderProblem& e) {
      PyErr_SetString(error_types.run_folder, e.what());
    } catch (const experiments::ConfigFileError& e) {
      PyErr_SetString(error_types.config, e.what());
    } catch (const experiments::DamagedRunError& e) {
      PyErr_SetString(error_types.damaged, e.what());
    } catch (const experiments::LogError& e) {
      PyErr_SetString(error_types.log, e.what());
    } catch (const experiments::InputError& e) {
      PyErr_SetString(error_types.input, e.what());
    } catch (const experiments::IoError& e) {
      PyErr_SetString(error_types.output, e.what());
    } catch (const experiments::Interrupted& e) {
      PyErr_SetString(error_types.interrupted, e.what());
    } catch (const experiments::Error& e) {
      PyErr_SetString(error_types.error, e.what());
    } catch (const selfplay::ConfigError& e) {
      PyErr_SetString(error_types.config, e.what());
    } catch (const selfplay::NonFiniteError& e) {
      PyErr_SetString(error_types.non_finite, e.what());
    } catch (const selfplay::Error& e) {
      PyErr_SetString(error_types.training, e.what());
    } catch (const io::Error& e) {
      PyErr_SetString(error_types.output, e.what());
    }
  });
}

// ---- Configurations ----

// One Python value of a config dict as a TOML node of the same kind, so that
// experiments::toml_assignments checks it as it checks a file's value.
void add_toml_value(toml::table& table, const std::string& key, py::handle value, const std::string& path,
                    std::size_t depth) {
  if (py::isinstance<py::bool_>(value)) {
    table.insert_or_assign(key, value.cast<bool>());
  } else if (py::isinstance<py::int_>(value) || (!py::isinstance<py::float_>(value) && PyIndex_Check(value.ptr()))) {
    // ints and numpy integers; one beyond int64 is refused as TOML refuses it
    const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(value.ptr()));
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
    if (overflow != 0) {
      throw experiments::ConfigFileError("msp.train config: key '" + path +
                                         "' is an integer beyond 64 bits, which no key accepts");
    }
    table.insert_or_assign(key, static_cast<std::int64_t>(v));
  } else if (py::isinstance<py::float_>(value)) {
    table.insert_or_assign(key, value.cast<double>());
  } else if (py::isinstance<py::str>(value)) {
    table.insert_or_assign(key, value.cast<std::string>());
  } else if (py::isinstance<py::dict>(value)) {
    if (depth >= experiments::kMaxTomlDepth) {
      throw experiments::ConfigFileError("msp.train config: dicts nest deeper than " +
                                         std::to_string(experiments::kMaxTomlDepth) + " levels (key '" + path + "')");
    }
    toml::table sub;
    for (const auto& [k, v] : value.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) {
        throw py::type_error("msp.train config: the keys of '" + path + "' must be strings, not " +
                             std::string(py::str(py::type::of(k).attr("__name__"))));
      }
      const auto name = k.cast<std::string>();
      add_toml_value(sub, name, v, path + "." + name, depth + 1);
    }
    table.insert_or_assign(key, std::move(sub));
  } else {
    throw py::type_error("msp.train config: key '" + path + "' is a " +
                         std::string(py::str(py::type::of(value).attr("__name__"))) +
                         "; a value is a bool, an int, a float, a str or a dict of them");
  }
}

// The Config of msp.train: the TOML file `file` (when not empty) or the dict
// `config`, with the `set` overrides over it, checked and validated as `msp
// train --config FILE --set k=v` does (bin/train_command.cpp).
selfplay::Config build_config(const std::optional<py::dict>& config, const std::string& file,
                              const std::vector<std::string>& sets) {
  std::vector<experiments::Assignment> extra;
  extra.reserve(sets.size());
  for (const std::string& s : sets) extra.push_back(experiments::parse_override(s, "msp.train set"));
  selfplay::Config c;
  if (!file.empty()) {
    c = experiments::load_config_file(file, extra);
  } else {
    std::vector<experiments::Assignment> a;
    if (config) {
      toml::table table;
      for (const auto& [k, v] : *config) {
        if (!py::isinstance<py::str>(k)) {
          throw py::type_error("msp.train config: a key must be a str, not " +
                               std::string(py::str(py::type::of(k).attr("__name__"))));
        }
        const auto name = k.cast<std::string>();
        add_toml_value(table, name, v, name, 1);
      }
      a = experiments::toml_assignments(table, "msp.train config", {}, "msp.train config");
    }
    a.insert(a.end(), extra.begin(), extra.end());
    c = experiments::resolve(a, "msp.train config");
  }
  try {
    c.validate();
  } catch (const selfplay::ConfigError& e) {
    // named by its source as load_config_file names a file; bare for `set`
    // alone, as `msp train --set` says it
    throw experiments::ConfigFileError(config && file.empty() ? std::string("msp.train config: ") + e.what()
                                                              : std::string(e.what()));
  }
  return c;
}

// ---- Training ----

// Note [ctrl-c from python]: Python's own SIGINT handler only sets a flag
// that PyErr_CheckSignals turns into KeyboardInterrupt (or whatever a
// Python handler raises), and only with the GIL held. So msp.train installs
// no signal handler of its own (experiments::StopOnSignals would replace
// Python's); the run's should_stop, asked at every batch boundary, takes the
// GIL for that check alone. A pending exception is kept, the run stops at
// that boundary with its checkpoint written (resumable, byte-identical on
// resume), and the exception is raised once the GIL is back.
std::string train(const std::optional<py::dict>& config, const std::string& file, const std::vector<std::string>& sets,
                  const std::string& out, bool resume, bool quiet, bool wait_for_lock) {
  // Note [tuned at start] (autograd/allocator.cpp): importing msp leaves the
  // interpreter's malloc alone; training tunes it, as `msp train` does, for
  // the rest of the process (GLIBC_TUNABLES still wins).
  autograd::tune_allocator();
  const fs::path dir = out;
  selfplay::Config c;
  if (resume) {
    if (!fs::exists(dir / "config.toml")) {
      throw RunFolderProblem("msp.resume: " + dir.string() + " is not a run folder (no config.toml)");
    }
    c = experiments::read_run_config(dir);
  } else {
    c = build_config(config, file, sets);
    if (fs::exists(dir / "config.toml")) {
      if (const std::string why = experiments::run_config_mismatch(dir, c); !why.empty()) {
        throw RunFolderProblem("msp.train: " + dir.string() + " holds another run (" + why +
                               "); train into a new folder, or msp.resume() this one");
      }
    }
  }
  // The run folder's lock refuses a second trainer (Note [run folder lock]),
  // as ConfigFileError; asked first, it is the RunFolderError of a folder
  // (a process taking the lock between here and run_in_dir still gets the
  // library's refusal).
  if (!wait_for_lock && experiments::run_locked(dir)) {
    throw RunFolderProblem((resume ? "msp.resume: " : "msp.train: ") + dir.string() +
                           " is in use by another msp (lock " + (dir / ".lock").string() +
                           " is held); pass wait_for_lock=True to wait for it");
  }
  experiments::ProgressPrinter printer(quiet);
  experiments::RunOptions opts;
  opts.label = c.env + " " + selfplay::to_string(c.setting) + " seed " + std::to_string(c.seed);
  opts.on_progress = [&](const experiments::RunProgress& p) { printer.update(p); };
  opts.wait_for_lock = wait_for_lock;
  std::optional<py::error_already_set> pending;
  opts.should_stop = [&] {
    if (pending) return true;
    const py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) pending.emplace();  // fetches and clears the Python error
    return pending.has_value();
  };
  experiments::RunStatus status = experiments::RunStatus::Finished;
  try {
    const py::gil_scoped_release release;
    status = experiments::run_in_dir(dir, c, opts);
  } catch (const experiments::Interrupted& e) {
    printer.finish();
    if (!pending) throw;
    if (!quiet) std::cerr << "msp: " << e.what() << "\n";
    throw std::move(*pending);
  }
  printer.finish();
  if (pending) throw std::move(*pending);  // the run finished in the batch the signal came in
  if (status == experiments::RunStatus::AlreadyFinished) {
    if (!quiet) std::cerr << "msp: " << dir.string() << " is already finished (summary.json exists)\n";
    return "already finished";
  }
  if (!quiet) std::cerr << "msp: run finished in " << dir.string() << "\n";
  return "finished";
}

// ---- Reading run folders ----

py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return py::none();
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    case json::value_t::string:
      return py::str(j.get_ref<const std::string&>());
    case json::value_t::array: {
      py::list l(j.size());
      for (std::size_t i = 0; i < j.size(); ++i) l[i] = to_python(j[i]);
      return l;
    }
    case json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return d;
    }
    default:
      return py::none();
  }
}

// The lines of the log at `path` (of kind `kind`, or all when empty) as
// columns: {"columns": [names in order of first appearance], "data": [one
// list per column, None where a line lacks the key], "rows": n,
// "partial_tail": whether a torn last line was skipped}. The reading and its
// rules are experiments::for_each_log_line's.
py::dict read_log_columns(const std::string& path, bool allow_partial_tail, const std::optional<std::string>& kind) {
  std::vector<std::string> names;
  std::map<std::string, std::size_t> index;
  std::vector<py::list> columns;
  std::size_t rows = 0;
  const experiments::LogLines lines =
      experiments::for_each_log_line(path, allow_partial_tail, [&](const json& j, std::int64_t /*line*/) {
        if (kind && j.at("kind").get_ref<const std::string&>() != *kind) return;
        for (const auto& [k, v] : j.items()) {
          auto it = index.find(k);
          if (it == index.end()) {
            it = index.emplace(k, names.size()).first;
            names.push_back(k);
            py::list col;
            for (std::size_t r = 0; r < rows; ++r) col.append(py::none());
            columns.push_back(std::move(col));
          }
          columns[it->second].append(to_python(v));
        }
        ++rows;
        for (py::list& col : columns) {
          if (col.size() < rows) col.append(py::none());
        }
      });
  py::dict out;
  out["exists"] = lines.exists;
  out["columns"] = names;
  py::list data;
  for (py::list& col : columns) data.append(col);
  out["data"] = data;
  out["rows"] = rows;
  out["partial_tail"] = lines.partial_tail;
  return out;
}

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(double));
  return a;
}

template <class T>
py::array_t<T> to_int_array(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

// Alice's pairs of exploration file `path` (experiments::read_exploration):
// {"exists", "sparse", "episode": int64 array, "start", "end": per pair a
// float64 array (dense) or the int32 indices of the ones (sparse)}.
py::dict read_exploration_pairs(const std::string& path) {
  const experiments::Exploration ex = experiments::read_exploration(path);
  py::dict out;
  out["exists"] = ex.exists;
  out["sparse"] = ex.sparse;
  std::vector<std::int64_t> episodes;
  py::list start, end;
  for (const auto& p : ex.pairs) {
    episodes.push_back(p.episode);
    if (ex.sparse) {
      start.append(to_int_array(p.start_ones));
      end.append(to_int_array(p.end_ones));
    } else {
      start.append(to_array(p.start));
      end.append(to_array(p.end));
    }
  }
  out["episode"] = to_int_array(episodes);
  out["start"] = start;
  out["end"] = end;
  return out;
}

// The target rewards of one run's log as `msp report` reads them
// (experiments::read_run_log): {"exists", "reward", "env_steps",
// "partial_tail", "selfplay_episodes"}.
py::dict read_rewards(const std::string& path, bool allow_partial_tail) {
  const experiments::RunLog log = experiments::read_run_log(path, allow_partial_tail);
  py::dict out;
  out["exists"] = log.exists;
  out["reward"] = to_array(log.reward);
  out["env_steps"] = to_int_array(log.env_steps);
  out["partial_tail"] = log.partial_tail;
  out["selfplay_episodes"] = log.selfplay_episodes;
  return out;
}

// ---- Experiment folders ----

py::dict report_spec(const experiments::ReportSpec& r) {
  py::dict d;
  d["window"] = r.window;
  d["checkpoints"] = r.checkpoints;
  d["threshold"] = r.has_threshold ? py::object(py::float_(r.threshold)) : py::object(py::none());
  d["paper"] = r.paper;
  d["compare"] = r.compare;
  d["baseline"] = r.baseline;
  py::list pairs;
  for (const auto& [a, b] : r.pairs) pairs.append(py::make_tuple(a, b));
  d["pairs"] = pairs;
  d["solve_threshold"] = r.has_solve_threshold ? py::object(py::float_(r.solve_threshold)) : py::object(py::none());
  d["solve_window"] = r.solve_window;
  return d;
}

// Where the experiment in `dir` stands (experiments::experiment_status, what
// `msp experiment status` prints): its name, backend, [report] request and
// one dict per run in plan order.
py::dict experiment_status(const std::string& dir) {
  const experiments::ExperimentStatus st = experiments::experiment_status(dir);
  py::dict out;
  out["name"] = st.experiment.name;
  out["backend"] = st.backend;
  out["code"] = st.code;
  out["report"] = report_spec(st.experiment.report);
  py::list runs;
  for (std::size_t i = 0; i < st.experiment.runs.size(); ++i) {
    const experiments::ExperimentRun& r = st.experiment.runs[i];
    const experiments::RunState& s = st.states.at(i);
    py::dict d;
    d["run"] = r.name;
    d["label"] = r.setting;
    d["seed"] = r.seed;
    d["setting"] = selfplay::to_string(r.config.setting);
    d["dir"] = (fs::path(dir) / r.dir).string();
    d["state"] = experiments::to_string(s.kind);
    d["episodes"] = s.episodes;
    d["total_episodes"] = s.total_episodes;
    d["exit_code"] = s.exit_code ? py::object(py::int_(*s.exit_code)) : py::object(py::none());
    d["detail"] = s.detail;
    d["bytes"] = s.bytes;
    runs.append(d);
  }
  out["runs"] = runs;
  return out;
}

py::dict write_report(const std::string& dir, bool figures, bool finished_only, bool per_seed, int resamples,
                      std::uint64_t seed, const std::string& gnuplot) {
  reports::ReportOptions o;
  o.dir = dir;
  o.figures = figures;
  o.finished_only = finished_only;
  o.per_seed = per_seed;
  o.resamples = resamples;
  o.seed = seed;
  o.gnuplot = gnuplot;
  reports::ReportSummary s;
  {
    const py::gil_scoped_release release;
    s = reports::write_report(o);
  }
  py::dict out;
  out["report"] = s.report.string();
  py::list figs;
  for (const auto& f : s.figures) figs.append(f.string());
  out["figures"] = figs;
  out["runs"] = s.runs;
  out["unfinished_runs"] = s.unfinished_runs;
  return out;
}

}  // namespace

void bind_experiments(py::module_& m) {
  bind_experiment_errors(m);
  m.attr("has_experiments") = true;
  m.def(
      "allocator_tuning_at_start",
      [] { return std::string(autograd::to_string(autograd::allocator_tuning_at_start())); },
      "What the C++ libraries' start-up malloc tuning did when the module loaded (Note [tuned at start])");
  m.def("train", &train, py::arg("config"), py::arg("file"), py::arg("sets"), py::arg("out"), py::arg("resume"),
        py::arg("quiet"), py::arg("wait_for_lock"),
        "Trains (or resumes) the run in folder `out`, as `msp train` does; see msp.train.");
  m.def(
      "resolved_config",
      [](const std::optional<py::dict>& config, const std::string& file, const std::vector<std::string>& sets) {
        return experiments::to_toml(build_config(config, file, sets));
      },
      py::arg("config"), py::arg("file"), py::arg("sets"),
      "The resolved configuration as TOML with each value's origin (`msp train --print-config`).");
  m.def(
      "run_config_toml", [](const std::string& dir) { return experiments::to_toml(experiments::read_run_config(dir)); },
      py::arg("dir"), "The resolved configuration stored in run folder `dir`, as TOML.");
  m.def(
      "run_log_path", [](const std::string& dir) { return experiments::run_log_path(dir).string(); }, py::arg("dir"),
      "DIR/log.jsonl.zst if it exists, else DIR/log.jsonl.");
  m.def(
      "run_exploration_path", [](const std::string& dir) { return experiments::run_exploration_path(dir).string(); },
      py::arg("dir"), "DIR/exploration.jsonl.zst if it exists, else DIR/exploration.jsonl.");
  m.def(
      "run_finished", [](const std::string& dir) { return experiments::run_finished(dir); }, py::arg("dir"),
      "Whether DIR/summary.json exists.");
  m.def("read_log_columns", &read_log_columns, py::arg("path"), py::arg("allow_partial_tail"), py::arg("kind"),
        "A log's lines (of one kind) as columns, read by the experiments library.");
  m.def("read_exploration_pairs", &read_exploration_pairs, py::arg("path"), "Alice's (s0, sT) pairs of a run.");
  m.def("read_rewards", &read_rewards, py::arg("path"), py::arg("allow_partial_tail"),
        "A log's target rewards and env steps as `msp report` reads them.");
  m.def("experiment_status", &experiment_status, py::arg("dir"), "Where an experiment folder's runs stand.");
  m.def("write_report", &write_report, py::arg("dir"), py::arg("figures"), py::arg("finished_only"),
        py::arg("per_seed"), py::arg("resamples"), py::arg("seed"), py::arg("gnuplot"),
        "Writes DIR/report.md and its figures, as `msp report` does.");
}

}  // namespace msp_python
