#include "envs/conformance.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "envs/registry.h"

namespace envs {

std::string ConformanceReport::summary() const {
  std::string out;
  for (const std::string& f : failures) out += (out.empty() ? "" : "\n") + f;
  return out;
}

namespace {

/// What one step did, kept to compare a replay with the original.
struct StepRecord {
  int action = 0;
  StepResult result;
  bool done = false;
  Observation obs;
};

std::string describe(const StepResult& r) {
  std::ostringstream s;
  s.precision(17);
  s << "{reward " << r.reward << ", terminal " << r.terminal << ", truncated " << r.truncated << "}";
  return s.str();
}

bool same(const StepResult& a, const StepResult& b) {
  return a.reward == b.reward && a.terminal == b.terminal && a.truncated == b.truncated;
}

// Note [conformance failures]: the checker records a line per failed property
// and carries on, so one run shows everything that is wrong (up to
// max_failures); an exception from the environment ends the phase it happened
// in and is itself a failure.
class ConformanceChecker {
 public:
  ConformanceChecker(const std::string& name, const std::function<std::unique_ptr<Env>()>& factory,
                     const ConformanceOptions& options, ConformanceReport& report)
      : name_(name), factory_(factory), opt_(options), report_(report) {}

  void run() {
    std::unique_ptr<Env> env = build();
    if (!env || !check_info(*env)) return;
    guarded("invalid-action check", [&] { check_invalid_actions(*env); });
    guarded("empty-snapshot check", [&] { check_empty_snapshot(*env); });
    guarded("random episodes", [&] { random_episodes(*env); });
    guarded("determinism check", [&] { determinism(); });
  }

 private:
  bool full() const { return static_cast<int>(report_.failures.size()) >= opt_.max_failures(); }
  void fail(const std::string& msg) {
    if (!full()) report_.failures.push_back(msg);
  }

  template <class F>
  void guarded(const char* phase, F&& f) {
    if (full()) return;
    try {
      f();
    } catch (const std::exception& e) {
      fail(std::string(phase) + ": unexpected exception: " + e.what());
    }
  }

  std::unique_ptr<Env> build() {
    std::unique_ptr<Env> env;
    try {
      env = factory_();
    } catch (const std::exception& e) {
      fail("building the environment threw: " + std::string(e.what()));
      return nullptr;
    }
    if (!env) fail("the factory returned no environment");
    return env;
  }

  // Returns false when the info is too broken to play with.
  bool check_info(const Env& env) {
    const EnvInfo& info = env.info();
    bool playable = true;
    if (info.name != name_) fail("info().name is '" + info.name + "', expected '" + name_ + "'");
    if (info.num_actions <= 0) {
      fail("info().num_actions is " + std::to_string(info.num_actions) + "; it must be positive");
      playable = false;
    }
    if (static_cast<int>(info.action_names.size()) != info.num_actions) {
      fail("info() has " + std::to_string(info.action_names.size()) + " action names for " +
           std::to_string(info.num_actions) + " actions");
    }
    for (std::size_t i = 0; i < info.action_names.size(); ++i) {
      if (info.action_names[i].empty()) fail("action " + std::to_string(i) + " has an empty name");
      for (std::size_t j = 0; j < i; ++j) {
        if (info.action_names[i] == info.action_names[j]) {
          fail("actions " + std::to_string(j) + " and " + std::to_string(i) + " share the name '" +
               info.action_names[i] + "'");
        }
      }
    }
    if (env.num_actions() != info.num_actions) fail("num_actions() differs from info().num_actions");
    if (info.obs_dim <= 0) {
      fail("info().obs_dim is " + std::to_string(info.obs_dim) + "; it must be positive");
      playable = false;
    }
    if (info.obs_kind == ObsKind::SparseBinary && (info.max_obs_nnz <= 0 || info.max_obs_nnz > info.obs_dim)) {
      fail("info().max_obs_nnz is " + std::to_string(info.max_obs_nnz) +
           "; for a sparse observation "
           "it must lie in [1, obs_dim = " +
           std::to_string(info.obs_dim) + "]");
      playable = false;
    }
    if (info.obs_kind == ObsKind::Dense && !(info.obs_low <= info.obs_high)) {
      fail("info().obs_low exceeds info().obs_high");
    }
    per_dim_bounds_problems(info);
    if (info.max_steps < 0) fail("info().max_steps is negative");
    if (!playable) return false;
    const Observation obs = env.make_observation();
    if (obs.kind() != info.obs_kind || obs.dim() != info.obs_dim) {
      fail("make_observation() does not match info()'s kind and obs_dim");
      return false;
    }
    return true;
  }

