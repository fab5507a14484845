#include "armlab/cell/task_run.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "armlab/control/telemetry_writer.hpp"
#include "armlab/kinematics/inverse.hpp"
#include "armlab/planner/colour_guess.hpp"
#include "armlab/planner/stack_task.hpp"
#include "armlab/trajectory/limits.hpp"
#include "armlab/trajectory/waypoints.hpp"

namespace armlab::cell {
namespace {

using planner::Vec2;

constexpr double kSizeTolerance_m = 0.006;  // a seen side this near a size's is that size
constexpr double kTagTaken_m = 0.030;       // a block this near a tag's centre stands on it
constexpr double kBrakeWait_s = 2.0;        // the longest a stopped arm takes to come to rest

std::string where(const planner::TaskFile& task, const planner::Step& step) {
  return task.file + ":" + std::to_string(step.where.line) + ":" +
         std::to_string(step.where.column) + ": " + std::string(planner::step_name(step.action));
}

struct Seen {
  std::size_t index = 0;  // the tracker's
  planner::BlockPose pose;
  std::optional<planner::Colour> colour;
};

class TaskRun {
 public:
  TaskRun(Cell& cell, CellVision& vision, planner::CommandIds& ids, const planner::TaskFile& task,
          const TaskRunRequest& request, const CellDriver& driver)
      : cell_(cell),
        vision_(vision),
        ids_(ids),
        task_(task),
        request_(request),
        driver_(driver),
        base_(cell.robot().T_world_base.translation().head<2>()) {
    const auto& classes = vision.perception().blocks().options().colours;
    for (const auto& c : classes) {
      std::optional<planner::Colour> colour;
      for (std::size_t k = 0; k < planner::kNumColours; ++k) {
        const auto named = static_cast<planner::Colour>(k);
        if (planner::colour_name(named) == c.name) colour = named;
      }
      colours_.push_back(colour);
      if (colour)
        centres_[static_cast<std::size_t>(*colour)] =
            vision::ColourClassifier::feature(c.relative_to_board);
    }
  }

  TaskRunResult run() {
    if (!survey()) return std::move(result_);
    for (const planner::PlannedStep& planned : planner::expand(task_)) {
      const planner::Step& step = *planned.step;
      step_ = where(task_, step);
      driver_.say("step " + planned.index + ": " + planner::describe(planned));
      refresh();
      relabelled_.clear();  // a colour taken for another holds within the step that chose it
      std::string failed = std::visit([&](const auto& s) { return run_step(s); }, step.action);
      if (!failed.empty()) {
        result_.status = step_ + ": " + failed;
        return std::move(result_);
      }
      ++result_.steps_done;
    }
    result_.ok = true;
    result_.status =
        "done: " + std::to_string(result_.steps_done) + " steps, " +
        std::to_string(result_.blocks_moved) + " blocks moved" +
        (result_.skipped.empty() ? std::string()
                                 : ", " + std::to_string(result_.skipped.size()) + " skipped");
    return std::move(result_);
  }

 private:
  // ---- seeing ---------------------------------------------------------------------------------
  bool survey() {
    result_.status = cell::survey(cell_, vision_, ids_, driver_, request_.looks, "step");
    if (!result_.status.empty()) return false;
    refresh();
    driver_.say("the camera sees " + std::to_string(tracker_.size()) + " blocks");
    return true;
  }

  void refresh() {
    tracker_.update(vision_.world().blocks());
    tracker_.follow_new(vision_.world().blocks(), request_.sightings_to_plan);
  }

  std::optional<planner::Colour> colour_of(std::size_t index) const {
    if (const auto r = relabelled_.find(index); r != relabelled_.end()) return r->second;
    const int c = tracker_.colour(index);
    if (c < 0 || static_cast<std::size_t>(c) >= colours_.size()) return std::nullopt;
    return colours_[static_cast<std::size_t>(c)];
  }

