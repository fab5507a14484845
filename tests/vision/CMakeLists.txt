# Detection and calibration on frames from the real renderer (sim_camera) decoded by the real libapriltag.
armlab_test(NAME vision_test
  SOURCES projection_test.cpp tag_detector_test.cpp calibration_test.cpp calibration_left_out_test.cpp
  DEPS armlab::vision armlab::sim_camera armlab::kinematics)
armlab_test(NAME vision_blocks_test
  SOURCES block_detector_test.cpp colour_classifier_test.cpp world_model_test.cpp
  DEPS armlab::vision armlab::sim_camera armlab::world armlab::kinematics armlab::cell_sim)
armlab_test(NAME vision_eval_command_test
  SOURCES eval_command_test.cpp detect_command_test.cpp
  DEPS armlab::core armlab::camera opencv_imgcodecs nlohmann_json::nlohmann_json)
target_compile_definitions(vision_eval_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(vision_eval_command_test armlabd)
# The intrinsics calibration on checkerboard pictures the simulated camera renders.
armlab_test(NAME vision_intrinsics_test
  SOURCES intrinsics_calibration_test.cpp
  DEPS armlab::vision armlab::sim_camera opencv_imgcodecs)
armlab_test(NAME vision_calibrate_command_test
  SOURCES intrinsics_command_test.cpp
  DEPS armlab::vision armlab::sim_camera opencv_imgcodecs)
target_compile_definitions(vision_calibrate_command_test PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(vision_calibrate_command_test armlabd)
