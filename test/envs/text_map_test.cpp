// envs/text_map.h: the plain-text map `msp env play` shows.
#include "envs/text_map.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "envs/mazebase_lightkey.h"
#include "envs/random.h"
#include "envs/registry.h"

namespace {

using envs::MazeBaseLightKey;
using envs::MazeItemType;

MazeBaseLightKey reset_text_map_maze(std::uint64_t seed, int width = 10, int height = 10) {
  MazeBaseLightKey env(envs::MazeBaseOptions().width(width).height(height));
  envs::Rng rng(seed);
  env.reset(rng);
  return env;
}

// A loaded 5x5 map: the wall on column x = 2 with the closed door (key 1) at
// y = 2, a block off the wall at (4, 1), water at (1, 2).
MazeBaseLightKey loaded_text_map_maze() {
  MazeBaseLightKey env(envs::MazeBaseOptions().width(5).height(5));
  env.load_items(nlohmann::json::parse(R"([
    {"type": "Block", "x": 2, "y": 0}, {"type": "Block", "x": 2, "y": 1},
    {"type": "Block", "x": 2, "y": 3}, {"type": "Block", "x": 2, "y": 4},
    {"type": "Door", "x": 2, "y": 2, "state": 1, "isopen": false},
    {"type": "Water", "x": 1, "y": 2}, {"type": "Block", "x": 4, "y": 1},
    {"type": "Goal", "x": 4, "y": 3, "goal_id": 0},
    {"type": "Switch", "x": 0, "y": 1, "state": 0, "nstates": 2},
    {"type": "SwitchesAgent", "x": 0, "y": 2},
    {"type": "Corner", "x": 0, "y": 0}, {"type": "Corner", "x": 0, "y": 4},
    {"type": "Corner", "x": 4, "y": 0}, {"type": "Corner", "x": 4, "y": 4}
  ])"));
  return env;
}

// The three characters of cell (x, y) in a drawn map.
std::string text_map_cell(const envs::TextMap& map, int height, int x, int y) {
  return map.rows.at(static_cast<std::size_t>(1 + (height - 1 - y))).substr(static_cast<std::size_t>(1 + 3 * x), 3);
}

// The 10x10 map of seed 17 (items checked by hand against env.items(): the
// wall on column x = 3 with the closed door, key 1, at y = 8; the goal at
// (5, 4), the switch in state 0 at (9, 4), the agent at (5, 1)).
TEST(TextMapTest, KnownSeedRendersTheExpectedFrame) {
  const envs::TextMap map = envs::draw_text_map(reset_text_map_maze(17));
  const std::vector<std::string> rows = {
      "+------------------------------+",  //
      "|   ~~~%%%###      %%%   %%%   |",  // y = 9
      "|      ~~~ D1            ~~~   |",  //
      "|%%%      ###      %%%~~~   %%%|",  //
      "|         ###~~~               |",  //
      "|   ~~~   ###      ~~~         |",  //
      "|         ###    G           S0|",  // y = 4
      "|      ~~~###~~~   ~~~         |",  //
      "|      %%%###                  |",  //
      "|   %%%~~~###   A  ~~~         |",  // y = 1
      "|      %%%###   %%%   ~~~      |",  // y = 0
      "+------------------------------+",
  };
  EXPECT_EQ(map.rows, rows);
  const std::string expected =
      "+------------------------------+   A    agent (you)\n"
      "|   ~~~%%%###      %%%   %%%   |   G    goal\n"
      "|      ~~~ D1            ~~~   |   S    switch, then its state\n"
      "|%%%      ###      %%%~~~   %%%|   D    closed door, then the switch state that opens it\n"
      "|         ###~~~               |   #    wall (impassable)\n"
      "|   ~~~   ###      ~~~         |   %    block (impassable)\n"
      "|         ###    G           S0|   ~    water (passable, -0.2 a step)\n"
      "|      ~~~###~~~   ~~~         |   +-|  edge of the map\n"
      "|      %%%###                  |\n"
      "|   %%%~~~###   A  ~~~         |\n"
      "|      %%%###   %%%   ~~~      |\n"
      "+------------------------------+\n";
  EXPECT_EQ(map.str(), expected);
}

TEST(TextMapTest, BorderSurroundsMapsOfEverySize) {
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{3, 3}, {5, 8}, {10, 10}, {20, 7}, {20, 20}}) {
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const envs::TextMap map = envs::draw_text_map(reset_text_map_maze(seed, w, h));
      const std::string where = std::to_string(w) + "x" + std::to_string(h) + " seed " + std::to_string(seed);
      ASSERT_EQ(map.rows.size(), static_cast<std::size_t>(h + 2)) << where;
      const std::string edge = "+" + std::string(static_cast<std::size_t>(3 * w), '-') + "+";
      EXPECT_EQ(map.rows.front(), edge) << where;
      EXPECT_EQ(map.rows.back(), edge) << where;
      for (std::size_t r = 1; r + 1 < map.rows.size(); ++r) {
        const std::string& row = map.rows[r];
        ASSERT_EQ(row.size(), static_cast<std::size_t>(3 * w + 2)) << where << " row " << r;
        EXPECT_EQ(row.front(), '|') << where << " row " << r;
        EXPECT_EQ(row.back(), '|') << where << " row " << r;
        EXPECT_EQ(row.substr(1, row.size() - 2).find_first_of("+-|\x1b"), std::string::npos) << where << " row " << r;
      }
    }
  }
}

