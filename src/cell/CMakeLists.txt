# The daemon config file (armlabd.yaml): its own target, so check-config and the tests read it
# without linking a cell.
armlab_module(NAME cell_config
  SOURCES cell_config.cpp
  DEPS armlab::core armlab::control)
