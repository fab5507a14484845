#include "armlab/vision/calibration_check.hpp"

#include <algorithm>
#include <cmath>

#include "armlab/vision/projection.hpp"

namespace armlab::vision {

PoseError pose_error(const Transform& estimate, const Transform& truth) {
  const Eigen::AngleAxisd delta(Mat3(truth.linear().transpose() * estimate.linear()));
  return PoseError{(estimate.translation() - truth.translation()).norm(), std::abs(delta.angle())};
}

TagCentreCheck check_tag_centres(const ExtrinsicCalibration& calibration,
                                 const TagDetections& detections, const camera::BoardConfig& board,
                                 const camera::Frame& frame, int depth_window_px) {
  TagCentreCheck check;
  for (const TagFit& fit : calibration.tags) {
    const TagDetection* d = detections.find(fit.id);
    const camera::TagConfig* tag = board.find_tag(fit.id);
    if (d == nullptr || tag == nullptr) continue;
    const Vec3 centre = tag->T_world_tag.translation();
    TagCentreError e;
    e.id = fit.id;
    const auto on_plane = pixel_to_world_plane(d->centre_px.x(), d->centre_px.y(), centre.z(),
                                               frame.intrinsics, calibration.T_world_camera);
    if (on_plane) {
      e.on_plane_m = *on_plane - centre;
      check.max_xy_on_plane_m = std::max(check.max_xy_on_plane_m, e.on_plane_m.head<2>().norm());
    }
    if (!frame.depth_mm.empty()) {
      const auto depth =
          median_depth_mm(frame.depth_mm, d->centre_px.x(), d->centre_px.y(), depth_window_px);
      const auto p = depth ? pixel_to_world(d->centre_px.x(), d->centre_px.y(), *depth,
                                            frame.intrinsics, calibration.T_world_camera)
                           : std::nullopt;
      if (p) {
        e.with_depth_m = *p - centre;
        check.max_xy_with_depth_m =
            std::max(check.max_xy_with_depth_m, e.with_depth_m->head<2>().norm());
        check.max_z_with_depth_m =
            std::max(check.max_z_with_depth_m, std::abs(e.with_depth_m->z()));
      }
    }
    check.tags.push_back(e);
  }
  return check;
}

}  // namespace armlab::vision
