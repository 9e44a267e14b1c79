// replay_mazebase: the MazeBase LightKey golden traces (test/data/reference/README.md) against
// MazeBaseLightKey, once from the explicit item list and once regenerated
// from the seed.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/mazebase_lightkey.h"
#include "envs/traces.h"

namespace envs {

namespace {

constexpr std::size_t kMaxReportedMismatches = 100;

std::string fmt_double(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

const nlohmann::json& field(const nlohmann::json& obj, const char* key, const std::string& at) {
  if (!obj.is_object()) throw ParseError("mazebase trace: " + at + ": expected an object, got " + obj.type_name());
  auto it = obj.find(key);
  if (it == obj.end()) throw ParseError("mazebase trace: " + at + "." + key + ": missing");
  return *it;
}

long long int_field(const nlohmann::json& obj, const char* key, const std::string& at) {
  const auto& v = field(obj, key, at);
  if (!v.is_number_integer()) {
    throw ParseError("mazebase trace: " + at + "." + key + ": expected an integer, got " + v.type_name());
  }
  return v.get<long long>();
}

double num_field(const nlohmann::json& obj, const char* key, const std::string& at) {
  const auto& v = field(obj, key, at);
  if (!v.is_number())
    throw ParseError("mazebase trace: " + at + "." + key + ": expected a number, got " + v.type_name());
  return v.get<double>();
}

bool bool_field(const nlohmann::json& obj, const char* key, const std::string& at) {
  const auto& v = field(obj, key, at);
  if (!v.is_boolean())
    throw ParseError("mazebase trace: " + at + "." + key + ": expected a boolean, got " + v.type_name());
  return v.get<bool>();
}

std::vector<std::int32_t> index_list(const nlohmann::json& obj, const char* key, const std::string& at) {
  const auto& v = field(obj, key, at);
  if (!v.is_array())
    throw ParseError("mazebase trace: " + at + "." + key + ": expected an array, got " + v.type_name());
  std::vector<std::int32_t> out;
  out.reserve(v.size());
  for (const auto& e : v) {
    if (!e.is_number_integer()) {
      throw ParseError("mazebase trace: " + at + "." + key + ": expected integers, got " + e.type_name());
    }
    out.push_back(e.get<std::int32_t>());
  }
  return out;
}

std::pair<int, int> xy_field(const nlohmann::json& obj, const char* key, const std::string& at) {
  const auto& v = field(obj, key, at);
  if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer()) {
    throw ParseError("mazebase trace: " + at + "." + key + ": expected [x, y]");
  }
  return {v[0].get<int>(), v[1].get<int>()};
}

std::string describe(const MazeItemSpec& s) {
  std::string d =
      std::string(mazebase_type_name(s.type)) + " at (" + std::to_string(s.x) + ", " + std::to_string(s.y) + ")";
  if (s.type == MazeItemType::Switch) d += " state " + std::to_string(s.state) + "/" + std::to_string(s.nstates);
  if (s.type == MazeItemType::Door) {
    d += " state " + std::to_string(s.state);
    if (s.isopen) d += *s.isopen ? " open" : " closed";
  }
  if (s.type == MazeItemType::Goal) d += " id " + std::to_string(s.goal_id);
  return d;
}

bool same_item(const MazeItemSpec& a, const MazeItemSpec& b) {
  if (a.type != b.type || a.x != b.x || a.y != b.y) return false;
  switch (a.type) {
    case MazeItemType::Switch:
      return a.state == b.state && a.nstates == b.nstates;
    case MazeItemType::Door:
      return a.state == b.state && a.isopen.value_or(false) == b.isopen.value_or(false);
    case MazeItemType::Goal:
      return a.goal_id == b.goal_id;
    default:
      return true;
  }
}

std::string list_prefix(const std::vector<std::int32_t>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < 8; ++i) {
    if (i != 0) s += ',';
    s += std::to_string(v[i]);
  }
  if (v.size() > 8) s += ",...";
  return "[" + s + "] (" + std::to_string(v.size()) + " entries)";
}

// Collects mismatches for one replay.
struct TraceChecker {
  ReplayReport& report;
  ReplayEnvResult& result;

