# armlabctl: the control socket's client. Depends on core only (design.md), so it installs and
# runs without the simulator's libraries.
add_executable(armlabctl armlabctl.cpp)
target_link_libraries(armlabctl PRIVATE armlab::core CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(armlabctl PRIVATE ${PROJECT_SOURCE_DIR}/include)
armlab_target_defaults(armlabctl)
install(TARGETS armlabctl RUNTIME DESTINATION bin)