// Every item of the list is where draw_text_map puts it, and the wall (the
// generation's line) is drawn '#', every other block '%'.
TEST(TextMapTest, EveryItemIsDrawnInItsCell) {
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    const MazeBaseLightKey env = reset_text_map_maze(seed, 8, 6);
    const envs::TextMap map = envs::draw_text_map(env);
    const envs::MazeGeneration& gen = env.last_generation();
    for (const envs::MazeItemSpec& it : env.items()) {
      const std::string c = text_map_cell(map, 6, it.x, it.y);
      const std::string where = "seed " + std::to_string(seed) + " " + envs::mazebase_type_name(it.type) + " at (" +
                                std::to_string(it.x) + ", " + std::to_string(it.y) + "): '" + c + "'";
      const bool on_wall = (gen.wall_dim == 0 ? it.y : it.x) == gen.wall_line;
      switch (it.type) {
        case MazeItemType::Block:
          EXPECT_EQ(c, on_wall ? "###" : "%%%") << where;
          break;
        case MazeItemType::Water:
          // The ground shows in every slot no item takes (all three taken: the
          // agent on a switch on water).
          if (c.find(' ') == std::string::npos && c.find('~') == std::string::npos) {
            EXPECT_EQ(c[0], 'A') << where;
            EXPECT_TRUE(c[1] == 'S' || c[1] == 'D' || c[1] == 'd') << where;
          } else {
            EXPECT_EQ(c.find(' '), std::string::npos) << where;
          }
          break;
        case MazeItemType::Goal:
          EXPECT_EQ(c[1], 'G') << where;
          break;
        case MazeItemType::Switch:
          EXPECT_EQ(c.substr(1), "S" + std::to_string(it.state)) << where;
          break;
        case MazeItemType::Door:
          EXPECT_TRUE(on_wall) << where;
          EXPECT_EQ(c.substr(1), (env.door_open() ? "d" : "D") + std::to_string(it.state)) << where;
          break;
        case MazeItemType::Agent:
          EXPECT_EQ(c[0], 'A') << where;
          break;
        case MazeItemType::Corner:
          break;
      }
    }
  }
}