  // Before a step that wants one block of each of `wanted` from `from`: which blocks to take
  // for the wanted colours none reads as (planner/colour_guess.hpp), said and kept for the step.
  void relabel(const planner::BlockSelector& from, const std::vector<planner::Colour>& wanted,
               const std::set<std::size_t>& excluded) {
    relabelled_.clear();
    planner::BlockSelector any = from;
    any.colour.reset();
    std::vector<planner::ColourReading> readings;
    for (const Seen& s : select(any, excluded)) {
      planner::ColourReading r{s.index, s.colour, std::nullopt};
      const vision::LinearColour relative = tracker_.colour_relative(s.index);
      if (relative[0] + relative[1] + relative[2] > 0.0)
        r.feature = vision::ColourClassifier::feature(relative);
      readings.push_back(r);
    }
    const auto guessed = planner::guess_missing_colours(readings, wanted, centres_);
    for (const auto& [index, colour] : guessed) {
      const auto read = colour_of(index);
      driver_.say("  no block reads " + std::string(planner::colour_name(colour)) +
                  ": the one read " +
                  (read ? std::string(planner::colour_name(*read)) : std::string("unknown")) +
                  " nearest it is taken for it");
    }
    relabelled_ = guessed;
  }

  static bool is_size(const planner::BlockPose& pose, planner::Size size) {
    return std::abs(pose.side_m - planner::block_side_m(size)) <= kSizeTolerance_m;
  }
  bool in_region(const std::string& name, const planner::BlockPose& pose) const {
    if (name.empty()) return true;
    const planner::Region* region = task_.find_region(name);
    return region != nullptr && planner::contains(*region, pose.centre_m.head<2>());
  }

  // The blocks the selector takes (every block seen now, less `excluded`), nearest the arm first.
  std::vector<Seen> select(const planner::BlockSelector& selector,
                           const std::set<std::size_t>& excluded = {}) const {
    std::vector<Seen> out;
    for (std::size_t i = 0; i < tracker_.size(); ++i) {
      const auto pose = tracker_.locate(i);
      if (!pose || excluded.count(i) > 0) continue;
      const Seen s{i, *pose, colour_of(i)};
      if (selector.colour && s.colour != selector.colour) continue;
      if (selector.size && !is_size(s.pose, *selector.size)) continue;
      if (!in_region(selector.region, s.pose)) continue;
      out.push_back(s);
    }
    std::sort(out.begin(), out.end(), [&](const Seen& a, const Seen& b) {
      return (a.pose.centre_m.head<2>() - base_).norm() <
             (b.pose.centre_m.head<2>() - base_).norm();
    });
    return out;
  }

  std::string describe(const Seen& s) const {
    return std::string(s.colour ? planner::colour_name(*s.colour) : "unknown-colour") + " " +
           (is_size(s.pose, planner::Size::kSmall) ? "small" : "large") + " block at " +
           format_mm(s.pose.centre_m);
  }

  // ---- reach ----------------------------------------------------------------------------------
  // The arm reaches a block of side `side_m` whose bottom is at `bottom` as PickPlace goes there:
  // the grasp straight down (or, with `level_too`, with the fingers level where straight down is
  // out of reach), and the hover above it at whatever approach reaches it.
  bool reaches(const Vec3& bottom, double side_m, bool level_too = false) const {
    const kinematics::RobotModel& robot = cell_.robot();
    const planner::PickPlaceConfig motion;
    const Vec3 grasp =
        bottom + Vec3(0, 0, side_m / 2 + motion.grasp_above_centre_m + motion.release_drop_m);
    kinematics::IkTarget target;
    target.position_m = robot.T_world_base.inverse() * grasp;
    target.psi_rad = kPi / 2;
    if (kinematics::solve_ik(robot, target).valid_count() == 0) {
      target.psi_rad = 0.0;
      if (!level_too || kinematics::solve_ik(robot, target).valid_count() == 0) return false;
    }
    const Vec3 above = target.position_m + motion.hover_m * robot.T_world_base.linear().col(2);
    return kinematics::solve_reachable(robot, above, target.psi_rad, 0.0, robot.home_rad).ok();
  }

  // How many blocks of side `side_m` a stack at `base` holds before the arm cannot put one more
  // on it straight down (with `level_too`: or level).
  int stack_limit(const Vec3& base, double side_m, bool level_too) const {
    int n = 0;
    while (n < 100 && reaches(base + Vec3(0, 0, n * side_m), side_m, level_too)) ++n;
    return n;
  }

