#include "armlab/world/scoring.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace armlab::sim {
namespace {

constexpr std::array<std::string_view, 5> kEventNames = {
    "pick_n_sort", "pick_n_stack", "line_em_up", "stack_em_high", "to_the_sky"};

// The block's extent along world z: a flat cube is its side, a tilted one is taller.
bool upright(const BlockState& b, double tolerance_rad) {
  const Mat3 R = b.T_world_block.rotation();
  const double best = std::max({std::abs(R(2, 0)), std::abs(R(2, 1)), std::abs(R(2, 2))});
  return best >= std::cos(tolerance_rad);
}

std::string mm(double metres) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << metres * 1000.0 << " mm";
  return s.str();
}

std::string describe(const BlockState& b) {
  return std::string(size_name(b.size)) + " " + std::string(colour_name(b.colour));
}

// The block's two axes that lie flat, in the world: a cube that has rolled onto another face
// still stands on a square, along the two of its axes least aligned with world z.
struct Footprint {
  Vec3 centre;
  Vec3 axis_a;
  Vec3 axis_b;
  double half_side_m;
};
Footprint footprint(const BlockState& b) {
  const Mat3 R = b.T_world_block.rotation();
  int up = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(R(2, i)) > std::abs(R(2, up))) up = i;
  }
  return {b.T_world_block.translation(), R.col((up + 1) % 3), R.col((up + 2) % 3),
          block_side_m(b.size) / 2.0};
}

// Whether p lies over the block's footprint (heights ignored).
bool over_footprint(const BlockState& b, const Vec3& p) {
  const Footprint f = footprint(b);
  Vec3 d = p - f.centre;
  d.z() = 0.0;
  return std::abs(d.dot(f.axis_a)) <= f.half_side_m && std::abs(d.dot(f.axis_b)) <= f.half_side_m;
}

bool footprint_inside(const BlockState& b, const SceneRegion& zone) {
  const Footprint f = footprint(b);
  for (double sa : {-f.half_side_m, f.half_side_m}) {
    for (double sb : {-f.half_side_m, f.half_side_m}) {
      const Vec3 c = f.centre + sa * f.axis_a + sb * f.axis_b;
      if (c.x() < zone.min_x_m || c.x() > zone.max_x_m || c.y() < zone.min_y_m ||
          c.y() > zone.max_y_m)
        return false;
    }
  }
  return true;
}