// Each glyph of the rows has its legend entry (digits by the switch's and
// the door's), and each entry's glyphs are in the rows.
void expect_legend_lists_each_glyph_used(const envs::TextMap& map, const std::string& where) {
  std::string legend_glyphs;
  for (const envs::MapGlyph& g : map.legend) {
    EXPECT_FALSE(g.meaning.empty()) << where;
    legend_glyphs += g.glyphs;
    for (const char c : g.glyphs) {
      bool found = false;
      for (const std::string& row : map.rows) found = found || row.find(c) != std::string::npos;
      EXPECT_TRUE(found) << where << ": the legend lists '" << c << "', which the map does not use";
    }
  }
  for (const std::string& row : map.rows) {
    for (const char c : row) {
      if (c == ' ') continue;
      const bool digit = c >= '0' && c <= '9';
      const std::string needed = digit ? "SDd" : std::string(1, c);
      EXPECT_NE(legend_glyphs.find_first_of(needed), std::string::npos)
          << where << ": '" << c << "' drawn but not in the legend";
    }
  }
}

TEST(TextMapTest, LegendListsEachGlyphUsed) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    expect_legend_lists_each_glyph_used(envs::draw_text_map(reset_text_map_maze(seed)), "seed " + std::to_string(seed));
  }
  // No water, no blocks off the wall: neither is in the legend.
  MazeBaseLightKey dry(envs::MazeBaseOptions().width(6).height(6).block_pct(0).water_pct(0));
  envs::Rng rng(3);
  dry.reset(rng);
  const envs::TextMap map = envs::draw_text_map(dry);
  expect_legend_lists_each_glyph_used(map, "dry");
  for (const envs::MapGlyph& g : map.legend) {
    EXPECT_NE(g.glyphs, "~");
    EXPECT_NE(g.glyphs, "%");
  }
}

// A loaded map (no generation to ask) finds its wall through the door; the
// agent on the switch and the door opened by it.
TEST(TextMapTest, LoadedMapWallAndOpenDoor) {
  MazeBaseLightKey env = loaded_text_map_maze();
  envs::TextMap map = envs::draw_text_map(env);
  const std::vector<std::string> closed = {
      "+---------------+",  //
      "|      ###      |",  //
      "|      ###    G |",  //
      "|A  ~~~ D1      |",  //
      "| S0   ###   %%%|",  //
      "|      ###      |",  //
      "+---------------+",
  };
  EXPECT_EQ(map.rows, closed);
  expect_legend_lists_each_glyph_used(map, "loaded");
  env.step(MazeBaseLightKey::kDown);
  env.step(MazeBaseLightKey::kToggleSwitch);
  ASSERT_TRUE(env.door_open());
  map = envs::draw_text_map(env);
  EXPECT_EQ(map.rows[3], "|   ~~~ d1      |");
  EXPECT_EQ(map.rows[4], "|AS1   ###   %%%|");
  expect_legend_lists_each_glyph_used(map, "opened");
  // A 5-row map has fewer rows than legend entries: the rest go below it.
  const std::string text = map.str();
  EXPECT_EQ(text.find("+---------------+   A    agent (you)\n"), 0u) << text;
  EXPECT_NE(text.find("\n+---------------+   ~    water (passable, -0.2 a step)\n"), std::string::npos) << text;
  EXPECT_EQ(text.substr(text.rfind('\n', text.size() - 2) + 1), std::string(17, ' ') + "   +-|  edge of the map\n")
      << text;
}

TEST(TextMapTest, NoMapYetThrows) {
  const MazeBaseLightKey env;
  EXPECT_THROW(envs::draw_text_map(env), envs::Error);
}

TEST(TextMapTest, PlayViewDrawsTheMapOfMazeBaseAndRendersTheOthers) {
  envs::register_builtin_envs();
  for (const std::string& name : envs::names()) {
    const std::unique_ptr<envs::Env> env = envs::make(name);
    envs::Rng rng(5);
    env->reset(rng);
    const auto* maze = dynamic_cast<const MazeBaseLightKey*>(env.get());
    EXPECT_EQ(envs::play_view(*env), maze != nullptr ? envs::draw_text_map(*maze).str() : env->render()) << name;
  }
}

}  // namespace
