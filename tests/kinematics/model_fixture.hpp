#pragma once

#include <random>

#include "armlab/kinematics/robot_model.hpp"
#include "support/property.hpp"

namespace armlab::kinematics::test {

inline const RobotModel& rx200() {
  static const RobotModel model =
      load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
  return model;
}

inline JointArray random_joints(const RobotModel& model, std::mt19937_64& rng) {
  JointArray q{};
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    std::uniform_real_distribution<double> d(model.joints[i].limits.min_rad,
                                             model.joints[i].limits.max_rad);
    q[i] = d(rng);
  }
  return q;
}

}  // namespace armlab::kinematics::test
