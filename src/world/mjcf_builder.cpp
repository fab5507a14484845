#include "world/mjcf_builder.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <iomanip>
#include <sstream>

#include "armlab/core/units.hpp"
#include "armlab/world/palette.hpp"

namespace armlab::sim {
namespace {

// Collision classes: arm links never touch each other (the real links clear at every reachable
// pose), everything else touches everything.
constexpr const char* kArmCollision = R"( contype="1" conaffinity="2")";
constexpr const char* kObjectCollision = R"( contype="2" conaffinity="3")";

class Xml {
 public:
  Xml() { out_ << std::setprecision(17); }
  std::ostringstream& out() { return out_; }
  std::string str() const { return out_.str(); }
  void vec(const char* name, const Vec3& v) {
    out_ << ' ' << name << "=\"" << v.x() << ' ' << v.y() << ' ' << v.z() << '"';
  }
  void quat(const Eigen::Quaterniond& q) {
    out_ << " quat=\"" << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << '"';
  }

 private:
  std::ostringstream out_;
};

void write_blocks(Xml& xml, const std::vector<BlockState>& blocks, const PhysicsParams& physics) {
  auto& o = xml.out();
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const auto& b = blocks[i];
    const double h = block_side_m(b.size) / 2.0;
    const LinearRgb rgb = block_albedo(b.colour);  // the camera's palette
    o << "    <body name=\"" << block_body_name(i) << "\"";
    xml.vec("pos", b.T_world_block.translation());
    xml.quat(Eigen::Quaterniond(b.T_world_block.rotation()));
    o << ">\n      <freejoint/>\n      <geom type=\"box\" size=\"" << h << ' ' << h << ' ' << h
      << "\" mass=\"" << block_mass_kg(b.size) << "\" friction=\"" << physics.block_friction
      << " 0.005 0.0001\" rgba=\"" << rgb.r << ' ' << rgb.g << ' ' << rgb.b << " 1\""
      << kObjectCollision << "/>\n    </body>\n";
  }
}

// Wood of the blocks' density, for the distractors' masses.
constexpr double kWoodDensity_kg_m3 =
    kLargeBlockMass_kg / (kLargeBlockSide_m * kLargeBlockSide_m * kLargeBlockSide_m);

void write_distractors(Xml& xml, const std::vector<DistractorState>& objects,
                       const PhysicsParams& physics) {
  auto& o = xml.out();
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto& d = objects[i];
    const LinearRgb rgb = block_albedo(d.colour);
    std::ostringstream look;
    look << std::setprecision(17) << " friction=\"" << physics.block_friction
         << " 0.005 0.0001\" rgba=\"" << rgb.r << ' ' << rgb.g << ' ' << rgb.b << " 1\""
         << kObjectCollision;
    o << "    <body name=\"" << distractor_body_name(i) << "\"";
    xml.vec("pos", d.T_world_object.translation());
    xml.quat(Eigen::Quaterniond(d.T_world_object.rotation()));
    o << ">\n      <freejoint/>\n";
    const double h = kDistractorHeight_m / 2.0;
    if (d.shape == DistractorShape::kCylinder) {
      const double mass =
          kWoodDensity_kg_m3 * kPi * kCylinderRadius_m * kCylinderRadius_m * kDistractorHeight_m;
      o << "      <geom type=\"cylinder\" size=\"" << kCylinderRadius_m << ' ' << h << "\" mass=\""
        << mass << "\"" << look.str() << "/>\n";
    } else {
      // Two legs either side of the opening and the lintel over it.
      const double leg = (kArchLength_m - kArchOpeningWidth_m) / 2.0;
      const double lintel = kDistractorHeight_m - kArchOpeningHeight_m;
      const double depth = kArchDepth_m / 2.0;
      const double leg_mass = kWoodDensity_kg_m3 * leg * kArchDepth_m * kArchOpeningHeight_m;
      const double lintel_mass = kWoodDensity_kg_m3 * kArchLength_m * kArchDepth_m * lintel;
      for (double side : {-1.0, 1.0}) {
        o << "      <geom type=\"box\" size=\"" << leg / 2 << ' ' << depth << ' '
          << kArchOpeningHeight_m / 2 << "\" pos=\"" << side * (kArchOpeningWidth_m + leg) / 2
          << " 0 " << -h + kArchOpeningHeight_m / 2 << "\" mass=\"" << leg_mass << "\""
          << look.str() << "/>\n";
      }
      o << "      <geom type=\"box\" size=\"" << kArchLength_m / 2 << ' ' << depth << ' '
        << lintel / 2 << "\" pos=\"0 0 " << h - lintel / 2 << "\" mass=\"" << lintel_mass << "\""
        << look.str() << "/>\n";
    }
    o << "    </body>\n";
  }
}

