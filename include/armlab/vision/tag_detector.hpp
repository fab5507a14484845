#pragma once
// The board's AprilTags in a camera frame: libapriltag (Debian's apriltag package), the family
// named in config/board.yaml. The decoder knows the board's own codes with max_bits_corrected
// bits corrected, and the rest of the family only exactly (to name a stray tag): the whole of
// tagStandard41h12 with 2 bits takes 0.6 s and 170 MB to tabulate, the lab board's four codes
// under a millisecond. The tables are built once per process for a family, bit count and set of
// ids, and shared by every detector with those.
//
// Pixel convention: frame.hpp's (the centre of pixel (u, v) is at (u, v)); libapriltag puts it at
// (u + 0.5, v + 0.5) and the detector converts. Corners come in tag_corners_world()'s order
// (camera/board.hpp), so corner k of a detection is the image of corner k of the board's tag.
//
// Only tags the board lists are returned; any other id decoded exactly is refused and reported (a
// stray tag, or a tag table with a wrong id), and so is a board id decoded more than once.
//
// Not realtime-safe (the vision thread's per-frame work): detect() does not allocate once its
// output and grey buffer have been sized by a first frame of the same size, beyond what
// libapriltag allocates inside apriltag_detector_detect. Not thread-safe: one detector per thread
// (detectors on different threads may share the table: decoding only reads it).
// The constructor throws ArmlabError (bad options, a family libapriltag does not have, a board id
// outside the family).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"

struct apriltag_detector;
struct apriltag_family;
struct image_u8;

namespace armlab::vision {

struct TagDetectorOptions {
  int threads = 1;  // libapriltag worker threads
  // Bits the decoder may correct (libapriltag's bits_corrected). 2 is its default; more finds
  // worn tags but decodes noise as tags more often.
  int max_bits_corrected = 2;
  // Edge-snapping of the quads and the decoder's sharpening (libapriltag's defaults).
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  // libapriltag's quad_decimate: quads are found on an image this many times smaller, then their
  // edges are refined (refine_edges) and the bits decoded at full resolution.
  // 1.5 finds every tag of the lab board in the simulated frames in a tenth of the full-resolution
  // time (bench/vision); see refine_at_full_resolution for the corners.
  double quad_decimate = 1.5;
  // With quad_decimate above 1 and fewer board tags found than board.yaml lists, detect again at
  // full resolution and keep whichever found more (small or blurred tags; costs a full-resolution
  // pass on every frame where a tag is covered).
  bool full_resolution_retry = true;
  // With quad_decimate above 1: each tag found is detected again at full resolution in a crop
  // around it, and its corners taken from there (the decimated quads' corners are off by up to a
  // few tenths of a pixel even after refine_edges; a crop costs a few hundred microseconds).
  bool refine_at_full_resolution = true;
  // With fewer board tags found than board.yaml lists, detect again on the image divided by its
  // local white level (a grey closing over shadow_kernel_px, which keeps the paper and shadows
  // wider than the kernel and drops the tags' black cells) and add the board tags found only
  // there. A shadow across a tag (a block beside it, the arm) makes libapriltag's local threshold
  // call the shaded paper black and join it to the border, so the quad is lost; divided out, the
  // tag reads as if evenly lit. Costs a closing and a full-resolution pass on those frames only.
  bool shadow_retry = true;
  int shadow_kernel_px = 11;  // wider than the tag's black runs (about 3 cells of 3 px at 1 m)
  // Gaussian blur (px) before quad detection; 0 keeps the 3 px tag cells at 1 m sharp.
  double quad_sigma_px = 0.0;
  // Detections with a lower decision margin (the weakest bit's contrast, 0..255) are refused.
  double min_decision_margin = 15.0;

  // Throws ArmlabError naming the field and the value.
  void validate() const;
};

struct TagDetection {
  int id = -1;
  std::array<Eigen::Vector2d, 4> corners_px{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                            Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // image of the tag centre (homography)
  double decision_margin = 0.0;
  int hamming = 0;  // bits corrected
};

// The output of one detect(): the caller owns it and passes it back each frame (buffers reused).
struct TagDetections {
  std::vector<TagDetection> tags;  // board tags seen once each, in libapriltag's order
  std::vector<int> unknown_ids;    // decoded ids the board does not list (refused)
  std::vector<int> repeated_ids;   // board ids decoded more than once (every copy refused)
  int weak = 0;                    // decodes below min_decision_margin (refused)

  void clear() {
    tags.clear();
    unknown_ids.clear();
    repeated_ids.clear();
    weak = 0;
  }
  const TagDetection* find(int id) const;
};

// How many sets of decode tables this process has built (one per family, bits corrected and
// board ids).
int tag_decode_tables_built();

class TagDetector {
 public:
  explicit TagDetector(const camera::BoardConfig& board, const TagDetectorOptions& options = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Detects the board's tags in a colour (CV_8UC3, BGR) or grey (CV_8UC1) image into `out`.
  // Throws ArmlabError for another image type (a programmer error).
  void detect(const cv::Mat& image, TagDetections& out);
  void detect(const camera::Frame& frame, TagDetections& out) { detect(frame.color_bgr, out); }

  const camera::BoardConfig& board() const { return board_; }
  const TagDetectorOptions& options() const { return options_; }

 private:
  camera::BoardConfig board_;
  TagDetectorOptions options_;
  void detect_grey(const image_u8& grey, TagDetections& out);
  void refine_at_full_resolution(const cv::Mat& grey, TagDetections& out);
  void detect_in_shadow(const cv::Mat& grey, TagDetections& out);

  apriltag_detector* detector_ = nullptr;
  apriltag_family* board_family_ = nullptr;  // the board's codes, shared (see above)
  std::vector<int> code_ids_;                // the id of each code of board_family_
  cv::Mat grey_;
  cv::Mat white_level_;  // the shadow retry's buffers
  cv::Mat flattened_;
  TagDetections retry_;
};

}  // namespace armlab::vision
