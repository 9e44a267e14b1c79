#include "envs/mazebase_lightkey.h"

#include <array>
#include <atomic>
#include <limits>

#include <nlohmann/json.hpp>

namespace envs {

namespace {

constexpr int kSwitchStates = 2;  // LightKey's switch_states

// Note [map ids]: every generated or loaded map gets a process-wide unique
// id, so an environment can tell whether a restored snapshot shows the map
// its cached static features were built for.
std::atomic<std::uint64_t> g_next_map_id{1};

std::string where(const std::string& field) { return std::string(MazeBaseLightKey::kName) + ": " + field; }

std::string item_ref(std::size_t i) { return "items[" + std::to_string(i) + "]"; }

}  // namespace

const char* mazebase_type_name(MazeItemType type) {
  switch (type) {
    case MazeItemType::Block:
      return "Block";
    case MazeItemType::Water:
      return "Water";
    case MazeItemType::Corner:
      return "Corner";
    case MazeItemType::Goal:
      return "Goal";
    case MazeItemType::Switch:
      return "Switch";
    case MazeItemType::Door:
      return "Door";
    case MazeItemType::Agent:
      return "SwitchesAgent";
  }
  return "?";
}

// ---------------------------------------------------------------------------
// Item lists from JSON

namespace {

std::string json_kind(const nlohmann::json& v) { return v.type_name(); }

int required_int(const nlohmann::json& obj, const char* key, const std::string& at) {
  auto it = obj.find(key);
  if (it == obj.end()) throw ParseError(where(at + "." + key + ": missing"));
  if (!it->is_number_integer()) {
    throw ParseError(where(at + "." + key + ": expected an integer, got " + json_kind(*it) + " " + it->dump()));
  }
  if (it->is_number_unsigned()) {
    const auto u = it->get<unsigned long long>();
    if (u > static_cast<unsigned long long>(std::numeric_limits<int>::max())) {
      throw ParseError(where(at + "." + key + ": " + it->dump() + " is out of range"));
    }
    return static_cast<int>(u);
  }
  const auto v = it->get<long long>();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    throw ParseError(where(at + "." + key + ": " + it->dump() + " is out of range"));
  }
  return static_cast<int>(v);
}

int optional_int(const nlohmann::json& obj, const char* key, const std::string& at, int def) {
  if (obj.find(key) == obj.end()) return def;
  return required_int(obj, key, at);
}

void check_range(int v, int lo, int hi, const std::string& at, const char* key, const char* what) {
  if (v < lo || v > hi) {
    throw ParseError(where(at + "." + key + ": " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                           std::to_string(hi) + "] (" + what + ")"));
  }
}

}  // namespace

namespace {

MazeItemType parse_mazebase_item_type(const nlohmann::json& it, const std::string& at) {
  auto t = it.find("type");
  if (t == it.end()) throw ParseError(where(at + ".type: missing"));
  if (!t->is_string()) throw ParseError(where(at + ".type: expected a string, got " + json_kind(*t)));
  const std::string& name = t->get_ref<const std::string&>();
  static constexpr MazeItemType kTypes[] = {MazeItemType::Block, MazeItemType::Water,  MazeItemType::Corner,
                                            MazeItemType::Goal,  MazeItemType::Switch, MazeItemType::Door,
                                            MazeItemType::Agent};
  for (const MazeItemType type : kTypes) {
    if (name == mazebase_type_name(type)) return type;
  }
  throw ParseError(where(at + ".type: unknown item type '" + name +
                         "' (known: Block, Water, Corner, Goal, Switch, Door, SwitchesAgent)"));
}

void parse_mazebase_door(const nlohmann::json& it, const std::string& at, MazeItemSpec& spec) {
  spec.state = required_int(it, "state", at);
  check_range(spec.state, 0, 9, at, "state", "door key states are 0..9");
  auto o = it.find("isopen");
  if (o != it.end()) {
    if (!o->is_boolean()) throw ParseError(where(at + ".isopen: expected a boolean, got " + json_kind(*o)));
    spec.isopen = o->get<bool>();
  }
}

void check_mazebase_agent(const nlohmann::json& it, const std::string& at) {
  const int speed = optional_int(it, "speed", at, 1);
  if (speed != 1) {
    throw ParseError(
        where(at + ".speed: " + std::to_string(speed) + " is not supported (the LightKey agent has speed 1)"));
  }
  auto a = it.find("actions");
  if (a == it.end()) return;
  if (!a->is_array()) throw ParseError(where(at + ".actions: expected an array, got " + json_kind(*a)));
  for (std::size_t k = 0; k < a->size(); ++k) {
    if (!(*a)[k].is_string()) {
      throw ParseError(where(at + ".actions[" + std::to_string(k) + "]: expected a string, got " + json_kind((*a)[k])));
    }
  }
}

// One item: its type, position and the fields of its type.
MazeItemSpec parse_mazebase_item(const nlohmann::json& it, const std::string& at) {
  if (!it.is_object()) throw ParseError(where(at + ": expected an object, got " + json_kind(it)));
  MazeItemSpec spec;
  spec.type = parse_mazebase_item_type(it, at);
  spec.x = required_int(it, "x", at);
  spec.y = required_int(it, "y", at);
  switch (spec.type) {
    case MazeItemType::Switch:
      spec.nstates = optional_int(it, "nstates", at, kSwitchStates);
      check_range(spec.nstates, 1, 9, at, "nstates", "MazeBase switches have fewer than 10 states");
      spec.state = required_int(it, "state", at);
      check_range(spec.state, 0, spec.nstates - 1, at, "state", "must be below nstates");
      break;
    case MazeItemType::Door:
      parse_mazebase_door(it, at, spec);
      break;
    case MazeItemType::Goal:
      spec.goal_id = optional_int(it, "goal_id", at, 0);
      check_range(spec.goal_id, 0, 9, at, "goal_id", "MazeBase goal ids are 0..9");
      break;
    case MazeItemType::Agent:
      check_mazebase_agent(it, at);
      break;
    case MazeItemType::Block: {
      auto o = it.find("origin");
      if (o != it.end() && !o->is_string()) {
        throw ParseError(where(at + ".origin: expected a string, got " + json_kind(*o)));
      }
      break;
    }
    case MazeItemType::Water:
    case MazeItemType::Corner:
      break;
  }
  return spec;
}

}  // namespace

