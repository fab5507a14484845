armlab_module(NAME trajectory
  SOURCES limits.cpp plan_result.cpp trajectory.cpp input_check.cpp joint_profile.cpp
          jerk_limited.cpp seed_profile.cpp waypoints.cpp cartesian_line.cpp
  DEPS armlab::kinematics)
