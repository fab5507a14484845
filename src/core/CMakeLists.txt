armlab_module(NAME core
  SOURCES units.cpp clock.cpp errors.cpp config.cpp paths.cpp
  DEPS Eigen3::Eigen yaml-cpp)
