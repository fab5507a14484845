armlab_test(NAME trajectory_test
  SOURCES jerk_limited_test.cpp seed_profile_test.cpp waypoints_test.cpp
          trajectory_value_test.cpp limits_test.cpp cartesian_line_test.cpp no_allocation_test.cpp
          trajectory_check_test.cpp optimality_test.cpp
  DEPS armlab::trajectory)
