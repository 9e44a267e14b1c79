// Plain-text maps of the grid worlds (envs/text_map.h).
#include "envs/text_map.h"

#include <algorithm>
#include <array>
#include <cstddef>

namespace envs {

namespace {

// Note [text map cells]: a cell is three characters, [agent][item][digit],
// each slot holding the cell's ground (' ', the wall's '#', a block's '%',
// water's '~') unless something stands there: the agent 'A' on the left, so
// that it never hides what it stands on ("AS1": the agent on the switch,
// whose state is 1; "A~~": on water); the goal 'G', the switch 'S' or a door
// ('D' closed, 'd' open) in the middle; the switch's state, or the door's key
// (the switch state that opens it), on the right. Corners draw nothing, as in
// display(). Only the agent on a switch or door that stands on water fills
// all three slots and hides the water. The wall is told from the other blocks by its place, the line
// through the door that only blocks fill (MazeBase draws it so, and sprinkles
// blocks and water only on empty cells, so no sprinkled item is on it).
struct TextMapCell {
  char ground = ' ';
  char agent = 0;
  char item = 0;
  char digit = 0;
};

// Which glyphs a frame uses, in the legend's order.
constexpr std::array<char, 9> kTextMapLegendOrder = {kMapAgent, kMapGoal,  kMapSwitch, kMapClosedDoor, kMapOpenDoor,
                                                     kMapWall,  kMapBlock, kMapWater,  kMapEdgeColumn};

const char* text_map_meaning(char glyph) {
  switch (glyph) {
    case kMapAgent:
      return "agent (you)";
    case kMapGoal:
      return "goal";
    case kMapSwitch:
      return "switch, then its state";
    case kMapClosedDoor:
      return "closed door, then the switch state that opens it";
    case kMapOpenDoor:
      return "open door, then the switch state that opens it";
    case kMapWall:
      return "wall (impassable)";
    case kMapBlock:
      return "block (impassable)";
    case kMapWater:
      return "water (passable, -0.2 a step)";
    case kMapEdgeColumn:
      return "edge of the map";
    default:
      return "";
  }
}

using TextMapGrid = std::vector<std::vector<TextMapCell>>;  // [x][y]

// The cells of the current map, every block drawn as a block (the wall comes next).
TextMapGrid text_map_cells(const MazeBaseLightKey& env, const std::vector<MazeItemSpec>& items) {
  TextMapGrid cells(static_cast<std::size_t>(env.width()),
                    std::vector<TextMapCell>(static_cast<std::size_t>(env.height())));
  for (const MazeItemSpec& it : items) {
    TextMapCell& c = cells[static_cast<std::size_t>(it.x)][static_cast<std::size_t>(it.y)];
    switch (it.type) {
      case MazeItemType::Block:
        c.ground = kMapBlock;
        break;
      case MazeItemType::Water:
        c.ground = kMapWater;
        break;
      case MazeItemType::Corner:
        break;
      case MazeItemType::Goal:
        c.item = kMapGoal;
        break;
      case MazeItemType::Switch:
        c.item = kMapSwitch;
        c.digit = static_cast<char>('0' + it.state);
        break;
      case MazeItemType::Door:
        c.item = env.door_open() ? kMapOpenDoor : kMapClosedDoor;
        c.digit = static_cast<char>('0' + it.state);
        break;
      case MazeItemType::Agent:
        c.agent = kMapAgent;
        break;
    }
  }
  return cells;
}

// The cells of the door's row (dim 0) or column (dim 1), the door's own included.
std::vector<TextMapCell*> text_map_line(TextMapGrid& cells, int dim, int door_x, int door_y) {
  std::vector<TextMapCell*> line;
  const std::size_t n = dim == 0 ? cells.size() : cells[0].size();
  for (std::size_t i = 0; i < n; ++i) {
    line.push_back(dim == 0 ? &cells[i][static_cast<std::size_t>(door_y)]
                            : &cells[static_cast<std::size_t>(door_x)][i]);
  }
  return line;
}

// Redraws the wall's blocks as wall: the generation's line when it drew this
// map, else (a loaded map) the door's row, else its column, whichever only
// blocks fill beside the door.
void text_map_mark_wall(TextMapGrid& cells, const MazeBaseLightKey& env) {
  const MazeGeneration& gen = env.last_generation();
  const std::array<int, 3> dims = {gen.attempts > 0 ? gen.wall_dim : 0, 0, 1};
  for (const int dim : dims) {
    std::vector<TextMapCell*> line = text_map_line(cells, dim, env.door_x(), env.door_y());
    const bool wall = std::all_of(line.begin(), line.end(), [](const TextMapCell* c) {
      return c->ground == kMapBlock || c->item == kMapClosedDoor || c->item == kMapOpenDoor;
    });
    if (!wall) continue;
    for (TextMapCell* c : line) {
      if (c->ground == kMapBlock) c->ground = kMapWall;
    }
    return;
  }
}

}  // namespace

TextMap draw_text_map(const MazeBaseLightKey& env) {
  const std::vector<MazeItemSpec> items = env.items();
  if (items.empty()) throw Error("draw_text_map: mazebase-lightkey has no map yet; call reset() or load_items() first");
  const int W = env.width();
  const int H = env.height();
  TextMapGrid cells = text_map_cells(env, items);
  text_map_mark_wall(cells, env);

  TextMap out;
  std::array<bool, 256> used{};
  auto put = [&used](std::string& row, char glyph) {
    row += glyph;
    used[static_cast<unsigned char>(glyph)] = true;
  };
  std::string edge(1, kMapEdgeCorner);
  edge += std::string(static_cast<std::size_t>(3 * W), kMapEdgeRow);
  edge += kMapEdgeCorner;
  out.rows.push_back(edge);
  for (int y = H - 1; y >= 0; --y) {
    std::string row;
    put(row, kMapEdgeColumn);
    for (int x = 0; x < W; ++x) {
      const TextMapCell& c = cells[static_cast<std::size_t>(x)][static_cast<std::size_t>(y)];
      put(row, c.agent != 0 ? c.agent : c.ground);
      put(row, c.item != 0 ? c.item : c.ground);
      put(row, c.digit != 0 ? c.digit : c.ground);
    }
    put(row, kMapEdgeColumn);
    out.rows.push_back(row);
  }
  out.rows.push_back(edge);
  for (const char g : kTextMapLegendOrder) {
    if (!used[static_cast<unsigned char>(g)]) continue;
    // The edge's entry names its three glyphs.
    const std::string glyphs =
        g == kMapEdgeColumn ? std::string{kMapEdgeCorner, kMapEdgeRow, kMapEdgeColumn} : std::string(1, g);
    out.legend.push_back(MapGlyph{glyphs, text_map_meaning(g)});
  }
  return out;
}

std::string TextMap::str() const {
  std::size_t width = 0;
  for (const std::string& r : rows) width = std::max(width, r.size());
  std::string out;
  const std::size_t n = std::max(rows.size(), legend.size());
  for (std::size_t i = 0; i < n; ++i) {
    std::string line = i < rows.size() ? rows[i] : std::string();
    if (i < legend.size()) {
      line.resize(width, ' ');
      line += "   ";
      line += legend[i].glyphs;  // one glyph, or the edge's three: meanings aligned after 3 + 2
      line.append(5 - std::min<std::size_t>(legend[i].glyphs.size(), 3), ' ');
      line += legend[i].meaning;
    }
    out += line;
    out += '\n';
  }
  return out;
}

std::string play_view(const Env& env) {
  if (const auto* maze = dynamic_cast<const MazeBaseLightKey*>(&env)) return draw_text_map(*maze).str();
  return env.render();
}

}  // namespace envs