  std::optional<Vec2> free_spot(const std::string& region_name, const Seen& block) const {
    planner::Region anywhere{"board", request_.spots.board, false, {}};
    const planner::Region* region =
        region_name.empty() ? &anywhere : task_.find_region(region_name);
    if (region == nullptr) return std::nullopt;  // (the check refused an unknown region)
    std::vector<planner::BlockPose> occupied = tracker_.others(block.index);
    if (!planner::rests_on_board(block.pose)) {
      // What it stands on stays: the camera has never seen the blocks under a stack's top.
      planner::BlockPose below = block.pose;
      below.centre_m.z() -= block.pose.side_m;
      occupied.push_back(below);
    }
    return planner::find_free_spot(
        *region, block.pose.side_m, occupied, block.pose.centre_m.head<2>(), base_, request_.spots,
        [&](const Vec2& p) { return reaches(Vec3(p.x(), p.y(), 0.0), block.pose.side_m); });
  }

  // ---- moving ---------------------------------------------------------------------------------
  // The request's blocks (bottom first) stacked on its base (a spot, for one block): "" when they
  // were, else the task's failure. A failure that ends the task (a fault, out of time, a stop) is
  // also put in `fatal`.
  std::string stack_up(planner::StackRequest request, const std::string& what, std::string& fatal) {
    driver_.say(what);
    planner::StackTask task(cell_.robot(), ids_, tracker_, std::move(request), {}, &sag_);
    std::string stopped = drive_task(cell_, vision_, tracker_, task, ids_, driver_);
    result_.blocks_moved += task.placed();
    result_.retries.insert(result_.retries.end(), task.retries().begin(), task.retries().end());
    result_.landing_misses_m.insert(result_.landing_misses_m.end(), task.landing_misses_m().begin(),
                                    task.landing_misses_m().end());
    if (!stopped.empty()) {
      fatal = stopped;
      return stopped;
    }
    if (task.succeeded()) return {};
    // A failed motion stopped the arm: the next one starts once the brake is over, not during it.
    const TimePoint until = cell_.now() + from_seconds(kBrakeWait_s);
    while (cell_.controller().state().safety == control::SafetyState::kMoving &&
           cell_.now() < until)
      driver_.advance();
    const control::ControllerState state = cell_.controller().state();
    if (control::needs_reset(state.safety)) {
      fatal =
          "the controller stopped the arm (" +
          control::TelemetryWriter::describe(state.last_transition, cell_.robot().joint_names()) +
          "): " + task.status();
    }
    return task.status();
  }

  // One block to `spot`: true when it got there. A block left where it was is skipped (reported)
  // and the task goes on; `fatal` as for stack_up.
  bool put(const Seen& block, const Vec2& spot, double yaw_rad, const std::string& what,
           std::string& fatal, std::optional<double> neighbours_along = std::nullopt) {
    planner::StackRequest r;
    r.blocks = {block.index};
    r.base_m = Vec3(spot.x(), spot.y(), 0.0);
    r.yaw_rad = yaw_rad;
    r.neighbours_along_rad = neighbours_along;
    const std::string failed = stack_up(std::move(r), what, fatal);
    if (!failed.empty() && fatal.empty()) skip(what + ": " + failed);
    return failed.empty();
  }

  void skip(const std::string& why) {
    result_.skipped.push_back(step_ + ": " + why);
    driver_.say("  skipped: " + why);
  }

  // ---- the steps ------------------------------------------------------------------------------
  std::string run_step(const planner::MoveStep& m) {
    return move_joints(cell_, ids_.take(), driver_, m.joints_rad,
                       m.kind == planner::MoveStep::Kind::kNamedPose ? "to the " + m.pose + " pose"
                                                                     : "to the step's joints");
  }

  std::string run_step(const planner::WaitStep& w) {
    const TimePoint until = cell_.now() + from_seconds(w.duration_s);
    while (cell_.now() < until) {
      if (!driver_.keep_going()) return "interrupted";
      if (vision_.poll(cell_)) tracker_.update(vision_.world().blocks());
      driver_.advance();
    }
    return {};
  }

  std::string run_step(const planner::GripperStep& g) {
    control::ControlCommand c;
    c.kind = g.open ? control::ControlCommand::Kind::kGripperOpen
                    : control::ControlCommand::Kind::kGripperClose;
    c.id = ids_.take();
    c.issued_at = cell_.now();
    c.gripper_effort = g.effort.value_or(1.0);
    if (!cell_.controller().submit(c)) return "the controller's command queue is full";
    return run_step(planner::WaitStep{1.0});  // the fingers' travel
  }

