#pragma once
/// MazeBase "LightKey": the grid world of the Memory Augmented Self-Play
/// reference code, reproduced exactly from Python MazeBase (py/, 3e50545)
/// as written out in docs/environments.md ("MazeBase LightKey" and the
/// "MazeBase: ..." subsections).
///
/// A wall with one gap splits the map; the gap holds a Door that is open
/// only while the Switch is in state 1. The agent must reach the Goal,
/// toggling the switch first when the goal lies across the wall. Rewards:
/// -0.1 per act, -0.1 + -0.2 when the act ends on Water, +1 (replacing the
/// cost) for the act that reaches the goal; acts after that are ignored.
///
/// Observation: the sorted flat indices `(x*H + y)*78 + c` of the ones of
/// the W x H x 78 few-hot feature grid (ObsKind::SparseBinary).

#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "envs/env.h"
#include "envs/random.h"

namespace envs {

/// The item classes of a LightKey map (MazeBase class names in comments).
enum class MazeItemType : std::uint8_t {
  Block,   ///< `Block`: impassable
  Water,   ///< `Water`: passable, costs an extra 0.2
  Corner,  ///< `Corner`: marks the four map corners, no effect
  Goal,    ///< `Goal` (goal_id): reaching it ends the game
  Switch,  ///< `Switch` (state, nstates): toggled by the agent
  Door,    ///< `Door` (state, isopen): passable only when open
  Agent,   ///< `SwitchesAgent` (id LightKeyAgent): the player
};

/// The MazeBase class name of an item type ("Block", ..., "SwitchesAgent").
const char* mazebase_type_name(MazeItemType type);

/// One entry of an explicit MazeBase item list (the golden traces' layout:
/// docs/environments.md, MazeBase LightKey, "Explicit maps"; test/data/reference/README.md).
struct MazeItemSpec {
  MazeItemType type = MazeItemType::Block;
  int x = 0;
  int y = 0;
  /// Switch: its current state (0..nstates-1). Door: its key state (the
  /// switch state that opens it, 0..9). Unused otherwise.
  int state = 0;
  /// Switch only: number of states (1..9).
  int nstates = 2;
  /// Door only: the stored open flag; when given it must agree with the
  /// switch (a loaded map runs the door hook, which recomputes it).
  std::optional<bool> isopen;
  /// Goal only: its id (0..9).
  int goal_id = 0;

