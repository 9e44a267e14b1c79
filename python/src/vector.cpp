// msp._msp.VectorCore: N environments of one kind stepped together, the C++
// half of msp.vector.VectorEnv (python/msp/vector.py). One call steps every
// environment, writing observations, rewards and flags into numpy arrays
// allocated once, with the GIL released and the environments split over a
// small pool of threads.

#include <pthread.h>
#include <pybind11/stl.h>

#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <vector>

#include "bindings.h"
#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/mazebase_lightkey.h"
#include "envs/mountaincar.h"
#include "envs/registry.h"

namespace msp_python {
namespace {

// ---- Forks ----

// How many times this process is a fork child of the process that loaded the
// module (counted by a pthread_atfork child handler; getpid() would be a
// system call on every step, as glibc no longer caches it).
std::atomic<std::uint64_t> fork_count{0};
void count_fork() { fork_count.fetch_add(1, std::memory_order_relaxed); }

// ---- A fixed pool of worker threads ----

/// Runs a job as `tasks` pieces at once: the calling thread runs piece 0,
/// one worker thread each of the others. Exceptions of a piece are caught
/// and the first is rethrown by run(), after every piece has finished.
class Pool {
 public:
  explicit Pool(int tasks) : tasks_(tasks) {
    for (int t = 1; t < tasks_; ++t) threads_.emplace_back([this, t] { work(t); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  int tasks() const { return tasks_; }

  template <class F>
  void run(F&& piece) {
    errors_.assign(static_cast<std::size_t>(tasks_), nullptr);
    const std::function<void(int)> job = [&](int t) {
      try {
        piece(t);
      } catch (...) {
        errors_[static_cast<std::size_t>(t)] = std::current_exception();
      }
    };
    if (tasks_ > 1) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        job_ = &job;
        pending_ = tasks_ - 1;
        ++generation_;
      }
      wake_.notify_all();
    }
    job(0);
    if (tasks_ > 1) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return pending_ == 0; });
      job_ = nullptr;
    }
    for (const std::exception_ptr& e : errors_) {
      if (e) std::rethrow_exception(e);
    }
  }

 private:
  void work(int t) {
    std::uint64_t seen = 0;
    for (;;) {
      const std::function<void(int)>* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        job = job_;
      }
      (*job)(t);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--pending_ == 0) done_.notify_one();
      }
    }
  }

  int tasks_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  const std::function<void(int)>* job_ = nullptr;
  std::vector<std::exception_ptr> errors_;
};

// ---- The per-type batch loops ----

/// Where one call writes its results (raw pointers into the numpy buffers).
struct Outputs {
  char* obs = nullptr;
  char* final_obs = nullptr;
  std::size_t row_bytes = 0;
  double* rewards = nullptr;
  bool* terminated = nullptr;
  bool* truncated = nullptr;
  bool* final_mask = nullptr;
};

class Batch {
 public:
  virtual ~Batch() = default;
  /// Resets environments [b, e) from their generators and writes their observations.
  virtual void reset(int b, int e, int task, const Outputs& out) = 0;
  /// Steps environments [b, e) (gymnasium's next-step or same-step autoreset).
  virtual void step(int b, int e, int task, const std::int64_t* actions, bool same_step, const Outputs& out) = 0;
};

// Note [typed batch]: the loop is compiled once per environment class, so
// step_fast / observe_fast bind statically and inline (the classic-control
// steps are a few hundred nanoseconds; a virtual call and an Observation
// copy per environment would be a visible share of that). envs::Env itself
// is the fallback for any other registered environment.
template <class E>
class TypedBatch final : public Batch {
 public:
  TypedBatch(std::vector<std::unique_ptr<envs::Env>>& envs, std::vector<envs::Rng>& rngs,
             std::vector<std::uint8_t>& autoreset, ObsMode mode, int width, int tasks)
      : envs_(envs), rngs_(rngs), autoreset_(autoreset), mode_(mode), width_(width) {
    for (int t = 0; t < tasks; ++t) scratch_.push_back(envs_.front()->make_observation());
  }

  void reset(int b, int e, int task, const Outputs& out) override {
    for (int i = b; i < e; ++i) {
      E& env = at(i);
      env.reset(rngs_[static_cast<std::size_t>(i)]);
      observe(env, task, out.obs + static_cast<std::size_t>(i) * out.row_bytes);
      out.rewards[i] = 0.0;
      out.terminated[i] = false;
      out.truncated[i] = false;
      out.final_mask[i] = false;
      autoreset_[static_cast<std::size_t>(i)] = 0;
    }
  }

