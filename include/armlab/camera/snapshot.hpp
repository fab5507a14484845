#pragma once
// The snapshot layout: one frame and what was true when it was taken, as plain files people can
// open and the replay source reads back.
//
//   DIR/color.png        8-bit colour (PNG stores RGB; read back as BGR)
//   DIR/depth.png        16-bit grey, depth in mm aligned to color.png, 0 = no data
//   DIR/intrinsics.yaml  width, height, fx, fy, cx, cy (px), depth_unit (m), time (s), sequence
//   DIR/truth.json       ground truth: camera pose, block poses (world frame, metres,
//                        quaternions [w, x, y, z]), scene name and seed
//   DIR/joints.yaml      the arm's measured joint angles (rad) at the frame's time, when known
//                        (vision masks the arm with them)
//
// Set-up/tooling code (file I/O, allocates): never on a realtime path.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/core/result.hpp"

namespace armlab::camera {

struct BlockTruth {
  std::string name;                                 // e.g. "block3"
  std::string colour;                               // "red", "orange", ...
  double size_m = 0.0;                              // edge length of the cube
  Transform T_world_block = Transform::Identity();  // block centre
};

struct SnapshotTruth {
  std::string scene;  // scene file or name the frame came from
  std::uint64_t seed = 0;
  Transform T_world_camera = Transform::Identity();  // optical frame in world
  std::vector<BlockTruth> blocks;
};

struct Snapshot {
  Frame frame;
  SnapshotTruth truth;
  // The arm's joint angles (rad, waist first) when the frame was taken; empty when unknown.
  std::vector<double> arm_joints_rad;
};

// File names inside a snapshot directory.
inline constexpr const char* kSnapshotColourFile = "color.png";
inline constexpr const char* kSnapshotDepthFile = "depth.png";
inline constexpr const char* kSnapshotIntrinsicsFile = "intrinsics.yaml";
inline constexpr const char* kSnapshotTruthFile = "truth.json";
inline constexpr const char* kSnapshotJointsFile = "joints.yaml";

// Writes the files into `dir` (created if missing). Errors name the file that failed.
Status write_snapshot(const std::filesystem::path& dir, const Snapshot& snapshot);
// Reads a directory written by write_snapshot; checks that the images match the intrinsics.
Result<Snapshot> read_snapshot(const std::filesystem::path& dir);
// True when `dir` holds a colour image and intrinsics (the minimum read_snapshot needs).
bool is_snapshot_dir(const std::filesystem::path& dir);

}  // namespace armlab::camera
