#include "envs/traces.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <span>
#include <sstream>

#include "envs/acrobot.h"
#include "envs/cartpole.h"
#include "envs/env.h"
#include "envs/mountaincar.h"

namespace envs {

using nlohmann::json;

namespace {

// Tolerances of docs/environments.md, Classic control: floating-point rules.
constexpr double kOneStepTolerance = 1e-12;
constexpr double kRolloutTolerance = 1e-9;
constexpr double kTwoPi = 2 * 3.141592653589793;
/// Mismatch descriptions kept in a report; the rest are only counted.
constexpr std::size_t kMaxMessages = 20;

// Values at full precision (they round-trip), deviations and tolerances short.
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string short_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// ---- Strict JSON access: every problem is a ParseError naming the path. ----

const json& object_field(const json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) throw ParseError(where + ": expected an object, got " + obj.type_name());
  auto it = obj.find(key);
  if (it == obj.end()) throw ParseError(where + ": missing field '" + key + "'");
  return *it;
}

double as_number(const json& v, const std::string& where) {
  if (!v.is_number()) throw ParseError(where + ": expected a number, got " + v.type_name());
  return v.get<double>();
}

long long as_integer(const json& v, const std::string& where) {
  if (!v.is_number_integer()) throw ParseError(where + ": expected an integer, got " + v.type_name());
  return v.get<long long>();
}

const json& as_array(const json& v, const std::string& where) {
  if (!v.is_array()) throw ParseError(where + ": expected an array, got " + v.type_name());
  return v;
}

std::vector<double> as_numbers(const json& v, std::size_t n, const std::string& where) {
  as_array(v, where);
  if (v.size() != n) {
    throw ParseError(where + ": expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
  }
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = as_number(v[i], where + "[" + std::to_string(i) + "]");
  return out;
}

/// One recorded episode, checked for internal consistency.
struct Episode {
  long long id = 0;
  int n_steps = 0;
  bool ended_by_terminal = false;
  std::vector<double> initial_state, initial_obs;
  std::vector<int> actions;
  std::vector<double> states;  // n_steps x state_dim, row-major
  std::vector<double> obs;     // n_steps x obs_dim
  std::vector<double> rewards;
  std::vector<bool> terminals;
};

Episode parse_episode(const json& e, const std::string& where, int state_dim, int obs_dim, int num_actions) {
  Episode ep;
  ep.id = as_integer(object_field(e, "id", where), where + ".id");
  const long long n = as_integer(object_field(e, "n_steps", where), where + ".n_steps");
  if (n < 0 || n > 100000000) throw ParseError(where + ".n_steps: " + std::to_string(n) + " is out of range");
  ep.n_steps = static_cast<int>(n);
  const std::size_t steps = static_cast<std::size_t>(n);
  const json& ended_by = object_field(e, "ended_by", where);
  if (!ended_by.is_string()) throw ParseError(where + ".ended_by: expected a string, got " + ended_by.type_name());
  const std::string ended = ended_by.get<std::string>();
  if (ended == "terminal") {
    ep.ended_by_terminal = true;
  } else if (ended.rfind("step_cap", 0) != 0) {
    throw ParseError(where + ".ended_by: '" + ended + "' is neither 'terminal' nor 'step_cap_<n>'");
  }
  ep.initial_state = as_numbers(object_field(e, "initial_state", where), static_cast<std::size_t>(state_dim),
                                where + ".initial_state");
  ep.initial_obs =
      as_numbers(object_field(e, "initial_obs", where), static_cast<std::size_t>(obs_dim), where + ".initial_obs");

  auto sized_array = [&](const char* key) -> const json& {
    const std::string w = where + "." + key;
    const json& a = as_array(object_field(e, key, where), w);
    if (a.size() != steps) {
      throw ParseError(w + ": has " + std::to_string(a.size()) + " entries but n_steps is " + std::to_string(n));
    }
    return a;
  };
  const json& actions = sized_array("actions");
  const json& states = sized_array("states");
  const json& obs = sized_array("obs");
  const json& rewards = sized_array("rewards");
  const json& terminals = sized_array("terminals");
  ep.actions.resize(steps);
  ep.states.reserve(steps * static_cast<std::size_t>(state_dim));
  ep.obs.reserve(steps * static_cast<std::size_t>(obs_dim));
  ep.rewards.resize(steps);
  ep.terminals.resize(steps);
  for (std::size_t t = 0; t < steps; ++t) {
    const std::string at = "[" + std::to_string(t) + "]";
    const long long a = as_integer(actions[t], where + ".actions" + at);
    if (a < 0 || a >= num_actions) {
      throw ParseError(where + ".actions" + at + ": " + std::to_string(a) + " is not a valid action (0.." +
                       std::to_string(num_actions - 1) + ")");
    }
    ep.actions[t] = static_cast<int>(a);
    for (double v : as_numbers(states[t], static_cast<std::size_t>(state_dim), where + ".states" + at)) {
      ep.states.push_back(v);
    }
    for (double v : as_numbers(obs[t], static_cast<std::size_t>(obs_dim), where + ".obs" + at)) {
      ep.obs.push_back(v);
    }
    ep.rewards[t] = as_number(rewards[t], where + ".rewards" + at);
    if (!terminals[t].is_boolean()) {
      throw ParseError(where + ".terminals" + at + ": expected a boolean, got " + terminals[t].type_name());
    }
    ep.terminals[t] = terminals[t].get<bool>();
    if (ep.terminals[t] && t + 1 < steps) {
      throw ParseError(where + ".terminals" + at + ": the episode continues after a terminal step");
    }
  }
  const bool last_terminal = steps > 0 && ep.terminals[steps - 1];
  if (ep.ended_by_terminal != last_terminal) {
    throw ParseError(where + ".ended_by: '" + ended + "' contradicts the last terminal flag");
  }
  return ep;
}

/// Replays every episode of one environment object and adds to `report`.
/// `E` is a ClassicControlEnv (Note [classic-control plumbing]): its state
/// as gym's values, and which of them are wrapped angles.
template <class E>
class EnvReplay {
 public:
  static constexpr int kStateDim = E::kStateDim;
  static constexpr int kObsDim = E::kObsDim;
  static constexpr std::array<bool, kStateDim> kWrapped = [] {
    std::array<bool, kStateDim> w{};
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = E::State::fields()[i].wrapped;
    return w;
  }();

  /// `key`: the environment's key in the trace file (its registry name).
  EnvReplay(const char* key, ReplayReport& report, std::size_t& suppressed)
      : key_(key), report_(report), suppressed_(suppressed) {
    result_.env = key_;
  }

  void run(const json& env_doc) {
    const std::string where = key_;
    const json& episodes = as_array(object_field(env_doc, "episodes", where), where + ".episodes");
    for (std::size_t i = 0; i < episodes.size(); ++i) {
      const std::string w = where + ".episodes[" + std::to_string(i) + "]";
      const Episode ep = parse_episode(episodes[i], w, kStateDim, kObsDim, E::kNumActions);
      replay(ep);
      ++result_.episodes;
      result_.steps += ep.n_steps;
    }
    report_.envs.push_back(result_);
  }

 private:
  void mismatch(const std::string& msg) {
    ++result_.mismatches;
    if (report_.mismatches.size() < kMaxMessages) {
      report_.mismatches.push_back(msg);
    } else {
      ++suppressed_;
    }
  }

  // Compares n values; returns "" or a description of the first value out of
  // tolerance. Angles are compared by their difference wrapped into [-pi, pi].
  std::string compare(const char* what, const double* got, const double* want, int n, const bool* angle,
                      double tolerance) {
    std::string problem;
    for (int i = 0; i < n; ++i) {
      const double raw = got[i] - want[i];
      const double d = (angle != nullptr && angle[i]) ? std::fabs(std::remainder(raw, kTwoPi)) : std::fabs(raw);
      if (std::isnan(d) || d > result_.worst_deviation) result_.worst_deviation = d;
      if (!(d <= tolerance) && problem.empty()) {
        problem = std::string(what) + "[" + std::to_string(i) + "] = " + num(got[i]) + ", expected " + num(want[i]) +
                  " (|diff| " + short_num(d) + " > " + short_num(tolerance) + ")";
      }
    }
    return problem;
  }

  // "" when the step matches, else what differs.
  std::string check_step(const E& env, const StepResult& r, const Episode& ep, std::size_t t, double tolerance) {
    const std::array<double, kStateDim> state = E::values_of(env.state());
    double obs[kObsDim];
    env.observe_fast(obs);
    std::string p = compare("state", state.data(), &ep.states[t * kStateDim], kStateDim, kWrapped.data(), tolerance);
    if (!p.empty()) return p;
    p = compare("obs", obs, &ep.obs[t * kObsDim], kObsDim, nullptr, tolerance);
    if (!p.empty()) return p;
    if (r.reward != ep.rewards[t]) return "reward = " + num(r.reward) + ", expected " + num(ep.rewards[t]);
    if (r.terminal != ep.terminals[t]) {
      return std::string("terminal = ") + (r.terminal ? "true" : "false") + ", expected " +
             (ep.terminals[t] ? "true" : "false");
    }
    return "";
  }

  std::string label(const Episode& ep) const { return key_ + " episode " + std::to_string(ep.id); }

  // The fresh start with the kStateDim values at v.
  static typename E::State start(const double* v) {
    return E::state_of(std::span<const double, kStateDim>(v, static_cast<std::size_t>(kStateDim)));
  }

  void replay(const Episode& ep) {
    // The traces run the bare environment: no step cap.
    E env(EnvOptions{{"max_steps", "0"}});
    const std::size_t n = static_cast<std::size_t>(ep.n_steps);

    env.set_state(start(ep.initial_state.data()));
    double obs0[kObsDim];
    env.observe_fast(obs0);
    const std::string p0 = compare("initial_obs", obs0, ep.initial_obs.data(), kObsDim, nullptr, kOneStepTolerance);
    if (!p0.empty()) mismatch(label(ep) + " initial state: " + p0);

    // One step from each recorded state (docs/environments.md, Classic control: floating-point rules).
    for (std::size_t t = 0; t < n; ++t) {
      const double* prev = t == 0 ? ep.initial_state.data() : &ep.states[(t - 1) * kStateDim];
      std::string p;
      try {
        env.set_state(start(prev));
        const StepResult r = env.step_fast(ep.actions[t]);
        p = check_step(env, r, ep, t, kOneStepTolerance);
      } catch (const Error& e) {
        p = std::string("the step threw: ") + e.what();
      }
      if (!p.empty()) mismatch(label(ep) + " step " + std::to_string(t) + " (one-step check): " + p);
    }

    // The whole action sequence from the initial state (a full rollout). After the
    // first difference every later step differs too, so only that one counts.
    try {
      env.set_state(start(ep.initial_state.data()));
      for (std::size_t t = 0; t < n; ++t) {
        const StepResult r = env.step_fast(ep.actions[t]);
        const std::string p = check_step(env, r, ep, t, kRolloutTolerance);
        if (!p.empty()) {
          mismatch(label(ep) + " step " + std::to_string(t) + " (full rollout): " + p);
          return;
        }
      }
    } catch (const Error& e) {
      mismatch(label(ep) + " (full rollout): the step threw: " + e.what());
    }
  }

  std::string key_;
  ReplayReport& report_;
  std::size_t& suppressed_;
  ReplayEnvResult result_;
};

}  // namespace

std::string detect_trace_layout(const json& doc) {
  if (!doc.is_object()) {
    throw ParseError(std::string("trace file: the top level is a JSON ") + doc.type_name() + ", not an object");
  }
  const bool classic =
      doc.contains("header") && (doc.contains("acrobot") || doc.contains("cartpole") || doc.contains("mountaincar"));
  const bool mazebase = doc.contains("meta") && doc.contains("vocabulary") && doc.contains("episodes");
  if (classic && !mazebase) return "classic-control";
  if (mazebase && !classic) return "mazebase-lightkey";
  throw ParseError(classic ? "trace file: has the keys of both layouts"
                           : "trace file: has neither the classic-control layout (header + acrobot/cartpole/"
                             "mountaincar) nor the MazeBase LightKey layout (meta + vocabulary + episodes)");
}

ReplayReport replay_classic_control(const json& doc) {
  if (!doc.is_object()) throw ParseError(std::string("trace: the top level is a JSON ") + doc.type_name());
  ReplayReport report;
  report.layout = "classic-control";
  std::size_t suppressed = 0;
  bool any = false;
  if (doc.contains("acrobot")) {
    EnvReplay<Acrobot>("acrobot", report, suppressed).run(doc["acrobot"]);
    any = true;
  }
  if (doc.contains("cartpole")) {
    EnvReplay<CartPole>("cartpole", report, suppressed).run(doc["cartpole"]);
    any = true;
  }
  if (doc.contains("mountaincar")) {
    EnvReplay<MountainCar>("mountaincar", report, suppressed).run(doc["mountaincar"]);
    any = true;
  }
  if (!any) throw ParseError("trace: none of 'acrobot', 'cartpole', 'mountaincar' is present");
  if (suppressed > 0) report.mismatches.push_back("... and " + std::to_string(suppressed) + " more mismatches");
  return report;
}

ReplayReport replay_trace_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ParseError(name + ": cannot read: it is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    throw ParseError(name + ": cannot read: " + (err != 0 ? std::strerror(err) : "open failed"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ParseError(name + ": cannot read: I/O error");
  json doc;
  try {
    doc = json::parse(text.str());
  } catch (const json::exception& e) {
    // parse_error for bad syntax, out_of_range for a number that overflows a
    // double (1e999): both are bad input, neither may escape as itself.
    throw ParseError(name + ": not valid JSON (truncated or corrupted?): " + e.what());
  }
  try {
    const std::string layout = detect_trace_layout(doc);
    if (layout == "mazebase-lightkey") {
      return replay_mazebase(doc);  // envs/mazebase_traces.cpp
    }
    return replay_classic_control(doc);
  } catch (const ParseError& e) {
    throw ParseError(name + ": " + e.what());
  }
}

}  // namespace envs