  void step(int b, int e, int task, const std::int64_t* actions, bool same_step, const Outputs& out) override {
    for (int i = b; i < e; ++i) {
      E& env = at(i);
      const auto slot = static_cast<std::size_t>(i);
      char* row = out.obs + slot * out.row_bytes;
      out.final_mask[i] = false;
      if (!same_step && autoreset_[slot]) {
        // next-step: the step after an episode's end resets it, ignoring the action.
        env.reset(rngs_[slot]);
        out.rewards[i] = 0.0;
        out.terminated[i] = false;
        out.truncated[i] = false;
        autoreset_[slot] = 0;
        observe(env, task, row);
        continue;
      }
      const envs::StepResult r = step_one(env, static_cast<int>(actions[i]));
      out.rewards[i] = r.reward;
      out.terminated[i] = r.terminal;
      out.truncated[i] = r.truncated;
      if (same_step && r.done()) {
        // same-step: the final observation goes to info["final_obs"], the reset's to obs.
        observe(env, task, out.final_obs + slot * out.row_bytes);
        out.final_mask[i] = true;
        env.reset(rngs_[slot]);
      } else {
        autoreset_[slot] = r.done() ? 1 : 0;
      }
      observe(env, task, row);
    }
  }

 private:
  E& at(int i) { return static_cast<E&>(*envs_[static_cast<std::size_t>(i)]); }

  static envs::StepResult step_one(E& env, int action) {
    if constexpr (std::is_same_v<E, envs::Env>) {
      return env.step(action);
    } else {
      return env.step_fast(action);
    }
  }

  void observe(const E& env, int task, char* row) {
    if constexpr (std::is_same_v<E, envs::Acrobot> || std::is_same_v<E, envs::CartPole> ||
                  std::is_same_v<E, envs::MountainCar>) {
      (void)task;
      env.observe_fast(reinterpret_cast<double*>(row));
    } else {
      envs::Observation& obs = scratch_[static_cast<std::size_t>(task)];
      env.observe(obs);
      write_row(obs, mode_, width_, row);
    }
  }

  std::vector<std::unique_ptr<envs::Env>>& envs_;
  std::vector<envs::Rng>& rngs_;
  std::vector<std::uint8_t>& autoreset_;  // Note [one byte per environment]
  ObsMode mode_;
  int width_;
  std::vector<envs::Observation> scratch_;  // one per task
};

// ---- The vector environment ----

