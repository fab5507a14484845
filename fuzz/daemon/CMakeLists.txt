# libFuzzer target for the control socket: the request parser and the control server with a
# typed-request dispatch standing in for the supervisor (clang only: the fuzz preset). The cell
# (MuJoCo, the renderer) is not linked: the server and parser sources are compiled in here,
# instrumented; core (the "did you mean" helper) is linked as it is.
add_executable(daemon_request_fuzz
  request_fuzz.cpp
  ${PROJECT_SOURCE_DIR}/src/daemon/request.cpp
  ${PROJECT_SOURCE_DIR}/src/daemon/control_server.cpp)
target_include_directories(daemon_request_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(daemon_request_fuzz PRIVATE armlab::core nlohmann_json::nlohmann_json)
armlab_target_defaults(daemon_request_fuzz)
target_compile_options(daemon_request_fuzz PRIVATE -fsanitize=fuzzer,address,undefined
                                                   -fno-sanitize-recover=undefined -g)
target_link_options(daemon_request_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
