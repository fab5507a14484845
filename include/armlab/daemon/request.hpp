#pragma once
// One control-socket request, checked field by field (daemon/control_server.hpp carries the
// lines). parse_request() turns a line of JSON into a typed Request, or an Error whose message
// names the field, the type or values it needs and what was sent. Refused: a line that is not one
// JSON object, a duplicate key at any depth (never last-wins), a missing or wrongly typed field,
// an unknown command or field (with the nearest known one), nesting deeper than kMaxDepth.
// Never throws; not realtime (allocates).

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
    kBlocks
  };
  enum class Pose { kHome, kSleep };
  enum class Gripper { kOpen, kClose };

  Command command = Command::kStatus;
  Pose pose = Pose::kHome;           // kPose: "name"
  Gripper gripper = Gripper::kOpen;  // kGripper: "action"
  std::string snapshot_dir;          // kSnapshot: "dir", not empty
};

inline constexpr int kMaxDepth = 8;

Result<Request> parse_request(std::string_view line);

const char* to_string(Request::Command command);
const char* to_string(Request::Pose pose);

}  // namespace armlab::daemon
