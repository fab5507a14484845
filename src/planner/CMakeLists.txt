armlab_module(NAME planner
  SOURCES pick_place.cpp block_tracker.cpp colour_guess.cpp grasp_choice.cpp transit.cpp stack_task.cpp stack_plan.cpp free_spot.cpp task_file.cpp task_guard.cpp task_regions.cpp task_plan.cpp
  DEPS armlab::control armlab::kinematics armlab::trajectory armlab::vision)
