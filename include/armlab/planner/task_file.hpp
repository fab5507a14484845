#pragma once
// Task files (docs/tasks.md): what a person asks the arm to do, as plain values an executor runs
// step by step. Reading a file checks it completely before anything moves: the YAML and its keys,
// colours, sizes, regions and tags by name, bounded repeats, and every fixed target (a place at a
// world point or tag, a move to joints or a tool pose) against the arm's IK and joint limits.
// Every problem is a diagnostic "file:line:column: key.path: what is wrong" saying what is allowed.
//
// Hostile input is refused before it is built into nodes: over 1 MiB, binary content (NUL or
// invalid UTF-8), nesting deeper than 64, or aliases that would expand beyond a small node budget.
//
// Lengths in metres, angles in radians, world frame (the board, z up). Set-up only: allocates;
// nothing here throws on bad input.

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "armlab/core/config.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/kinematics/robot_model.hpp"

namespace armlab::planner {

using Vec2 = Eigen::Vector2d;
using kinematics::JointArray;

inline constexpr std::size_t kMaxTaskFileBytes = 1 << 20;
inline constexpr int kMaxTaskNesting = 64;
inline constexpr std::size_t kMaxTaskNodes = 20000;  // after alias expansion
inline constexpr int kMaxRepeatTimes = 100;
inline constexpr std::size_t kMaxPlannedSteps = 2000;  // after repeats are unrolled

// The six block colours in rainbow order and the two sizes, named as world/blocks.hpp names them.
enum class Colour { kRed, kOrange, kYellow, kGreen, kBlue, kViolet };
inline constexpr std::size_t kNumColours = 6;
enum class Size { kLarge, kSmall };
inline constexpr std::size_t kNumSizes = 2;
std::string_view colour_name(Colour colour);
std::string_view size_name(Size size);
double block_side_m(Size size);  // 38 mm, 25 mm

// Where something was written: for the executor's messages about a step.
struct Where {
  std::string key_path;  // "steps[2].place.at"
  int line = 0;          // 1-based
  int column = 0;
};

// ---- regions ----------------------------------------------------------------------------------
struct BoxRegion {
  double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
};
// The points p with (p - point) . normal >= 0.
struct HalfPlaneRegion {
  Vec2 point_m = Vec2::Zero();
  Vec2 normal = Vec2(0.0, 1.0);  // unit length
};
// A disc around a tag's centre (centre resolved from the board's tag table).
struct TagSurroundRegion {
  int tag_id = 0;
  double radius_m = 0.0;
  Vec2 centre_m = Vec2::Zero();
};
struct Region {
  std::string name;
  std::variant<BoxRegion, HalfPlaneRegion, TagSurroundRegion> shape;
  bool from_task = false;  // defined in the task file (else in board.yaml)
  Where where;
};
bool contains(const Region& region, const Vec2& xy_m);

// ---- what a step refers to --------------------------------------------------------------------
// Which blocks a step may take: any of them when every field is empty.
struct BlockSelector {
  std::optional<Colour> colour;
  std::optional<Size> size;
  std::string region;  // a region name; empty: anywhere on the board
};

// The order in which matching blocks are taken.
struct PickOrder {
  enum class By { kNearest, kFarthest, kColours };
  By by = By::kNearest;
  std::vector<Colour> colours;  // kColours: this colour first, then the next (nearest among equals)
};

// A target the validator solved: the tool point's pose and the IK solution that reaches it.
struct FixedTarget {
  Vec3 tool_world_m = Vec3::Zero();
  double psi_rad = 0.0;  // approach below horizontal (90 deg: straight down)
  JointArray q_rad{};
  double clearance_m = 0.0;  // height of the lowest joint axis, wrist or tool point above the board
  bool solved = false;       // false when no robot model was given to check it
};

// A stack's fixed targets are at its top block (the highest the arm must reach).
struct PlaceAtPoint {
  Vec3 centre_m = Vec3::Zero();  // the block's centre; z from the block size when not written
  bool z_given = false;
  FixedTarget target;
};
struct PlaceOnTag {
  std::vector<int> tag_ids;          // the first one without a block on it
  std::vector<FixedTarget> targets;  // one per tag, at the placed block's centre
};
struct PlaceOnBlock {
  BlockSelector block;  // on top of this block or the stack it tops
};
struct PlaceInRegion {
  std::string region;
};
using PlaceTarget = std::variant<PlaceAtPoint, PlaceOnTag, PlaceOnBlock, PlaceInRegion>;

// ---- steps (docs/tasks.md has an example of each) ---------------------------------------------
struct PickStep {
  BlockSelector block;
  PickOrder order;
};
struct PlaceStep {
  PlaceTarget target;
  std::optional<double> yaw_rad;  // the block's yaw in the world; empty: the grasp's
};
struct StackStep {
  std::vector<Colour> colours;  // bottom first; empty: any colour
  BlockSelector from;           // the blocks it may use (colour ignored when colours are given)
  PlaceTarget where;
  int height = 0;  // blocks in the stack; kAsHighAsPossible: until the arm cannot reach higher
  static constexpr int kAsHighAsPossible = -1;
};
struct SortStep {
  enum class By { kSize, kColour };
  By by = By::kSize;
  std::array<std::string, kNumSizes> region_by_size;      // by size: region per Size (empty: leave)
  std::array<std::string, kNumColours> region_by_colour;  // by colour: region per Colour
  std::string from_region;  // only blocks in here; empty: anywhere outside the targets
};
struct LineUpStep {
  std::vector<Colour> order;  // first at `start`
  BlockSelector from;
  Vec2 start_m = Vec2::Zero();
  Vec2 end_m = Vec2::Zero();
  double spacing_m = 0.0;          // centre to centre
  std::vector<FixedTarget> slots;  // one per colour, along the segment
};
struct UnstackStep {
  std::string region;     // clear the stacks in here; empty: every stack on the board
  std::string to_region;  // where the removed blocks go; empty: the nearest free spot
};
struct MoveStep {
  enum class Kind { kNamedPose, kJoints, kToolPose };
  Kind kind = Kind::kNamedPose;
  std::string pose;         // kNamedPose: home, sleep
  JointArray joints_rad{};  // kJoints (and, once solved, every kind)
  FixedTarget tool;         // kToolPose
};
struct GripperStep {
  bool open = true;
  std::optional<double> width_m;  // opening between the fingers
  std::optional<double> effort;   // 0..1 of the gripper's limit
};
struct WaitStep {
  double duration_s = 0.0;
};
// One recorded waypoint: the arm's joints, and what the gripper does once it is there.
struct RecordedWaypoint {
  kinematics::JointArray joints_rad{};
  std::optional<bool> close_gripper;  // true: close, false: open, none: leave it
};
inline constexpr std::size_t kMaxRecordedWaypoints = 1000;

// A waypoints file as the replay step reads it (joint angles in degrees, with the joints' names in
// a comment), e.g. what `armlabctl teach save` writes.
std::string format_waypoints(const std::vector<RecordedWaypoint>& waypoints,
                             const std::array<std::string, kinematics::kNumJoints>& joint_names);

struct ReplayStep {
  std::filesystem::path file;  // recorded waypoints (resolved against the task file's folder)
  double speed = 1.0;          // fraction of the arm's speed limits, (0, 1]
  std::vector<RecordedWaypoint> waypoints;  // read from `file` when the task is read
};

struct Step;
struct RepeatStep {
  int times = 1;
  std::vector<Step> steps;
};

using StepAction = std::variant<PickStep, PlaceStep, StackStep, SortStep, LineUpStep, UnstackStep,
                                MoveStep, GripperStep, WaitStep, RepeatStep, ReplayStep>;
struct Step {
  StepAction action;
  Where where;
};
std::string_view step_name(const StepAction& action);  // "pick", "place", ...

struct TaskFile {
  std::string file;         // the name it was read from (in every message)
  std::string name;         // the task's name
  std::string event;        // one of the lab's events, or empty
  std::vector<int> levels;  // the event's levels it is meant for (1..3)
  std::string description;
  std::vector<Region> regions;  // the board's regions, then the task's own
  std::vector<Step> steps;