std::vector<MazeItemSpec> parse_mazebase_items(const nlohmann::json& items) {
  if (!items.is_array()) {
    throw ParseError(where("items: expected an array of items, got " + json_kind(items)));
  }
  std::vector<MazeItemSpec> out;
  out.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) out.push_back(parse_mazebase_item(items[i], item_ref(i)));
  return out;
}

// ---------------------------------------------------------------------------
// Options

MazeBaseOptions MazeBaseOptions::from(const EnvOptions& options) {
  options.check_known(MazeBaseLightKey::kName,
                      {"width", "height", "max_steps", "fix_door_features", "block_pct", "water_pct", "goal_side"});
  MazeBaseOptions o;
  o.width(static_cast<int>(options.get_int("width", 10, MazeBaseLightKey::kMinSide, MazeBaseLightKey::kMaxSide)));
  o.height(static_cast<int>(options.get_int("height", 10, MazeBaseLightKey::kMinSide, MazeBaseLightKey::kMaxSide)));
  o.max_steps(options.get_int("max_steps", 0, 0, 1000000000));
  o.fix_door_features(options.get_bool("fix_door_features", false));
  o.block_pct(options.get_double("block_pct", 0.1, 0.0, 1.0));
  o.water_pct(options.get_double("water_pct", 0.1, 0.0, 1.0));
  if (options.has("goal_side")) {
    const std::string& v = options.values().at("goal_side");
    if (v == "far") {
      o.goal_side(GoalSide::Far);
    } else if (v != "any") {
      throw InvalidOption(std::string(MazeBaseLightKey::kName) + ": option goal_side: '" + v + "' is not any or far");
    }
  }
  return o;
}

std::unique_ptr<Env> make_mazebase_lightkey(const EnvOptions& options) {
  return std::make_unique<MazeBaseLightKey>(MazeBaseOptions::from(options));
}

// ---------------------------------------------------------------------------
// Construction

const std::vector<std::string>& MazeBaseLightKey::vocabulary() {
  static const std::vector<std::string> words = [] {
    std::vector<std::string> w = {"",
                                  "ALL",
                                  "AVOID",
                                  "AbsoluteLocationVocabulary",
                                  "Agent",
                                  "BaseMazeGame",
                                  "BaseVocabulary",
                                  "Block",
                                  "BlockedDoor",
                                  "Breadcrumb",
                                  "BreadcrumbDropping",
                                  "ConditionedGoals",
                                  "Corner",
                                  "DOWN",
                                  "Door",
                                  "Exclusion",
                                  "GAME",
                                  "GOTO",
                                  "Goal",
                                  "Goto",
                                  "GotoHidden",
                                  "IF",
                                  "INFO",
                                  "LEFT",
                                  "LightKey",
                                  "MazeItem",
                                  "MultiGoals",
                                  "NPC"};
    for (int i = 0; i < 10; ++i) w.emplace_back("OBJ" + std::to_string(i));
    for (const char* s : {"PUSH", "PushBlock", "PushBlockCardinal", "Pushable", "Pushing", "RIGHT", "RewardOnEndMixin",
                          "SAME", "STATE", "SWITCH", "SingleGoal", "SingleTileMovable", "Switch", "Switches",
                          "Toggling", "UP", "Water", "WithWaterAndBlocksMixin", "closed"}) {
      w.emplace_back(s);
    }
    for (int i = 0; i < 10; ++i) w.push_back("goal_id" + std::to_string(i));
    w.emplace_back("open");
    for (int i = 0; i < 10; ++i) w.push_back("state" + std::to_string(i));
    return w;
  }();
  return words;
}

const std::vector<std::string>& MazeBaseLightKey::actions() {
  static const std::vector<std::string> names = {"breadcrumb", "down",          "left",       "pass",
                                                 "push_down",  "push_left",     "push_right", "push_up",
                                                 "right",      "toggle_switch", "up"};
  return names;
}