  std::string run_step(const planner::UnstackStep& u) {
    std::set<std::size_t> tried = stacked_;
    bool moved = false;
    for (;;) {
      // The highest block sitting on another in the region goes first: it frees what is under it.
      std::vector<Seen> up;
      for (const Seen& s : select({std::nullopt, std::nullopt, u.region}, tried)) {
        if (!planner::rests_on_board(s.pose)) up.push_back(s);
      }
      if (up.empty()) {
        if (!moved) return {};
        // The blocks uncovered were under the stacks the camera saw, and the arm, where it let go
        // of the last, hides some of the board: a look from there and from the look pose, so the
        // next step plans with them (a line that does not know its red leaves the slot to orange).
        // What it finds still on another block (the one under a stack's top, seen only now) is
        // unstacked in turn, until a look finds none.
        if (std::string failed = cell::survey(cell_, vision_, ids_, driver_, request_.looks,
                                              "step after the unstacking");
            !failed.empty())
          return failed;
        refresh();
        moved = false;
        continue;
      }
      const Seen top = *std::max_element(up.begin(), up.end(), [](const Seen& a, const Seen& b) {
        return a.pose.centre_m.z() < b.pose.centre_m.z();
      });
      tried.insert(top.index);
      const auto spot = free_spot(u.to_region, top);
      if (!spot) {
        skip(describe(top) + ": no free spot the arm reaches" +
             (u.to_region.empty() ? std::string() : " in " + u.to_region));
        continue;
      }
      std::string fatal;
      put(top, *spot, 0.0, "unstack the " + describe(top), fatal);
      if (!fatal.empty()) return fatal;
      moved = true;
      refresh();
    }
  }

  std::string run_step(const planner::SortStep& s) {
    std::set<std::size_t> tried;
    for (;;) {
      std::optional<Seen> next;
      std::string to;
      for (const Seen& b : select({std::nullopt, std::nullopt, s.from_region}, tried)) {
        std::string target;
        if (s.by == planner::SortStep::By::kSize) {
          const planner::Size size = is_size(b.pose, planner::Size::kSmall) ? planner::Size::kSmall
                                                                            : planner::Size::kLarge;
          target = s.region_by_size[static_cast<std::size_t>(size)];
        } else if (b.colour) {
          target = s.region_by_colour[static_cast<std::size_t>(*b.colour)];
        }
        if (target.empty() || (in_region(target, b.pose) && planner::rests_on_board(b.pose)))
          continue;
        next = b;
        to = target;
        break;
      }
      if (!next) return {};
      tried.insert(next->index);
      const auto spot = free_spot(to, *next);
      if (!spot) {
        skip(describe(*next) + ": no free spot the arm reaches in " + to);
        continue;
      }
      std::string fatal;
      put(*next, *spot, 0.0, "the " + describe(*next) + " to " + to, fatal);
      if (!fatal.empty()) return fatal;
      refresh();
    }
  }

  std::string run_step(const planner::LineUpStep& l) {
    const Vec2 along = l.end_m - l.start_m;
    const Vec2 dir = along.norm() > 0 ? Vec2(along.normalized()) : Vec2(1.0, 0.0);
    const double yaw = std::atan2(dir.y(), dir.x());
    std::set<std::size_t> lined;
    std::size_t slot = 0;
    relabel(l.from, l.order, lined);
    for (const planner::Colour colour : l.order) {
      planner::BlockSelector selector = l.from;
      selector.colour = colour;
      for (;;) {
        const std::vector<Seen> found = select(selector, lined);
        if (found.empty()) break;
        const Seen& b = found.front();
        lined.insert(b.index);
        const Vec2 at = l.start_m + dir * (static_cast<double>(slot) * l.spacing_m);
        if (!planner::rests_on_board(b.pose)) {
          skip(describe(b) + ": it sits on another block (unstack first)");
          continue;
        }
        std::string fatal;
        if (put(b, at, yaw, "the " + describe(b) + " to slot " + std::to_string(slot + 1), fatal,
                yaw))
          ++slot;
        if (!fatal.empty()) return fatal;
        refresh();
      }
    }
    return {};
  }

  // The base a stack goes on: the point, or the first listed tag with no block on it.
  std::optional<Vec3> stack_base(const planner::PlaceTarget& where_to) const {
    if (const auto* p = std::get_if<planner::PlaceAtPoint>(&where_to))
      return Vec3(p->centre_m.x(), p->centre_m.y(), 0.0);
    if (const auto* t = std::get_if<planner::PlaceOnTag>(&where_to)) {
      for (const int id : t->tag_ids) {
        if (id < 1 || static_cast<std::size_t>(id) > request_.tags_m.size()) continue;
        const Vec3 tag = request_.tags_m[static_cast<std::size_t>(id - 1)];
        bool taken = false;
        for (std::size_t i = 0; i < tracker_.size(); ++i) {
          const auto pose = tracker_.locate(i);
          if (pose && (pose->centre_m - tag).head<2>().norm() < kTagTaken_m) taken = true;
        }
        if (!taken) return Vec3(tag.x(), tag.y(), 0.0);
      }
    }
    return std::nullopt;
  }