// A capsule from the body origin to `to` (body coordinates), or nothing if the link is too short.
void link_capsule(Xml& xml, const Vec3& to, double radius, double mass) {
  auto& o = xml.out();
  if (to.norm() < 1e-6 || radius <= 0.0) {
    o << "        <geom type=\"sphere\" size=\"0.02\" mass=\"" << mass << "\"" << kArmCollision
      << "/>\n";
    return;
  }
  o << "        <geom type=\"capsule\" size=\"" << radius << "\" fromto=\"0 0 0 " << to.x() << ' '
    << to.y() << ' ' << to.z() << "\" mass=\"" << mass << "\" rgba=\"0.1 0.1 0.1 1\""
    << kArmCollision << "/>\n";
}

void write_joint(Xml& xml, const ArmGeometry& arm, std::size_t j, const PhysicsParams& physics) {
  auto& o = xml.out();
  o << "        <joint name=\"" << arm.joint_names[j] << "\" type=\"hinge\"";
  xml.vec("axis", arm.axis_base[j]);
  o << " range=\"" << arm.min_rad[j] << ' ' << arm.max_rad[j] << "\" limited=\"true\" armature=\""
    << arm.armature_kg_m2[j] << "\" damping=\"" << physics.joint_damping_nm_s << "\"/>\n";
}

void write_gripper(Xml& xml, const ArmGeometry& arm, const Vec3& tool_local,
                   const PhysicsParams& physics) {
  auto& o = xml.out();
  const auto& s = arm.shapes;
  const Vec3 approach = tool_local.normalized();
  const Vec3 close = arm.axis_base[0].cross(approach).normalized();  // the fingers' travel axis
  const Vec3 up = approach.cross(close);
  Eigen::Matrix3d R;
  R.col(0) = approach;
  R.col(1) = close;
  R.col(2) = up;
  const Eigen::Quaterniond q(R);
  const double L = tool_local.norm();

  o << "        <geom type=\"box\" size=\"" << s.palm_length_m / 2 << ' ' << s.palm_half_width_m
    << ' ' << s.palm_half_height_m << "\"";
  xml.vec("pos", approach * (s.palm_length_m / 2));
  xml.quat(q);
  o << " mass=\"" << arm.masses.gripper_kg << "\" rgba=\"0.1 0.1 0.1 1\"" << kArmCollision
    << "/>\n";

  const double pad_centre = L + s.tip_past_tool_m - s.pad_length_m / 2;
  const double bar_x = pad_centre - s.pad_length_m / 2 - s.bar_half_thickness_m;
  o << "        <geom type=\"box\" size=\"" << s.bar_half_thickness_m << ' '
    << arm.gripper.finger_max_m + s.pad_thickness_m << ' ' << s.bar_half_height_m << "\"";
  xml.vec("pos", approach * bar_x);
  xml.quat(q);
  o << " mass=\"" << arm.masses.gripper_bar_kg << "\" rgba=\"0.15 0.15 0.15 1\"" << kArmCollision
    << "/>\n";
  o << "        <site name=\"" << kToolSite << "\" size=\"0.003\"";
  xml.vec("pos", tool_local);
  xml.quat(q);
  o << "/>\n";

  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? 1.0 : -1.0;
    o << "        <body name=\"" << (side == 0 ? kFingerLeft : kFingerRight) << "\"";
    xml.vec("pos", approach * pad_centre);
    xml.quat(q);
    o << ">\n          <joint name=\"" << (side == 0 ? kFingerLeft : kFingerRight)
      << "\" type=\"slide\" axis=\"0 " << sign << " 0\" range=\"" << arm.gripper.finger_min_m << ' '
      << arm.gripper.finger_max_m << "\" limited=\"true\" armature=\"" << arm.finger_armature_kg
      << "\" damping=\"0.5\"/>\n";
    o << "          <geom type=\"box\" size=\"" << s.pad_length_m / 2 << ' '
      << s.pad_thickness_m / 2 << ' ' << s.pad_half_height_m << "\" pos=\"0 "
      << sign * (s.pad_thickness_m / 2 - arm.gripper.pad_m) << " 0\" mass=\""
      << arm.masses.finger_kg << "\" friction=\"" << physics.pad_friction
      << " 0.005 0.0001\" solref=\""
      << std::max(physics.pad_contact_timeconst_s, 2.0 * physics.timestep_s)
      << " 1\" solmix=\"1000\" rgba=\"0.2 0.2 0.2 1\"" << kArmCollision << "/>\n        </body>\n";
  }
}