  bool operator==(const MazeItemSpec&) const = default;
};

/// Parses a JSON item list in the trace layout: an array of objects
/// `{type, x, y, ...}` with `type` one of Block, Water, Corner, Goal,
/// Switch, Door, SwitchesAgent and the extras Switch{state, nstates},
/// Door{state, isopen}, Goal{goal_id}, SwitchesAgent{speed, actions},
/// Block{origin}. Unlisted keys are ignored. Throws ParseError naming the
/// item index and the field (`items[3].x: missing`) when the list is not an
/// array, an item is not an object, the type is unknown, or a field is
/// missing, mistyped or out of its range. Positions are checked against the
/// map by `MazeBaseLightKey::load_items`.
std::vector<MazeItemSpec> parse_mazebase_items(const nlohmann::json& items);

/// Options of MazeBaseLightKey, with chained setters.
///
/// EnvOptions keys (see `from`): width, height (3..20, default 10: the
/// reference code's 10x10; the paper's text says 8x8), max_steps (step cap,
/// 0 = none, default 0), fix_door_features (default false = MazeBase's
/// always-"open" door quirk), block_pct and water_pct (sprinkle
/// probabilities, default 0.1), goal_side (`any`, default: Python
/// MazeBase's placement, the goal anywhere; `far`: the agent and the switch
/// on the far side of the wall from the goal, so every episode needs the
/// switch and the door: the hard Light Key target task of asymmetric
/// self-play, Sukhbaatar et al. 2017).
class MazeBaseOptions {
 public:
  /// Where the goal lies relative to the agent's side of the wall.
  enum class GoalSide { Any, Far };
  MazeBaseOptions& width(int v) {
    width_ = v;
    return *this;
  }
  MazeBaseOptions& height(int v) {
    height_ = v;
    return *this;
  }
  MazeBaseOptions& max_steps(long long v) {
    max_steps_ = v;
    return *this;
  }
  MazeBaseOptions& fix_door_features(bool v) {
    fix_door_features_ = v;
    return *this;
  }
  MazeBaseOptions& block_pct(double v) {
    block_pct_ = v;
    return *this;
  }
  MazeBaseOptions& water_pct(double v) {
    water_pct_ = v;
    return *this;
  }
  MazeBaseOptions& goal_side(GoalSide v) {
    goal_side_ = v;
    return *this;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  long long max_steps() const { return max_steps_; }
  bool fix_door_features() const { return fix_door_features_; }
  double block_pct() const { return block_pct_; }
  double water_pct() const { return water_pct_; }
  GoalSide goal_side() const { return goal_side_; }

  /// Reads the keys listed above; throws InvalidOption for an unknown key
  /// or a value that does not parse or is out of range.
  static MazeBaseOptions from(const EnvOptions& options);

 private:
  int width_ = 10;
  int height_ = 10;
  long long max_steps_ = 0;
  bool fix_door_features_ = false;
  double block_pct_ = 0.1;
  double water_pct_ = 0.1;
  GoalSide goal_side_ = GoalSide::Any;
};

/// What the last successful `reset` drew (for tests and diagnostics).
struct MazeGeneration {
  int attempts = 0;  ///< generation attempts used (1..100); 0 if the map was loaded
  int wall_dim = 0;  ///< 0: wall on row y = line; 1: wall on column x = line
  int wall_line = 0;
  int wall_opening = 0;
  int side = 0;  ///< -1 or +1: the agent's side of the wall
};

/// MazeBase LightKey. Final, so `step`/`observe` called on the concrete type
/// bind statically; none of step, observe, snapshot and restore allocates.
/// Snapshots hold a fixed-size state of about 4 KB (any map up to
/// kMaxSide x kMaxSide = 20 x 20 fits Snapshot::kCapacity; larger sizes are
/// rejected by the constructor with InvalidOption).
class MazeBaseLightKey final : public Env {
 public:
  static constexpr const char* kName = "mazebase-lightkey";
  static constexpr int kNumChannels = 78;
  static constexpr int kNumActions = 11;
  static constexpr int kMinSide = 3;
  static constexpr int kMaxSide = 20;
  static constexpr int kMaxCells = kMaxSide * kMaxSide;
  /// Items (agent excluded) a state can hold; load_items rejects more.
  static constexpr int kMaxItems = 900;
  static constexpr int kMaxAttempts = 100;
  static constexpr std::uint32_t kSnapshotTag = 0x4d424c4bU;  // "MBLK"
  /// Reward parameters of the reference run (docs/environments.md, MazeBase: generation, step by step).
  static constexpr double kTurnPenalty = 0.1;
  static constexpr double kWaterPenalty = 0.2;
  static constexpr double kGoalReward = 1.0;

  /// Action indices: MazeBase's sorted union of all agents' actions
  /// (docs/environments.md, MazeBase LightKey, "Actions").
  enum Action : int {
    kBreadcrumb = 0,
    kDown = 1,
    kLeft = 2,
    kPass = 3,
    kPushDown = 4,
    kPushLeft = 5,
    kPushRight = 6,
    kPushUp = 7,
    kRight = 8,
    kToggleSwitch = 9,
    kUp = 10,
  };

  /// Feature channels (positions in the sorted 78-word vocabulary; docs/environments.md, MazeBase: featurization)
  /// that LightKey items can emit.
  enum Channel : int {
    kChAgent = 4,
    kChBlock = 7,
    kChCorner = 12,
    kChDoor = 14,
    kChGoal = 18,
    kChSingleTileMovable = 49,
    kChSwitch = 50,
    kChToggling = 52,
    kChWater = 54,
    kChClosed = 56,
    kChGoalId0 = 57,
    kChOpen = 67,
    kChState0 = 68,
  };