  std::string run_step(const planner::StackStep& s) {
    const auto base = stack_base(s.where);
    if (!base) return "no free place for the stack (every tag listed has a block on it)";
    planner::StackRequest r;
    r.base_m = *base;
    // Blocks already in a stack an earlier step built stay there.
    std::set<std::size_t> excluded = stacked_;
    const auto near_base = [&](const Seen& b) {
      return (b.pose.centre_m - *base).head<2>().norm() < kTagTaken_m;
    };
    if (!s.colours.empty()) {
      relabel(s.from, s.colours, excluded);
      for (const planner::Colour colour : s.colours) {
        planner::BlockSelector selector = s.from;
        selector.colour = colour;
        const std::vector<Seen> found = select(selector, excluded);
        if (found.empty()) {
          driver_.say("  no " + std::string(planner::colour_name(colour)) + " block: skipped");
          continue;
        }
        r.blocks.push_back(found.front().index);
        excluded.insert(found.front().index);
      }
    } else {
      std::vector<Seen> found = select(s.from, excluded);
      found.erase(std::remove_if(found.begin(), found.end(), near_base), found.end());
      // Large first (they make the bottom), nearest the stack first among equals.
      std::stable_sort(found.begin(), found.end(), [&](const Seen& a, const Seen& b) {
        if (std::abs(a.pose.side_m - b.pose.side_m) > kSizeTolerance_m)
          return a.pose.side_m > b.pose.side_m;
        return (a.pose.centre_m - *base).head<2>().norm() <
               (b.pose.centre_m - *base).head<2>().norm();
      });
      std::size_t want = found.size();
      if (s.height == planner::StackStep::kAsHighAsPossible) {
        const double side = found.empty() ? planner::block_side_m(planner::Size::kLarge)
                                          : found.front().pose.side_m;
        result_.stack_limit = stack_limit(*base, side, false);
        result_.level_stack_limit = stack_limit(*base, side, true);
        driver_.say("  the arm reaches " + std::to_string(result_.stack_limit) +
                    " blocks high at " + format_mm(*base) + " straight down (its limit there: " +
                    std::to_string(result_.level_stack_limit) +
                    " with the fingers level, which the planner does not do yet)");
        want = std::min(want, static_cast<std::size_t>(result_.stack_limit));
      } else if (static_cast<std::size_t>(s.height) > found.size()) {
        // Blocks left over (4 blocks make one stack of 3): said and skipped, not a failure.
        const std::string why = "a stack of " + std::to_string(s.height) + " needs that many " +
                                "blocks and " + std::to_string(found.size()) + " are left";
        result_.skipped.push_back(step_ + ": " + why);
        driver_.say("  skipped: " + why);
        return {};
      } else {
        want = static_cast<std::size_t>(s.height);
      }
      for (std::size_t k = 0; k < want; ++k) r.blocks.push_back(found[k].index);
      r.any_order = true;
    }
    if (r.blocks.empty()) return "no block to stack";
    std::string fatal;
    const std::string failed = stack_up(
        r, "a stack of " + std::to_string(r.blocks.size()) + " at " + format_mm(*base), fatal);
    stacked_.insert(r.blocks.begin(), r.blocks.end());
    if (!fatal.empty()) return fatal;
    if (!failed.empty()) return "the stack was not built: " + failed;
    return {};
  }