  // The per-entry bounds: both empty, or (dense only) obs_dim values each,
  // low <= high, inside the scalar [obs_low, obs_high].
  void per_dim_bounds_problems(const EnvInfo& info) {
    const auto& lo = info.obs_low_per_dim;
    const auto& hi = info.obs_high_per_dim;
    if (lo.empty() && hi.empty()) return;
    if (info.obs_kind != ObsKind::Dense) {
      fail("info().obs_low_per_dim / obs_high_per_dim are set on a sparse observation");
      return;
    }
    const auto dim = static_cast<std::size_t>(std::max(info.obs_dim, 0));
    if (lo.size() != dim || hi.size() != dim) {
      fail("info().obs_low_per_dim has " + std::to_string(lo.size()) + " and obs_high_per_dim " +
           std::to_string(hi.size()) + " values; both must have obs_dim = " + std::to_string(info.obs_dim));
      return;
    }
    for (std::size_t i = 0; i < dim; ++i) {
      if (!(lo[i] <= hi[i]) || lo[i] < info.obs_low || hi[i] > info.obs_high) {
        std::ostringstream s;
        s.precision(17);
        s << "info(): entry " << i << "'s bounds [" << lo[i] << ", " << hi[i] << "] are reversed or outside ["
          << info.obs_low << ", " << info.obs_high << "]";
        fail(s.str());
      }
    }
  }

  // "" when `obs` keeps the contract, else what is wrong.
  std::string observation_problem(const EnvInfo& info, const Observation& obs) const {
    if (obs.kind() != info.obs_kind || obs.dim() != info.obs_dim) return "kind or size changed";
    if (obs.kind() == ObsKind::Dense) {
      auto v = obs.values();
      if (static_cast<int>(v.size()) != info.obs_dim) {
        return "has " + std::to_string(v.size()) + " values, expected " + std::to_string(info.obs_dim);
      }
      const bool per_dim = info.obs_low_per_dim.size() == v.size() && info.obs_high_per_dim.size() == v.size();
      for (std::size_t i = 0; i < v.size(); ++i) {
        const double lo = per_dim ? info.obs_low_per_dim[i] : info.obs_low;
        const double hi = per_dim ? info.obs_high_per_dim[i] : info.obs_high;
        if (!std::isfinite(v[i]) || v[i] < lo || v[i] > hi) {
          std::ostringstream s;
          s.precision(17);
          s << "value " << i << " = " << v[i] << " is outside [" << lo << ", " << hi << "] or not finite";
          return s.str();
        }
      }
      return "";
    }
    auto idx = obs.indices();
    if (static_cast<int>(idx.size()) > info.max_obs_nnz) {
      return "has " + std::to_string(idx.size()) + " ones, more than max_obs_nnz = " + std::to_string(info.max_obs_nnz);
    }
    for (std::size_t i = 0; i < idx.size(); ++i) {
      if (idx[i] < 0 || idx[i] >= info.obs_dim) {
        return "index " + std::to_string(idx[i]) + " is outside [0, " + std::to_string(info.obs_dim) + ")";
      }
      if (i > 0 && idx[i] <= idx[i - 1]) {
        return "indices are not strictly increasing at position " + std::to_string(i);
      }
    }
    return "";
  }

  void check_obs(const Env& env, Observation& obs, const std::string& where) {
    env.observe(obs);
    const std::string problem = observation_problem(env.info(), obs);
    if (!problem.empty()) fail(where + ": observation " + problem);
  }

  void check_render(const Env& env, const std::string& where) {
    if (env.render().empty()) fail(where + ": render() is empty");
  }

  int random_action(const Env& env, Rng& rng) const { return static_cast<int>(rng.randint(0, env.num_actions() - 1)); }

