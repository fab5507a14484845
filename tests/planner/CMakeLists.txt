armlab_test(NAME planner_test
  SOURCES pick_place_test.cpp stack_plan_test.cpp block_tracker_test.cpp grasp_choice_test.cpp
    stack_task_test.cpp free_spot_test.cpp colour_guess_test.cpp
    transit_test.cpp
  DEPS armlab::planner)
# The task language (issue 12): parsing, refusals, validation against the shipped board and arm.
armlab_test(NAME planner_task_file_test
  SOURCES task_file_test.cpp
  DEPS armlab::planner armlab::camera)
