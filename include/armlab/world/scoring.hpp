#pragma once
// Scorers for the lab's events (facts/armlab.md), applied to ground-truth block poses after a task:
//   pick 'n sort   small blocks fully inside the left zone, large inside the right (y < 0)
//   pick 'n stack  standing stacks of 3 whose bottom block sits on an AprilTag
//   line 'em up    one line per size: rainbow order, centres within 30 mm of a line, under 300 mm
//   stack 'em high one rainbow stack per size, red at the bottom: the n-th block scores 10 n
//   to the sky     the tallest standing stack of large blocks
// World frame (the board, z up), metres. A block stands on the board or on the block below when it
// sits flat (a face down within upright_tolerance) at that level and over that block's centre.
//
// Not realtime-safe (allocates); run after a task.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/world/blocks.hpp"
#include "armlab/world/scene.hpp"

namespace armlab::sim {

enum class Event { kPickNSort, kPickNStack, kLineEmUp, kStackEmHigh, kToTheSky };

std::string_view event_name(Event event);  // "pick_n_sort", ...
std::optional<Event> event_from_name(std::string_view name);
// The lab's time limit for the event (facts/armlab.md), seconds.
double event_time_limit_s(Event event);

struct ScoringRules {
  // Pick 'n sort: seen from the arm (looking along +y), small blocks go left, large right.
  SceneRegion small_zone{"small_zone", -0.5, -0.175, 0.0, 0.0};
  SceneRegion large_zone{"large_zone", 0.0, -0.175, 0.5, 0.0};
  // Pick 'n stack: the tags stacks go on (tag centres, world).
  std::vector<Vec3> tag_positions_m{
      {-0.25, -0.025, 0.0}, {0.25, -0.025, 0.0}, {0.25, 0.275, 0.0}, {-0.25, 0.275, 0.0}};
  int stack_height = 3;
  double line_tolerance_m = 0.030;
  double line_max_length_m = 0.300;
  double level_tolerance_m = 0.008;       // a block's bottom against the top of what it sits on
  double centre_offset_fraction = 0.5;    // horizontal offset over the lower block's side
  double upright_tolerance_rad = 0.1745;  // 10 degrees
};

// The rules on a given board (config/board.yaml): stacks go on its tags that lie on the board
// surface, and the sort zones are its two quarters behind the arm (y < 0), left and right of x = 0.
ScoringRules scoring_rules_for(const camera::BoardConfig& board);

// A standing stack: block indices from the bottom (on the board) up.
struct BlockStack {
  std::vector<std::size_t> blocks;
  double top_m = 0.0;  // height of the top face above the board
};

// Every standing stack (a lone block on the board is a stack of one). Blocks that are tilted or
// do not rest on anything (fallen, leaning, held) are in no stack.
std::vector<BlockStack> find_stacks(const std::vector<BlockState>& blocks,
                                    const ScoringRules& rules = {});

struct ScoreLine {
  std::string item;    // what was checked ("stack on tag 2", "large line")
  std::string result;  // what was found, in mm and words
  double points = 0.0;
  bool ok = false;
};

struct ScoreReport {
  Event event = Event::kPickNSort;
  double points = 0.0;
  double max_points = 0.0;
  bool success = false;  // the event's rule of success met
  std::vector<ScoreLine> lines;
  std::vector<BlockState> blocks;  // the ground truth scored
};

ScoreReport score_event(Event event, const std::vector<BlockState>& blocks,
                        const ScoringRules& rules = {});

// A fixed-width text table for people (mm), one line per check and a total.
std::string format_table(const ScoreReport& report);
// {"event", "points", "max_points", "success", "lines": [...], "blocks": [{colour, size,
// position_m, rpy_rad}]}
nlohmann::json to_json(const ScoreReport& report);

}  // namespace armlab::sim
