#pragma once
// One control-socket request, checked field by field (daemon/control_server.hpp carries the
// lines). parse_request() turns a line of JSON into a typed Request, or an Error whose message
// names the field, the type or values it needs and what was sent. Refused: a line that is not one
// JSON object, a duplicate key at any depth (never last-wins), a missing or wrongly typed field,
// an unknown command or field (with the nearest known one), nesting deeper than kMaxDepth.
// Never throws; not realtime (allocates).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "armlab/core/result.hpp"

namespace armlab::daemon {

struct Request {
  enum class Command {
    kStatus,
    kStop,
    kEStop,
    kReset,
    kEnable,
    kDisable,
    kPose,
    kGripper,
    kSnapshot,
    kBlocks,
    kTaskRun,
    kTaskStatus,
    kTaskCancel,
    kTaskList,
    kWorld,
    kStats,
    kTeachStart,
    kTeachRecord,
    kTeachSave,
    kTeachStop,
    kSimHand,
    kMoveTo
  };
  enum class Pose { kHome, kSleep };
  enum class Gripper { kOpen, kClose };

  Command command = Command::kStatus;
  Pose pose = Pose::kHome;               // kPose: "name"
  Gripper gripper = Gripper::kOpen;      // kGripper: "action"
  std::string snapshot_dir;              // kSnapshot: "dir", not empty
  std::string task;                      // kTaskRun: "task", a file or a shipped task's name
  std::optional<Gripper> teach_gripper;  // kTeachRecord: "gripper", what the fingers do there
  std::string teach_file;                // kTeachSave: "file"
  int teach_times = 1;                   // kTeachSave: "times", the replay repeated (1 to 1000)
  std::optional<std::array<double, 5>> hand_joints_rad;  // kSimHand: "joints" (null: let go)
  std::array<double, 3> point_mm{};  // kMoveTo: "point_mm", the tool's point (world frame, mm)
};

// Who sent a request: the client's credentials as the kernel gives them (SO_PEERCRED), logged
// with every command that moves the arm and kept in a task's record.
struct Requester {
  std::uint32_t uid = 0;
  std::uint32_t gid = 0;
  std::int32_t pid = 0;
};

inline constexpr int kMaxDepth = 8;

Result<Request> parse_request(std::string_view line);

// Which requests move the arm (or stop it, or let it go limp): logged with who sent them.
bool moves_the_arm(Request::Command c);

const char* to_string(Request::Command command);
// A request as the log names it, when it moves the arm: "task_run pick_n_stack", "pose".
std::string describe_move(const Request& request);
const char* to_string(Request::Pose pose);

}  // namespace armlab::daemon