  const Region* find_region(std::string_view name) const;
};

// What a task is checked against. Without a robot model, reach is not checked.
struct TaskContext {
  struct Tag {
    int id = 0;
    Vec3 centre_m = Vec3::Zero();
  };
  std::vector<Tag> tags;
  std::vector<Region> board_regions;
  const kinematics::RobotModel* robot = nullptr;
  std::filesystem::path task_dir;  // where replay files are looked up
};

// The `regions:` mapping of config/board.yaml (other keys are left to camera::read_board_config).
std::vector<Region> read_board_regions(config::Map& root,
                                       const std::vector<TaskContext::Tag>& tags);
std::vector<Region> load_board_regions(const std::filesystem::path& board_yaml,
                                       const std::vector<TaskContext::Tag>& tags,
                                       config::Diagnostics& diagnostics);

// Reads and checks a task. Problems go to `diagnostics`; the result is usable only when none were
// added.
TaskFile parse_task(const std::string& text, const std::string& name, const TaskContext& context,
                    config::Diagnostics& diagnostics);
TaskFile load_task_file(const std::filesystem::path& path, const TaskContext& context,
                        config::Diagnostics& diagnostics);

// The steps as they would run: repeats unrolled, each with its index path ("3.2" = the second
// step of the third step's repeat, pass 2 shows as "3.2#2").
struct PlannedStep {
  std::string index;
  const Step* step = nullptr;  // into the TaskFile, which must outlive the plan
};
std::vector<PlannedStep> expand(const TaskFile& task);
// One line per planned step: what it does, fixed targets with IK joints in degrees and clearance.
std::string describe(const PlannedStep& step);

}  // namespace armlab::planner
