armlab_test(NAME cell_config_test
  SOURCES cell_config_test.cpp
  DEPS armlab::cell_config)