// Rainbow order of the colours of one size present in the blocks.
std::vector<BlockColour> colours_present(const std::vector<BlockState>& blocks, BlockSize size) {
  std::vector<BlockColour> out;
  for (const auto& b : blocks) {
    if (b.size == size && std::find(out.begin(), out.end(), b.colour) == out.end())
      out.push_back(b.colour);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void score_pick_n_sort(const std::vector<BlockState>& blocks, const ScoringRules& rules,
                       ScoreReport& r) {
  for (const auto& b : blocks) {
    const SceneRegion& zone = b.size == BlockSize::kSmall ? rules.small_zone : rules.large_zone;
    const bool ok = footprint_inside(b, zone);
    const Vec3 p = b.T_world_block.translation();
    r.lines.push_back({describe(b),
                       "at (" + mm(p.x()) + ", " + mm(p.y()) + ")" +
                           (ok ? " inside " : " not inside ") + zone.name,
                       ok ? 1.0 : 0.0, ok});
    r.points += ok ? 1.0 : 0.0;
  }
  r.max_points = static_cast<double>(blocks.size());
  r.success = !blocks.empty() && r.points == r.max_points;
}

void score_pick_n_stack(const std::vector<BlockState>& blocks, const ScoringRules& rules,
                        ScoreReport& r) {
  const auto stacks = find_stacks(blocks, rules);
  const int h = std::max(1, rules.stack_height);
  for (std::size_t t = 0; t < rules.tag_positions_m.size(); ++t) {
    const Vec3& tag = rules.tag_positions_m[t];
    const BlockStack* best = nullptr;
    for (const auto& s : stacks) {
      if (over_footprint(blocks[s.blocks.front()], tag) &&
          (!best || s.blocks.size() > best->blocks.size()))
        best = &s;
    }
    const std::size_t n = best ? best->blocks.size() : 0;
    const bool ok = n >= static_cast<std::size_t>(h);
    std::ostringstream item;
    item << "stack on tag " << t + 1;
    r.lines.push_back(
        {item.str(), std::to_string(n) + " standing" + (best ? ", top at " + mm(best->top_m) : ""),
         ok ? 1.0 : 0.0, ok});
    r.points += ok ? 1.0 : 0.0;
  }
  r.max_points = std::min(static_cast<double>(rules.tag_positions_m.size()),
                          std::floor(static_cast<double>(blocks.size()) / h));
  r.success = r.max_points > 0 && r.points >= r.max_points;
}

void score_line_em_up(const std::vector<BlockState>& blocks, const ScoringRules& rules,
                      ScoreReport& r) {
  const auto stacks = find_stacks(blocks, rules);
  int lines = 0;
  for (BlockSize size : {BlockSize::kLarge, BlockSize::kSmall}) {
    std::vector<std::size_t> members;
    bool all_on_board = true;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if (blocks[i].size != size) continue;
      members.push_back(i);
      const bool alone = std::any_of(stacks.begin(), stacks.end(), [&](const BlockStack& s) {
        return s.blocks.size() == 1 && s.blocks.front() == i;
      });
      all_on_board = all_on_board && alone;
    }
    if (members.size() < 2) continue;
    ++lines;
    // The best line through the centres: the principal direction of their spread.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (auto i : members) mean += blocks[i].T_world_block.translation().head<2>();
    mean /= static_cast<double>(members.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (auto i : members) {
      const Eigen::Vector2d d = blocks[i].T_world_block.translation().head<2>() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d dir = eig.eigenvectors().col(1);
    std::vector<std::pair<double, std::size_t>> along;
    double worst = 0.0;
    for (auto i : members) {
      const Eigen::Vector2d d = blocks[i].T_world_block.translation().head<2>() - mean;
      along.emplace_back(d.dot(dir), i);
      worst = std::max(worst, std::abs(d.x() * dir.y() - d.y() * dir.x()));
    }
    std::sort(along.begin(), along.end());
    const double length = along.back().first - along.front().first + block_side_m(size);
    bool forward = true;
    bool backward = true;
    for (std::size_t k = 1; k < along.size(); ++k) {
      const auto a = blocks[along[k - 1].second].colour;
      const auto b = blocks[along[k].second].colour;
      forward = forward && a < b;
      backward = backward && a > b;
    }
    const bool in_order = forward || backward;
    const bool straight = worst <= rules.line_tolerance_m;
    const bool short_enough = length < rules.line_max_length_m;
    const bool ok = all_on_board && in_order && straight && short_enough;
    std::ostringstream result;
    result << members.size() << " blocks, "
           << (all_on_board ? "all on the board" : "some not flat on the board") << ", "
           << (in_order ? "rainbow order" : "out of order") << ", farthest " << mm(worst)
           << " from the line, " << mm(length) << " long";
    r.lines.push_back({std::string(size_name(size)) + " line", result.str(), ok ? 1.0 : 0.0, ok});
    r.points += ok ? 1.0 : 0.0;
  }
  r.max_points = lines;
  r.success = lines > 0 && r.points == r.max_points;
}

void score_stack_em_high(const std::vector<BlockState>& blocks, const ScoringRules& rules,
                         ScoreReport& r) {
  const auto stacks = find_stacks(blocks, rules);
  bool all_full = true;
  bool any = false;
  for (BlockSize size : {BlockSize::kLarge, BlockSize::kSmall}) {
    const auto order = colours_present(blocks, size);
    if (order.empty()) continue;
    any = true;
    double best = 0.0;
    std::size_t best_levels = 0;
    for (const auto& s : stacks) {
      double points = 0.0;
      std::size_t levels = 0;
      for (std::size_t n = 0; n < s.blocks.size() && n < order.size(); ++n) {
        const auto& b = blocks[s.blocks[n]];
        if (b.size != size || b.colour != order[n]) break;
        points += 10.0 * static_cast<double>(n + 1);
        levels = n + 1;
      }
      if (points > best) {
        best = points;
        best_levels = levels;
      }
    }
    double max = 0.0;
    for (std::size_t n = 1; n <= order.size(); ++n) max += 10.0 * static_cast<double>(n);
    const bool ok = best_levels == order.size();
    all_full = all_full && ok;
    std::ostringstream result;
    result << best_levels << " of " << order.size() << " in rainbow order from red up";
    r.lines.push_back({std::string(size_name(size)) + " stack", result.str(), best, ok});
    r.points += best;
    r.max_points += max;
  }
  r.success = any && all_full;
}

void score_to_the_sky(const std::vector<BlockState>& blocks, const ScoringRules& rules,
                      ScoreReport& r) {
  const auto stacks = find_stacks(blocks, rules);
  std::size_t large = 0;
  for (const auto& b : blocks) large += b.size == BlockSize::kLarge ? 1 : 0;
  const BlockStack* best = nullptr;
  for (const auto& s : stacks) {
    const bool all_large = std::all_of(s.blocks.begin(), s.blocks.end(), [&](std::size_t i) {
      return blocks[i].size == BlockSize::kLarge;
    });
    if (all_large && (!best || s.blocks.size() > best->blocks.size())) best = &s;
  }
  const std::size_t n = best ? best->blocks.size() : 0;
  r.lines.push_back({"tallest large stack",
                     std::to_string(n) + (n == 1 ? " block" : " blocks") + " standing" +
                         (best ? ", top at " + mm(best->top_m) : ""),
                     static_cast<double>(n), n == large && large > 0});
  r.points = static_cast<double>(n);
  r.max_points = static_cast<double>(large);
  r.success = large > 0 && n == large;
}

}  // namespace

std::string_view event_name(Event event) {
  return kEventNames[static_cast<int>(event)];
}

std::optional<Event> event_from_name(std::string_view name) {
  for (std::size_t i = 0; i < kEventNames.size(); ++i) {
    if (kEventNames[i] == name) return static_cast<Event>(i);
  }
  return std::nullopt;
}

double event_time_limit_s(Event event) {
  switch (event) {
    case Event::kPickNSort:
      return 180.0;
    case Event::kPickNStack:
      return 120.0;
    case Event::kLineEmUp:
    case Event::kStackEmHigh:
    case Event::kToTheSky:
      return 600.0;
  }
  return 600.0;
}

ScoringRules scoring_rules_for(const camera::BoardConfig& board) {
  ScoringRules rules;
  rules.small_zone = {"small_zone", board.x_min_m, board.y_min_m, 0.0, 0.0};
  rules.large_zone = {"large_zone", 0.0, board.y_min_m, board.x_max_m, 0.0};
  rules.tag_positions_m.clear();
  for (const auto& tag : board.tags) {
    const Vec3 centre = tag.T_world_tag.translation();
    if (std::abs(centre.z()) < 0.005) rules.tag_positions_m.push_back(centre);
  }
  return rules;
}

std::vector<BlockStack> find_stacks(const std::vector<BlockState>& blocks,
                                    const ScoringRules& rules) {
  const std::size_t n = blocks.size();
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  // support[i]: the block i rests on, kNone for the board, or unsupported.
  std::vector<std::size_t> support(n, kNone);
  std::vector<bool> standing(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& b = blocks[i];
    if (!upright(b, rules.upright_tolerance_rad)) continue;
    const Vec3 p = b.T_world_block.translation();
    const double half = block_side_m(b.size) / 2.0;
    if (std::abs(p.z() - half) <= rules.level_tolerance_m) {
      standing[i] = true;
      continue;
    }
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < n; ++k) {
      if (k == i || !upright(blocks[k], rules.upright_tolerance_rad)) continue;
      const Vec3 q = blocks[k].T_world_block.translation();
      const double below_side = block_side_m(blocks[k].size);
      const double level = q.z() + below_side / 2.0 + half;
      const double offset = (p - q).head<2>().norm();
      if (std::abs(p.z() - level) <= rules.level_tolerance_m &&
          offset <= rules.centre_offset_fraction * below_side && offset < nearest) {
        nearest = offset;
        support[i] = k;
        standing[i] = true;
      }
    }
  }
  // Follow each chain up from a block on the board; a block can carry at most one block (the
  // nearest-centred one), the others on it fall out as unsupported.
  std::vector<std::size_t> above(n, kNone);
  for (std::size_t i = 0; i < n; ++i) {
    if (!standing[i] || support[i] == kNone) continue;
    const std::size_t k = support[i];
    const auto centre_offset = [&](std::size_t j) {
      return (blocks[j].T_world_block.translation() - blocks[k].T_world_block.translation())
          .head<2>()
          .norm();
    };
    if (above[k] == kNone || centre_offset(i) < centre_offset(above[k])) above[k] = i;
  }
  std::vector<BlockStack> stacks;
  for (std::size_t i = 0; i < n; ++i) {
    if (!standing[i] || support[i] != kNone) continue;
    BlockStack s;
    for (std::size_t j = i; j != kNone && s.blocks.size() <= n; j = above[j]) s.blocks.push_back(j);
    const auto& top = blocks[s.blocks.back()];
    s.top_m = top.T_world_block.translation().z() + block_side_m(top.size) / 2.0;
    stacks.push_back(std::move(s));
  }
  return stacks;
}

ScoreReport score_event(Event event, const std::vector<BlockState>& blocks,
                        const ScoringRules& rules) {
  ScoreReport r;
  r.event = event;
  r.blocks = blocks;
  switch (event) {
    case Event::kPickNSort:
      score_pick_n_sort(blocks, rules, r);
      break;
    case Event::kPickNStack:
      score_pick_n_stack(blocks, rules, r);
      break;
    case Event::kLineEmUp:
      score_line_em_up(blocks, rules, r);
      break;
    case Event::kStackEmHigh:
      score_stack_em_high(blocks, rules, r);
      break;
    case Event::kToTheSky:
      score_to_the_sky(blocks, rules, r);
      break;
  }
  return r;
}

std::string format_table(const ScoreReport& report) {
  std::size_t item_width = 5;
  std::size_t result_width = 6;
  for (const auto& l : report.lines) {
    item_width = std::max(item_width, l.item.size());
    result_width = std::max(result_width, l.result.size());
  }
  std::ostringstream s;
  s << event_name(report.event) << "\n";
  s << std::left << std::setw(static_cast<int>(item_width)) << "check"
    << "  " << std::setw(static_cast<int>(result_width)) << "result"
    << "  points\n";
  for (const auto& l : report.lines) {
    s << std::left << std::setw(static_cast<int>(item_width)) << l.item << "  "
      << std::setw(static_cast<int>(result_width)) << l.result << "  " << l.points
      << (l.ok ? "" : "  (no)") << "\n";
  }
  s << "total " << report.points << " of " << report.max_points
    << (report.success ? ": success" : ": not met") << "\n";
  return s.str();
}

nlohmann::json to_json(const ScoreReport& report) {
  nlohmann::json j;
  j["event"] = std::string(event_name(report.event));
  j["points"] = report.points;
  j["max_points"] = report.max_points;
  j["success"] = report.success;
  j["lines"] = nlohmann::json::array();
  for (const auto& l : report.lines) {
    j["lines"].push_back(
        {{"item", l.item}, {"result", l.result}, {"points", l.points}, {"ok", l.ok}});
  }
  j["blocks"] = nlohmann::json::array();
  for (const auto& b : report.blocks) {
    const Vec3 p = b.T_world_block.translation();
    const Vec3 rpy = b.T_world_block.rotation().eulerAngles(2, 1, 0).reverse();
    j["blocks"].push_back({{"colour", std::string(colour_name(b.colour))},
                           {"size", std::string(size_name(b.size))},
                           {"position_m", {p.x(), p.y(), p.z()}},
                           {"rpy_rad", {rpy.x(), rpy.y(), rpy.z()}}});
  }
  return j;
}

}  // namespace armlab::sim
