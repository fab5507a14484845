# HTTP on Boost.Beast (header-only, part of Debian's libboost-dev; docs/web.md says why).
find_package(Boost 1.74 REQUIRED)
armlab_module(NAME web
  SOURCES web_server.cpp metrics_text.cpp
  DEPS armlab::core Boost::boost Threads::Threads)
# GCC warns that TSan does not model the atomic_thread_fence inside Asio's io_context scheduler.
# This module uses Asio's blocking calls only, which never run that scheduler.
if(ARMLAB_SANITIZE STREQUAL "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(armlab_web PRIVATE -Wno-tsan)
endif()

# The page: its files copied into <build>/web, beside armlabd, where default_web_root() finds
# them; scripts/setup adds three.js there from npm (web/package.json).
set(ARMLAB_PAGE_FILES index.html app.js arm3d.js style.css)
list(TRANSFORM ARMLAB_PAGE_FILES PREPEND ${PROJECT_SOURCE_DIR}/web/ OUTPUT_VARIABLE ARMLAB_PAGE_SOURCES)
add_custom_target(armlab_page ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/web
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${ARMLAB_PAGE_SOURCES} ${CMAKE_BINARY_DIR}/web/
  DEPENDS ${ARMLAB_PAGE_SOURCES}
  COMMENT "the web page into ${CMAKE_BINARY_DIR}/web")
install(FILES ${ARMLAB_PAGE_SOURCES} DESTINATION share/armlabd/web)
# three.js as setup installed it, when it did (the page says what is missing otherwise).
install(DIRECTORY ${CMAKE_BINARY_DIR}/web/node_modules/three/build
  DESTINATION share/armlabd/web/node_modules/three OPTIONAL)
install(DIRECTORY ${CMAKE_BINARY_DIR}/web/node_modules/three/examples/jsm/controls
  DESTINATION share/armlabd/web/node_modules/three/examples/jsm OPTIONAL)
