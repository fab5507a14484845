#pragma once
// Writes the MJCF (MuJoCo's XML) of a workcell: the board as a plane, the blocks as free bodies,
// and, if given, the arm from its ArmGeometry with one motor per joint and the two coupled fingers.
// Internal to module world; World loads the text through MuJoCo's virtual file system.

#include <optional>
#include <string>
#include <vector>

#include "armlab/world/blocks.hpp"
#include "world/arm_geometry.hpp"

namespace armlab::sim {

struct PhysicsParams {
  double timestep_s = 0.002;
  double block_friction = 0.5;  // wood on wood, sliding
  double pad_friction = 1.0;    // the fingers' rubber pads
  double board_friction = 0.5;
  double joint_damping_nm_s = 0.02;  // gear friction felt when the servo is limp
  // The pads squeeze a 39 g block with about 15 N: MuJoCo's default contact (0.02 s) would let the
  // fingers sink millimetres into it, so the pads' contacts are stiffer (at least 2 physics steps).
  double pad_contact_timeconst_s = 0.004;
  // MuJoCo's contacts are soft, so a static friction contact still slips a little under load. With
  // the default ratio (1) a stack of five large blocks placed with a few millimetres and degrees of
  // misalignment creeps apart at about 0.3 mm/s and falls within a minute; wooden blocks do not.
  // At 50 a fourteen-block stack moves under 0.5 mm in two minutes (Physics.AMisalignedStack...).
  double friction_impedance_ratio = 50.0;
};

// Names the world looks things up by.
inline constexpr const char* kToolSite = "tool";
inline constexpr const char* kFingerLeft = "finger_left";
inline constexpr const char* kFingerRight = "finger_right";
std::string block_body_name(std::size_t index);
std::string distractor_body_name(std::size_t index);
std::string joint_actuator_name(const std::string& joint);

std::string build_mjcf(const std::optional<ArmGeometry>& arm, const std::vector<BlockState>& blocks,
                       const std::vector<DistractorState>& distractors,
                       const PhysicsParams& physics);

}  // namespace armlab::sim
