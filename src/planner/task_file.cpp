// Reading a task file: the guard on its text, then one pass over the document that reads every
// step and checks it against the board (tags, regions) and the arm (IK, joint limits).

#include "armlab/planner/task_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "armlab/kinematics/forward.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "planner/task_guard.hpp"
#include "planner/task_reading.hpp"

namespace armlab::planner {

namespace {
constexpr std::array<std::string_view, kNumColours> kColourNames = {"red",   "orange", "yellow",
                                                                    "green", "blue",   "violet"};
const std::vector<std::string> kEvents = {"pick_n_sort", "pick_n_stack", "line_em_up",
                                          "stack_em_high", "to_the_sky"};
const std::vector<std::string> kStepNames = {"pick",    "place",   "stack", "sort",
                                             "line_up", "unstack", "move",  "gripper",
                                             "wait",    "repeat",  "replay"};
constexpr double kVertical_rad = kPi / 2;
}  // namespace

std::string_view colour_name(Colour colour) {
  return kColourNames[static_cast<std::size_t>(colour)];
}
std::string_view size_name(Size size) {
  return size == Size::kLarge ? "large" : "small";
}
double block_side_m(Size size) {
  return size == Size::kLarge ? 0.038 : 0.025;
}

std::string_view step_name(const StepAction& action) {
  return kStepNames[action.index()];  // kStepNames is in StepAction's order
}

const Region* TaskFile::find_region(std::string_view region_name) const {
  for (const auto& r : regions) {
    if (r.name == region_name) return &r;
  }
  return nullptr;
}

namespace {

using config::Map;
using config::Value;
using detail::where_of;

// An IK message as the middle of a sentence.
std::string clause(std::string message) {
  while (!message.empty() && (message.back() == '.' || message.back() == ' ')) message.pop_back();
  return message;
}

std::string mm(const Vec3& p) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << "(" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3 << ") mm";
  return s.str();
}

// Reads one task document; `task_` collects the result.
// The file's text, at most kMaxTaskFileBytes; nothing (and why, in `diagnostics`) when it is larger
// or cannot be read. `what` names the kind of file in the messages.
std::optional<std::string> read_bounded(const std::filesystem::path& path, const std::string& what,
                                        config::Diagnostics& diagnostics) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxTaskFileBytes) {
    diagnostics.add(ConfigDiagnostic{path.string(), 0, 0, "",
                                     "the file is " + std::to_string(bytes) + " bytes; a " + what +
                                         " may be at most 1 MiB (" +
                                         std::to_string(kMaxTaskFileBytes) + " bytes)"});
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) {
    diagnostics.add(
        ConfigDiagnostic{path.string(), 0, 0, "",
                         "cannot open the " + what + " (check the path and its permissions)"});
    return std::nullopt;
  }
  // At most one byte past the limit, whatever the size said (a file that grows, a pipe).
  std::string text(kMaxTaskFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

class Reader {
 public:
  Reader(const TaskContext& context, config::Diagnostics& diagnostics)
      : context_(context), diagnostics_(diagnostics) {}

  TaskFile read(Map& root, const std::string& file) {
    task_.file = file;
    task_.name = root.required("name").string();
    if (auto e = root.optional("event")) task_.event = e->choice(kEvents);
    if (auto l = root.optional("levels")) {
      for (const Value& v : l->list()) task_.levels.push_back(static_cast<int>(v.integer_in(1, 3)));
    }
    task_.description = root.string_or("description", "");
    task_.regions = context_.board_regions;
    if (auto r = root.optional("regions")) {
      auto own = detail::read_regions(*r, context_.tags, task_.regions, true);
      task_.regions.insert(task_.regions.end(), own.begin(), own.end());
    }
    const Value steps = root.required("steps");
    task_.steps = read_steps(steps);
    if (steps.is_list() && task_.steps.empty() && steps.list().empty()) {
      steps.error("no steps: a task needs at least one step (" + step_list() + ")");
    }
    if (planned_ > kMaxPlannedSteps) {
      steps.error("the steps unroll to " + std::to_string(planned_) + " steps, more than " +
                  std::to_string(kMaxPlannedSteps) + ": lower the repeat counts");
    }
    return std::move(task_);
  }

 private:
  static std::string step_list() {
    std::string s;
    for (const auto& n : kStepNames) s += (s.empty() ? "" : ", ") + n;
    return s;
  }

  std::vector<Step> read_steps(const Value& list) {
    std::vector<Step> out;
    for (const Value& item : list.list()) {
      if (auto s = read_step(item)) out.push_back(std::move(*s));
    }
    return out;
  }

  std::optional<Step> read_step(const Value& item) {
    Map m = item.map();
    if (!item.is_map()) return std::nullopt;
    std::vector<std::pair<std::string, Value>> present;
    for (const auto& name : kStepNames) {
      if (auto v = m.optional(name)) present.emplace_back(name, *v);
    }
    m.finish();
    if (present.empty()) {
      item.error("a step is a mapping with one of: " + step_list());
      return std::nullopt;
    }
    if (present.size() > 1) {
      item.error("one action per step, found '" + present[0].first + "' and '" + present[1].first +
                 "': put each in its own list item");
      return std::nullopt;
    }
    const auto& [name, v] = present[0];
    Step step;
    step.where = where_of(v);
    ++planned_;
    if (name == "pick") step.action = read_pick(v);
    if (name == "place") step.action = read_place(v);
    if (name == "stack") step.action = read_stack(v);
    if (name == "sort") step.action = read_sort(v);
    if (name == "line_up") step.action = read_line_up(v);
    if (name == "unstack") step.action = read_unstack(v);
    if (name == "move") step.action = read_move(v);
    if (name == "gripper") step.action = read_gripper(v);
    if (name == "wait") step.action = read_wait(v);
    if (name == "repeat") step.action = read_repeat(v);
    if (name == "replay") step.action = read_replay(v);
    return step;
  }

  // ---- pieces ---------------------------------------------------------------------------------

  Colour colour(const Value& v) {
    std::vector<std::string> allowed(kColourNames.begin(), kColourNames.end());
    allowed.emplace_back("purple");
    const std::string s = v.choice(allowed);
    if (s == "purple") return Colour::kViolet;
    const auto it = std::find(kColourNames.begin(), kColourNames.end(), s);
    return it == kColourNames.end() ? Colour::kRed : static_cast<Colour>(it - kColourNames.begin());
  }

  // A list of colours, or rainbow / reverse_rainbow.
  std::vector<Colour> colours(const Value& v) {
    std::vector<Colour> out;
    if (v.is_scalar()) {
      const std::string s = v.choice({"rainbow", "reverse_rainbow"});
      for (std::size_t i = 0; i < kNumColours; ++i) out.push_back(static_cast<Colour>(i));
      if (s == "reverse_rainbow") std::reverse(out.begin(), out.end());
      return out;
    }
    if (!v.is_list()) {
      v.error("expected a list of colours (" + std::string(kColourNames[0]) +
              ", ...) or rainbow / reverse_rainbow");
      return out;
    }
    for (const Value& c : v.list()) out.push_back(colour(c));
    if (out.empty()) v.error("an empty list of colours: name at least one");
    return out;
  }

  Size size(const Value& v) {
    return v.choice({"large", "small"}) == "small" ? Size::kSmall : Size::kLarge;
  }

  std::string region(const Value& v) {
    std::string name = v.string();
    if (v.is_missing() || !v.is_scalar()) return name;
    if (task_.find_region(name)) return name;
    std::vector<std::string> names;
    for (const auto& r : task_.regions) names.push_back(r.name);
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    std::string msg = "unknown region '" + name + "'";
    const std::string near = config::nearest(name, names);
    if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    msg += "; known regions: " + (list.empty() ? std::string("none") : list) +
           " (define more under regions: in board.yaml or in this task)";
    v.error(msg);
    return name;
  }

  // colour, size, region keys of a step's mapping.
  BlockSelector selector(Map& m, const char* region_key = "region", bool with_colour = true) {
    BlockSelector s;
    if (with_colour) {
      if (auto c = m.optional("colour")) s.colour = colour(*c);
    }
    if (auto z = m.optional("size")) s.size = size(*z);
    if (auto r = m.optional(region_key)) s.region = region(*r);
    return s;
  }

  // IK for a tool point in the world; a diagnostic at `v` when no joint solution reaches it.
  FixedTarget solve(const Value& v, const Vec3& tool_world_m,
                    std::optional<double> exact_psi_rad = {}) {
    FixedTarget t;
    t.tool_world_m = tool_world_m;
    const kinematics::RobotModel* robot = context_.robot;
    if (!robot) return t;
    if (!tool_world_m.allFinite()) return t;  // a bad number was reported already
    const Vec3 p_base = robot->T_world_base.inverse() * tool_world_m;
    if (exact_psi_rad) {
      const kinematics::IkTarget target{p_base, *exact_psi_rad, 0.0};
      const auto all = kinematics::solve_ik(*robot, target);
      auto chosen = kinematics::choose_solution(*robot, target, all, robot->home_rad);
      if (!chosen) {
        v.error("the arm cannot reach the tool pose at " + mm(tool_world_m) + ": " +
                clause(chosen.error().message) +
                "; move the target closer to the arm or change its pitch");
        return t;
      }
      t.q_rad = chosen->q_rad;
      t.psi_rad = *exact_psi_rad;
    } else {
      auto solved =
          kinematics::solve_reachable(*robot, p_base, kVertical_rad, 0.0, robot->home_rad);
      if (!solved) {
        v.error(
            "the arm cannot reach " + mm(tool_world_m) +
            " with any approach: " + clause(solved.error().message) +
            "; move the target closer to the arm (its reach is about 0.4 m from the waist axis)");
        return t;
      }
      t.q_rad = solved->solution.q_rad;
      t.psi_rad = solved->psi_rad;
    }
    t.solved = true;
    t.clearance_m = clearance(*robot, t.q_rad);
    return t;
  }

  static double clearance(const kinematics::RobotModel& robot, const JointArray& q) {
    const auto f = kinematics::fk_pox_frames(robot, q);
    double lowest = (robot.T_world_base * f.T_base_tool).translation().z();
    for (std::size_t i = 1; i < kinematics::kNumJoints; ++i) {
      lowest = std::min(lowest, (robot.T_world_base * f.T_base_joint[i]).translation().z());
    }
    return std::min(lowest, (robot.T_world_base * f.T_base_wrist).translation().z());
  }

  // at / tag / on / region: exactly one. `block_size` and `level` (0 = on the board) give the
  // height of a fixed target's block centre.
  PlaceTarget place_target(Map& m, const Value& where_to, Size block_size, int level) {
    auto at = m.optional("at");
    auto tag = m.optional("tag");
    auto on = m.optional("on");
    auto in = m.optional("region");
    const int given = (at ? 1 : 0) + (tag ? 1 : 0) + (on ? 1 : 0) + (in ? 1 : 0);
    if (given != 1) {
      where_to.error(std::string(given ? "more than one target" : "no target") +
                     ": give exactly one of at: [x, y] or [x, y, z], tag: ID or [IDs], "
                     "on: {colour: ..., size: ...}, region: NAME");
    }
    const double side = block_side_m(block_size);
    const double lift = level * side;
    if (at) {
      PlaceAtPoint p;
      const auto xyz = at->numbers(Quantity::kLength);
      if (xyz.size() == 2 || xyz.size() == 3) {
        p.z_given = xyz.size() == 3;
        p.centre_m = Vec3(xyz[0], xyz[1], p.z_given ? xyz[2] : side / 2);
        if (p.centre_m.allFinite()) p.target = solve(*at, p.centre_m + Vec3(0, 0, lift));
      } else if (at->is_list()) {
        at->error("expected [x, y] or [x, y, z] (the block's centre; z defaults to half its side)");
      }
      return p;
    }
    if (tag) {
      PlaceOnTag p;
      const std::vector<Value> ids = tag->is_list() ? tag->list() : std::vector<Value>{*tag};
      if (tag->is_list() && ids.empty()) tag->error("an empty list of tags: name at least one");
      for (const Value& id : ids) {
        if (const auto* t = detail::find_tag(context_.tags, id)) {
          p.tag_ids.push_back(t->id);
          p.targets.push_back(solve(id, t->centre_m + Vec3(0, 0, side / 2 + lift)));
        }
      }
      return p;
    }
    if (on) {
      PlaceOnBlock p;
      Map b = on->map();
      p.block = selector(b);
      b.finish();
      return p;
    }
    PlaceInRegion p;
    if (in) p.region = region(*in);
    return p;
  }

  // ---- steps ----------------------------------------------------------------------------------

  PickStep read_pick(const Value& v) {
    PickStep p;
    if (v.is_scalar() && v.string() == "any") return p;
    Map m = v.map();
    p.block = selector(m);
    if (auto o = m.optional("order")) {
      if (o->is_scalar() && (o->string() == "nearest" || o->string() == "farthest")) {
        p.order.by = o->string() == "nearest" ? PickOrder::By::kNearest : PickOrder::By::kFarthest;
      } else if (o->is_scalar() && o->string() != "rainbow" && o->string() != "reverse_rainbow") {
        (void)o->choice({"nearest", "farthest", "rainbow", "reverse_rainbow"});
      } else {
        p.order.by = PickOrder::By::kColours;
        p.order.colours = colours(*o);
      }
    }
    m.finish();
    return p;
  }

  PlaceStep read_place(const Value& v) {
    PlaceStep p;
    Map m = v.map();
    if (auto y = m.optional("yaw")) p.yaw_rad = y->number_in(Quantity::kAngle, -2 * kPi, 2 * kPi);
    auto z = m.optional("size");  // the block in hand, for a fixed target's height
    const Size s = z ? size(*z) : Size::kLarge;
    p.target = place_target(m, v, s, 0);
    m.finish();
    return p;
  }

  StackStep read_stack(const Value& v) {
    StackStep st;
    Map m = v.map();
    if (auto c = m.optional("colours")) st.colours = colours(*c);
    st.from = selector(m, "from", false);
    if (auto h = m.optional("height")) {
      if (h->is_scalar() && h->string() == "max") {
        st.height = StackStep::kAsHighAsPossible;
      } else {
        st.height = static_cast<int>(h->integer_in(1, 30));
      }
    } else if (!st.colours.empty()) {
      st.height = static_cast<int>(st.colours.size());
    } else if (v.is_map()) {
      v.error("missing 'height' (a number of blocks, or max) or 'colours' (bottom first)");
    }
    if (!st.colours.empty() && st.height > 0 && st.height != static_cast<int>(st.colours.size())) {
      v.error("height " + std::to_string(st.height) + " but " + std::to_string(st.colours.size()) +
              " colours: give one colour per block, or leave height out");
    }
    const Size s = st.from.size.value_or(Size::kLarge);
    st.where = place_target(m, v, s, std::max(st.height, 1) - 1);
    m.finish();
    return st;
  }

  SortStep read_sort(const Value& v) {
    SortStep st;
    Map m = v.map();
    st.by = m.required("by").choice({"size", "colour"}) == "colour" ? SortStep::By::kColour
                                                                    : SortStep::By::kSize;
    if (auto f = m.optional("from")) st.from_region = region(*f);
    int bins = 0;
    if (st.by == SortStep::By::kSize) {
      for (std::size_t i = 0; i < kNumSizes; ++i) {
        if (auto r = m.optional(size_name(static_cast<Size>(i)))) {
          st.region_by_size[i] = region(*r);
          ++bins;
        }
      }
    } else {
      for (std::size_t i = 0; i < kNumColours; ++i) {
        if (auto r = m.optional(kColourNames[i])) {
          st.region_by_colour[i] = region(*r);
          ++bins;
        }
      }
    }
    if (v.is_map() && bins == 0) {
      v.error(st.by == SortStep::By::kSize
                  ? "no target regions: give large: REGION and/or small: REGION"
                  : "no target regions: give COLOUR: REGION for the colours to sort");
    }
    m.finish();
    return st;
  }

  LineUpStep read_line_up(const Value& v) {
    LineUpStep l;
    Map m = v.map();
    l.order = colours(m.required("colours"));
    l.from = selector(m, "region", false);
    const auto from = m.required("from");
    const auto to = m.required("to");
    const auto a = from.numbers(Quantity::kLength, 2);
    const auto b = to.numbers(Quantity::kLength, 2);
    l.start_m = Vec2(a[0], a[1]);
    l.end_m = Vec2(b[0], b[1]);
    const double length = (l.end_m - l.start_m).norm();
    const std::size_t n = l.order.size();
    const double side = block_side_m(l.from.size.value_or(Size::kLarge));
    auto spacing = m.optional("spacing");
    l.spacing_m = spacing ? spacing->number_in(Quantity::kLength, side, 1.0)
                          : (n > 1 ? length / static_cast<double>(n - 1) : 0.0);
    m.finish();
    if (from.is_missing() || to.is_missing()) return l;  // reported
    if (n > 1 && l.spacing_m * static_cast<double>(n - 1) > length + 1e-9 &&
        std::isfinite(length)) {
      (spacing ? *spacing : v)
          .error(std::to_string(n) + " blocks at " +
                 std::to_string(std::lround(l.spacing_m * 1e3)) + " mm need " +
                 std::to_string(std::lround(l.spacing_m * (n - 1) * 1e3)) + " mm, the segment is " +
                 std::to_string(std::lround(length * 1e3)) +
                 " mm: lengthen it or lower the spacing");
      return l;
    }
    if (n > 1 && l.spacing_m < side && !spacing) {
      v.error("the segment is too short for " + std::to_string(n) +
              " blocks side by side: lengthen it");
      return l;
    }
    const Vec2 dir = length > 1e-9 ? Vec2((l.end_m - l.start_m) / length) : Vec2(1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 xy = l.start_m + dir * (l.spacing_m * static_cast<double>(i));
      l.slots.push_back(solve(from, Vec3(xy.x(), xy.y(), side / 2)));
      if (!l.slots.back().solved && context_.robot) break;  // one message for the line
    }
    return l;
  }

  UnstackStep read_unstack(const Value& v) {
    UnstackStep u;
    if (v.is_null()) return u;
    Map m = v.map();
    if (auto r = m.optional("region")) u.region = region(*r);
    if (auto t = m.optional("to")) u.to_region = region(*t);
    m.finish();
    return u;
  }

  // Five joint angles, each checked against the arm's limits (when the context has the arm).
  kinematics::JointArray read_joints(const Value& joints) const {
    kinematics::JointArray q_rad{};
    const auto q = joints.numbers(Quantity::kAngle, kinematics::kNumJoints);
    const auto items = joints.is_list() ? joints.list() : std::vector<Value>{};
    for (std::size_t i = 0; i < kinematics::kNumJoints && i < q.size(); ++i) q_rad[i] = q[i];
    if (context_.robot && items.size() == kinematics::kNumJoints) {
      for (std::size_t i = 0; i < kinematics::kNumJoints; ++i) {
        const auto& spec = context_.robot->joints[i];
        if (q_rad[i] < spec.limits.min_rad || q_rad[i] > spec.limits.max_rad) {
          std::ostringstream s;
          s.precision(1);
          s << std::fixed << spec.name << " " << rad_to_deg(q_rad[i])
            << " deg is outside its limits [" << rad_to_deg(spec.limits.min_rad) << ", "
            << rad_to_deg(spec.limits.max_rad) << "] deg";
          items[i].error(s.str());
        }
      }
    }
    return q_rad;
  }

  MoveStep read_move(const Value& v) {
    MoveStep mv;
    if (v.is_scalar()) {
      mv.pose = v.choice({"home", "sleep"});
      if (context_.robot)
        mv.joints_rad = mv.pose == "sleep" ? context_.robot->sleep_rad : context_.robot->home_rad;
      return mv;
    }
    Map m = v.map();
    auto pose = m.optional("pose");
    auto joints = m.optional("joints");
    auto tool = m.optional("tool");
    const int given = (pose ? 1 : 0) + (joints ? 1 : 0) + (tool ? 1 : 0);
    if (v.is_map() && given != 1) {
      v.error(std::string(given ? "more than one target" : "no target") +
              ": give exactly one of pose: home|sleep, joints: [5 angles], "
              "tool: {position: [x, y, z], pitch: ANGLE}");
    }
    if (pose) {
      mv.pose = pose->choice({"home", "sleep"});
      if (context_.robot)
        mv.joints_rad = mv.pose == "sleep" ? context_.robot->sleep_rad : context_.robot->home_rad;
    } else if (joints) {
      mv.kind = MoveStep::Kind::kJoints;
      mv.joints_rad = read_joints(*joints);
    } else if (tool) {
      mv.kind = MoveStep::Kind::kToolPose;
      Map t = tool->map();
      const auto position = t.required("position");
      const Vec3 p = position.vec3(Quantity::kLength);
      const double pitch = t.number_or("pitch", Quantity::kAngle, kVertical_rad);
      t.finish();
      if (tool->is_map() && !position.is_missing()) {
        mv.tool = solve(*tool, p, pitch);
        mv.joints_rad = mv.tool.q_rad;
      }
    }
    m.finish();
    return mv;
  }

  GripperStep read_gripper(const Value& v) {
    GripperStep g;
    if (v.is_scalar()) {
      g.open = v.choice({"open", "close"}) == "open";
      return g;
    }
    Map m = v.map();
    g.open = m.required("action").choice({"open", "close"}) == "open";
    if (auto w = m.optional("width")) g.width_m = w->number_in(Quantity::kLength, 0.0, 0.1);
    if (auto e = m.optional("effort")) g.effort = e->number_in(Quantity::kDimensionless, 0.0, 1.0);
    m.finish();
    return g;
  }

  WaitStep read_wait(const Value& v) {
    WaitStep w;
    if (v.is_map()) {
      Map m = v.map();
      w.duration_s = m.required("duration").number_in(Quantity::kTime, 0.0, 600.0);
      m.finish();
    } else {
      w.duration_s = v.number_in(Quantity::kTime, 0.0, 600.0);
    }
    return w;
  }

  RepeatStep read_repeat(const Value& v) {
    RepeatStep r;
    Map m = v.map();
    r.times = static_cast<int>(m.required("times").integer_in(1, kMaxRepeatTimes));
    const std::size_t before = planned_;
    const Value steps = m.required("steps");
    r.steps = read_steps(steps);
    m.finish();
    if (steps.is_list() && steps.list().empty())
      steps.error("no steps to repeat: give at least one");
    // The body already counted once; the other passes add as many again (saturating).
    const std::size_t body = planned_ - before;
    const std::size_t extra = r.times > 1 ? body * static_cast<std::size_t>(r.times - 1) : 0;
    planned_ = std::min(planned_ + extra, kMaxPlannedSteps + 1);
    return r;
  }

  ReplayStep read_replay(const Value& v) {
    ReplayStep r;
    Map m = v.map();
    const Value file = m.required("file");
    r.file = file.string();
    if (auto s = m.optional("speed")) r.speed = s->number_in(Quantity::kDimensionless, 0.01, 1.0);
    m.finish();
    if (file.is_scalar() && !r.file.empty()) {
      if (r.file.is_relative()) r.file = context_.task_dir / r.file;
      std::error_code ec;
      if (!std::filesystem::is_regular_file(r.file, ec)) {
        file.error("no recorded waypoints at " + r.file.string() +
                   " (a relative path is read from the task file's folder)");
      } else {
        r.waypoints = read_waypoints(r.file);
      }
    }
    return r;
  }

  // A waypoints file (`armlabctl teach save` writes them): `waypoints:`, a list of
  // {joints: [5 angles], gripper: open|close (after reaching it)}. Its problems are its own
  // file:line:column.
  std::vector<RecordedWaypoint> read_waypoints(const std::filesystem::path& path) {
    std::vector<RecordedWaypoint> out;
    const std::optional<std::string> text = read_bounded(path, "waypoints file", diagnostics_);
    if (!text || !detail::guard_task_text(*text, path.string(), diagnostics_)) return out;
    auto doc = config::Document::parse(*text, path.string(), diagnostics_);
    if (!doc.parsed()) return out;
    Map root = doc.root();
    if (root.value().is_missing()) return out;
    const Value list = root.required("waypoints");
    root.finish();
    if (!list.is_list()) {
      if (!list.is_missing()) list.error("waypoints: needs a list of {joints: [5 angles]}");
      return out;
    }
    const std::vector<Value> items = list.list();
    if (items.empty()) list.error("no waypoints: record some (armlabctl teach record)");
    if (items.size() > kMaxRecordedWaypoints) {
      list.error(std::to_string(items.size()) + " waypoints; a recording may have at most " +
                 std::to_string(kMaxRecordedWaypoints));
      return out;
    }
    for (const Value& item : items) {
      Map w = item.map();
      RecordedWaypoint p;
      const Value joints = w.required("joints");
      if (!joints.is_missing()) p.joints_rad = read_joints(joints);
      if (const auto g = w.optional("gripper"))
        p.close_gripper = g->choice({"open", "close"}) == "close";
      w.finish();
      out.push_back(p);
    }
    return out;
  }

  const TaskContext& context_;
  config::Diagnostics& diagnostics_;
  TaskFile task_;
  std::size_t planned_ = 0;
};

}  // namespace