MazeBaseLightKey::MazeBaseLightKey(const MazeBaseOptions& options) : options_(options) {
  auto check_side = [](int v, const char* key) {
    if (v < kMinSide || v > kMaxSide) {
      throw InvalidOption(std::string(kName) + ": option " + key + ": " + std::to_string(v) + " is out of range [" +
                          std::to_string(kMinSide) + ", " + std::to_string(kMaxSide) + "]");
    }
  };
  check_side(options.width(), "width");
  check_side(options.height(), "height");
  if (options.max_steps() < 0 || options.max_steps() > std::numeric_limits<int>::max()) {
    throw InvalidOption(std::string(kName) + ": option max_steps: " + std::to_string(options.max_steps()) +
                        " is out of range [0, " + std::to_string(std::numeric_limits<int>::max()) + "]");
  }
  auto check_pct = [](double v, const char* key) {
    if (!(v >= 0.0 && v <= 1.0)) {
      throw InvalidOption(std::string(kName) + ": option " + key + ": " + std::to_string(v) +
                          " is out of range [0, 1]");
    }
  };
  check_pct(options.block_pct(), "block_pct");
  check_pct(options.water_pct(), "water_pct");

  const int cells = options.width() * options.height();
  info_.name = kName;
  info_.obs_kind = ObsKind::SparseBinary;
  info_.obs_dim = cells * kNumChannels;
  // Note [observation bound]: Block, Water and Corner may repeat, so each
  // cell can show those 3 channels; the unique items add at most
  // agent 3 + switch 2 + door 3 + goal 2 = 10 more in the whole grid.
  info_.max_obs_nnz = 3 * cells + 10;
  info_.num_actions = kNumActions;
  info_.action_names = actions();
  info_.max_steps = static_cast<int>(options.max_steps());
  info_.obs_low = 0.0;
  info_.obs_high = 1.0;

  state_ = State{};
  state_.width = static_cast<std::uint8_t>(options.width());
  state_.height = static_cast<std::uint8_t>(options.height());
  state_.switch_nstates = kSwitchStates;
  state_.door_state = 1;
  static_features_.assign(static_cast<std::size_t>(info_.max_obs_nnz), 0);
}

// ---------------------------------------------------------------------------
// Generation (docs/environments.md, MazeBase: generation, step by step; MazeBase: CPython's random numbers)

namespace {

std::uint8_t flag_of(MazeItemType t) {
  switch (t) {
    case MazeItemType::Block:
      return 1;
    case MazeItemType::Water:
      return 2;
    case MazeItemType::Door:
      return 4;
    case MazeItemType::Goal:
      return 8;
    case MazeItemType::Switch:
      return 16;
    case MazeItemType::Corner:
      return 32;
    case MazeItemType::Agent:
      return 0;
  }
  return 0;
}

}  // namespace

void MazeBaseLightKey::add_item(State& s, MazeItemType t, int x, int y, int aux) {
  s.items[s.num_items++] =
      Item{t, static_cast<std::uint8_t>(x), static_cast<std::uint8_t>(y), static_cast<std::uint8_t>(aux)};
  s.cell_flags[x * s.height + y] |= flag_of(t);
}

// add_vertical_wall: a full line of Blocks with one gap; then the door in the
// gap, with state = choice(range(1, switch_states)), closed.
void MazeBaseLightKey::draw_wall_and_door(Rng& rng, State& s, MazeGeneration& gen) {
  const int size[2] = {s.width, s.height};
  const int dim = static_cast<int>(rng.randbelow(2));  // choice([0, 1])
  const int line = static_cast<int>(rng.randint(1, size[1 - dim] - 2));
  const int opening = static_cast<int>(rng.randint(0, size[dim] - 1));
  for (int i = 0; i < size[dim]; ++i) {
    if (i == opening) continue;
    int loc[2];
    loc[dim] = i;
    loc[1 - dim] = line;
    add_item(s, MazeItemType::Block, loc[0], loc[1], 0);
  }
  int hole[2];
  hole[dim] = opening;
  hole[1 - dim] = line;

  const int door_state = 1 + static_cast<int>(rng.randbelow(kSwitchStates - 1));
  add_item(s, MazeItemType::Door, hole[0], hole[1], door_state);
  s.door_x = static_cast<std::uint8_t>(hole[0]);
  s.door_y = static_cast<std::uint8_t>(hole[1]);
  s.door_state = static_cast<std::uint8_t>(door_state);
  gen.wall_dim = dim;
  gen.wall_line = line;
  gen.wall_opening = opening;
}

// sprinkle(): one tile list kept (and reshuffled in place) across cells.
void MazeBaseLightKey::sprinkle(Rng& rng, State& s) const {
  const int W = s.width;
  const int H = s.height;
  struct Tile {
    MazeItemType type;
    double pct;
  };
  std::array<Tile, 2> tiles = {Tile{MazeItemType::Block, options_.block_pct()},
                               Tile{MazeItemType::Water, options_.water_pct()}};
  for (int x = 0; x < W; ++x) {
    for (int y = 0; y < H; ++y) {
      if (s.cell_flags[x * H + y] != 0) continue;  // only cells with no item at all
      rng.shuffle(tiles);
      for (const Tile& t : tiles) {
        if (rng.random() < t.pct) {
          add_item(s, t.type, x, y, 0);
          break;
        }
      }
    }
  }
}