  // Steps `env` once and checks the per-step contract; `t` is the 1-based
  // step count within the episode.
  StepRecord checked_step(Env& env, int action, long long t, const std::string& where) {
    StepRecord rec;
    rec.action = action;
    rec.obs = env.make_observation();
    rec.result = env.step(action);
    ++report_.steps;
    rec.done = env.done();
    if (rec.done != rec.result.done()) {
      fail(where + ": done() is " + std::to_string(rec.done) + " but the step returned " + describe(rec.result));
    }
    if (!std::isfinite(rec.result.reward)) fail(where + ": the reward is not finite");
    const int cap = env.info().max_steps;
    const bool expect_truncated = cap > 0 && t >= cap;
    if (rec.result.truncated != expect_truncated) {
      fail(where + ": truncated is " + std::to_string(rec.result.truncated) + " at step " + std::to_string(t) +
           " with max_steps " + std::to_string(cap));
    }
    check_obs(env, rec.obs, where);
    check_render(env, where);
    return rec;
  }

  void check_invalid_actions(Env& env) {
    Rng rng(opt_.seed());
    env.reset(rng);
    Observation before = env.make_observation();
    env.observe(before);
    const std::string render_before = env.render();
    const bool done_before = env.done();
    for (int action : {-1, env.num_actions()}) {
      const std::string a = std::to_string(action);
      try {
        env.step(action);
        fail("step(" + a + ") did not throw; actions outside [0, " + std::to_string(env.num_actions()) +
             ") must throw InvalidAction");
      } catch (const InvalidAction& e) {
        if (std::string(e.what()).find(a) == std::string::npos) {
          fail("step(" + a + ") threw InvalidAction whose message does not name the action: " + e.what());
        }
      } catch (const std::exception& e) {
        fail("step(" + a + ") threw something other than InvalidAction: " + e.what());
      }
      Observation after = env.make_observation();
      env.observe(after);
      if (!equal(before, after) || env.render() != render_before || env.done() != done_before) {
        fail("step(" + a + ") was rejected but changed the state");
      }
    }
  }

  void check_empty_snapshot(Env& env) {
    try {
      env.restore(Snapshot());
      fail("restore(Snapshot()) of an empty snapshot did not throw");
    } catch (const Error&) {
      // expected
    }
  }

  // Takes a snapshot, plays up to replay_steps random actions, restores, and
  // checks that replaying them (here and in a second instance) repeats them.
  // `t` is the number of steps the episode has taken so far.
  void snapshot_round_trip(Env& env, Rng& act_rng, long long t, const std::string& where) {
    const Snapshot snap = env.snapshot();
    Observation at_snap = env.make_observation();
    env.observe(at_snap);
    const std::string render_at_snap = env.render();
    const bool done_at_snap = env.done();

    std::vector<StepRecord> original;
    for (int k = 0; k < opt_.replay_steps() && !env.done(); ++k) {
      original.push_back(checked_step(env, random_action(env, act_rng), t + k + 1, where + " replay"));
    }
    auto compare_replay = [&](Env& target, const std::string& label) {
      target.restore(snap);
      Observation now = target.make_observation();
      target.observe(now);
      if (!equal(now, at_snap)) fail(where + ": " + label + ": the observation after restore differs");
      if (target.render() != render_at_snap) fail(where + ": " + label + ": render() after restore differs");
      if (target.done() != done_at_snap) fail(where + ": " + label + ": done() after restore differs");
      Observation obs = target.make_observation();
      for (std::size_t k = 0; k < original.size(); ++k) {
        const StepResult r = target.step(original[k].action);
        ++report_.steps;
        target.observe(obs);
        const std::string at = where + ": " + label + ", replayed step " + std::to_string(k + 1);
        if (!same(r, original[k].result)) {
          fail(at + ": result " + describe(r) + " differs from the original " + describe(original[k].result));
          return;
        }
        if (!equal(obs, original[k].obs)) {
          fail(at + ": the observation differs from the original (distance " +
               std::to_string(distance(obs, original[k].obs)) + ")");
          return;
        }
        if (target.done() != original[k].done) {
          fail(at + ": done() differs from the original");
          return;
        }
      }
    };
    compare_replay(env, "restore");
    std::unique_ptr<Env> other = build();
    if (other) compare_replay(*other, "restore into a second instance");
    env.restore(snap);
  }

