add_library(armlab_test_support STATIC main.cpp)
target_include_directories(armlab_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(armlab_test_support PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(armlab_test_support PUBLIC GTest::gtest)
armlab_target_defaults(armlab_test_support)

# Headless Chromium over the DevTools protocol, for the page's tests (Boost.Beast's websocket).
find_package(Boost 1.74 REQUIRED)
add_library(armlab_test_browser STATIC headless_browser.cpp)
target_include_directories(armlab_test_browser PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(armlab_test_browser PUBLIC Boost::boost nlohmann_json::nlohmann_json Threads::Threads)
armlab_target_defaults(armlab_test_browser)