  std::string run_step(const planner::PickStep&) {
    return "a pick on its own is not run yet: use stack, sort, line_up or unstack";
  }
  std::string run_step(const planner::PlaceStep&) {
    return "a place on its own is not run yet: use stack, sort, line_up or unstack";
  }
  // The recorded waypoints, passed without stopping between gripper actions (at most
  // trajectory::kMaxWaypoints a leg), the arm's limits scaled by the step's speed.
  std::string run_step(const planner::ReplayStep& r) {
    if (r.waypoints.empty()) return "no waypoints in " + r.file.string();
    trajectory::JointLimitsArray limits = trajectory::limits_of(cell_.robot());
    for (auto& l : limits) {
      l.velocity_rad_s *= r.speed;
      l.acceleration_rad_s2 *= r.speed;
      l.jerk_rad_s3 *= r.speed;
    }
    std::size_t next = 0;
    while (next < r.waypoints.size()) {
      trajectory::WaypointInput leg;
      leg.limits = limits;
      const std::size_t first = next;
      while (next < r.waypoints.size() && leg.count < trajectory::kMaxWaypoints) {
        leg.waypoints_rad[static_cast<std::size_t>(leg.count++)] = r.waypoints[next].joints_rad;
        if (r.waypoints[next++].close_gripper) break;  // the fingers act there: the arm stops
      }
      const std::string what = "waypoints " + std::to_string(first + 1) + "-" +
                               std::to_string(next) + " of " + std::to_string(r.waypoints.size());
      std::string failed =
          move_along(cell_, ids_.take(), driver_, what,
                     [&](const control::ControllerState& state, trajectory::Trajectory& out) {
                       leg.start = state.commanded;
                       const auto planned = trajectory::plan_waypoints(leg, out);
                       return planned == trajectory::PlanResult::kOk
                                  ? std::string()
                                  : "cannot plan " + what + ": " + trajectory::to_string(planned);
                     });
      if (!failed.empty()) return failed;
      if (const auto close = r.waypoints[next - 1].close_gripper) {
        if (std::string g = run_step(planner::GripperStep{!*close, std::nullopt, std::nullopt});
            !g.empty())
          return g;
      }
    }
    return {};
  }
  std::string run_step(const planner::RepeatStep&) { return {}; }  // (expand() unrolled it)

  Cell& cell_;
  CellVision& vision_;
  planner::CommandIds& ids_;
  const planner::TaskFile& task_;
  const TaskRunRequest& request_;
  const CellDriver& driver_;
  Vec2 base_;
  std::vector<std::optional<planner::Colour>> colours_;  // by the classifier's colour index
  planner::ColourCentres centres_;                       // the classes' features, by colour
  std::map<std::size_t, planner::Colour> relabelled_;    // by relabel(), for the step running
  planner::BlockTracker tracker_;
  planner::ArmSag sag_;  // measured at each settle, leads the next descent (pick_place.hpp)
  std::set<std::size_t> stacked_;  // blocks in a stack a step built
  std::string step_;               // file:line:column: name of the step running
  TaskRunResult result_;
};

}  // namespace

std::string survey(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                   const CellDriver& driver, int looks, const std::string& first) {
  std::string interrupted = "interrupted: while looking, before the first " + first;
  if (!vision.look(cell, driver.keep_going, driver.advance, looks)) return interrupted;
  if (const std::string failed = move_joints(cell, ids.take(), driver, cell.robot().look_rad,
                                             "to the look pose, to see the rest");
      !failed.empty())
    return "going to the look pose failed: " + failed;
  if (!vision.look(cell, driver.keep_going, driver.advance, looks)) return interrupted;
  return {};
}

std::string drive_task(Cell& cell, CellVision& vision, planner::BlockTracker& tracker,
                       planner::Task& task, planner::CommandIds& ids, const CellDriver& driver) {
  std::string last;
  std::optional<control::ControlCommand> pending;  // a command the full queue did not take yet
  bool going = true;
  while (!task.finished() && cell.now() < driver.deadline && (going = driver.keep_going())) {
    if (vision.poll(cell)) tracker.update(vision.world().blocks());
    if (!pending) pending = task.step(cell.now(), cell.controller().state());
    if (pending && cell.controller().submit(*pending)) pending.reset();
    if (const std::string status = task.status(); status != last) {
      driver.say("  " + status);
      last = status;
    }
    driver.advance();
  }
  if (task.finished()) return {};
  if (!going) return "interrupted: " + task.status();
  const bool sent = brake_to_rest(cell, ids.take());
  driver.say(std::string("out of time") + (sent ? ": the arm brakes to rest and holds"
                                                : ": the controller took no stop command"));
  return "out of time: " + task.status();
}

TaskRunResult run_task(Cell& cell, CellVision& vision, planner::CommandIds& ids,
                       const planner::TaskFile& task, const TaskRunRequest& request,
                       const CellDriver& driver) {
  return TaskRun(cell, vision, ids, task, request, driver).run();
}

}  // namespace armlab::cell
