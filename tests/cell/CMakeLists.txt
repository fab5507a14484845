find_package(OpenCV 4 REQUIRED COMPONENTS core)
# The simulated cells, lockstep and realtime (realtime: alone), and the camera thread.
armlab_test(NAME cell_sim_cell_test
  SOURCES sim_cell_test.cpp camera_thread_test.cpp ../support/opencv_setup.cpp
  DEPS armlab::cell_sim opencv_core
  TIMEOUT 600
  LABELS realtime
  SERIAL)

armlab_test(NAME cell_vision_eval_test
  SOURCES vision_eval_test.cpp
  DEPS armlab::cell_sim)

armlab_test(NAME cell_config_test
  SOURCES cell_config_test.cpp
  DEPS armlab::cell_config)

# Stacking from the camera alone, on a cell with no truth (lockstep underneath).
armlab_test(NAME cell_stacking_test
  SOURCES stacking_test.cpp ../support/opencv_setup.cpp
  DEPS armlab::cell_sim)