  /// Builds an environment holding an empty map; call `reset` or
  /// `load_items` before stepping. Throws InvalidOption for sizes outside
  /// [kMinSide, kMaxSide], a negative step cap or probabilities outside [0, 1].
  explicit MazeBaseLightKey(const MazeBaseOptions& options = {});

  /// The 78 feature words in channel order (docs/environments.md, MazeBase: featurization).
  static const std::vector<std::string>& vocabulary();
  /// The 11 action names in index order.
  static const std::vector<std::string>& actions();

  const EnvInfo& info() const override { return info_; }
  const MazeBaseOptions& options() const { return options_; }

  /// Generates a map exactly as Python MazeBase's `MazeGame.reset()` does
  /// after `random.seed(n)` when `rng` is `Rng(n)` (same draws, same items
  /// in the same order). Up to 100 attempts; throws Error after the 100th
  /// failed one, leaving the previous state untouched. Like MazeBase, the
  /// last reward is not cleared (docs/environments.md, MazeBase LightKey, "Rewards and termination").
  void reset(Rng& rng) override;

  /// Places an explicit item list (docs/environments.md, MazeBase LightKey,
  /// "Explicit maps"): every item in list order, at the end of its cell's
  /// list; the list must be complete (corners, wall blocks included) with
  /// exactly one Door, Switch, Goal and agent. Runs the door
  /// hook; reward-so-far becomes 0, or 1 with the game over if the agent
  /// starts on the goal (then the last reward is 1 too, else `last_reward`).
  /// Throws ParseError naming the item index and field for a position outside
  /// the map, a duplicate or missing unique item, a Door whose `isopen`
  /// contradicts the switch, an agent on a Block or closed Door, an out-of-range
  /// state, or more than kMaxItems items. The state is untouched on error.
  void load_items(std::span<const MazeItemSpec> items, double last_reward = 0.0);
  /// `load_items(parse_mazebase_items(items), last_reward)`.
  void load_items(const nlohmann::json& items, double last_reward = 0.0);

  /// MazeBase `act()`. Throws InvalidAction outside [0, 11), Error before
  /// the first reset/load. Once the game is over (or the step cap is
  /// reached) acts are ignored: nothing changes and the result repeats the
  /// last reward (Note [reward of ignored acts]). `truncated` is set whenever
  /// the cap is reached, as gym's TimeLimit does.
  StepResult step(int action) override { return step_fast(action); }
  /// The hot-loop step: non-virtual and inline, for code templated on the
  /// concrete type. Same contract as `step`.
  StepResult step_fast(int action);
  bool done() const override { return state_.over || cap_reached(); }

  /// Writes the sorted one-indices of the W*H*78 grid; throws Error if `out`
  /// is not a sparse buffer of this size (use make_observation()).
  void observe(Observation& out) const override;
  /// The same indices into a raw buffer; returns their count. Throws Error
  /// if `out` has fewer than `info().max_obs_nnz` entries.
  int observe_indices(std::span<std::int32_t> out) const;
  /// The hot-loop observation: writes the sorted indices to `out`, which must
  /// hold `info().max_obs_nnz` entries (unchecked), and returns their count.
  /// Requires a map (reset or load_items first; unchecked).
  int observe_fast(std::int32_t* out) const { return write_indices(out); }
  /// The reference wrapper's state vector (docs/environments.md, MazeBase
  /// LightKey, "Observation"): the grid concatenated with itself per cell, width W*H*156: index `(x*H + y)*156 + c` and
  /// `(x*H + y)*156 + 78 + c` are both one iff grid channel c is. Writes the
  /// sorted indices (2 * nnz of `observe`) and returns their count; throws
  /// Error if `out` has fewer than 2 * `info().max_obs_nnz` entries.
  int observe_duplicated(std::span<std::int32_t> out) const;

  Snapshot snapshot() const override;
  /// Restores without re-running generation; throws Error for a snapshot of
  /// another environment type or map size.
  void restore(const Snapshot& snap) override;

  /// `display()`.
  std::string render() const override { return display(); }
  /// MazeBase `display()` output, byte for byte: H+2 lines with ANSI colours
  /// (white border, blue water, red goal, cyan switch, `█1█` closed door).
  std::string display() const;