  void mismatch(const std::string& where, const std::string& what) {
    ++result.mismatches;
    if (report.mismatches.size() < kMaxReportedMismatches) {
      report.mismatches.push_back(std::string(MazeBaseLightKey::kName) + " " + where + ": " + what);
    }
  }
  void exact(const std::string& where, const char* name, double got, double want) {
    const double dev = std::fabs(got - want);
    if (dev > result.worst_deviation) result.worst_deviation = dev;
    if (got != want) mismatch(where, std::string(name) + " " + fmt_double(got) + " != trace " + fmt_double(want));
  }
  void same(const std::string& where, const char* name, long long got, long long want) {
    if (got != want) {
      mismatch(where, std::string(name) + " " + std::to_string(got) + " != trace " + std::to_string(want));
    }
  }
  void obs(const std::string& where, const MazeBaseLightKey& env, const std::vector<std::int32_t>& want) {
    std::vector<std::int32_t> got(static_cast<std::size_t>(env.info().max_obs_nnz));
    got.resize(static_cast<std::size_t>(env.observe_indices(got)));
    if (got != want) mismatch(where, "observation " + list_prefix(got) + " != trace " + list_prefix(want));
  }
};

// The state fields that `initial` and every step record.
void check_state(TraceChecker& ck, const std::string& where, const MazeBaseLightKey& env, const nlohmann::json& rec,
                 const std::string& at, bool check_reward, const char* reward_key) {
  const auto [ax, ay] = xy_field(rec, "agent", at);
  ck.same(where, "agent x", env.agent_x(), ax);
  ck.same(where, "agent y", env.agent_y(), ay);
  ck.same(where, "switch_state", env.switch_state(), int_field(rec, "switch_state", at));
  ck.same(where, "door_isopen", env.door_open(), bool_field(rec, "door_isopen", at));
  ck.same(where, "is_over", env.is_over(), bool_field(rec, "is_over", at));
  if (check_reward) ck.exact(where, reward_key, env.reward(), num_field(rec, reward_key, at));
  ck.exact(where, "reward_so_far", env.reward_so_far(), num_field(rec, "reward_so_far", at));
  ck.obs(where, env, index_list(rec, "obs_nonzero", at));
}

}  // namespace

