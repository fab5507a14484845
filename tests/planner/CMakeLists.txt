armlab_test(NAME planner_test
  SOURCES pick_place_test.cpp stack_plan_test.cpp
  DEPS armlab::planner)
