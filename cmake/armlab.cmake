# Shared build helpers: one place for warnings, sanitizers and the shape of a module.

function(armlab_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror -Wno-unused-parameter)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports false positives inside libstdc++ string code at -O2 (GCC bug 105329).
    target_compile_options(${target} PRIVATE -Wno-restrict -Wno-stringop-overflow)
  endif()
  if(ARMLAB_SANITIZE)
    # Sanitizer trees build with -g, and ccache hashes the build directory of a -g object unless
    # the debug info's paths are mapped: with this, a tree in another worktree hits the cache.
    target_compile_options(${target} PRIVATE -fdebug-prefix-map=${PROJECT_SOURCE_DIR}=.)
  endif()
  if(ARMLAB_SANITIZE STREQUAL "thread")
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  elseif(ARMLAB_SANITIZE)
    # ON, "address" or "address,undefined": ASan and UBSan together (they share one build).
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# armlab_module(NAME name SOURCES ... DEPS ...): library armlab_<name>, alias armlab::<name>.
function(armlab_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(armlab_${M_NAME} STATIC ${M_SOURCES})
  add_library(armlab::${M_NAME} ALIAS armlab_${M_NAME})
  target_include_directories(armlab_${M_NAME} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                               PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(armlab_${M_NAME} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  armlab_target_defaults(armlab_${M_NAME})
endfunction()

# armlab_test(NAME name SOURCES ... DEPS ... [TIMEOUT s] [LABELS ...] [SERIAL]): a GoogleTest
# executable registered with ctest. SERIAL: its tests run alone (realtime tests: threads on the
# real clock that a parallel ctest on a 2-core machine would starve). LABELS realtime: the tests
# with threads on the real clock that `scripts/sanitize tsan` runs under ThreadSanitizer.
function(armlab_test)
  cmake_parse_arguments(T "SERIAL" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_DEPS} armlab_test_support GTest::gtest GTest::gmock)
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${T_NAME} PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  armlab_target_defaults(${T_NAME})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(ARMLAB_SANITIZE)
    # An instrumented build runs several times slower: realtime tests read ARMLAB_SANITIZED
    # (tests/support/sanitized.hpp) to run their cells at a rate the build can hold, and ctest
    # allows them three times as long. The normal build's rates and timeouts are untouched.
    target_compile_definitions(${T_NAME} PRIVATE ARMLAB_SANITIZED=1)
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 3")
  endif()
  # (An empty value would shift the list: add each property only when it has one.)
  set(T_PROPERTIES TIMEOUT ${T_TIMEOUT})
  if(T_LABELS)
    list(APPEND T_PROPERTIES LABELS "${T_LABELS}")
  endif()
  if("realtime" IN_LIST T_LABELS)
    # `cmake --build --target realtime_tests`: what `ctest -L realtime` runs (the TSan tree
    # builds only these).
    if(NOT TARGET realtime_tests)
      add_custom_target(realtime_tests)
    endif()
    add_dependencies(realtime_tests ${T_NAME})
  endif()
  if(T_SERIAL)
    list(APPEND T_PROPERTIES RUN_SERIAL TRUE)
  endif()
  # A sanitizer tree lists each binary's tests when ctest runs, not when it links: the listing
  # runs the binary, whose start-up (OpenCV's codecs loading GDAL: camera/opencv_setup.hpp) trips
  # a third-party report that only scripts/sanitize's suppressions (scripts/*.supp) silence.
  set(T_DISCOVERY POST_BUILD)
  if(ARMLAB_SANITIZE)
    set(T_DISCOVERY PRE_TEST)
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 DISCOVERY_MODE ${T_DISCOVERY}
                       PROPERTIES ${T_PROPERTIES})
endfunction()

# armlab_bench(NAME name SOURCES ... DEPS ...): a Google Benchmark executable (not run by ctest).
function(armlab_bench)
  cmake_parse_arguments(B "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${B_NAME} ${B_SOURCES})
  target_link_libraries(${B_NAME} PRIVATE ${B_DEPS} benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(${B_NAME} PRIVATE ARMLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  armlab_target_defaults(${B_NAME})
endfunction()