class VectorCore {
 public:
  VectorCore(const std::string& name, const std::map<std::string, std::string>& options, int num_envs, int num_threads,
             const std::string& autoreset_mode, const std::string& obs_mode)
      : name_(name) {
    if (num_envs < 1) throw py::value_error("num_envs must be at least 1, got " + std::to_string(num_envs));
    if (num_threads < 1) throw py::value_error("num_threads must be at least 1, got " + std::to_string(num_threads));
    if (autoreset_mode == "next_step") {
      same_step_ = false;
    } else if (autoreset_mode == "same_step") {
      same_step_ = true;
    } else {
      throw py::value_error("autoreset_mode must be 'next_step' or 'same_step', got '" + autoreset_mode + "'");
    }
    const envs::EnvOptions opts = to_env_options(options);
    for (int i = 0; i < num_envs; ++i) envs_.push_back(envs::make(name, opts));
    info_ = envs_.front()->info();
    mode_ = parse_obs_mode(obs_mode, info_);
    width_ = obs_width(info_, mode_);
    const py::dtype dtype = obs_dtype(info_, mode_);
    rngs_.resize(static_cast<std::size_t>(num_envs));
    seeded_.assign(static_cast<std::size_t>(num_envs), false);
    autoreset_.assign(static_cast<std::size_t>(num_envs), 0);
    threads_ = std::min(num_threads, num_envs);

    const envs::Env* first = envs_.front().get();
    if (dynamic_cast<const envs::Acrobot*>(first) != nullptr) {
      batch_ = make_batch<envs::Acrobot>();
    } else if (dynamic_cast<const envs::CartPole*>(first) != nullptr) {
      batch_ = make_batch<envs::CartPole>();
    } else if (dynamic_cast<const envs::MountainCar*>(first) != nullptr) {
      batch_ = make_batch<envs::MountainCar>();
    } else if (dynamic_cast<const envs::MazeBaseLightKey*>(first) != nullptr) {
      batch_ = make_batch<envs::MazeBaseLightKey>();
    } else {
      batch_ = make_batch<envs::Env>();
    }

    const auto n = static_cast<py::ssize_t>(num_envs);
    const auto w = static_cast<py::ssize_t>(width_);
    obs_ = py::array(dtype, {n, w});
    final_obs_ = py::array(dtype, {n, w});
    rewards_ = py::array_t<double>(n);
    terminated_ = py::array_t<bool>(n);
    truncated_ = py::array_t<bool>(n);
    final_mask_ = py::array_t<bool>(n);
    std::memset(obs_.mutable_data(), 0, static_cast<std::size_t>(obs_.nbytes()));
    std::memset(final_obs_.mutable_data(), 0, static_cast<std::size_t>(final_obs_.nbytes()));
    out_.obs = static_cast<char*>(obs_.mutable_data());
    out_.final_obs = static_cast<char*>(final_obs_.mutable_data());
    out_.row_bytes = static_cast<std::size_t>(w) * static_cast<std::size_t>(dtype.itemsize());
    out_.rewards = rewards_.mutable_data();
    out_.terminated = terminated_.mutable_data();
    out_.truncated = truncated_.mutable_data();
    out_.final_mask = final_mask_.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) {
      out_.rewards[i] = 0.0;
      out_.terminated[i] = out_.truncated[i] = out_.final_mask[i] = false;
    }
    forks_ = fork_count.load(std::memory_order_relaxed);
    if (threads_ > 1) pool_ = std::make_unique<Pool>(threads_);
  }

  ~VectorCore() { release_pool(); }
  VectorCore(const VectorCore&) = delete;
  VectorCore& operator=(const VectorCore&) = delete;

  /// Resets every environment; `seeds[i]` reseeds environment i (None keeps
  /// its stream, or seeds it from entropy the first time). Returns the
  /// observation buffer.
  py::object reset(const std::vector<std::optional<py::object>>& seeds) {
    check_fork();
    BusyGuard guard(busy_, "reset");
    check_open("reset");
    if (seeds.size() != envs_.size()) {
      throw py::value_error(name_ + ": reset: " + std::to_string(seeds.size()) + " seeds for " +
                            std::to_string(envs_.size()) + " environments");
    }
    std::vector<std::uint64_t> values(seeds.size());
    std::vector<bool> given(seeds.size(), false);
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (seeds[i] && !seeds[i]->is_none()) {
        values[i] = to_seed(*seeds[i]);
        given[i] = true;
      }
    }
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (given[i]) {
        rngs_[i].seed(values[i]);
        seeded_[i] = true;
      } else if (!seeded_[i]) {
        rngs_[i].seed(entropy_seed());
        seeded_[i] = true;
      }
    }
    check_forked_during_call();
    run([&](int b, int e, int task) { batch_->reset(b, e, task, out_); });
    ready_ = true;
    return obs_;
  }

  /// Steps every environment with `actions` (num_envs integers). Returns
  /// (obs, rewards, terminated, truncated, ended): fresh copies of the
  /// buffers, or the buffers themselves when `copy` is false; `ended` is
  /// whether a same-step reset happened (final_obs() and final_mask() then
  /// say where).
  py::tuple step(py::handle actions, bool copy) {
    check_fork();
    BusyGuard guard(busy_, "step");
    check_open("step");
    convert_actions(actions);
    if (!ready_) throw ResetNeeded(name_ + ": step() before reset(); call reset() first");
    check_forked_during_call();
    const std::int64_t* a = actions_.data();
    run([&](int b, int e, int task) { batch_->step(b, e, task, a, same_step_, out_); });
    bool ended = false;
    if (same_step_) {
      for (int i = 0; i < num_envs() && !ended; ++i) ended = out_.final_mask[i];
    }
    if (!copy) return py::make_tuple(obs_, rewards_, terminated_, truncated_, ended);
    return py::make_tuple(copy_of(obs_), copy_of(rewards_), copy_of(terminated_), copy_of(truncated_), ended);
  }

  /// The same-step final observations (rows where final_mask() is set are
  /// valid) and their mask, as the internal buffers.
  py::array final_obs() const { return final_obs_; }
  py::array final_mask() const { return final_mask_; }

  void close() {
    BusyGuard guard(busy_, "close");
    release_pool();
    envs_.clear();
    closed_ = true;
  }
  bool closed() const { return closed_; }
  int num_envs() const { return static_cast<int>(rngs_.size()); }
  int num_threads() const { return threads_; }
  py::dict info() const { return info_dict(info_, name_, mode_); }

 private:
  static py::object copy_of(const py::array& a) {
    PyObject* c = py::detail::npy_api::get().PyArray_NewCopy_(a.ptr(), 0 /* NPY_CORDER */);
    if (c == nullptr) throw py::error_already_set();
    return py::reinterpret_steal<py::object>(c);
  }

  template <class E>
  std::unique_ptr<Batch> make_batch() {
    return std::make_unique<TypedBatch<E>>(envs_, rngs_, autoreset_, mode_, width_, threads_);
  }

  void check_open(const char* fn) const {
    if (closed_) throw ClosedEnv(name_ + ": " + fn + "() on a closed vector environment");
  }

  // Note [fork]: a fork() copies this object but not the pool's worker
  // threads. In the child the old pool is abandoned (never joined or
  // destroyed: its threads do not exist there and its mutex may have been
  // held by one of them) and a new one is started, so the child's
  // environments carry on from the state they had at the fork. If another
  // thread of the parent was inside a step or reset at the fork, the copy
  // is half-stepped and the busy flag is set: the child is refused.
  void check_fork() {
    if (fork_count.load(std::memory_order_relaxed) == forks_) return;
    if (busy_.load()) {
      throw envs::Error(name_ +
                        ": this process was forked while another thread was stepping this vector environment; its "
                        "copy in the child is incomplete: make a new one in the child");
    }
    (void)pool_.release();  // Note [fork]: abandoned on purpose
    forks_ = fork_count.load(std::memory_order_relaxed);
    if (threads_ > 1 && !closed_) pool_ = std::make_unique<Pool>(threads_);
  }

  // A callback run by this call (the actions' __array__, a seed's
  // __index__) may itself fork: the child then continues this very call with
  // the parent's pool. It is refused before any environment is touched; the
  // child's next call starts a new pool (Note [fork]).
  void check_forked_during_call() const {
    if (fork_count.load(std::memory_order_relaxed) != forks_) {
      throw envs::Error(name_ +
                        ": the process forked inside this call (from a callback); nothing was stepped, call again");
    }
  }

  void release_pool() {
    if (fork_count.load(std::memory_order_relaxed) != forks_) {
      (void)pool_.release();  // Note [fork]
    } else {
      pool_.reset();
    }
  }

  // Splits [0, num_envs) into contiguous ranges, one per task, and runs them
  // with the GIL released.
  template <class F>
  void run(F&& range) {
    const int n = num_envs();
    const int tasks = pool_ ? pool_->tasks() : 1;
    auto piece = [&](int t) {
      const int b = static_cast<int>(static_cast<long long>(n) * t / tasks);
      const int e = static_cast<int>(static_cast<long long>(n) * (t + 1) / tasks);
      range(b, e, t);
    };
    py::gil_scoped_release release;
    if (pool_) {
      pool_->run(piece);
    } else {
      piece(0);
    }
  }

  // Copies the actions into actions_ (so no other thread can change them
  // while the GIL is released) after checking their type, shape and range:
  // a bad batch leaves every environment untouched.
  void convert_actions(py::handle actions) {
    // numpy.asarray rather than py::array::ensure: an exception raised by
    // the caller's __array__ (a ConcurrentUse among them) reaches the caller
    // as itself instead of being replaced.
    static PyObject* asarray = py::object(py::module_::import("numpy").attr("asarray")).release().ptr();
    py::array arr;
    if (py::isinstance<py::array>(actions)) {
      arr = py::reinterpret_borrow<py::array>(actions);
    } else {
      py::object converted = py::reinterpret_borrow<py::object>(asarray)(actions);
      if (!py::isinstance<py::array>(converted)) {
        throw py::type_error(name_ + ": step: the actions must be an array of " + std::to_string(num_envs()) +
                             " integers, got " + Py_TYPE(actions.ptr())->tp_name);
      }
      arr = py::reinterpret_steal<py::array>(converted.release());
    }
    const char kind = arr.dtype().kind();
    if (kind != 'i' && kind != 'u') {
      throw py::type_error(name_ + ": step: the actions must be integers, got an array of dtype " +
                           py::str(arr.dtype()).cast<std::string>());
    }
    if (arr.ndim() != 1 || arr.shape(0) != num_envs()) {
      std::string shape;
      for (py::ssize_t i = 0; i < arr.ndim(); ++i) shape += (i ? ", " : "") + std::to_string(arr.shape(i));
      throw py::value_error(name_ + ": step: the actions must have shape (" + std::to_string(num_envs()) + ",), got (" +
                            shape + ")");
    }
    auto ints = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(arr);
    if (!ints) throw py::error_already_set();
    actions_.assign(ints.data(), ints.data() + ints.size());
    const bool unsigned_big = kind == 'u' && arr.dtype().itemsize() == 8;
    for (std::size_t i = 0; i < actions_.size(); ++i) {
      const std::int64_t a = actions_[i];
      if (a < 0 || a >= info_.num_actions) {
        std::string names;
        for (std::size_t k = 0; k < info_.action_names.size(); ++k) {
          names += (k == 0 ? "" : ", ") + std::to_string(k) + " = " + info_.action_names[k];
        }
        const std::string shown = unsigned_big ? py::str(arr[py::int_(i)]).cast<std::string>() : std::to_string(a);
        throw envs::InvalidAction(name_ + ": step: actions[" + std::to_string(i) + "] = " + shown +
                                  " is not a valid action; valid actions are 0.." +
                                  std::to_string(info_.num_actions - 1) + " (" + names + ")");
      }
    }
  }

  std::string name_;
  envs::EnvInfo info_;
  ObsMode mode_ = ObsMode::Dense;
  int width_ = 0;
  bool same_step_ = false;
  int threads_ = 1;
  std::vector<std::unique_ptr<envs::Env>> envs_;
  std::vector<envs::Rng> rngs_;
  std::vector<bool> seeded_;
  // Note [one byte per environment]: the worker threads write the flags of
  // neighbouring environments at once, so each has a byte of its own; a
  // std::vector<bool> packs 64 into a word, and two threads' read-modify-
  // writes of one word lose each other's bits (a next-step reset skipped or
  // repeated: the observations then differ with the thread count).
  std::vector<std::uint8_t> autoreset_;
  std::unique_ptr<Batch> batch_;
  std::unique_ptr<Pool> pool_;
  std::uint64_t forks_ = 0;  // fork_count when pool_ was started
  std::vector<std::int64_t> actions_;
  py::array obs_, final_obs_;
  py::array_t<double> rewards_;
  py::array_t<bool> terminated_, truncated_, final_mask_;
  Outputs out_;
  bool ready_ = false;
  bool closed_ = false;
  std::atomic<bool> busy_{false};
};

}  // namespace