  // Whether to take a snapshot at step t of episode e: always after reset,
  // then near 4, 16, 64, ... so short and long episodes are both probed.
  bool snapshot_point(int e, long long t) const {
    if (opt_.snapshots_per_episode() <= 0) return false;
    if (t == 0) return true;
    long long p = 1;
    for (int j = 1; j < opt_.snapshots_per_episode(); ++j) {
      p *= 4;
      if (t == p + e % 4) return true;
    }
    return false;
  }

  void random_episodes(Env& env) {
    Rng env_rng(opt_.seed());
    Rng act_rng(opt_.seed() + 1);
    Observation obs = env.make_observation();
    int playable = 0;
    for (int e = 0; e < opt_.episodes() && !full(); ++e) {
      ++report_.episodes;
      const std::string ep = "episode " + std::to_string(e);
      env.reset(env_rng);
      // An episode may be over at reset (1.5% of MazeBase maps start on the
      // goal), but not every one of them.
      if (!env.done()) ++playable;
      check_obs(env, obs, ep + " after reset");
      check_render(env, ep + " after reset");
      long long t = 0;
      while (!env.done() && t < opt_.max_steps_per_episode() && !full()) {
        if (snapshot_point(e, t)) {
          snapshot_round_trip(env, act_rng, t, ep + " snapshot at step " + std::to_string(t));
        }
        ++t;
        checked_step(env, random_action(env, act_rng), t, ep + " step " + std::to_string(t));
      }
      if (env.done()) {
        // A finished episode must survive a snapshot round trip too.
        const Snapshot snap = env.snapshot();
        std::unique_ptr<Env> other = build();
        if (other) {
          other->restore(snap);
          Observation a = env.make_observation();
          Observation b = other->make_observation();
          env.observe(a);
          other->observe(b);
          if (!equal(a, b) || !other->done() || other->render() != env.render()) {
            fail(ep + ": a snapshot of the finished episode does not restore the same state");
          }
        }
      }
    }
    if (opt_.episodes() > 0 && playable == 0 && !full()) {
      fail("every episode was already over (done()) right after reset");
    }
  }

  // Two instances with the same seeds must play the same episodes.
  void determinism() {
    std::unique_ptr<Env> a = build();
    std::unique_ptr<Env> b = build();
    if (!a || !b) return;
    Rng env_a(opt_.seed() + 2), env_b(opt_.seed() + 2);
    Rng act_a(opt_.seed() + 3), act_b(opt_.seed() + 3);
    Observation oa = a->make_observation();
    Observation ob = b->make_observation();
    for (int e = 0; e < 2 && !full(); ++e) {
      ++report_.episodes;
      const std::string ep = "determinism episode " + std::to_string(e);
      a->reset(env_a);
      b->reset(env_b);
      a->observe(oa);
      b->observe(ob);
      if (!equal(oa, ob)) {
        fail(ep + ": two instances reset with the same seed start differently");
        return;
      }
      for (long long t = 1; t <= opt_.max_steps_per_episode() && !a->done(); ++t) {
        const StepResult ra = a->step(random_action(*a, act_a));
        const StepResult rb = b->step(random_action(*b, act_b));
        report_.steps += 2;
        a->observe(oa);
        b->observe(ob);
        if (!same(ra, rb) || !equal(oa, ob) || a->done() != b->done()) {
          fail(ep + " step " + std::to_string(t) + ": two instances with the same seed diverge (" + describe(ra) +
               " vs " + describe(rb) + ")");
          return;
        }
      }
    }
    if (env_a.next_u32() != env_b.next_u32()) fail("determinism: reset consumed different randomness");
  }

  const std::string& name_;
  const std::function<std::unique_ptr<Env>()>& factory_;
  const ConformanceOptions& opt_;
  ConformanceReport& report_;
};

}  // namespace

ConformanceReport check_conformance_of(const std::string& name, const std::function<std::unique_ptr<Env>()>& factory,
                                       const ConformanceOptions& conformance) {
  ConformanceReport report;
  report.env = name;
  ConformanceChecker(name, factory, conformance, report).run();
  return report;
}

ConformanceReport check_conformance(const std::string& name, const EnvOptions& options,
                                    const ConformanceOptions& conformance) {
  // Build once outside the checker so an unknown name or bad options throw
  // to the caller instead of being reported as a conformance failure.
  make(name, options);
  return check_conformance_of(
      name, [&] { return make(name, options); }, conformance);
}

}  // namespace envs
