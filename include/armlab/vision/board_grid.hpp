#pragma once
// The board's printed grid lines as a calibration target: with a pose from the tags, each line's
// projection is searched across for the dark line in the image, and the points found constrain
// the pose the way the tags do, but over the whole board. Two tags 500 mm apart leave the rotation
// about the line through them loosely fixed (a 25 mm tag's corners barely see it); the grid lines
// span the board in both directions and fix it (docs/vision.md).
//
// The lines are those facts/armlab.md gives for the lab board: 2 mm black lines every 50 mm,
// through x = 0 and y = 25 mm. The white paper around each board tag covers them there; blocks, the
// arm and shadows cover others, so a point is kept only where the image shows a thin dark line
// between two equal sides, and the fit rejects the ones that disagree with the rest.
//
// Units: world metres; pixels in frame.hpp's convention. Set-up/calibration time only: allocates.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"

namespace armlab::vision {

struct BoardGridOptions {
  double pitch_m = 0.05;         // line spacing; 0 turns the grid off
  double origin_x_m = 0.0;       // a line of the x family (x = const) passes here
  double origin_y_m = 0.025;     // and one of the y family (y = const) here
  double sample_step_m = 0.025;  // between the points searched along a line
  // Points this close to a board tag's centre (along its axes) lie under its paper (75 mm square).
  double tag_clearance_m = 0.045;
  double edge_clearance_m = 0.015;  // and this close to the board's edge are not searched
  double search_px = 6.0;           // either side of the projected line, on the first pass
  int min_points = 40;              // fewer points found leaves the tags' pose as it is

  // Throws ArmlabError naming the field and the value.
  void validate() const;
};

// One point of a grid line seen in the image: the world line (two points on it) and where the
// image shows it, undistorted (ideal normalised coordinates).
struct GridObservation {
  Vec3 a_world = Vec3::Zero();
  Vec3 b_world = Vec3::Zero();
  Eigen::Vector2d seen_normalised = Eigen::Vector2d::Zero();
};

// Searches `grey` (CV_8UC1) within search_px either side of each grid sample's projection through
// T_world_camera for a thin dark line, and returns the points found. Only samples within
// within_m (on the board) of one of `anchors` are searched: a pose from the tags is good near
// them and worse away from them, so a fit starts near the tags and grows.
std::vector<GridObservation> find_grid_points(const cv::Mat& grey, const camera::BoardConfig& board,
                                              const camera::Intrinsics& intrinsics,
                                              const Transform& T_world_camera,
                                              const BoardGridOptions& options, double search_px,
                                              const std::vector<Vec3>& anchors, double within_m);

// Signed distance (ideal normalised units) of the seen point from the world line's projection
// through T_camera_world (world to camera); nothing when the line is behind the camera.
std::optional<double> grid_residual(const GridObservation& o, const Transform& T_camera_world);

}  // namespace armlab::vision
