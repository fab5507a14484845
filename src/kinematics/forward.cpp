#include "armlab/kinematics/forward.hpp"

#include "rigid.hpp"

namespace armlab::kinematics {

using detail::Rigid;

Transform screw_exp(const Screw& screw, double theta_rad) {
  Rigid r;
  r.then_screw(screw, theta_rad);
  return r.transform();
}

Transform dh_transform(const DhRow& row, double theta_rad) {
  Rigid r;
  r.then_dh(row, theta_rad);
  return r.transform();
}

Transform fk_pox(const RobotModel& model, const JointArray& q_rad) {
  Rigid acc;
  const auto sc = detail::joint_sincos(q_rad);
  for (std::size_t i = 0; i < kNumJoints; ++i) acc.then_screw(model.pox.screws[i], sc[i]);
  // M then the tool offset along the wrist x axis, in one translation; M's rotation is the
  // identity on the RX200, so its product is skipped there.
  const Transform& M = model.pox.M_base_wrist;
  acc.then_translation(M.translation() + model.tool_length_m * M.linear().col(0));
  if (!(M.linear().array() == Mat3::Identity().array()).all()) acc.R = (acc.R * M.linear()).eval();
  return acc.transform();
}

Transform fk_dh(const RobotModel& model, const JointArray& q_rad) {
  Rigid acc;
  JointArray offset{}, alpha{};
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    offset[i] = model.dh.rows[i].theta_offset_rad;
    alpha[i] = model.dh.rows[i].alpha_rad;
  }
  const auto theta = detail::joint_sincos(q_rad, offset), twist = detail::joint_sincos(alpha);
  for (std::size_t i = 0; i < kNumJoints; ++i)
    acc.then_dh(model.dh.rows[i].d_m, model.dh.rows[i].a_m, theta[i], twist[i]);
  acc.then(model.dh.T_dh_wrist);
  acc.then_translation(Vec3(model.tool_length_m, 0, 0));
  return acc.transform();
}

FkFrames fk_pox_frames(const RobotModel& model, const JointArray& q_rad) {
  FkFrames out;
  Rigid acc;
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    acc.then_screw(model.pox.screws[i], q_rad[i]);
    out.T_base_joint[i] = acc.transform() * translation(model.pox.screws[i].point());
  }
  out.T_base_wrist = acc.transform() * model.pox.M_base_wrist;
  out.T_base_tool = out.T_base_wrist * model.T_wrist_tool();
  return out;
}

FkFrames fk_dh_frames(const RobotModel& model, const JointArray& q_rad) {
  FkFrames out;
  Rigid acc;
  // DH frame i-1 carries joint i's axis as its z.
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    out.T_base_joint[i] = acc.transform();
    acc.then_dh(model.dh.rows[i], q_rad[i] + model.dh.rows[i].theta_offset_rad);
  }
  out.T_base_wrist = acc.transform() * model.dh.T_dh_wrist;
  out.T_base_tool = out.T_base_wrist * model.T_wrist_tool();
  return out;
}

}  // namespace armlab::kinematics