// The goal anywhere free, then the switch and the agent on one side of the
// wall; false when a candidate list is empty (mazeutils.choice raises before
// drawing). Sets gen.side.
bool MazeBaseLightKey::place_goal_switch_agent(Rng& rng, State& s, MazeGeneration& gen) const {
  const int W = s.width;
  const int H = s.height;
  // Candidate lists are x-major like creationutils.empty_locations.
  std::array<std::uint16_t, kMaxCells> cand;
  auto collect = [&](std::uint8_t bad, auto&& mask) {
    int n = 0;
    for (int x = 0; x < W; ++x) {
      for (int y = 0; y < H; ++y) {
        if (mask(x, y) && (s.cell_flags[x * H + y] & bad) == 0) cand[n++] = static_cast<std::uint16_t>(x * H + y);
      }
    }
    return n;
  };
  auto pick = [&](int n) {  // mazeutils.choice: list[randbelow(len)]
    return static_cast<int>(cand[static_cast<std::size_t>(rng.randbelow(static_cast<std::uint64_t>(n)))]);
  };
  const auto anywhere = [](int, int) { return true; };

  int n = collect(kFlagBlock | kFlagDoor, anywhere);
  if (n == 0) return false;
  const int goal = pick(n);
  add_item(s, MazeItemType::Goal, goal / H, goal % H, 0);
  s.goal_x = static_cast<std::uint8_t>(goal / H);
  s.goal_y = static_cast<std::uint8_t>(goal % H);

  const int dim = gen.wall_dim;
  const int line = gen.wall_line;
  int side = rng.randbelow(2) == 0 ? -1 : 1;  // choice([-1, 1])
  if (options_.goal_side() == MazeBaseOptions::GoalSide::Far) {
    // Note [far goal]: the agent's side is the one without the goal (the
    // goal is never on the wall line, all Blocks and the Door). The draw
    // above is still made, so every later draw is the one `any` makes.
    const int goal_c = dim == 0 ? s.goal_y : s.goal_x;
    side = goal_c > line ? -1 : 1;
  }
  gen.side = side;
  const auto on_side = [&](int x, int y) {
    const int c = dim == 0 ? y : x;  // (x, y)[1 - dim]
    return side * (c - line) > 0;
  };
  n = collect(kFlagBlock | kFlagDoor | kFlagGoal, on_side);
  if (n == 0) return false;
  const int sw = pick(n);
  add_item(s, MazeItemType::Switch, sw / H, sw % H, kSwitchStates);
  s.switch_x = static_cast<std::uint8_t>(sw / H);
  s.switch_y = static_cast<std::uint8_t>(sw % H);
  s.switch_state = 0;
  s.switch_nstates = kSwitchStates;

  n = collect(kFlagBlock | kFlagDoor, on_side);
  if (n == 0) return false;
  const int agent = pick(n);
  s.agent_x = static_cast<std::uint8_t>(agent / H);
  s.agent_y = static_cast<std::uint8_t>(agent % H);
  s.agent_rank = s.num_items;
  return true;
}

// Reachability (creationutils.dijkstra with agent_movefunc): Blocks stop the
// flood, Doors do not. True when the agent reaches the goal and the switch.
bool MazeBaseLightKey::agent_reaches_goal_and_switch(const State& s) {
  const int W = s.width;
  const int H = s.height;
  std::array<bool, kMaxCells> seen{};
  std::array<std::uint8_t, kMaxCells> qx, qy;  // coordinates, so no divisions in the loop
  int head = 0, tail = 0;
  const int agent = s.agent_x * H + s.agent_y;
  const int goal = s.goal_x * H + s.goal_y;
  const int sw = s.switch_x * H + s.switch_y;
  seen[static_cast<std::size_t>(agent)] = true;
  qx[0] = s.agent_x;
  qy[0] = s.agent_y;
  tail = 1;
  while (head < tail) {
    const int x = qx[static_cast<std::size_t>(head)], y = qy[static_cast<std::size_t>(head)];
    ++head;
    const int nb[4][2] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
    for (const auto& p : nb) {
      if (p[0] < 0 || p[0] >= W || p[1] < 0 || p[1] >= H) continue;
      const int d = p[0] * H + p[1];
      if (seen[static_cast<std::size_t>(d)] || (s.cell_flags[d] & kFlagBlock) != 0) continue;
      seen[static_cast<std::size_t>(d)] = true;
      qx[static_cast<std::size_t>(tail)] = static_cast<std::uint8_t>(p[0]);
      qy[static_cast<std::size_t>(tail)] = static_cast<std::uint8_t>(p[1]);
      ++tail;
    }
  }
  return seen[static_cast<std::size_t>(goal)] && seen[static_cast<std::size_t>(sw)];
}

