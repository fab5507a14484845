armlab_test(NAME world_test
  SOURCES scene_test.cpp scoring_test.cpp physics_test.cpp arm_test.cpp emulated_arm_test.cpp
  DEPS armlab::world armlab::kinematics)
