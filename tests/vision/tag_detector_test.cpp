// The detector on rendered frames: every board tag found once with its corners where the truth
// projects them (in board.hpp's corner order and frame.hpp's pixel convention), and refusals of
// stray ids, repeated ids and a tag table the family cannot have.

#include "armlab/vision/tag_detector.hpp"

#include <algorithm>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "armlab/core/errors.hpp"
#include "armlab/sim_camera/world_camera.hpp"
#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/projection.hpp"
#include "vision_fixture.hpp"

namespace armlab::vision {
namespace {

using testing::BoardFrames;

class TagDetectorTest : public BoardFrames {
 protected:
  camera::TagConfig extra_tag(int id, const Vec3& centre) const {
    return camera::TagConfig{id, translation(centre), board.tags.front().size_m};
  }

  // What the board.yaml detector finds on a board printed with one more tag of id `id`.
  TagDetections detect_with_extra_tag(int id, std::uint64_t seed) {
    camera::BoardConfig drawn = board;
    drawn.tags.push_back(extra_tag(id, Vec3(0.0, 0.3, 0.0)));
    TagDetector& detector = board_detector();
    TagDetections found;
    detector.detect(render(sim::testing::lab_camera_pose(), seed, 0, {}, &drawn), found);
    return found;
  }
};

TEST_F(TagDetectorTest, EveryBoardTagIsFoundOnceWithItsCornersOnTheTrueProjections) {
  const Transform T_world_camera = sim::testing::lab_camera_pose();
  const camera::Frame frame = render(T_world_camera, 1, 12);
  TagDetector& detector = board_detector();
  TagDetections found;
  detector.detect(frame, found);
  ASSERT_EQ(found.tags.size(), board.tags.size());
  EXPECT_TRUE(found.unknown_ids.empty());
  EXPECT_TRUE(found.repeated_ids.empty());
  Eigen::Vector2d bias = Eigen::Vector2d::Zero();
  int corners = 0;
  for (const auto& tag : board.tags) {
    const TagDetection* d = found.find(tag.id);
    ASSERT_NE(d, nullptr) << "tag " << tag.id;
    EXPECT_EQ(d->hamming, 0);
    EXPECT_GE(d->decision_margin, detector.options().min_decision_margin);
    const auto truth = camera::tag_corners_world(tag);
    for (int k = 0; k < 4; ++k) {
      const auto px = world_to_pixel(truth[k], frame.intrinsics, T_world_camera);
      ASSERT_TRUE(px.has_value());
      EXPECT_LT((d->corners_px[k] - *px).norm(), 0.4) << "tag " << tag.id << " corner " << k;
      bias += d->corners_px[k] - *px;
      ++corners;
    }
    const auto centre =
        world_to_pixel(tag.T_world_tag.translation(), frame.intrinsics, T_world_camera);
    EXPECT_LT((d->centre_px - *centre).norm(), 0.3) << "tag " << tag.id;
  }
  // A wrong half-pixel convention would shift every corner by 0.5 px on both axes.
  bias /= corners;
  EXPECT_LT(bias.cwiseAbs().maxCoeff(), 0.15) << "mean corner offset " << bias.transpose() << " px";
}

TEST_F(TagDetectorTest, AGreyImageGivesTheSameDetectionsAsItsColourFrame) {
  const camera::Frame frame = render(sim::testing::lab_camera_pose(), 2);
  cv::Mat grey;
  cv::cvtColor(frame.color_bgr, grey, cv::COLOR_BGR2GRAY);
  TagDetector& detector = board_detector();
  TagDetections from_colour, from_grey;
  detector.detect(frame, from_colour);
  detector.detect(grey, from_grey);
  ASSERT_EQ(from_grey.tags.size(), from_colour.tags.size());
  for (std::size_t i = 0; i < from_grey.tags.size(); ++i) {
    EXPECT_EQ(from_grey.tags[i].id, from_colour.tags[i].id);
    EXPECT_EQ(from_grey.tags[i].corners_px[0], from_colour.tags[i].corners_px[0]);
  }
  EXPECT_THROW(detector.detect(frame.depth_mm, from_grey), ArmlabError);
}

TEST_F(TagDetectorTest, ATagTheBoardDoesNotListIsRefusedAndReported) {
  const TagDetections found = detect_with_extra_tag(5, 3);
  EXPECT_EQ(found.tags.size(), board.tags.size());
  EXPECT_EQ(found.find(5), nullptr);
  EXPECT_EQ(found.unknown_ids, std::vector<int>{5});
}

TEST_F(TagDetectorTest, ABoardIdDecodedTwiceIsRefusedInEveryCopy) {
  const TagDetections found = detect_with_extra_tag(2, 4);
  EXPECT_EQ(found.find(2), nullptr);
  EXPECT_EQ(found.repeated_ids, std::vector<int>{2});
  EXPECT_EQ(found.tags.size(), board.tags.size() - 1);
}

TEST_F(TagDetectorTest, DetectingAgainReusesTheOutputsBuffers) {
  const camera::Frame frame = render(sim::testing::lab_camera_pose(), 5);
  TagDetector& detector = board_detector();
  TagDetections found;
  detector.detect(frame, found);
  const TagDetection* storage = found.tags.data();
  const std::size_t capacity = found.tags.capacity();
  detector.detect(frame, found);
  EXPECT_EQ(found.tags.data(), storage);
  EXPECT_EQ(found.tags.capacity(), capacity);
  EXPECT_EQ(found.tags.size(), board.tags.size());
}

TEST_F(TagDetectorTest, EveryDetectorOfAFamilyAfterTheFirstSharesItsDecodeTable) {
  TagDetector& first = board_detector();
  const int built = tag_decode_tables_built();
  EXPECT_GE(built, 1);
  for (int i = 0; i < 3; ++i) {
    TagDetector again(board);
    EXPECT_EQ(tag_decode_tables_built(), built);
  }
  // Another number of bits corrected is another table, built once too.
  TagDetectorOptions one_bit;
  one_bit.max_bits_corrected = 1;
  { TagDetector a(board, one_bit); }
  const TagDetector b(board, one_bit);
  EXPECT_EQ(tag_decode_tables_built(), built + 1);
  // The detectors gone, the first still decodes with the shared table.
  TagDetections found;
  first.detect(render(sim::testing::lab_camera_pose(), 6), found);
  EXPECT_EQ(found.tags.size(), board.tags.size());
}

// The RMS distance of the detected corners from the true projections of the board's tags.
double corner_rms_px(const TagDetections& found, const camera::BoardConfig& board,
                     const camera::Intrinsics& k, const Transform& T_world_camera) {
  double sum_sq = 0.0;
  int n = 0;
  for (const auto& t : found.tags) {
    const auto truth = camera::tag_corners_world(*board.find_tag(t.id));
    for (int c = 0; c < 4; ++c) {
      sum_sq += (t.corners_px[c] - *world_to_pixel(truth[c], k, T_world_camera)).squaredNorm();
      ++n;
    }
  }
  return n == 0 ? 1e9 : std::sqrt(sum_sq / n);
}

// The RMS distance between the corners of the tags two detectors both found.
double corner_rms_between_px(const TagDetections& a, const TagDetections& b) {
  double sum_sq = 0.0;
  int n = 0;
  for (const auto& t : a.tags) {
    const TagDetection* other = b.find(t.id);
    if (other == nullptr) continue;
    for (int c = 0; c < 4; ++c) {
      sum_sq += (t.corners_px[c] - other->corners_px[c]).squaredNorm();
      ++n;
    }
  }
  return n == 0 ? 1e9 : std::sqrt(sum_sq / n);
}

TEST_F(TagDetectorTest, DecimatedQuadsTakeTheirCornersFromAFullResolutionPass) {
  TagDetectorOptions full;
  full.quad_decimate = 1.0;
  TagDetectorOptions coarse;
  coarse.refine_at_full_resolution = false;
  TagDetector& decimated = board_detector();
  ASSERT_GT(decimated.options().quad_decimate, 1.0);
  TagDetector full_detector(board, full);
  TagDetector coarse_detector(board, coarse);
  double refined = 0.0, full_resolution = 0.0, coarse_only = 0.0;
  double refined_from_full = 0.0, coarse_from_full = 0.0;
  constexpr int kFrames = 6;
  for (std::uint64_t seed = 20; seed < 20 + kFrames; ++seed) {
    const Transform T_world_camera = random_camera_mount(seed, board);
    const camera::Frame frame = render(T_world_camera, seed, 12);
    TagDetections a, b, c;
    decimated.detect(frame, a);
    full_detector.detect(frame, b);
    coarse_detector.detect(frame, c);
    ASSERT_EQ(a.tags.size(), b.tags.size()) << "seed " << seed;
    refined += corner_rms_px(a, board, frame.intrinsics, T_world_camera) / kFrames;
    full_resolution += corner_rms_px(b, board, frame.intrinsics, T_world_camera) / kFrames;
    coarse_only += corner_rms_px(c, board, frame.intrinsics, T_world_camera) / kFrames;
    refined_from_full += corner_rms_between_px(a, b) / kFrames;
    coarse_from_full += corner_rms_between_px(c, b) / kFrames;
  }
  std::cout << "mean corner RMS against the truth: decimated and refined " << refined
            << " px, full resolution " << full_resolution << " px, decimated only " << coarse_only
            << " px; from the full-resolution corners: refined " << refined_from_full
            << " px, decimated only " << coarse_from_full << " px\n";
  EXPECT_LT(refined, 1.05 * full_resolution);
  EXPECT_GT(coarse_only, refined);
  // Against the truth every detector shares an error floor (lens, defocus, noise: about 0.15 px)
  // that hides most of what decimation adds; against the full-resolution detector's corners the
  // refined ones are 0.03 px off and the decimated-only ones 0.13 px.
  EXPECT_LT(refined_from_full, 0.5 * coarse_from_full);
}

TEST_F(TagDetectorTest, TagsTheDecimatedPassMissesAreFoundByTheFullResolutionRetry) {
  // At a quarter of the resolution the lab board's 15 px tags are too small to find.
  TagDetectorOptions options;
  options.quad_decimate = 4.0;
  options.full_resolution_retry = false;
  options.shadow_retry = false;  // a full-resolution pass of its own
  const camera::Frame frame = render(sim::testing::lab_camera_pose(), 7);
  TagDetections without_retry, with_retry;
  TagDetector(board, options).detect(frame, without_retry);
  options.full_resolution_retry = true;
  TagDetector(board, options).detect(frame, with_retry);
  EXPECT_LT(without_retry.tags.size(), board.tags.size());
  EXPECT_EQ(with_retry.tags.size(), board.tags.size());
}

// Frames of `armlabd eval calibration` (a scene of config/sim/ with its seed and a random mount)
// where a block's shadow falls across an uncovered tag: the shaded paper joins the border under
// libapriltag's local threshold and the tag is lost, though nothing covers it (the eval's
// diagnosis: in view, uncovered, not detected). Divided by the image's local white level it is
// found, its corners on their true projections.
TEST_F(TagDetectorTest, ATagInABlocksShadowIsFoundByTheShadowRetry) {
  const kinematics::RobotModel robot =
      kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  struct Case {
    const char* scene;
    std::uint64_t seed;
    int shaded_tag;
  };
  for (const Case& c : {Case{"line_em_up", 20014, 1}, Case{"pick_n_sort", 20045, 3},
                        Case{"to_the_sky", 20023, 3}}) {
    SCOPED_TRACE(std::string(c.scene) + " seed " + std::to_string(c.seed));
    config::Diagnostics diag;
    sim::Scene scene = sim::load_scene(
        armlab::testing::source_path("config/sim/" + std::string(c.scene) + ".yaml"), c.seed, diag);
    diag.throw_if_any();
    scene.T_world_camera = random_camera_mount(c.seed, board);
    const camera::Snapshot snap = sim::take_scene_snapshot(robot, scene, camera, board);
    TagDetectorOptions options;
    options.shadow_retry = false;
    TagDetections without_retry, with_retry;
    TagDetector(board, options).detect(snap.frame, without_retry);
    options.shadow_retry = true;
    TagDetector(board, options).detect(snap.frame, with_retry);
    EXPECT_EQ(without_retry.find(c.shaded_tag), nullptr);
    ASSERT_NE(with_retry.find(c.shaded_tag), nullptr);
    TagDetections shaded;
    shaded.tags.push_back(*with_retry.find(c.shaded_tag));
    EXPECT_LT(corner_rms_px(shaded, board, snap.frame.intrinsics, scene.T_world_camera), 0.5);
  }
}

TEST_F(TagDetectorTest, ABoardIdOutsideTheFamilyIsRefusedAtSetUp) {
  camera::BoardConfig wrong = board;
  wrong.tag_family = "tag36h11";  // 587 codes
  wrong.tags.push_back(extra_tag(600, Vec3(0.0, 0.3, 0.0)));
  try {
    TagDetector detector(wrong);
    FAIL() << "a tag id outside the family was accepted";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("600"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0..586"), std::string::npos) << e.what();
  }
}

TEST_F(TagDetectorTest, BadOptionsAndAnEmptyTagTableAreRefusedAtSetUp) {
  TagDetectorOptions options;
  options.threads = 0;
  EXPECT_THROW(TagDetector(board, options), ArmlabError);
  options = {};
  options.min_decision_margin = -1.0;
  EXPECT_THROW(TagDetector(board, options), ArmlabError);
  options = {};
  options.quad_decimate = 0.5;
  EXPECT_THROW(TagDetector(board, options), ArmlabError);
  camera::BoardConfig empty = board;
  empty.tags.clear();
  EXPECT_THROW(TagDetector{empty}, ArmlabError);
}

}  // namespace
}  // namespace armlab::vision
