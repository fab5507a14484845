# Detection and calibration on frames from the real renderer (sim) decoded by the real libapriltag.
armlab_test(NAME vision_test
  SOURCES projection_test.cpp tag_detector_test.cpp calibration_test.cpp
  DEPS armlab::vision armlab::sim armlab::kinematics)
