# Web clients against a running `armlabd run`: do they disturb the control loop? The bench runs
# the daemon binary itself ($ARMLABD overrides this build's; armlabctl is the one beside it).
# Boost's imported target is found here again: src/web's find_package is not visible from bench/.
find_package(Boost 1.74 REQUIRED)
armlab_bench(NAME web_clients_bench SOURCES web_clients_bench.cpp
  DEPS Boost::boost nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(web_clients_bench PRIVATE ARMLABD_PATH="$<TARGET_FILE:armlabd>")
add_dependencies(web_clients_bench armlabd armlabctl)
