armlab_test(NAME kinematics_test
  SOURCES robot_model_test.cpp forward_test.cpp inverse_test.cpp forward_axes_test.cpp
  DEPS armlab::kinematics)
