# libFuzzer target for the task language: random YAML through the guard, the parser and the
# validator (reach checked with the shipped arm), then the plan (clang only: the fuzz preset). The
# task sources are compiled in here, instrumented; core and kinematics are linked as they are.
add_executable(planner_task_fuzz
  task_fuzz.cpp
  ${PROJECT_SOURCE_DIR}/src/planner/task_file.cpp
  ${PROJECT_SOURCE_DIR}/src/planner/task_guard.cpp
  ${PROJECT_SOURCE_DIR}/src/planner/task_regions.cpp
  ${PROJECT_SOURCE_DIR}/src/planner/task_plan.cpp)
target_include_directories(planner_task_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(planner_task_fuzz PRIVATE armlab::core armlab::kinematics)
target_compile_definitions(planner_task_fuzz PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
armlab_target_defaults(planner_task_fuzz)
target_compile_options(planner_task_fuzz PRIVATE -fsanitize=fuzzer,address,undefined
                                                 -fno-sanitize-recover=undefined -g)
target_link_options(planner_task_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