bool MazeBaseLightKey::try_generate(Rng& rng, State& s, MazeGeneration& gen) const {
  const int W = options_.width();
  const int H = options_.height();
  // BaseMazeGame.reset: width and height are drawn even from one-value ranges.
  rng.randint(W, W);
  rng.randint(H, H);

  const double stale_reward = state_.last_reward;
  s = State{};
  s.width = static_cast<std::uint8_t>(W);
  s.height = static_cast<std::uint8_t>(H);
  s.last_reward = stale_reward;  // MazeBase never clears it (docs/environments.md)

  draw_wall_and_door(rng, s, gen);
  sprinkle(rng, s);
  if (!place_goal_switch_agent(rng, s, gen)) return false;
  if (!agent_reaches_goal_and_switch(s)) return false;

  // BaseMazeGame.reset adds the corners after the game's _reset.
  add_item(s, MazeItemType::Corner, 0, 0, 0);
  add_item(s, MazeItemType::Corner, 0, H - 1, 0);
  add_item(s, MazeItemType::Corner, W - 1, 0, 0);
  add_item(s, MazeItemType::Corner, W - 1, H - 1, 0);

  s.door_open = s.switch_state == s.door_state;  // the _step hook
  s.over = s.agent_x == s.goal_x && s.agent_y == s.goal_y;
  s.steps = 0;
  if (s.over) {
    s.last_reward = kGoalReward;
    s.reward_so_far = kGoalReward;
  } else {
    s.reward_so_far = 0.0;
  }
  return true;
}

void MazeBaseLightKey::reset(Rng& rng) {
  // MazeGame.reset(): random.choice(self.games) over its single game.
  rng.randbelow(1);
  // A local state keeps the environment unchanged if every attempt fails.
  State s;  // filled by try_generate
  MazeGeneration gen;
  for (int attempt = 1; attempt <= kMaxAttempts; ++attempt) {
    if (try_generate(rng, s, gen)) {
      gen.attempts = attempt;
      generation_ = gen;
      commit(s);
      return;
    }
  }
  throw Error(std::string(kName) + ": reset: failed to create a " + std::to_string(options_.width()) + "x" +
              std::to_string(options_.height()) + " map after " + std::to_string(kMaxAttempts) +
              " attempts (block_pct " + std::to_string(options_.block_pct()) + ", water_pct " +
              std::to_string(options_.water_pct()) + ")");
}

void MazeBaseLightKey::commit(const State& s) {
  state_ = s;
  state_.map_id = g_next_map_id.fetch_add(1, std::memory_order_relaxed);
  rebuild_static_features();
}

// ---------------------------------------------------------------------------
// Loading an explicit item list (docs/environments.md, MazeBase LightKey, "Explicit maps")

void MazeBaseLightKey::load_items(const nlohmann::json& items, double last_reward) {
  load_items(parse_mazebase_items(items), last_reward);
}

namespace {

void check_item_in_map(const MazeItemSpec& it, const std::string& at, int W, int H) {
  if (it.x < 0 || it.x >= W) {
    throw ParseError(where(at + ".x: " + std::to_string(it.x) + " is outside the " + std::to_string(W) + "x" +
                           std::to_string(H) + " map (x must be in [0, " + std::to_string(W) + "))"));
  }
  if (it.y < 0 || it.y >= H) {
    throw ParseError(where(at + ".y: " + std::to_string(it.y) + " is outside the " + std::to_string(W) + "x" +
                           std::to_string(H) + " map (y must be in [0, " + std::to_string(H) + "))"));
  }
}

// Records item `i` in `first` if it is one of the unique types; a second one is an error.
template <std::size_t N>
void check_item_unique(MazeItemType t, std::size_t i, const std::string& at, std::array<long long, N>& first) {
  if (t != MazeItemType::Goal && t != MazeItemType::Switch && t != MazeItemType::Door && t != MazeItemType::Agent) {
    return;
  }
  const auto k = static_cast<std::size_t>(t);
  if (first[k] >= 0) {
    throw ParseError(where(at + ".type: a second " + std::string(mazebase_type_name(t)) + " (the first is " +
                           item_ref(static_cast<std::size_t>(first[k])) +
                           "); a LightKey map has exactly one Door, Switch, Goal and SwitchesAgent"));
  }
  first[k] = static_cast<long long>(i);
}

}  // namespace

void MazeBaseLightKey::store_loaded_item(State& s, const MazeItemSpec& it, const std::string& at) {
  const auto x8 = static_cast<std::uint8_t>(it.x);
  const auto y8 = static_cast<std::uint8_t>(it.y);
  int aux = 0;
  switch (it.type) {
    case MazeItemType::Agent:
      s.agent_x = x8;
      s.agent_y = y8;
      s.agent_rank = s.num_items;
      return;  // the agent is not stored in the item array (Note [state layout])
    case MazeItemType::Switch:
      check_range(it.nstates, 1, 9, at, "nstates", "MazeBase switches have fewer than 10 states");
      check_range(it.state, 0, it.nstates - 1, at, "state", "must be below nstates");
      s.switch_x = x8;
      s.switch_y = y8;
      s.switch_state = static_cast<std::uint8_t>(it.state);
      s.switch_nstates = static_cast<std::uint8_t>(it.nstates);
      aux = it.nstates;
      break;
    case MazeItemType::Door:
      check_range(it.state, 0, 9, at, "state", "door key states are 0..9");
      s.door_x = x8;
      s.door_y = y8;
      s.door_state = static_cast<std::uint8_t>(it.state);
      aux = it.state;
      break;
    case MazeItemType::Goal:
      check_range(it.goal_id, 0, 9, at, "goal_id", "MazeBase goal ids are 0..9");
      s.goal_x = x8;
      s.goal_y = y8;
      aux = it.goal_id;
      break;
    case MazeItemType::Block:
    case MazeItemType::Water:
    case MazeItemType::Corner:
      break;
  }
  if (s.num_items >= kMaxItems) {
    throw ParseError(
        where(at + ": more than " + std::to_string(kMaxItems) + " items (the most a MazeBase state holds)"));
  }
  add_item(s, it.type, it.x, it.y, aux);
}

