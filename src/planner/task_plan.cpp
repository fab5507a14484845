// A task's steps as they would run (repeats unrolled) and one line per step for check-task.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "armlab/planner/task_file.hpp"

namespace armlab::planner {
namespace {

void unroll(const std::vector<Step>& steps, const std::string& prefix,
            std::vector<PlannedStep>& out) {
  for (std::size_t i = 0; i < steps.size() && out.size() < kMaxPlannedSteps; ++i) {
    const std::string index = prefix + std::to_string(i + 1);
    if (const auto* r = std::get_if<RepeatStep>(&steps[i].action)) {
      for (int pass = 1; pass <= r->times && out.size() < kMaxPlannedSteps; ++pass) {
        unroll(r->steps, index + "#" + std::to_string(pass) + ".", out);
      }
      continue;
    }
    out.push_back(PlannedStep{index, &steps[i]});
  }
}

std::string mm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", m * 1e3);
  return b;
}
std::string deg(double rad) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", rad_to_deg(rad));
  return b;
}

std::string joints(const JointArray& q) {
  std::string s = "[";
  for (std::size_t i = 0; i < q.size(); ++i) s += (i ? ", " : "") + deg(q[i]);
  return s + "] deg";
}

std::string target(const FixedTarget& t) {
  std::string s = "(" + mm(t.tool_world_m.x()) + ", " + mm(t.tool_world_m.y()) + ", " +
                  mm(t.tool_world_m.z()) + ") mm";
  if (!t.solved) return s + " (reach not checked)";
  return s + ": IK " + joints(t.q_rad) + ", approach " + deg(t.psi_rad) +
         " deg below horizontal, clearance " + mm(t.clearance_m) + " mm";
}

std::string selector(const BlockSelector& b, bool plural = false) {
  std::string s;
  if (b.size) s += std::string(size_name(*b.size)) + " ";
  if (b.colour) s += std::string(colour_name(*b.colour)) + " ";
  s += plural ? "blocks" : "block";
  if (!b.region.empty()) s += " in " + b.region;
  return s;
}

std::string colours(const std::vector<Colour>& c) {
  std::string s;
  for (const auto colour : c) s += (s.empty() ? "" : ", ") + std::string(colour_name(colour));
  return s;
}

std::string place_target(const PlaceTarget& t) {
  if (const auto* p = std::get_if<PlaceAtPoint>(&t)) return "at " + target(p->target);
  if (const auto* p = std::get_if<PlaceOnTag>(&t)) {
    std::string s = "on the first free tag of";
    for (std::size_t i = 0; i < p->tag_ids.size(); ++i) {
      s += "\n      tag " + std::to_string(p->tag_ids[i]) + " " +
           (i < p->targets.size() ? target(p->targets[i]) : std::string());
    }
    return s;
  }
  if (const auto* p = std::get_if<PlaceOnBlock>(&t)) return "on the " + selector(p->block);
  return "in region " + std::get<PlaceInRegion>(t).region;
}

struct Describe {
  std::string operator()(const PickStep& p) const {
    std::string order = p.order.by == PickOrder::By::kNearest ? "nearest first"
                        : p.order.by == PickOrder::By::kFarthest
                            ? "farthest first"
                            : "in the order " + colours(p.order.colours);
    return "pick a " + selector(p.block) + ", " + order;
  }
  std::string operator()(const PlaceStep& p) const {
    std::string s = "place " + place_target(p.target);
    if (p.yaw_rad) s += ", yaw " + deg(*p.yaw_rad) + " deg";
    return s;
  }
  std::string operator()(const StackStep& s) const {
    std::string out = "stack ";
    out += s.height == StackStep::kAsHighAsPossible ? std::string("as high as the arm reaches")
                                                    : std::to_string(s.height) + " high";
    if (!s.colours.empty()) out += " (" + colours(s.colours) + ", bottom first)";
    out += " from " + selector(s.from, true) + ", " + place_target(s.where);
    if (std::holds_alternative<PlaceAtPoint>(s.where) ||
        std::holds_alternative<PlaceOnTag>(s.where)) {
      out += "\n      (targets at the top block's height)";
    }
    return out;
  }
  std::string operator()(const SortStep& s) const {
    std::string out =
        "sort by " + std::string(s.by == SortStep::By::kSize ? "size" : "colour") + ":";
    if (s.by == SortStep::By::kSize) {
      for (std::size_t i = 0; i < kNumSizes; ++i) {
        if (!s.region_by_size[i].empty())
          out += " " + std::string(size_name(static_cast<Size>(i))) + " -> " + s.region_by_size[i];
      }
    } else {
      for (std::size_t i = 0; i < kNumColours; ++i) {
        if (!s.region_by_colour[i].empty())
          out += " " + std::string(colour_name(static_cast<Colour>(i))) + " -> " +
                 s.region_by_colour[i];
      }
    }
    if (!s.from_region.empty()) out += " (from " + s.from_region + ")";
    return out;
  }
  std::string operator()(const LineUpStep& l) const {
    std::string out = "line up " + colours(l.order) + " (" + selector(l.from, true) +
                      "), spacing " + mm(l.spacing_m) + " mm";
    for (std::size_t i = 0; i < l.slots.size(); ++i) {
      out += "\n      " + std::string(colour_name(l.order[i])) + " " + target(l.slots[i]);
    }
    return out;
  }
  std::string operator()(const UnstackStep& u) const {
    return "unstack " +
           (u.region.empty() ? std::string("every stack") : "the stacks in " + u.region) +
           ", blocks to " +
           (u.to_region.empty() ? std::string("the nearest free spot") : u.to_region);
  }
  std::string operator()(const MoveStep& m) const {
    if (m.kind == MoveStep::Kind::kNamedPose)
      return "move to " + m.pose + " " + joints(m.joints_rad);
    if (m.kind == MoveStep::Kind::kJoints) return "move to joints " + joints(m.joints_rad);
    return "move the tool to " + target(m.tool);
  }
  std::string operator()(const GripperStep& g) const {
    std::string s = g.open ? "open the gripper" : "close the gripper";
    if (g.width_m) s += " to " + mm(*g.width_m) + " mm";
    if (g.effort) s += ", effort " + std::to_string(std::lround(*g.effort * 100)) + " %";
    return s;
  }
  std::string operator()(const WaitStep& w) const {
    char b[48];
    std::snprintf(b, sizeof b, "wait %.2f s", w.duration_s);
    return b;
  }
  std::string operator()(const RepeatStep& r) const {
    return "repeat " + std::to_string(r.times) + " times";
  }
  std::string operator()(const ReplayStep& r) const {
    return "replay " + r.file.string() + " at " + std::to_string(std::lround(r.speed * 100)) +
           " % speed";
  }
};

}  // namespace

std::vector<PlannedStep> expand(const TaskFile& task) {
  std::vector<PlannedStep> out;
  unroll(task.steps, "", out);
  return out;
}

std::string describe(const PlannedStep& step) {
  if (!step.step) return step.index + ": (nothing)";
  std::string text = std::visit(Describe{}, step.step->action);
  const std::string line = "  [line " + std::to_string(step.step->where.line) + "]";
  text.insert(std::min(text.find('\n'), text.size()), line);  // on the step's own line
  return step.index + ": " + text;
}

}  // namespace armlab::planner
