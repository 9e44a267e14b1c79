#pragma once
/// Plain-text maps of the grid worlds, for a person at a terminal (`msp env
/// play`): the map's edge, its walls, blocks and water drawn with glyphs that
/// need no colours, and a legend of the glyphs the map uses.
///
/// `Env::render()` stays what it is (for MazeBase, the reference `display()`
/// byte for byte, whose border, blocks and water are ANSI background colours
/// that a terminal without them, or a pipe, shows as blanks).
#include "envs/cxx20.h"  // first: a consumer built as C++17 stops there

#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/mazebase_lightkey.h"

namespace envs {

/// A legend entry of a text map: its glyph (or, for the map's edge, the
/// three glyphs "+-|") and what it stands for.
struct MapGlyph {
  std::string glyphs;
  std::string meaning;
  bool operator==(const MapGlyph&) const = default;
};

/// A drawn map: its rows (the edge included, top row first, no ANSI codes,
/// no trailing newline) and the legend of the glyphs these rows use, in a
/// fixed order (agent, goal, switch, doors, wall, block, water, edge).
struct TextMap {
  std::vector<std::string> rows;
  std::vector<MapGlyph> legend;

  /// The rows with the legend beside them (one entry per row from the top;
  /// entries that do not fit beside a small map go below it), each line ending
  /// in '\n'.
  std::string str() const;
};

/// The glyphs of `draw_text_map` (Note [text map cells] in text_map.cpp).
inline constexpr char kMapEdgeCorner = '+';
inline constexpr char kMapEdgeRow = '-';
inline constexpr char kMapEdgeColumn = '|';
inline constexpr char kMapAgent = 'A';
inline constexpr char kMapGoal = 'G';
inline constexpr char kMapSwitch = 'S';
inline constexpr char kMapClosedDoor = 'D';
inline constexpr char kMapOpenDoor = 'd';
inline constexpr char kMapWall = '#';
inline constexpr char kMapBlock = '%';
inline constexpr char kMapWater = '~';

/// Draws a MazeBase Light Key's current map: H + 2 rows of 3 W + 2
/// characters (the edge around W x H cells three characters wide, Note [text
/// map cells] in text_map.cpp), y = H - 1 at the top as in `display()`. The
/// wall is the row or column of blocks through the door. Throws envs::Error
/// when the environment has no map yet (before reset or load_items).
TextMap draw_text_map(const MazeBaseLightKey& env);

/// What `msp env play` shows of a state: `draw_text_map(env).str()` for a
/// MazeBase Light Key, `env.render()` for the others (whose renderings are
/// plain text already).
std::string play_view(const Env& env);

}  // namespace envs