void MazeBaseLightKey::check_loaded_map(const State& s, std::span<const MazeItemSpec> items,
                                        const std::array<long long, kNumItemTypes>& first, int door_index) {
  for (MazeItemType t : {MazeItemType::Door, MazeItemType::Switch, MazeItemType::Goal, MazeItemType::Agent}) {
    if (first[static_cast<std::size_t>(t)] < 0) {
      throw ParseError(where("items: no " + std::string(mazebase_type_name(t)) +
                             "; a LightKey map needs exactly one Door, Switch, Goal and SwitchesAgent"));
    }
  }
  const MazeItemSpec& door = items[static_cast<std::size_t>(door_index)];
  if (door.isopen.has_value() && *door.isopen != s.door_open) {
    throw ParseError(where(item_ref(static_cast<std::size_t>(door_index)) +
                           ".isopen: " + (*door.isopen ? "true" : "false") + " contradicts the switch: switch state " +
                           std::to_string(s.switch_state) + (s.door_open ? " equals" : " differs from") +
                           " the door state " + std::to_string(s.door_state)));
  }
  const std::uint8_t agent_cell = s.cell_flags[s.agent_x * s.height + s.agent_y];
  const std::string agent_at = item_ref(static_cast<std::size_t>(first[static_cast<std::size_t>(MazeItemType::Agent)]));
  if ((agent_cell & kFlagBlock) != 0) {
    throw ParseError(where(agent_at + ": the agent stands on a Block at (" + std::to_string(s.agent_x) + ", " +
                           std::to_string(s.agent_y) + ")"));
  }
  if ((agent_cell & kFlagDoor) != 0 && !s.door_open) {
    throw ParseError(where(agent_at + ": the agent stands in the closed Door at (" + std::to_string(s.agent_x) + ", " +
                           std::to_string(s.agent_y) + ")"));
  }
}

void MazeBaseLightKey::load_items(std::span<const MazeItemSpec> items, double last_reward) {
  const int W = options_.width();
  const int H = options_.height();
  State s{};
  s.width = static_cast<std::uint8_t>(W);
  s.height = static_cast<std::uint8_t>(H);
  std::array<long long, kNumItemTypes> first;  // index of the unique items seen so far, -1 = none
  first.fill(-1);
  int door_index = -1;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const MazeItemSpec& it = items[i];
    const std::string at = item_ref(i);
    check_item_in_map(it, at, W, H);
    check_item_unique(it.type, i, at, first);
    store_loaded_item(s, it, at);
    if (it.type == MazeItemType::Door) door_index = static_cast<int>(i);
  }
  s.door_open = s.switch_state == s.door_state;  // the _step hook
  check_loaded_map(s, items, first, door_index);
  s.over = s.agent_x == s.goal_x && s.agent_y == s.goal_y;
  s.steps = 0;
  s.last_reward = s.over ? kGoalReward : last_reward;
  s.reward_so_far = s.over ? kGoalReward : 0.0;
  generation_ = MazeGeneration{};
  commit(s);
}

std::vector<MazeItemSpec> MazeBaseLightKey::items() const {
  std::vector<MazeItemSpec> out;
  if (state_.map_id == 0) return out;
  out.reserve(static_cast<std::size_t>(state_.num_items) + 1);
  for (int i = 0; i <= state_.num_items; ++i) {
    if (i == state_.agent_rank) {
      MazeItemSpec a;
      a.type = MazeItemType::Agent;
      a.x = state_.agent_x;
      a.y = state_.agent_y;
      out.push_back(a);
    }
    if (i == state_.num_items) break;
    const Item& it = state_.items[i];
    MazeItemSpec spec;
    spec.type = it.type;
    spec.x = it.x;
    spec.y = it.y;
    switch (it.type) {
      case MazeItemType::Switch:
        spec.state = state_.switch_state;
        spec.nstates = it.aux;
        break;
      case MazeItemType::Door:
        spec.state = it.aux;
        spec.isopen = state_.door_open;
        break;
      case MazeItemType::Goal:
        spec.goal_id = it.aux;
        break;
      default:
        break;
    }
    out.push_back(spec);
  }
  return out;
}

// ---------------------------------------------------------------------------
// Dynamics (docs/environments.md, MazeBase: dynamics of one act)

void MazeBaseLightKey::throw_invalid_action(int action) const {
  throw InvalidAction(std::string(kName) + ": action " + std::to_string(action) + " is out of range [0, " +
                      std::to_string(kNumActions) + ")");
}

void MazeBaseLightKey::throw_no_map(const char* fn) const {
  throw Error(std::string(kName) + ": " + fn + ": no map yet; call reset() or load_items() first");
}

// ---------------------------------------------------------------------------
// Featurization (docs/environments.md, MazeBase: featurization)

