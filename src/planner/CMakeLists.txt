armlab_module(NAME planner
  SOURCES pick_place.cpp stack_task.cpp stack_plan.cpp
  DEPS armlab::control armlab::kinematics armlab::trajectory)