void write_arm(Xml& xml, const ArmGeometry& arm, const PhysicsParams& physics) {
  auto& o = xml.out();
  const auto& s = arm.shapes;
  o << "    <body name=\"base\"";
  xml.vec("pos", arm.T_world_base.translation());
  xml.quat(Eigen::Quaterniond(arm.T_world_base.rotation()));
  o << ">\n";
  const Vec3 base_top = arm.point_base_m[0];
  o << "      <geom type=\"cylinder\" size=\"" << s.base_radius_m << ' ' << base_top.z() / 2
    << "\" pos=\"0 0 " << base_top.z() / 2 << "\" mass=\"" << arm.masses.base_kg
    << "\" rgba=\"0.1 0.1 0.1 1\"" << kArmCollision << "/>\n";

  const double link_mass[kNumJoints] = {arm.masses.shoulder_kg, arm.masses.upper_arm_kg,
                                        arm.masses.forearm_kg, arm.masses.wrist_kg, 0.0};
  Vec3 parent = Vec3::Zero();
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    const Vec3 here = arm.point_base_m[j];
    o << "      <body name=\"link_" << arm.joint_names[j] << "\"";
    xml.vec("pos", here - parent);
    o << ">\n";
    write_joint(xml, arm, j, physics);
    if (j + 1 < kNumJoints) {
      link_capsule(xml, arm.point_base_m[j + 1] - here, s.link_radius_m[j], link_mass[j]);
    } else {
      write_gripper(xml, arm, arm.tool_point_base_m - here, physics);
    }
    parent = here;
  }
  for (std::size_t j = 0; j < kNumJoints; ++j) o << "      </body>\n";
  o << "    </body>\n";
}

void write_actuators(Xml& xml, const ArmGeometry& arm) {
  auto& o = xml.out();
  o << "  <equality>\n    <joint joint1=\"" << kFingerRight << "\" joint2=\"" << kFingerLeft
    << "\" polycoef=\"0 1 0 0 0\"/>\n  </equality>\n  <actuator>\n";
  for (std::size_t j = 0; j < kNumJoints; ++j) {
    o << "    <motor name=\"" << joint_actuator_name(arm.joint_names[j]) << "\" joint=\""
      << arm.joint_names[j] << "\" gear=\"1\"/>\n";
  }
  for (const char* finger : {kFingerLeft, kFingerRight}) {
    o << "    <motor name=\"" << joint_actuator_name(finger) << "\" joint=\"" << finger
      << "\" gear=\"1\"/>\n";
  }
  o << "  </actuator>\n";
}

}  // namespace

std::string block_body_name(std::size_t index) {
  return "block" + std::to_string(index);
}
std::string distractor_body_name(std::size_t index) {
  return "distractor" + std::to_string(index);
}
std::string joint_actuator_name(const std::string& joint) {
  return "motor_" + joint;
}

std::string build_mjcf(const std::optional<ArmGeometry>& arm, const std::vector<BlockState>& blocks,
                       const std::vector<DistractorState>& distractors,
                       const PhysicsParams& physics) {
  Xml xml;
  auto& o = xml.out();
  o << "<mujoco model=\"armlab_workcell\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"true\"/>\n"
    << "  <option timestep=\"" << physics.timestep_s
    << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\" impratio=\""
    << physics.friction_impedance_ratio << "\"/>\n"
    << "  <size njmax=\"" << 400 + 40 * (blocks.size() + distractors.size()) << "\" nconmax=\""
    << 100 + 16 * (blocks.size() + distractors.size()) << "\"/>\n"
    << "  <worldbody>\n"
    << "    <geom name=\"board\" type=\"plane\" pos=\"0 0.15 0\" size=\"0.5 0.325 0.01\" "
       "friction=\""
    << physics.board_friction
    << " 0.005 0.0001\" rgba=\"0.8 0.8 0.8 1\" contype=\"2\" conaffinity=\"0\"/>\n";
  write_blocks(xml, blocks, physics);
  write_distractors(xml, distractors, physics);
  if (arm) write_arm(xml, *arm, physics);
  o << "  </worldbody>\n";
  if (arm) write_actuators(xml, *arm);
  o << "</mujoco>\n";
  return xml.str();
}

}  // namespace armlab::sim