void MazeBaseLightKey::rebuild_static_features() {
  static_map_id_ = state_.map_id;
  static_nnz_ = 0;
  if (state_.map_id == 0) return;
  const int cells = options_.width() * options_.height();
  std::array<std::array<std::uint64_t, 2>, kMaxCells> mask;
  for (int c = 0; c < cells; ++c) mask[static_cast<std::size_t>(c)] = {0, 0};
  auto set = [&](int c, int ch) {
    mask[static_cast<std::size_t>(c)][static_cast<std::size_t>(ch >> 6)] |= std::uint64_t{1} << (ch & 63);
  };
  const bool quirk = !options_.fix_door_features();
  for (int i = 0; i < state_.num_items; ++i) {
    const Item& it = state_.items[i];
    const int c = cell(it.x, it.y);
    switch (it.type) {
      case MazeItemType::Block:
        set(c, kChBlock);
        break;
      case MazeItemType::Water:
        set(c, kChWater);
        break;
      case MazeItemType::Corner:
        set(c, kChCorner);
        break;
      case MazeItemType::Goal:
        set(c, kChGoal);
        set(c, kChGoalId0 + it.aux);
        break;
      case MazeItemType::Switch:
        set(c, kChSwitch);
        break;  // its state channel is dynamic
      case MazeItemType::Door:
        set(c, kChDoor);
        set(c, kChState0 + it.aux);
        // Note [door quirk]: MazeBase's Door.featurize tests the bound method
        // `self.open` (always truthy) instead of `self.isopen`, so every door
        // reads "open". Faithful by default; fix_door_features emits the real
        // flag as a dynamic channel instead.
        if (quirk) set(c, kChOpen);
        break;
      case MazeItemType::Agent:
        break;
    }
  }
  std::int32_t* out = static_features_.data();
  for (int c = 0; c < cells; ++c) {
    for (int w = 0; w < 2; ++w) {
      std::uint64_t m = mask[static_cast<std::size_t>(c)][static_cast<std::size_t>(w)];
      while (m != 0) {
        const int b = __builtin_ctzll(m);
        m &= m - 1;
        out[static_nnz_++] = c * kNumChannels + w * 64 + b;
      }
    }
  }
}

int MazeBaseLightKey::write_indices(std::int32_t* out) const {
  const State& s = state_;
  std::int32_t dyn[5];
  int nd = 0;
  const std::int32_t a = cell(s.agent_x, s.agent_y) * kNumChannels;
  dyn[nd++] = a + kChAgent;
  dyn[nd++] = a + kChSingleTileMovable;
  dyn[nd++] = a + kChToggling;
  dyn[nd++] = cell(s.switch_x, s.switch_y) * kNumChannels + kChState0 + s.switch_state;
  if (options_.fix_door_features()) {
    dyn[nd++] = cell(s.door_x, s.door_y) * kNumChannels + (s.door_open ? kChOpen : kChClosed);
  }
  for (int i = 1; i < nd; ++i) {  // insertion sort of at most 5 entries
    const std::int32_t v = dyn[i];
    int j = i;
    while (j > 0 && dyn[j - 1] > v) {
      dyn[j] = dyn[j - 1];
      --j;
    }
    dyn[j] = v;
  }
  // Merge with the sorted static indices; a dynamic channel can coincide
  // with a static one (a switch in state k on the cell of a door with key
  // state k), and the grid is binary, so equal entries collapse.
  const std::int32_t* st = static_features_.data();
  const int ns = static_nnz_;
  int i = 0, j = 0, n = 0;
  while (i < ns && j < nd) {
    const std::int32_t u = st[i], v = dyn[j];
    if (u < v) {
      out[n++] = u;
      ++i;
    } else if (v < u) {
      out[n++] = v;
      ++j;
    } else {
      out[n++] = u;
      ++i;
      ++j;
    }
  }
  while (i < ns) out[n++] = st[i++];
  while (j < nd) out[n++] = dyn[j++];
  return n;
}

void MazeBaseLightKey::observe(Observation& out) const {
  if (out.kind() != ObsKind::SparseBinary || out.dim() != info_.obs_dim ||
      out.index_storage().size() < static_cast<std::size_t>(info_.max_obs_nnz)) {
    throw Error(std::string(kName) + ": observe: the buffer is not a sparse observation of width " +
                std::to_string(info_.obs_dim) + " with capacity " + std::to_string(info_.max_obs_nnz) +
                " (use make_observation())");
  }
  if (state_.map_id == 0) throw_no_map("observe");
  out.set_nnz(write_indices(out.index_storage().data()));
}

int MazeBaseLightKey::observe_indices(std::span<std::int32_t> out) const {
  if (out.size() < static_cast<std::size_t>(info_.max_obs_nnz)) {
    throw Error(std::string(kName) + ": observe_indices: buffer has " + std::to_string(out.size()) +
                " entries, needs max_obs_nnz = " + std::to_string(info_.max_obs_nnz));
  }
  if (state_.map_id == 0) throw_no_map("observe");
  return write_indices(out.data());
}

