#include "armlab/vision/arm_mask.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "armlab/core/errors.hpp"
#include "armlab/kinematics/forward.hpp"
#include "armlab/vision/projection.hpp"

namespace armlab::vision {
namespace {

// Circles along each capsule this far apart (a fraction of the thinnest radius keeps the outline
// smooth).
constexpr double kSampleStepM = 0.008;

void require_positive(double value, const char* field) {
  if (!(value > 0.0)) {
    throw ArmlabError(std::string("vision: arm_mask.") + field + " must be > 0 m (it is " +
                      std::to_string(value) + ")");
  }
}

}  // namespace

void ArmMaskOptions::validate() const {
  require_positive(base_radius_m, "base_radius");
  require_positive(base_height_m, "base_height");
  require_positive(link_radius_m, "link_radius");
  require_positive(gripper_radius_m, "gripper_radius");
  if (!(margin_m >= 0.0)) throw ArmlabError("vision: arm_mask.margin must be >= 0 m");
  if (!(finger_reach_m >= 0.0)) throw ArmlabError("vision: arm_mask.finger_reach must be >= 0 m");
}

ArmMask::ArmMask(const kinematics::RobotModel& robot, const ArmMaskOptions& options)
    : robot_(robot), options_(options) {
  options_.validate();
}

void ArmMask::draw(const kinematics::JointArray& q_rad, const camera::Intrinsics& k,
                   const Transform& T_world_camera, cv::Mat& mask) const {
  mask.create(k.height_px, k.width_px, CV_8UC1);
  mask.setTo(0);
  const kinematics::FkFrames fk = kinematics::fk_pox_frames(robot_, q_rad);
  const Transform& T_world_base = robot_.T_world_base;
  const Vec3 base = T_world_base.translation();
  const Vec3 up = T_world_base.linear().col(2);

  auto capsule = [&](const Vec3& a, const Vec3& b, double radius_m) {
    const double r = radius_m + options_.margin_m;
    const double length = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(length / kSampleStepM)));
    for (int i = 0; i <= steps; ++i) {
      const Vec3 p = a + (b - a) * (static_cast<double>(i) / steps);
      const auto px = world_to_pixel(p, k, T_world_camera);
      if (!px) continue;
      const Vec3 p_camera = T_world_camera.inverse() * p;
      const double radius_px = k.fx_px * r / p_camera.z();
      cv::circle(
          mask,
          cv::Point(static_cast<int>(std::lround(px->x())), static_cast<int>(std::lround(px->y()))),
          std::max(1, static_cast<int>(std::ceil(radius_px))), cv::Scalar(255), cv::FILLED,
          cv::LINE_8);
    }
  };

  capsule(base, base + up * options_.base_height_m, options_.base_radius_m);
  Vec3 previous = base + up * options_.base_height_m;
  for (std::size_t j = 1; j < kinematics::kNumJoints; ++j) {
    const Vec3 joint = T_world_base * fk.T_base_joint[j].translation();
    capsule(previous, joint, options_.link_radius_m);
    previous = joint;
  }
  const Transform T_world_tool = T_world_base * fk.T_base_tool;
  const Vec3 tool = T_world_tool.translation();
  capsule(previous, tool, options_.link_radius_m);
  // The gripper: palm and fingers around the tool point, along the approach axis (tool x).
  const Vec3 approach = T_world_tool.linear().col(0);
  capsule(tool - approach * 0.05, tool + approach * options_.finger_reach_m,
          options_.gripper_radius_m);
}

}  // namespace armlab::vision