  /// Map size in cells (fixed per instance).
  int width() const { return options_.width(); }
  int height() const { return options_.height(); }
  /// Cell coordinates (x to the right, y upward) of the unique items.
  int agent_x() const { return state_.agent_x; }
  int agent_y() const { return state_.agent_y; }
  int goal_x() const { return state_.goal_x; }
  int goal_y() const { return state_.goal_y; }
  int switch_x() const { return state_.switch_x; }
  int switch_y() const { return state_.switch_y; }
  int door_x() const { return state_.door_x; }
  int door_y() const { return state_.door_y; }
  /// The switch state (0 or 1) and the door's real open flag.
  int switch_state() const { return state_.switch_state; }
  bool door_open() const { return state_.door_open; }
  /// MazeBase `is_over()`: the agent stands on the goal.
  bool is_over() const { return state_.over; }
  /// MazeBase `reward()`: the reward of the last act (stale after reset;
  /// docs/environments.md, MazeBase LightKey, "Rewards and termination").
  double reward() const { return state_.last_reward; }
  /// MazeBase `reward_so_far()`.
  double reward_so_far() const { return state_.reward_so_far; }
  /// Acts applied in this episode (ignored ones not counted).
  long long steps_taken() const { return state_.steps; }
  /// Generation attempts used by the last reset (0 after load_items).
  int generation_attempts() const { return generation_.attempts; }
  const MazeGeneration& last_generation() const { return generation_; }
  /// The current item list in insertion order (agent at its current
  /// position, switch and door in their current state, isopen set).
  std::vector<MazeItemSpec> items() const;

 private:
  // Note [state layout]: only the agent ever moves, and MazeBase's display
  // draws it last (PRIO 100) while features are a per-cell set, so the
  // agent's place inside its cell's list is unobservable. The state keeps
  // every other item in global insertion order (which fixes every cell's
  // order) plus the agent's rank in that order for `items()`, and per-cell
  // flags for O(1) moves. Door, Switch and Goal are unique, so their
  // positions and dynamic fields live in the header. Everything is fixed
  // size (kMaxCells, kMaxItems): a 20x20 map fits Snapshot::kCapacity.
  struct Item {
    MazeItemType type;
    std::uint8_t x;
    std::uint8_t y;
    std::uint8_t aux;  // Switch: nstates; Door: key state; Goal: goal id
  };
  // No default member initializers: the type stays trivially default
  // constructible, so Snapshot::as does not zero 4 KB before its memcpy.
  // Value-initialize (`State{}`) where zeros are wanted.
  struct State {
    std::uint64_t map_id;  // identifies the static layout (Note [static features]); 0 = no map
    double last_reward;
    double reward_so_far;
    std::int64_t steps;
    std::uint8_t width, height;
    std::uint8_t agent_x, agent_y, goal_x, goal_y;
    std::uint8_t switch_x, switch_y, door_x, door_y;
    std::uint8_t switch_state, switch_nstates, door_state;
    bool door_open;
    bool over;
    std::uint16_t num_items;
    std::uint16_t agent_rank;            // items inserted before the agent
    std::uint8_t cell_flags[kMaxCells];  // CellFlag bits, index x*H + y
    Item items[kMaxItems];               // insertion order, agent excluded
  };
  static_assert(sizeof(State) <= Snapshot::kCapacity, "MazeBase state must fit a Snapshot");

  enum CellFlag : std::uint8_t {
    kFlagBlock = 1,
    kFlagWater = 2,
    kFlagDoor = 4,
    kFlagGoal = 8,
    kFlagSwitch = 16,
    kFlagCorner = 32,
  };

