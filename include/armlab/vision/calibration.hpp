#pragma once
// The camera's pose in the world from the board's AprilTags: every corner of every board tag the
// detector found (tag_detector.hpp) against the same corner in the world (camera/board.hpp's
// tag table), solved with OpenCV's PnP and refined by Levenberg-Marquardt on the reprojection
// error. The result is refused, with a message that says what was seen and what to do, when too
// few tags are seen, a tag the board does not list is seen, the corners do not fit the pose (the
// reprojection RMS is too high) or, given the depth image, the depth at the tags disagrees with
// the pose (a wrong tag size or depth scale).
//
// Given the colour image, the board's printed grid lines then refine that pose (board_grid.hpp):
// with a tag covered, the two or three left fix the rotation about the line through them badly.
//
// Frames and units: T_world_camera is the camera's optical frame (x right, y down, z forward) in
// the world (board surface, z up), metres; errors in px and mm. The detected corners are
// undistorted through camera.yaml's lens before the fit.
// Set-up/calibration time only: allocates, not realtime-safe. Never throws for bad input (a
// value with a message); validate() throws ArmlabError for bad options.

#include <optional>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/core/result.hpp"
#include "armlab/vision/board_grid.hpp"
#include "armlab/vision/tag_detector.hpp"

namespace armlab::vision {

// How PnP finds the first pose before the refinement. Measured on the simulated cell (`armlabd
// eval calibration --seeds 10`, 77 frames): with the LM refinement every solver lands on the same
// pose (camera position error median 0.42 mm, max 4.3 mm); IPPE alone is off by up to 60 mm
// (its pose comes from an algebraic homography fit), SQPnP and ITERATIVE alone match the refined
// figures. IPPE + LM costs about 0.1 ms for 16 corners (bench/vision).
enum class PnpSolver {
  kAuto,   // IPPE when the tag corners are coplanar (the board), SQPnP when some tags are raised
  kIppe,   // OpenCV SOLVEPNP_IPPE (coplanar points only)
  kSqpnp,  // OpenCV SOLVEPNP_SQPNP
  kIterative,  // OpenCV SOLVEPNP_ITERATIVE (homography / DLT start, then LM)
};

struct CalibrationOptions {
  int min_tags = 3;  // fewer seen board tags are refused, unless the grid lines fix the pose:
  int min_tags_with_grid = 2;  // then this many suffice (with the colour image and a grid)
  double max_rms_px = 1.5;     // reprojection RMS over all corners used
  PnpSolver solver = PnpSolver::kAuto;
  bool refine_lm = true;            // cv::solvePnPRefineLM after the first pose
  bool refuse_unknown_tags = true;  // a decoded id the board does not list refuses the calibration
  // With a depth image: the median over tags of |measured - predicted depth| at the tag centres
  // above this refuses the calibration (0 turns the check off). Raw board depth on a real camera
  // is off by up to tens of mm (facts/armlab.md), so this only catches gross errors.
  double max_depth_disagreement_mm = 40.0;
  int depth_window_px = 2;  // median depth over a (2n+1)^2 window at each tag centre
  // With the colour image (the frame overload), the board's grid lines refine the tags' pose
  // (board_grid.hpp): the tag corners and the line points in one robust least-squares fit. The
  // refined pose is kept only when the tag corners still fit it within max_rms_px.
  // grid.pitch_m = 0 leaves the tags' pose alone.
  BoardGridOptions grid;

  // Throws ArmlabError naming the field and the value.
  void validate() const;
};

struct TagFit {
  int id = -1;
  double reprojection_rms_px = 0.0;         // over its four corners, with the solved pose
  std::optional<double> depth_residual_mm;  // measured minus predicted depth at its centre
};

struct ExtrinsicCalibration {
  Transform T_world_camera = Transform::Identity();
  std::vector<TagFit> tags;          // the tags used, in detection order
  double reprojection_rms_px = 0.0;  // over every corner used
  int tags_used = 0;
  std::optional<double> depth_disagreement_mm;  // median |depth residual| over tags, with depth
  int grid_points = 0;                          // grid line points in the fit (0: the tags alone)
  double grid_rms_px = 0.0;                     // their distance from the lines, RMS, after the fit
};

// Solves the camera pose from the detections of the board's tags.
Result<ExtrinsicCalibration> calibrate_extrinsics(const TagDetections& detections,
                                                  const camera::BoardConfig& board,
                                                  const camera::Intrinsics& intrinsics,
                                                  const CalibrationOptions& options = {});
// The same, and checks the pose against the frame's depth image at the tag centres.
Result<ExtrinsicCalibration> calibrate_extrinsics(const TagDetections& detections,
                                                  const camera::BoardConfig& board,
                                                  const camera::Frame& frame,
                                                  const CalibrationOptions& options = {});

// Median of the non-zero depth counts (mm) in the (2n+1)^2 window around pixel (u, v), or
// nothing when the window holds no depth.
std::optional<double> median_depth_mm(const cv::Mat& depth_mm, double u_px, double v_px,
                                      int half_window_px);

}  // namespace armlab::vision
