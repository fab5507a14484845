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
