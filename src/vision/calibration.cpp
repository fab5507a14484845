#include "armlab/vision/calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "armlab/core/errors.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {
namespace {

constexpr int kMaxDepthWindow = 8;

std::string id_list(const std::vector<int>& ids) {
  std::string s;
  for (int id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
  return s.empty() ? "none" : s;
}

std::string fixed(double value, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::vector<int> board_ids(const camera::BoardConfig& board) {
  std::vector<int> ids;
  for (const auto& t : board.tags) ids.push_back(t.id);
  return ids;
}

// What the detector saw, for the messages: "saw tags 1, 3 of the board's 1, 2, 3, 4".
std::string seen_summary(const TagDetections& detections, const camera::BoardConfig& board) {
  std::vector<int> seen, missing;
  for (const auto& t : board.tags)
    (detections.find(t.id) != nullptr ? seen : missing).push_back(t.id);
  std::string s = "saw " + std::to_string(seen.size()) + " of the board's " +
                  std::to_string(board.tags.size()) + " tags (seen: " + id_list(seen) +
                  "; missing: " + id_list(missing) + ")";
  if (!detections.repeated_ids.empty())
    s += "; decoded more than once and ignored: " + id_list(detections.repeated_ids);
  if (detections.weak > 0)
    s += "; " + std::to_string(detections.weak) + " decode(s) too weak to use";
  return s;
}

bool coplanar_board(const camera::BoardConfig& board, const TagDetections& detections) {
  // board.yaml's tags lie flat (only a yaw), so their corners are coplanar when the centres share
  // z.
  std::optional<double> z;
  for (const auto& d : detections.tags) {
    const double tz = board.find_tag(d.id)->T_world_tag.translation().z();
    if (z && std::abs(tz - *z) > 1e-9) return false;
    z = tz;
  }
  return true;
}

int opencv_flag(PnpSolver solver, bool coplanar) {
  switch (solver) {
    case PnpSolver::kIppe:
      return cv::SOLVEPNP_IPPE;
    case PnpSolver::kSqpnp:
      return cv::SOLVEPNP_SQPNP;
    case PnpSolver::kIterative:
      return cv::SOLVEPNP_ITERATIVE;
    case PnpSolver::kAuto:
      break;
  }
  return coplanar ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_SQPNP;
}

Transform to_transform(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Mat3 R;
  Vec3 t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  return make_transform(R, t);
}

// A tag corner for the joint fit: its world point and where the image shows it, undistorted.
struct CornerObservation {
  Vec3 world = Vec3::Zero();
  Eigen::Vector2d seen_normalised = Eigen::Vector2d::Zero();
};

using Pose6 = Eigen::Matrix<double, 6, 1>;

// A small motion (rotation vector, then translation) applied on the left of T_camera_world.
Transform perturbed(const Transform& T_camera_world, const Pose6& delta) {
  const double angle = delta.head<3>().norm();
  const Mat3 R = angle > 0.0 ? Eigen::AngleAxisd(angle, delta.head<3>() / angle).toRotationMatrix()
                             : Mat3::Identity();
  return make_transform(R * T_camera_world.linear(),
                        R * T_camera_world.translation() + delta.tail<3>());
}

// Residuals in px of the pinhole (fx for x and the grid, fy for y): each corner's two, then each
// grid point's distance from its line times its weight. Nothing when a point falls behind.
std::optional<Eigen::VectorXd> joint_residuals(const Transform& T_camera_world,
                                               const std::vector<CornerObservation>& corners,
                                               const std::vector<GridObservation>& grid,
                                               const std::vector<double>& weights,
                                               const camera::Intrinsics& k) {
  Eigen::VectorXd r(static_cast<Eigen::Index>(2 * corners.size() + grid.size()));
  Eigen::Index i = 0;
  for (const auto& c : corners) {
    const Vec3 p = T_camera_world * c.world;
    if (!(p.z() > 0.0)) return std::nullopt;
    r[i++] = k.fx_px * (p.x() / p.z() - c.seen_normalised.x());
    r[i++] = k.fy_px * (p.y() / p.z() - c.seen_normalised.y());
  }
  for (std::size_t g = 0; g < grid.size(); ++g) {
    const auto d = grid_residual(grid[g], T_camera_world);
    if (!d) return std::nullopt;
    r[i++] = weights[g] * k.fx_px * *d;
  }
  return r;
}

// Gauss-Newton with a little damping on the joint residuals (numeric Jacobian: six parameters).
Transform solve_joint(Transform T, const std::vector<CornerObservation>& corners,
                      const std::vector<GridObservation>& grid, const std::vector<double>& weights,
                      const camera::Intrinsics& k) {
  constexpr double kStep = 1e-7;
  for (int iteration = 0; iteration < 6; ++iteration) {
    const auto r0 = joint_residuals(T, corners, grid, weights, k);
    if (!r0) return T;
    Eigen::MatrixXd J(r0->size(), 6);
    for (int j = 0; j < 6; ++j) {
      Pose6 delta = Pose6::Zero();
      delta[j] = kStep;
      const auto r = joint_residuals(perturbed(T, delta), corners, grid, weights, k);
      if (!r) return T;
      J.col(j) = (*r - *r0) / kStep;
    }
    Eigen::Matrix<double, 6, 6> H = J.transpose() * J;
    H.diagonal() *= 1.0 + 1e-6;
    const Pose6 step = H.ldlt().solve(-J.transpose() * *r0);
    const Transform next = perturbed(T, step);
    const auto r1 = joint_residuals(next, corners, grid, weights, k);
    if (!r1 || r1->squaredNorm() > r0->squaredNorm()) return T;
    T = next;
    if (step.norm() < 1e-8) break;  // 10 nm, 10 nrad
  }
  return T;
}

// The tags' pose refined with the board's grid lines: search about the lines' projections, fit,
// and search again closer, each time weighting the points by how far they sit from their line
// (Huber) and dropping the ones far off (a block's or the arm's edge). Returns the pose
// (T_camera_world) and the points kept, or nothing when too few lines were found.
struct GridFit {
  Transform T_camera_world = Transform::Identity();
  int points = 0;
  double rms_px = 0.0;
};

std::optional<GridFit> refine_with_grid(const Transform& T_camera_world_tags,
                                        const std::vector<CornerObservation>& corners,
                                        const std::vector<Vec3>& anchors, const cv::Mat& grey,
                                        const camera::BoardConfig& board,
                                        const camera::Intrinsics& k,
                                        const BoardGridOptions& options) {
  constexpr double kHuberPx = 0.5;
  constexpr double kRejectPx = 1.5;
  constexpr int kMinPassPoints = 12;
  constexpr double kWholeBoardM = 1e3;
  Transform T = T_camera_world_tags;
  std::vector<GridObservation> grid;
  std::vector<double> weights;
  // Near the tags first, where their pose is good, then the whole board, searching closer each
  // time. A pass that finds too few points leaves the pose for the next.
  struct Pass {
    double search_px, within_m;
  };
  // A line's centre comes from its dark core wherever the search window finds it, so a closer
  // search after the whole board's would find the same points.
  const std::array<Pass, 3> passes{Pass{options.search_px, 0.15}, Pass{4.0, 0.3},
                                   Pass{3.0, kWholeBoardM}};
  for (const Pass& pass : passes) {
    grid = find_grid_points(grey, board, k, T.inverse(), options, pass.search_px, anchors,
                            pass.within_m);
    if (static_cast<int>(grid.size()) < kMinPassPoints) continue;
    weights.assign(grid.size(), 1.0);
    for (int reweight = 0; reweight < 2; ++reweight) {
      for (std::size_t g = 0; g < grid.size(); ++g) {
        const auto d = grid_residual(grid[g], T);
        const double px = d ? std::abs(*d) * k.fx_px : 1e9;
        weights[g] = px > kRejectPx ? 0.0 : px > kHuberPx ? std::sqrt(kHuberPx / px) : 1.0;
      }
      T = solve_joint(T, corners, grid, weights, k);
    }
  }
  GridFit fit;
  fit.T_camera_world = T;
  double sum_sq = 0.0;
  for (const auto& o : grid) {
    const auto d = grid_residual(o, T);
    if (!d || std::abs(*d) * k.fx_px > kRejectPx) continue;
    sum_sq += (*d * k.fx_px) * (*d * k.fx_px);
    ++fit.points;
  }
  if (fit.points < options.min_points) return std::nullopt;
  fit.rms_px = std::sqrt(sum_sq / fit.points);
  return fit;
}

// RMS over every board tag corner detected of its distance from its projection through the pose.
double tag_rms_px(const TagDetections& detections, const camera::BoardConfig& board,
                  const camera::Intrinsics& k, const Transform& T_world_camera) {
  double sum_sq = 0.0;
  int n = 0;
  for (const auto& d : detections.tags) {
    const camera::TagConfig* tag = board.find_tag(d.id);
    if (tag == nullptr) continue;
    const auto corners = camera::tag_corners_world(*tag);
    for (int c = 0; c < 4; ++c) {
      const auto px = world_to_pixel(corners[c], k, T_world_camera);
      sum_sq += px ? (*px - d.corners_px[c]).squaredNorm() : 1e12;
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum_sq / n) : 0.0;
}
}  // namespace

void CalibrationOptions::validate() const {
  auto fail = [](const std::string& field, double value, const std::string& limit) {
    throw ArmlabError("calibration option " + field + " = " + fixed(value, 3) + ": " + limit);
  };
  if (min_tags < 1)
    fail("min_tags", min_tags, "must be 1 or more (one tag's four corners fix a pose, badly)");
  if (min_tags_with_grid < 1) fail("min_tags_with_grid", min_tags_with_grid, "must be 1 or more");
  if (!(max_rms_px > 0.0)) fail("max_rms_px", max_rms_px, "must be above 0 px");
  if (!(max_depth_disagreement_mm >= 0.0))
    fail("max_depth_disagreement_mm", max_depth_disagreement_mm, "must be 0 (off) or more");
  if (depth_window_px < 0 || depth_window_px > kMaxDepthWindow) {
    fail("depth_window_px", depth_window_px, "must be 0.." + std::to_string(kMaxDepthWindow));
  }
  grid.validate();
}

std::optional<double> median_depth_mm(const cv::Mat& depth_mm, double u_px, double v_px,
                                      int half_window_px) {
  const int n = std::clamp(half_window_px, 0, kMaxDepthWindow);
  const int centre_u = static_cast<int>(std::lround(u_px));
  const int centre_v = static_cast<int>(std::lround(v_px));
  std::array<std::uint16_t, (2 * kMaxDepthWindow + 1) * (2 * kMaxDepthWindow + 1)> values{};
  std::size_t count = 0;
  for (int v = std::max(0, centre_v - n); v <= std::min(depth_mm.rows - 1, centre_v + n); ++v) {
    const auto* row = depth_mm.ptr<std::uint16_t>(v);
    for (int u = std::max(0, centre_u - n); u <= std::min(depth_mm.cols - 1, centre_u + n); ++u) {
      if (row[u] != 0) values[count++] = row[u];
    }
  }
  if (count == 0) return std::nullopt;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(count / 2);
  std::nth_element(values.begin(), mid, values.begin() + static_cast<std::ptrdiff_t>(count));
  return static_cast<double>(*mid);
}

namespace {

// Both overloads: the tags' pose, refined with the grid lines when `colour` is given.
Result<ExtrinsicCalibration> solve_extrinsics(const TagDetections& detections,
                                              const camera::BoardConfig& board,
                                              const camera::Intrinsics& k,
                                              const CalibrationOptions& options,
                                              const cv::Mat* colour) {
  options.validate();
  const std::string what = "camera calibration: ";
  if (options.refuse_unknown_tags && !detections.unknown_ids.empty()) {
    return make_error(
        what + "decoded tag id(s) " + id_list(detections.unknown_ids) +
        " that board.yaml does not list (its ids: " + id_list(board_ids(board)) + "); " +
        seen_summary(detections, board) +
        ". Fix the ids in board.yaml's tags.list to match the printed tags, or take the stray tags "
        "off the board");
  }
  const bool grid_possible = colour != nullptr && !colour->empty() && options.grid.pitch_m > 0.0;
  const int needed =
      grid_possible ? std::min(options.min_tags, options.min_tags_with_grid) : options.min_tags;
  const int seen = static_cast<int>(detections.tags.size());
  if (seen < needed) {
    return make_error(what + seen_summary(detections, board) + "; at least " +
                      std::to_string(needed) +
                      " are needed. Uncover the missing tags (blocks, the arm, a hand in the way), "
                      "check that they "
                      "are in the camera's view and lit, then calibrate again");
  }

  std::vector<cv::Point3d> world;
  std::vector<cv::Point2d> image;
  for (const auto& d : detections.tags) {
    const camera::TagConfig* tag = board.find_tag(d.id);
    if (tag == nullptr) continue;
    const auto corners = camera::tag_corners_world(*tag);
    for (int c = 0; c < 4; ++c) {
      world.emplace_back(corners[c].x(), corners[c].y(), corners[c].z());
      // PnP on the pinhole: the corner where an ideal lens would have put it.
      const Eigen::Vector2d n = k.normalised(d.corners_px[c].x(), d.corners_px[c].y());
      image.emplace_back(k.fx_px * n.x() + k.cx_px, k.fy_px * n.y() + k.cy_px);
    }
  }
  const cv::Matx33d K(k.fx_px, 0.0, k.cx_px, 0.0, k.fy_px, k.cy_px, 0.0, 0.0, 1.0);
  const bool coplanar = coplanar_board(board, detections);
  if (options.solver == PnpSolver::kIppe && !coplanar) {
    return make_error(
        what +
        "the IPPE solver needs the tags on one plane, but board.yaml raises some; use the auto or "
        "SQPnP solver");
  }
  cv::Mat rvec, tvec;
  bool solved = false;
  try {
    solved = cv::solvePnP(world, image, K, cv::noArray(), rvec, tvec, false,
                          opencv_flag(options.solver, coplanar));
    if (solved && options.refine_lm)
      cv::solvePnPRefineLM(world, image, K, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception& e) {
    return make_error(what + "OpenCV's PnP failed on " + std::to_string(world.size()) +
                      " corners (" + e.what() + "); " + seen_summary(detections, board));
  }
  if (!solved) {
    return make_error(what + "OpenCV's PnP found no pose for " + std::to_string(world.size()) +
                      " corners; " + seen_summary(detections, board) +
                      ". Check board.yaml's tag positions");
  }

  ExtrinsicCalibration cal;
  const Transform T_camera_world = to_transform(rvec, tvec);
  cal.T_world_camera = T_camera_world.inverse();
  if (colour != nullptr && !colour->empty() && options.grid.pitch_m > 0.0) {
    cv::Mat grey = *colour;
    if (colour->type() == CV_8UC3) cv::cvtColor(*colour, grey, cv::COLOR_BGR2GRAY);
    std::vector<CornerObservation> corners;
    for (std::size_t i = 0; i < world.size(); ++i) {
      corners.push_back(CornerObservation{
          Vec3(world[i].x, world[i].y, world[i].z),
          Eigen::Vector2d((image[i].x - k.cx_px) / k.fx_px, (image[i].y - k.cy_px) / k.fy_px)});
    }
    if (grey.type() == CV_8UC1) {
      std::vector<Vec3> anchors;
      for (const auto& d : detections.tags) {
        if (const camera::TagConfig* tag = board.find_tag(d.id))
          anchors.emplace_back(tag->T_world_tag.translation());
      }
      // One tag's four corners leave IPPE two poses to choose from, by a fraction of a pixel;
      // the grid tells them apart (the wrong one finds few lines).
      std::vector<Transform> starts{T_camera_world};
      if (detections.tags.size() == 1 && coplanar) {
        std::vector<cv::Mat> rvecs, tvecs;
        try {
          cv::solvePnPGeneric(world, image, K, cv::noArray(), rvecs, tvecs, false,
                              cv::SOLVEPNP_IPPE);
        } catch (const cv::Exception&) {
          rvecs.clear();
        }
        for (std::size_t i = 0; i < rvecs.size() && i < tvecs.size(); ++i)
          starts.push_back(to_transform(rvecs[i], tvecs[i]));
      }
      std::optional<GridFit> best;
      for (const Transform& start : starts) {
        const auto fit = refine_with_grid(start, corners, anchors, grey, board, k, options.grid);
        // Kept only when the tags agree with it.
        if (!fit ||
            tag_rms_px(detections, board, k, fit->T_camera_world.inverse()) > options.max_rms_px) {
          continue;
        }
        if (!best || fit->points > best->points) best = fit;
      }
      if (best) {
        ExtrinsicCalibration refined;
        refined.T_world_camera = best->T_camera_world.inverse();
        refined.grid_points = best->points;
        refined.grid_rms_px = best->rms_px;
        cal = refined;
      }
    }
  }
  if (seen < options.min_tags && cal.grid_points == 0) {
    return make_error(what + seen_summary(detections, board) + "; with fewer than " +
                      std::to_string(options.min_tags) +
                      " the board's grid lines must fix the pose, and too few of them were found "
                      "where the tags put them. Uncover the missing tags (blocks, the arm, a hand "
                      "in the way), check that the board is lit, then calibrate again");
  }
  double sum_sq = 0.0;
  const TagFit* worst = nullptr;
  for (const auto& d : detections.tags) {
    const camera::TagConfig* tag = board.find_tag(d.id);
    if (tag == nullptr) continue;
    const auto corners = camera::tag_corners_world(*tag);
    double tag_sq = 0.0;
    for (int c = 0; c < 4; ++c) {
      const auto px = world_to_pixel(corners[c], k, cal.T_world_camera);
      // A corner behind the camera cannot fit; count it as far off.
      tag_sq += px ? (*px - d.corners_px[c]).squaredNorm() : 1e12;
    }
    sum_sq += tag_sq;
    cal.tags.push_back(TagFit{d.id, std::sqrt(tag_sq / 4.0), std::nullopt});
  }
  for (const auto& t : cal.tags) {
    if (worst == nullptr || t.reprojection_rms_px > worst->reprojection_rms_px) worst = &t;
  }
  cal.tags_used = static_cast<int>(cal.tags.size());
  cal.reprojection_rms_px = std::sqrt(sum_sq / static_cast<double>(4 * cal.tags_used));
  if (!(cal.reprojection_rms_px <= options.max_rms_px)) {
    return make_error(
        what + "the tag corners do not fit one camera pose: reprojection RMS " +
        fixed(cal.reprojection_rms_px, 2) + " px over " + std::to_string(cal.tags_used) +
        " tags exceeds " + fixed(options.max_rms_px, 2) + " px (worst: tag " +
        std::to_string(worst->id) + " at " + fixed(worst->reprojection_rms_px, 2) +
        " px). Check board.yaml's tag ids, centres and size against the board, and camera.yaml's "
        "intrinsics, then calibrate again");
  }
  return cal;
}

}  // namespace

Result<ExtrinsicCalibration> calibrate_extrinsics(const TagDetections& detections,
                                                  const camera::BoardConfig& board,
                                                  const camera::Intrinsics& intrinsics,
                                                  const CalibrationOptions& options) {
  return solve_extrinsics(detections, board, intrinsics, options, nullptr);
}

Result<ExtrinsicCalibration> calibrate_extrinsics(const TagDetections& detections,
                                                  const camera::BoardConfig& board,
                                                  const camera::Frame& frame,
                                                  const CalibrationOptions& options) {
  Result<ExtrinsicCalibration> result =
      solve_extrinsics(detections, board, frame.intrinsics, options, &frame.color_bgr);
  if (!result || frame.depth_mm.empty()) return result;
  ExtrinsicCalibration cal = std::move(result).value();
  std::vector<double> disagreement;
  for (TagFit& fit : cal.tags) {
    const TagDetection* d = detections.find(fit.id);
    const std::optional<double> measured = median_depth_mm(
        frame.depth_mm, d->centre_px.x(), d->centre_px.y(), options.depth_window_px);
    if (!measured) continue;
    const Vec3 centre = board.find_tag(fit.id)->T_world_tag.translation();
    fit.depth_residual_mm = *measured - world_depth_mm(centre, cal.T_world_camera);
    disagreement.push_back(std::abs(*fit.depth_residual_mm));
  }
  if (disagreement.empty()) return cal;
  const auto mid = disagreement.begin() + static_cast<std::ptrdiff_t>(disagreement.size() / 2);
  std::nth_element(disagreement.begin(), mid, disagreement.end());
  cal.depth_disagreement_mm = *mid;
  if (options.max_depth_disagreement_mm > 0.0 && *mid > options.max_depth_disagreement_mm) {
    return make_error("camera calibration: the depth image disagrees with the solved pose by " +
                      fixed(*mid, 1) + " mm at the tags (median over " +
                      std::to_string(disagreement.size()) + "; limit " +
                      fixed(options.max_depth_disagreement_mm, 1) +
                      " mm). Check board.yaml's tag size and camera.yaml's intrinsics and depth "
                      "unit, then calibrate "
                      "again");
  }
  return cal;
}

}  // namespace armlab::vision
