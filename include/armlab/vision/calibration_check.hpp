#pragma once
// How good a calibration is: its pose against a known one (a simulated snapshot's truth.json),
// and the board's tag centres seen back into the world against board.yaml, the way the lab
// checks a calibration (the seed report's Table VI). For tests and `armlabd eval calibration`.
//
// Units: metres and radians (callers print mm and degrees). Allocates; not realtime-safe.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/vision/calibration.hpp"
#include "armlab/vision/tag_detector.hpp"

namespace armlab::vision {

struct PoseError {
  double position_m = 0.0;    // distance between the two origins
  double rotation_rad = 0.0;  // angle of the rotation between the two
};

PoseError pose_error(const Transform& estimate, const Transform& truth);

struct TagCentreError {
  int id = -1;
  // The detected centre pixel with the median depth around it, to the world, minus board.yaml's
  // centre; nothing when the depth image has no data there.
  std::optional<Vec3> with_depth_m;
  // The detected centre pixel's ray onto the tag's plane, minus board.yaml's centre (z is 0).
  Vec3 on_plane_m = Vec3::Zero();
};

struct TagCentreCheck {
  std::vector<TagCentreError> tags;  // one per tag the calibration used
  double max_xy_with_depth_m = 0.0;  // largest horizontal error over tags with depth
  double max_z_with_depth_m = 0.0;   // largest |z| error over tags with depth
  double max_xy_on_plane_m = 0.0;
};

// Looks at each tag the calibration used through `T_world_camera` (the calibration's pose), with
// the frame's depth (median over depth_window_px, as calibrate_extrinsics does).
TagCentreCheck check_tag_centres(const ExtrinsicCalibration& calibration,
                                 const TagDetections& detections, const camera::BoardConfig& board,
                                 const camera::Frame& frame,
                                 int depth_window_px = CalibrationOptions{}.depth_window_px);

// One tag left out of the calibration: the pose fitted on every other tag the detector saw, and
// that pose's view of the left-out tag's centre on its plane against board.yaml (out of sample:
// the tag's own corners took no part in the fit). The centre pixel is where the tag's diagonals
// cross once its corners are undistorted, which is exactly the image of its centre.
struct LeftOutTag {
  int id = -1;
  std::optional<Vec3> centre_error_m;  // predicted minus board.yaml's centre; nothing if refused
  std::string refusal;                 // why the fit without this tag was refused
};

struct LeaveOneOutCheck {
  std::vector<LeftOutTag> tags;  // one per detected board tag, in detection order
  double max_xy_m = 0.0;         // largest horizontal error over the tags whose fit succeeded
  int refused = 0;               // fits without one tag that calibrate_extrinsics refused
};

// Calibrates once per detected board tag with that tag removed from `detections` (the same
// options, but min_tags one fewer: the full fit counted the left-out tag), and measures the
// left-out tag as above.
LeaveOneOutCheck check_tags_left_out(const TagDetections& detections,
                                     const camera::BoardConfig& board,
                                     const camera::Intrinsics& intrinsics,
                                     const CalibrationOptions& options = {});
// The same with the frame's colour image: each fit also takes the board's grid lines
// (CalibrationOptions::grid; the depth check is left to the full calibration).
LeaveOneOutCheck check_tags_left_out(const TagDetections& detections,
                                     const camera::BoardConfig& board, const camera::Frame& frame,
                                     const CalibrationOptions& options = {});

// The image of a tag's centre from its detected corners: the undistorted corners' diagonals
// crossed, then put back through the lens. Nothing for a degenerate quad.
std::optional<Eigen::Vector2d> tag_centre_px(const TagDetection& detection,
                                             const camera::Intrinsics& intrinsics);

// A camera mount as a lab sets one up, drawn from `seed`: 0.95 to 1.05 m above the board, looking
// down (180 degrees about x) tilted 2 to 8 degrees in any direction and turned up to 10 degrees
// about z, its optical axis aimed within 30 mm of the middle of the board's tags. Deterministic for
// a seed on every platform (its own generator). Optical frame in world, metres.
Transform random_camera_mount(std::uint64_t seed, const camera::BoardConfig& board);

}  // namespace armlab::vision