  [[noreturn]] void throw_invalid_action(int action) const;
  [[noreturn]] void throw_no_map(const char* fn) const;
  bool cap_reached() const { return options_.max_steps() > 0 && state_.steps >= options_.max_steps(); }
  int cell(int x, int y) const { return x * options_.height() + y; }
  bool try_generate(Rng& rng, State& s, MazeGeneration& gen) const;
  // try_generate's steps, in MazeBase's order of draws.
  static void add_item(State& s, MazeItemType t, int x, int y, int aux);
  static void draw_wall_and_door(Rng& rng, State& s, MazeGeneration& gen);
  void sprinkle(Rng& rng, State& s) const;
  bool place_goal_switch_agent(Rng& rng, State& s, MazeGeneration& gen) const;
  static bool agent_reaches_goal_and_switch(const State& s);
  // load_items' steps: one item into the state, then the whole map's checks.
  static constexpr std::size_t kNumItemTypes = 7;  // MazeItemType's values, Block..Agent
  static void store_loaded_item(State& s, const MazeItemSpec& it, const std::string& at);
  static void check_loaded_map(const State& s, std::span<const MazeItemSpec> items,
                               const std::array<long long, kNumItemTypes>& first, int door_index);
  void rebuild_static_features();
  void commit(const State& s);
  int write_indices(std::int32_t* out) const;

  MazeBaseOptions options_;
  EnvInfo info_;
  State state_;
  MazeGeneration generation_;
  // Note [static features]: the observation indices of everything except the
  // agent, the switch state and (with fix_door_features) the door's open
  // flag, sorted. They depend only on the static layout, tagged by
  // state_.map_id (a process-wide counter value per generated or loaded
  // map), so restoring a snapshot of the same map skips the rebuild.
  std::vector<std::int32_t> static_features_;
  int static_nnz_ = 0;
  std::uint64_t static_map_id_ = 0;
};

// Note [reward of ignored acts]: MazeBase's act() returns at once when the
// game is over, and the reference loop then books reward(), i.e. the previous
// (+1) reward again; step() repeats it so that a caller mirroring that loop
// sees the same numbers. Past the step cap acts are ignored the same way.
inline StepResult MazeBaseLightKey::step_fast(int action) {
  if (static_cast<unsigned>(action) >= static_cast<unsigned>(kNumActions)) [[unlikely]] {
    throw_invalid_action(action);
  }
  State& s = state_;
  if (s.map_id == 0) [[unlikely]]
    throw_no_map("step");
  if (s.over || cap_reached()) return StepResult{s.last_reward, s.over, cap_reached()};
  const int W = options_.width();
  const int H = options_.height();
  int dx = 0, dy = 0;
  switch (action) {
    case kDown:
      dy = -1;
      break;
    case kLeft:
      dx = -1;
      break;
    case kRight:
      dx = 1;
      break;
    case kUp:
      dy = 1;
      break;
    case kToggleSwitch:
      if (s.agent_x == s.switch_x && s.agent_y == s.switch_y) {
        s.switch_state = static_cast<std::uint8_t>((s.switch_state + 1) % s.switch_nstates);
      }
      break;
    default:  // pass, and the actions this agent does not support
      break;
  }
  if ((dx | dy) != 0) {
    const int nx = s.agent_x + dx;
    const int ny = s.agent_y + dy;
    if (nx >= 0 && nx < W && ny >= 0 && ny < H) {
      // Only one agent exists, so no other agent can block the target.
      const std::uint8_t f = s.cell_flags[nx * H + ny];
      if ((f & kFlagBlock) == 0 && ((f & kFlagDoor) == 0 || s.door_open)) {
        s.agent_x = static_cast<std::uint8_t>(nx);
        s.agent_y = static_cast<std::uint8_t>(ny);
      }
    }
  }
  s.door_open = s.switch_state == s.door_state;  // LightKey's _step hook
  s.over = s.agent_x == s.goal_x && s.agent_y == s.goal_y;
  // _get_reward: -turn_penalty, += -water_penalty on water (so -0.1 + -0.2
  // = -0.30000000000000004), replaced by goal_reward when over.
  double r = -kTurnPenalty;
  if ((s.cell_flags[s.agent_x * H + s.agent_y] & kFlagWater) != 0) r += -kWaterPenalty;
  if (s.over) r = kGoalReward;
  s.last_reward = r;
  s.reward_so_far += r;
  ++s.steps;
  return StepResult{r, s.over, cap_reached()};
}

/// Registry factory: `MazeBaseLightKey(MazeBaseOptions::from(options))`.
std::unique_ptr<Env> make_mazebase_lightkey(const EnvOptions& options);

}  // namespace envs