int MazeBaseLightKey::observe_duplicated(std::span<std::int32_t> out) const {
  if (out.size() < 2 * static_cast<std::size_t>(info_.max_obs_nnz)) {
    throw Error(std::string(kName) + ": observe_duplicated: buffer has " + std::to_string(out.size()) +
                " entries, needs 2 * max_obs_nnz = " + std::to_string(2 * info_.max_obs_nnz));
  }
  if (state_.map_id == 0) throw_no_map("observe");
  // The grid indices go to the back half of `out`, then each cell's run is
  // written twice (first copy, then the copy shifted by 78) from the front;
  // the write position never overtakes the read position.
  const std::size_t cap = static_cast<std::size_t>(info_.max_obs_nnz);
  std::int32_t* grid = out.data() + cap;
  const int n = write_indices(grid);
  int w = 0;
  for (int i = 0; i < n;) {
    const int c = grid[i] / kNumChannels;
    int e = i;
    while (e < n && grid[e] / kNumChannels == c) ++e;
    const std::int32_t base = c * 2 * kNumChannels;
    const int run = e - i;
    // Copy the run before writing: out[w..w+2*run) may overlap grid[i..e).
    std::int32_t chan[kNumChannels];
    for (int k = 0; k < run; ++k) chan[k] = grid[i + k] - c * kNumChannels;
    for (int k = 0; k < run; ++k) out[static_cast<std::size_t>(w++)] = base + chan[k];
    for (int k = 0; k < run; ++k) out[static_cast<std::size_t>(w++)] = base + kNumChannels + chan[k];
    i = e;
  }
  return w;
}

// ---------------------------------------------------------------------------
// Snapshots (docs/environments.md, MazeBase LightKey, "Snapshots")

Snapshot MazeBaseLightKey::snapshot() const { return Snapshot::of(state_, kSnapshotTag); }

void MazeBaseLightKey::restore(const Snapshot& snap) {
  const State s = snap.as<State>(kSnapshotTag);
  if (s.width != options_.width() || s.height != options_.height()) {
    throw Error(std::string(kName) + ": restore: snapshot is of a " + std::to_string(s.width) + "x" +
                std::to_string(s.height) + " map but this environment is " + std::to_string(options_.width()) + "x" +
                std::to_string(options_.height()));
  }
  state_ = s;
  if (state_.map_id != static_map_id_) rebuild_static_features();
}

// ---------------------------------------------------------------------------
// display() (docs/environments.md, MazeBase: display())

std::string MazeBaseLightKey::display() const {
  const int W = options_.width();
  const int H = options_.height();
  const std::string white = "\x1b[47m";
  const std::string reset = "\x1b[0m";
  std::string out;
  const std::string edge = white + std::string(static_cast<std::size_t>(3 * (W + 2)), ' ') + reset + "\n";
  out += edge;
  // Items of each cell in insertion order.
  std::vector<std::vector<int>> per_cell(static_cast<std::size_t>(W * H));
  if (state_.map_id != 0) {
    for (int i = 0; i < state_.num_items; ++i) {
      per_cell[static_cast<std::size_t>(cell(state_.items[i].x, state_.items[i].y))].push_back(i);
    }
  }
  for (int y = H - 1; y >= 0; --y) {
    out += white + "   " + reset;
    for (int x = 0; x < W; ++x) {
      std::string text[3] = {" ", " ", " "};
      int fg = 0, bg = 0;
      auto overlay = [&](const std::string(&t)[3]) {
        for (int k = 0; k < 3; ++k) {
          if (t[k] != " ") text[k] = t[k];
        }
      };
      const auto& list = per_cell[static_cast<std::size_t>(cell(x, y))];
      // Sorted by PRIO (stable): Water (-100) first, the PRIO-0 items in
      // cell order, the agent (100) last.
      for (int pass = 0; pass < 2; ++pass) {
        for (int i : list) {
          const Item& it = state_.items[i];
          const bool water = it.type == MazeItemType::Water;
          if ((pass == 0) != water) continue;
          switch (it.type) {
            case MazeItemType::Block:
              bg = 47;
              break;
            case MazeItemType::Water:
              bg = 44;
              break;
            case MazeItemType::Corner:
              break;  // text "   ": no visible effect
            case MazeItemType::Goal: {
              fg = 31;
              const std::string t[3] = {"*", std::to_string(it.aux), "*"};
              overlay(t);
              break;
            }
            case MazeItemType::Switch: {
              fg = 36;
              const std::string t[3] = {" ", " ", std::to_string(state_.switch_state)};
              overlay(t);
              break;
            }
            case MazeItemType::Door:
              if (!state_.door_open) {
                const std::string t[3] = {"\u2588", std::to_string(it.aux), "\u2588"};
                overlay(t);
              }
              break;
            case MazeItemType::Agent:
              break;
          }
        }
      }
      if (state_.map_id != 0 && state_.agent_x == x && state_.agent_y == y) {
        const std::string t[3] = {" ", "A", " "};
        overlay(t);
      }
      if (bg != 0) out += "\x1b[" + std::to_string(bg) + "m";
      if (fg != 0) out += "\x1b[" + std::to_string(fg) + "m";
      out += text[0] + text[1] + text[2] + reset;
    }
    out += white + "   " + reset + "\n";
  }
  out += edge;
  return out;
}

}  // namespace envs
