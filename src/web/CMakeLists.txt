# HTTP on Boost.Beast (header-only, part of Debian's libboost-dev; docs/web.md says why).
find_package(Boost 1.74 REQUIRED)
armlab_module(NAME web
  SOURCES web_server.cpp metrics_text.cpp
  DEPS armlab::core Boost::boost Threads::Threads)