void bind_vector(py::module_& m) {
  // Note [fork]: the child handler counts forks for check_fork.
  static const int atfork = pthread_atfork(nullptr, nullptr, count_fork);
  if (atfork != 0) throw std::runtime_error("msp._msp: pthread_atfork failed");
  py::class_<VectorCore>(m, "VectorCore", "The C++ half of msp.vector.VectorEnv; use msp.vector.make.")
      .def(py::init<const std::string&, const std::map<std::string, std::string>&, int, int, const std::string&,
                    const std::string&>(),
           py::arg("name"), py::arg("options"), py::arg("num_envs"), py::arg("num_threads") = 1,
           py::arg("autoreset_mode") = "next_step", py::arg("obs_mode") = "dense")
      .def("_reset", &VectorCore::reset, py::arg("seeds"))
      .def("_step", &VectorCore::step, py::arg("actions"), py::arg("copy"))
      .def("_final_obs", &VectorCore::final_obs)
      .def("_final_mask", &VectorCore::final_mask)
      .def("_close", &VectorCore::close)
      .def_property_readonly("closed", &VectorCore::closed)
      .def_property_readonly("num_envs", &VectorCore::num_envs)
      .def_property_readonly("num_threads", &VectorCore::num_threads)
      .def("_info", &VectorCore::info);
}

}  // namespace msp_python
