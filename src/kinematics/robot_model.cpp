#include "armlab/kinematics/robot_model.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include "armlab/kinematics/forward.hpp"

namespace armlab::kinematics {
namespace {

using config::Map;
using config::Value;

const std::vector<std::string> kServoModels{"XM430-W350", "XL430-W250"};
const std::array<const char*, kNumJoints> kJointNames{"waist", "shoulder", "elbow", "wrist_angle",
                                                      "wrist_rotate"};

ServoRef read_servo(const Value& value) {
  Map m = value.map();
  ServoRef s;
  s.id = static_cast<int>(m.required("id").integer_in(0, 252));
  s.model = m.required("model").choice(kServoModels);
  s.reverse = m.boolean_or("reverse", false);
  m.finish();
  return s;
}

JointLimits read_limits(const Value& value) {
  Map m = value.map();
  JointLimits l;
  l.min_rad = m.required("min").number_in(Quantity::kAngle, -2 * kPi, 2 * kPi);
  l.max_rad = m.required("max").number_in(Quantity::kAngle, -2 * kPi, 2 * kPi);
  l.velocity_rad_s = m.required("velocity").number_in(Quantity::kAngularVelocity, 1e-3, 20.0);
  l.acceleration_rad_s2 =
      m.required("acceleration").number_in(Quantity::kAngularAcceleration, 1e-3, 200.0);
  l.jerk_rad_s3 = m.required("jerk").number_in(Quantity::kAngularJerk, 1e-3, 10000.0);
  if (l.min_rad >= l.max_rad) value.error("min must be below max");
  m.finish();
  return l;
}

JointSpec read_joint(const Value& value) {
  Map m = value.map();
  JointSpec j;
  j.name = m.required("name").string();
  Value servo_value = m.required("servo");
  {
    Map s = servo_value.map();
    j.servo.id = static_cast<int>(s.required("id").integer_in(0, 252));
    j.servo.model = s.required("model").choice(kServoModels);
    j.servo.reverse = s.boolean_or("reverse", false);
    if (auto shadow = s.optional("shadow")) {
      Map sh = shadow->map();
      ServoRef shadow_ref;
      shadow_ref.id = static_cast<int>(sh.required("id").integer_in(0, 252));
      shadow_ref.model = sh.string_or("model", j.servo.model);
      shadow_ref.reverse = sh.boolean_or("reverse", false);
      sh.finish();
      j.shadow = shadow_ref;
    }
    s.finish();
  }
  const auto direction = m.optional("direction");
  j.direction = direction ? static_cast<int>(direction->integer()) : 1;
  if (direction && j.direction != 1 && j.direction != -1)
    direction->error("direction must be 1 or -1");
  j.zero_offset_rad = m.number_or("zero_offset", Quantity::kAngle, 0.0);
  j.limits = read_limits(m.required("limits"));
  m.finish();
  return j;
}

GripperSpec read_gripper(const Value& value) {
  Map m = value.map();
  GripperSpec g;
  g.servo = read_servo(m.required("servo"));
  g.horn_radius_m = m.required("horn_radius").number_in(Quantity::kLength, 1e-3, 0.1);
  g.link_length_m = m.required("link_length").number_in(Quantity::kLength, 1e-3, 0.1);
  g.finger_min_m = m.required("finger_min").number_in(Quantity::kLength, 0.0, 0.1);
  g.finger_max_m = m.required("finger_max").number_in(Quantity::kLength, 0.0, 0.1);
  if (auto pad = m.optional("finger_pad")) g.pad_m = pad->number_in(Quantity::kLength, 0.0, 0.015);
  g.grasp_pwm = static_cast<int>(m.required("grasp_pwm").integer_in(1, 885));
  g.stall_velocity_rad_s =
      m.required("stall_velocity").number_in(Quantity::kAngularVelocity, 0.0, 10.0);
  if (g.finger_min_m >= g.finger_max_m) value.error("finger_min must be below finger_max");
  if (g.link_length_m <= g.horn_radius_m) value.error("link_length must exceed horn_radius");
  m.finish();
  return g;
}

JointArray read_joint_array(const Value& value) {
  const auto v = value.numbers(Quantity::kAngle, kNumJoints);
  JointArray q{};
  for (std::size_t i = 0; i < kNumJoints; ++i) q[i] = v[i];
  return q;
}

PoxModel read_pox(const Value& value) {
  Map m = value.map();
  PoxModel pox;
  pox.M_base_wrist = config::read_transform(m.required("M"));
  const Value screws = m.required("screws");
  const auto list = screws.list();
  if (screws.is_list() && list.size() != kNumJoints) {
    screws.error("expected " + std::to_string(kNumJoints) + " screw axes, got " +
                 std::to_string(list.size()));
  }
  for (std::size_t i = 0; i < list.size() && i < kNumJoints; ++i) {
    const auto s = list[i].numbers(Quantity::kDimensionless, 6);
    pox.screws[i].w = Vec3(s[0], s[1], s[2]);
    pox.screws[i].v = Vec3(s[3], s[4], s[5]);
    if (list[i].is_list() && std::abs(pox.screws[i].w.norm() - 1.0) > 1e-9) {
      list[i].error("the rotation part [wx, wy, wz] must be a unit vector");
    }
    if (list[i].is_list() && std::abs(pox.screws[i].w.dot(pox.screws[i].v)) > 1e-9) {
      list[i].error("a revolute screw needs v perpendicular to w (v = -w x q)");
    }
  }
  m.finish();
  return pox;
}

DhModel read_dh(const Value& dh_value, const Value& wrist_value) {
  DhModel dh;
  const auto rows = dh_value.list();
  if (dh_value.is_list() && rows.size() != kNumJoints) {
    dh_value.error("expected " + std::to_string(kNumJoints) + " DH rows, got " +
                   std::to_string(rows.size()));
  }
  for (std::size_t i = 0; i < rows.size() && i < kNumJoints; ++i) {
    Map r = rows[i].map();
    dh.rows[i].a_m = r.required("a").number(Quantity::kLength);
    dh.rows[i].alpha_rad = r.required("alpha").number(Quantity::kAngle);
    dh.rows[i].d_m = r.required("d").number(Quantity::kLength);
    dh.rows[i].theta_offset_rad = r.number_or("theta_offset", Quantity::kAngle, 0.0);
    r.finish();
  }
  dh.T_dh_wrist = config::read_transform(wrist_value);
  return dh;
}

// The analytic IK assumes the RX200's structure: waist about z, three parallel pitch axes (y) in
// the arm's vertical plane, the shoulder on the waist axis, and a wrist-rotate axis along the tool.
bool derive_chain(const PoxModel& pox, PlanarChain& chain, std::string& why) {
  const Vec3 z = Vec3::UnitZ(), y = Vec3::UnitY(), x = Vec3::UnitX();
  const auto& s = pox.screws;
  constexpr double kTol = 1e-9;
  if ((s[0].w - z).norm() > kTol) return why = "the waist axis must be +z", false;
  for (int i = 1; i <= 3; ++i) {
    if ((s[i].w - y).norm() > kTol) return why = "joints 2-4 must turn about +y", false;
  }
  if ((s[4].w - x).norm() > kTol) return why = "the wrist-rotate axis must be +x", false;
  const Vec3 shoulder = s[1].point(), elbow = s[2].point(), wrist_rotate = s[4].point();
  const Vec3 wrist = pox.M_base_wrist.translation();
  if (std::hypot(shoulder.x(), shoulder.y()) > kTol)
    return why = "the shoulder axis must cross the waist axis", false;
  if (std::abs(s[0].point().x()) > kTol || std::abs(s[0].point().y()) > kTol) {
    return why = "the waist axis must pass through the base origin", false;
  }
  if ((s[3].point() - Vec3(wrist.x(), 0, wrist.z())).norm() > kTol || std::abs(wrist.y()) > kTol) {
    return why = "M must sit on the wrist-angle axis, in the arm's plane", false;
  }
  if (std::abs(wrist_rotate.y()) > kTol || std::abs(wrist_rotate.z() - wrist.z()) > kTol) {
    return why = "the wrist-rotate axis must pass through the wrist point", false;
  }
  if (!pox.M_base_wrist.linear().isIdentity(kTol))
    return why = "M's rotation must be identity", false;
  const double ur = elbow.x() - shoulder.x(), uz = elbow.z() - shoulder.z();
  const double fr = wrist.x() - elbow.x(), fz = wrist.z() - elbow.z();
  chain.shoulder_z_m = shoulder.z();
  chain.upper_length_m = std::hypot(ur, uz);
  chain.upper_angle_rad = std::atan2(uz, ur);
  chain.fore_length_m = std::hypot(fr, fz);
  chain.fore_angle_rad = std::atan2(fz, fr);
  if (chain.upper_length_m < 1e-3 || chain.fore_length_m < 1e-3)
    return why = "links must be longer than 1 mm", false;
  return true;
}

// PoX and DH are two descriptions of one arm; a mismatch is a config error, found here rather than
// as a 20 mm surprise at the arm.
void check_forms_agree(const RobotModel& model, const Value& where) {
  const std::array<JointArray, 4> probes{{{0, 0, 0, 0, 0},
                                          {0.7, -0.4, 0.3, 1.1, -0.5},
                                          {-2.0, 0.9, -1.2, -0.6, 2.5},
                                          {1.3, 1.5, 1.0, 0.4, 0.9}}};
  for (const auto& q : probes) {
    const Transform a = fk_pox(model, q), b = fk_dh(model, q);
    const double dp = (a.translation() - b.translation()).norm();
    const double dr = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
    if (dp > 1e-6 || dr > 1e-6) {
      std::ostringstream msg;
      msg << "the DH table and the PoX model disagree: at q = [" << q[0] << ", " << q[1] << ", "
          << q[2] << ", " << q[3] << ", " << q[4] << "] rad the tool differs by " << dp * 1e3
          << " mm and " << rad_to_deg(dr) << " deg; fix one of them";
      where.error(msg.str());
      return;
    }
  }
}

// A named pose outside a joint's limits would start the daemon in a fault and fail its park: each
// joint is reported at its own number, with the limit it breaks.
void check_pose_within_limits(const RobotModel& model, const Value& pose) {
  const auto items = pose.list();
  if (items.size() != kNumJoints) return;  // the length error is already reported
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const JointSpec& joint = model.joints[i];
    const JointLimits& limits = joint.limits;
    if (limits.min_rad >= limits.max_rad) continue;  // bad limits are reported at the limits
    const auto q =
        parse_quantity(items[i].is_scalar() ? items[i].string() : std::string(), Quantity::kAngle);
    if (!q || (*q >= limits.min_rad && *q <= limits.max_rad)) continue;
    const bool below = *q < limits.min_rad;
    std::ostringstream msg;
    msg.setf(std::ios::fixed);
    msg.precision(1);
    msg << joint.name << " " << rad_to_deg(*q) << " deg is "
        << (below ? "below its min " : "above its max ")
        << rad_to_deg(below ? limits.min_rad : limits.max_rad) << " deg (joints[" << i
        << "].limits); move the pose inside the limits, or widen them if the arm really reaches it";
    items[i].error(msg.str());
  }
}

}  // namespace

