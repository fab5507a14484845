#pragma once
// Blocks from depth and colour. One frame, the calibrated camera pose and the arm's mask in; the
// blocks standing on the board out: the centre of each top face in the world, its yaw, size class,
// stack level, colour and a confidence. How (docs/vision.md has the measurements):
//
//  1. Every pixel with depth to the world through the calibrated pose and the lens (a ray table
//     built once per intrinsics).
//  2. The board plane fitted to the depth on the board (median, then least squares in a shrinking
//     window, so blocks and the arm do not pull it): depth's own tilt and offset (tens of mm on a
//     D435) cancel in the height above that plane.
//  3. What stands above the board, outside the arm's mask, in connected blobs. In each blob a
//     histogram of heights finds the flat top faces (a stack shows one, touching blocks of other
//     heights more); each top face is the connected pixels within a few mm of its height.
//  4. Each face's pixel rays meet the horizontal plane at its height, so its shape is in world
//     millimetres without depth noise: the centroid is the centre, the second complex moment says
//     how elongated it is, the fourth how square and at what yaw (mod 90 deg), the spread its size.
//     The yaw and centre are then refined on the colour image: the block's square turned and moved
//     until its edges lie on the strongest colour edges (no turn standing out: a disc, refused).
//     Faces that are two blocks touching are split at their neck (erosion until they part);
//     round faces (cylinders), long ones (arches) and blocks off the board are refused with the
//     reason.
//  5. Size class from the face, stack level from the height and the rims (the combination of
//     block sizes under it that adds up with the fewest choices against the larger blocks' rims
//     seen round smaller ones), colour from the face's mean colour relative to the board's
//     (colour_classifier.hpp), and a confidence from how well each of those fits.
//
// Frames and units: world metres (board surface z = 0, z up); yaw about world z, in [-45, 45) deg
// as radians; T_world_camera is the optical frame in the world (calibration.hpp).
// Vision-thread work, never the control tick: the per-pixel passes reuse their scratch images, but
// each face allocates a little (its pixel list, a split's masks, a rejection's reason); not
// thread-safe (one detector per thread); never throws for a bad frame (an empty result with the
// reason).

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/vision/colour_classifier.hpp"

namespace armlab::vision {

struct BlockDetectorOptions {
  std::vector<double> block_sides_m{0.025, 0.038};  // the size classes, cube edge lengths
  // A stack of n blocks stands a little lower than n edges (facts/armlab.md: 37.7 mm a large one).
  double stacked_height_ratio = 0.993;
  double min_height_m = 0.010;       // lower is the board (its noise and the tags' paper)
  double face_tolerance_m = 0.0055;  // a top face's pixels lie this close to its height
  double max_face_step_m = 0.0055;   // and their neighbours either side differ by less than this
  double side_tolerance_m = 0.0065;  // a face this far from every size class is no block
  // |second moment| over the spread: 0 a square, 0.6 a 2:1 rectangle (an arch's top, two blocks
  // in a row); a small block's ragged outline (edge holes) reaches 0.2-0.3.
  double max_elongation = 0.35;
  // Fourth moment, normalised: 0.6 a square, 0.3 a ragged small one, under 0.16 a cylinder's disc.
  double min_squareness = 0.2;
  double board_margin_m = 0.0;     // a block centre this far inside the board's edge, or more
  double plane_window_m = 0.03;    // board plane fit: pixels this close to the median first
  int plane_stride_px = 4;         // every n-th pixel of every n-th row fits the plane
  double white_percentile = 0.65;  // of the board's pixels, the white reference's rank
  // Yaw from the colour edges: the block's square turned to lie on them (false: from the depth
  // outline's fourth moment only).
  bool edge_yaw = true;
  bool edge_centre = true;  // and the centre moved onto them (at most 3 mm)
  bool trace = false;  // BlockDetections::trace gets a line for every face looked at (allocates)
  std::vector<ColourClass> colours = default_colour_classes();

  // Throws ArmlabError naming the field.
  void validate() const;
};

struct DetectedBlock {
  Vec3 top_centre_world_m = Vec3::Zero();       // centre of the top face
  double yaw_rad = 0.0;                         // about world z, in [-pi/4, pi/4)
  int size_class = 0;                           // index into block_sides_m
  double side_m = 0.0;                          // block_sides_m[size_class]
  double measured_side_m = 0.0;                 // from the face's spread (diagnostic)
  int level = 1;                                // 1 on the board, 2 on one block, ...
  int colour = -1;                              // index into the colour classes
  double colour_margin = 0.0;                   // classifier margin (small: unsure)
  LinearColour colour_relative{0.0, 0.0, 0.0};  // its top face's colour over the board's
  double confidence = 0.0;                      // 0..1
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  int pixels = 0;  // of its top face
};

// Something that stood above the board and was not taken for a block, and why.
struct RejectedObject {
  Vec3 centre_world_m = Vec3::Zero();
  std::string reason;  // "round top: a cylinder?", "off the board", ...
};

// The board plane as the depth sees it: height above the calibrated board (z = 0) at world (x, y)
// is offset + slope_x x + slope_y y.
struct BoardPlane {
  double offset_m = 0.0;
  double slope_x = 0.0;
  double slope_y = 0.0;
  double rms_m = 0.0;  // residual of the fit
  int pixels = 0;      // used in the fit
  double at(double x_m, double y_m) const { return offset_m + slope_x * x_m + slope_y * y_m; }
};

struct BlockDetections {
  std::vector<DetectedBlock> blocks;
  std::vector<RejectedObject> rejected;
  BoardPlane plane;
  LinearColour board_colour{0.0, 0.0, 0.0};  // the white reference measured in this frame
  std::string problem;  // why nothing could be detected (no depth, no board), empty when fine
  std::vector<std::string> trace;  // with options.trace: every blob, peak and face
  TimePoint time{0};               // the frame's

  void clear() {
    blocks.clear();
    rejected.clear();
    plane = {};
    board_colour = {0.0, 0.0, 0.0};
    problem.clear();
    trace.clear();
    time = TimePoint{0};
  }
};

class BlockDetector {
 public:
  explicit BlockDetector(const camera::BoardConfig& board, BlockDetectorOptions options = {});
  ~BlockDetector();
  BlockDetector(const BlockDetector&) = delete;
  BlockDetector& operator=(const BlockDetector&) = delete;

  // `arm_mask`: CV_8UC1 of the frame's size, non-zero where the arm is (arm_mask.hpp), or empty.
  void detect(const camera::Frame& frame, const Transform& T_world_camera, const cv::Mat& arm_mask,
              BlockDetections& out);

  const BlockDetectorOptions& options() const;
  const ColourClassifier& colours() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::vision