namespace {

// The action names and vocabulary must be the ones this implementation uses.
void check_mazebase_names(TraceChecker& ck, const nlohmann::json& doc) {
  const auto& actions = field(doc, "actions", "doc");
  if (!actions.is_array()) throw ParseError("mazebase trace: doc.actions: expected an array");
  if (actions != nlohmann::json(MazeBaseLightKey::actions())) {
    ck.mismatch("actions", actions.dump() + " differ from the implementation's action list");
  }
  const auto& vocab = field(doc, "vocabulary", "doc");
  if (vocab != nlohmann::json(MazeBaseLightKey::vocabulary())) {
    ck.mismatch("vocabulary", "the trace's channel order differs from the implementation's 78 words");
  }
}

// One episode record's fields, checked for shape before anything runs.
struct MazeTraceEpisode {
  std::string at, label;
  long long seed = 0;
  MazeBaseOptions opts;
  const nlohmann::json* init = nullptr;
  std::string display;
  const nlohmann::json* steps = nullptr;
  std::vector<MazeItemSpec> items;
};

MazeTraceEpisode read_mazebase_episode(const nlohmann::json& ep, std::size_t e) {
  MazeTraceEpisode r;
  r.at = "episodes[" + std::to_string(e) + "]";
  const std::string& at = r.at;
  r.seed = int_field(ep, "seed", at);
  std::string kind = "?";
  if (auto k = ep.find("kind"); k != ep.end() && k->is_string()) kind = k->get<std::string>();
  r.label = "episode " + std::to_string(e) + " (seed " + std::to_string(r.seed) + ", " + kind + ")";
  const long long w = int_field(ep, "width", at);
  const long long h = int_field(ep, "height", at);
  if (w < MazeBaseLightKey::kMinSide || w > MazeBaseLightKey::kMaxSide || h < MazeBaseLightKey::kMinSide ||
      h > MazeBaseLightKey::kMaxSide) {
    throw ParseError("mazebase trace: " + at + ": map size " + std::to_string(w) + "x" + std::to_string(h) +
                     " is outside the supported 3..20");
  }
  if (r.seed < 0) throw ParseError("mazebase trace: " + at + ".seed: must be non-negative");
  r.opts = MazeBaseOptions().width(static_cast<int>(w)).height(static_cast<int>(h));
  r.init = &field(ep, "initial", at);
  const nlohmann::json& items_json = field(ep, "items", at);
  const nlohmann::json& display = field(ep, "display_initial", at);
  if (!display.is_string()) throw ParseError("mazebase trace: " + at + ".display_initial: expected a string");
  r.display = display.get<std::string>();
  r.steps = &field(ep, "steps", at);
  if (!r.steps->is_array()) throw ParseError("mazebase trace: " + at + ".steps: expected an array");
  try {
    r.items = parse_mazebase_items(items_json);
  } catch (const ParseError& err) {
    throw ParseError("mazebase trace: " + at + ": " + err.what());
  }
  return r;
}

// (a) The map from the explicit item list.
void check_loaded_mazebase_map(TraceChecker& ck, const MazeTraceEpisode& ep, MazeBaseLightKey& loaded) {
  try {
    loaded.load_items(ep.items, num_field(*ep.init, "reward_reported", ep.at + ".initial"));
  } catch (const ParseError& err) {
    throw ParseError("mazebase trace: " + ep.at + ": " + err.what());
  }
  check_state(ck, ep.label + ", from items, initial", loaded, *ep.init, ep.at + ".initial", true, "reward_reported");
  if (loaded.display() != ep.display) ck.mismatch(ep.label + ", from items", "display() differs from display_initial");
}

void check_mazebase_generation(TraceChecker& ck, const std::string& where, const MazeBaseLightKey& generated,
                               const nlohmann::json& rec, const std::string& at) {
  ck.same(where, "generation_attempts", generated.generation_attempts(), int_field(rec, "generation_attempts", at));
  if (auto wall = rec.find("wall"); wall != rec.end()) {
    const auto& g = generated.last_generation();
    ck.same(where, "wall.dim", g.wall_dim, int_field(*wall, "dim", at + ".wall"));
    ck.same(where, "wall.line", g.wall_line, int_field(*wall, "line", at + ".wall"));
    ck.same(where, "wall.opening", g.wall_opening, int_field(*wall, "opening", at + ".wall"));
    const auto [dx, dy] = xy_field(*wall, "door_xy", at + ".wall");
    ck.same(where, "door x", generated.door_x(), dx);
    ck.same(where, "door y", generated.door_y(), dy);
  }
  if (rec.contains("side")) ck.same(where, "side", generated.last_generation().side, int_field(rec, "side", at));
}

// (b) The map regenerated from the seed; false when generation failed.
bool check_generated_mazebase_map(TraceChecker& ck, const MazeTraceEpisode& ep, const nlohmann::json& rec,
                                  MazeBaseLightKey& generated) {
  Rng rng(static_cast<std::uint64_t>(ep.seed));
  try {
    generated.reset(rng);
  } catch (const Error& err) {
    ck.mismatch(ep.label + ", from seed", std::string("generation failed: ") + err.what());
    return false;
  }
  const std::string where = ep.label + ", from seed";
  check_mazebase_generation(ck, where, generated, rec, ep.at);
  const std::vector<MazeItemSpec> got = generated.items();
  if (got.size() != ep.items.size()) {
    ck.mismatch(where, std::to_string(got.size()) + " items != trace " + std::to_string(ep.items.size()));
  }
  for (std::size_t i = 0; i < got.size() && i < ep.items.size(); ++i) {
    if (!same_item(got[i], ep.items[i])) {
      ck.mismatch(where, "items[" + std::to_string(i) + "] " + describe(got[i]) + " != trace " + describe(ep.items[i]));
      break;  // later items are shifted; one message is enough
    }
  }
  // reward_reported depends on the previous episode (MazeBase's stale reward) and is only
  // determined by the seed when the game is over at reset.
  check_state(ck, where + ", initial", generated, *ep.init, ep.at + ".initial", generated.is_over(), "reward_reported");
  if (generated.display() != ep.display) ck.mismatch(where, "display() differs from display_initial");
  return true;
}

int mazebase_trace_action(const nlohmann::json& name, const std::string& sat) {
  if (!name.is_string()) throw ParseError("mazebase trace: " + sat + ".action: expected a string");
  const auto& names = MazeBaseLightKey::actions();
  int action = -1;
  for (std::size_t a = 0; a < names.size(); ++a) {
    if (names[a] == name.get_ref<const std::string&>()) action = static_cast<int>(a);
  }
  if (action < 0) {
    throw ParseError("mazebase trace: " + sat + ".action: unknown action '" + name.get<std::string>() + "'");
  }
  return action;
}

// Every step, on both maps (on the generated one only if it was made).
void replay_mazebase_steps(TraceChecker& ck, ReplayEnvResult& result, const MazeTraceEpisode& ep,
                           MazeBaseLightKey& loaded, MazeBaseLightKey* generated) {
  const nlohmann::json& steps = *ep.steps;
  for (std::size_t t = 0; t < steps.size(); ++t) {
    const nlohmann::json& st = steps[t];
    const std::string sat = ep.at + ".steps[" + std::to_string(t) + "]";
    const auto& name = field(st, "action", sat);
    const int action = mazebase_trace_action(name, sat);
    const bool ignored = bool_field(st, "ignored_because_over", sat);
    const std::string step_label = " step " + std::to_string(t + 1) + " (" + name.get<std::string>() + ")";
    auto run = [&](MazeBaseLightKey& env, const std::string& source) {
      const std::string where = ep.label + ", " + source + "," + step_label;
      ck.same(where, "ignored_because_over", env.is_over(), ignored);
      const StepResult r = env.step(action);
      ck.exact(where, "step().reward", r.reward, env.reward());
      ck.same(where, "step().terminal", r.terminal, env.is_over());
      check_state(ck, where, env, st, sat, true, "reward");
    };
    run(loaded, "from items");
    if (generated != nullptr) run(*generated, "from seed");
    ++result.steps;
  }
}

}  // namespace

ReplayReport replay_mazebase(const nlohmann::json& doc) {
  ReplayReport report;
  report.layout = "mazebase-lightkey";
  report.envs.push_back(ReplayEnvResult{});
  ReplayEnvResult& result = report.envs.back();
  result.env = MazeBaseLightKey::kName;
  TraceChecker ck{report, result};

  check_mazebase_names(ck, doc);
  const auto& episodes = field(doc, "episodes", "doc");
  if (!episodes.is_array()) throw ParseError("mazebase trace: doc.episodes: expected an array");

  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const MazeTraceEpisode ep = read_mazebase_episode(episodes[e], e);
    MazeBaseLightKey loaded(ep.opts);
    check_loaded_mazebase_map(ck, ep, loaded);
    MazeBaseLightKey generated(ep.opts);
    const bool generated_ok = check_generated_mazebase_map(ck, ep, episodes[e], generated);
    replay_mazebase_steps(ck, result, ep, loaded, generated_ok ? &generated : nullptr);
    ++result.episodes;
  }
  return report;
}

}  // namespace envs