bool RobotModel::within_limits(const JointArray& q_rad) const {
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (q_rad[i] < joints[i].limits.min_rad || q_rad[i] > joints[i].limits.max_rad) return false;
  }
  return true;
}

RobotModel read_robot_model(config::Map& root) {
  RobotModel model;
  model.name = root.required("name").string();
  if (auto bus = root.optional("bus")) {
    Map b = bus->map();
    model.bus.baud = static_cast<int>(b.required("baud").integer_in(9600, 4500000));
    model.bus.return_delay_s = b.number_or("return_delay", Quantity::kTime, 0.0);
    b.finish();
  }

  const Value joints = root.required("joints");
  const auto list = joints.list();
  if (joints.is_list() && list.size() != kNumJoints) {
    joints.error("expected " + std::to_string(kNumJoints) +
                 " joints (waist, shoulder, elbow, wrist_angle, "
                 "wrist_rotate), got " +
                 std::to_string(list.size()));
  }
  for (std::size_t i = 0; i < list.size() && i < kNumJoints; ++i) {
    model.joints[i] = read_joint(list[i]);
    if (model.joints[i].name != kJointNames[i] && !model.joints[i].name.empty()) {
      list[i].error("joint " + std::to_string(i + 1) + " must be '" + kJointNames[i] + "', got '" +
                    model.joints[i].name + "'");
    }
  }
  const Value gripper = root.required("gripper");
  model.gripper = read_gripper(gripper);

  std::set<int> ids;
  auto claim_id = [&](int id, const Value& where) {
    if (!ids.insert(id).second) where.error("servo ID " + std::to_string(id) + " is used twice");
  };
  for (std::size_t i = 0; i < list.size() && i < kNumJoints; ++i) {
    claim_id(model.joints[i].servo.id, list[i]);
    if (model.joints[i].shadow) claim_id(model.joints[i].shadow->id, list[i]);
  }
  claim_id(model.gripper.servo.id, gripper);

  const Value tool = root.required("tool_length");
  model.tool_length_m = tool.number_in(Quantity::kLength, 0.0, 0.5);

  const Value kin_value = root.required("kinematics");
  Map kin = kin_value.map();
  model.pox = read_pox(kin.required("pox"));
  const Value dh_value = kin.required("dh");
  model.dh = read_dh(dh_value, kin.required("T_dh_wrist"));
  kin.finish();

  model.T_world_base = config::read_transform(root.required("T_world_base"));
  if (auto poses = root.optional("poses")) {
    Map p = poses->map();
    const Value home = p.required("home");
    const Value sleep = p.required("sleep");
    const auto look = p.optional("look");
    model.home_rad = read_joint_array(home);
    model.sleep_rad = read_joint_array(sleep);
    model.look_rad = look ? read_joint_array(*look) : model.sleep_rad;
    p.finish();
    if (joints.is_list() && list.size() == kNumJoints) {
      check_pose_within_limits(model, home);
      check_pose_within_limits(model, sleep);
      if (look) check_pose_within_limits(model, *look);
    }
  }
  if (auto masses = root.optional("masses")) {
    Map m = masses->map();
    auto mass = [&](const char* key) {
      return m.required(key).number_in(Quantity::kMass, 0.0, 10.0);
    };
    model.masses = LinkMasses{mass("base"),  mass("shoulder"), mass("upper_arm"),   mass("forearm"),
                              mass("wrist"), mass("gripper"),  mass("gripper_bar"), mass("finger")};
    m.finish();
  }
  root.finish();

  if (!kin_value.is_missing()) {
    std::string why;
    if (!derive_chain(model.pox, model.chain, why)) {
      kin_value.error(
          "kinematics.pox does not have the RX200's structure the analytic IK solves: " + why);
    } else {
      check_forms_agree(model, dh_value);
    }
  }
  return model;
}

std::array<std::string, kNumJoints> RobotModel::joint_names() const {
  std::array<std::string, kNumJoints> names;
  for (std::size_t i = 0; i < kNumJoints; ++i) names[i] = joints[i].name;
  return names;
}

RobotModel load_robot_model(const std::filesystem::path& path, config::Diagnostics& diagnostics) {
  const std::size_t before = diagnostics.size();
  auto doc = config::Document::load_file(path, diagnostics);
  if (diagnostics.size() != before) return {};
  config::Map root = doc.root();
  return read_robot_model(root);
}

RobotModel load_robot_model(const std::filesystem::path& path) {
  config::Diagnostics diagnostics;
  RobotModel model = load_robot_model(path, diagnostics);
  diagnostics.throw_if_any();
  return model;
}

}  // namespace armlab::kinematics