TaskFile parse_task(const std::string& text, const std::string& name, const TaskContext& context,
                    config::Diagnostics& diagnostics) {
  TaskFile empty;
  empty.file = name;
  if (!detail::guard_task_text(text, name, diagnostics)) return empty;
  auto doc = config::Document::parse(text, name, diagnostics);
  if (!doc.parsed()) return empty;
  Map root = doc.root();
  if (root.value().is_missing()) return empty;  // not a mapping: reported by root()
  Reader reader(context, diagnostics);
  TaskFile task = reader.read(root, name);
  root.finish();
  return task;
}

std::string format_waypoints(const std::vector<RecordedWaypoint>& waypoints,
                             const std::array<std::string, kinematics::kNumJoints>& joint_names) {
  std::ostringstream out;
  out << "# Recorded waypoints (armlabctl teach); joints:";
  for (const std::string& name : joint_names) out << " " << name;
  out << "\nwaypoints:\n";
  out.setf(std::ios::fixed);
  out.precision(3);
  for (const RecordedWaypoint& w : waypoints) {
    out << "  - {joints: [";
    for (std::size_t j = 0; j < w.joints_rad.size(); ++j)
      out << (j ? ", " : "") << rad_to_deg(w.joints_rad[j]) << " deg";
    out << "]";
    if (w.close_gripper) out << ", gripper: " << (*w.close_gripper ? "close" : "open");
    out << "}\n";
  }
  return out.str();
}

TaskFile load_task_file(const std::filesystem::path& path, const TaskContext& context,
                        config::Diagnostics& diagnostics) {
  TaskFile empty;
  empty.file = path.string();
  const std::optional<std::string> text = read_bounded(path, "task file", diagnostics);
  if (!text) return empty;
  TaskContext local = context;
  if (local.task_dir.empty()) local.task_dir = path.parent_path();
  return parse_task(*text, path.string(), local, diagnostics);
}

}  // namespace armlab::planner
