armlab_test(NAME web_test
  SOURCES web_server_test.cpp metrics_text_test.cpp
  DEPS armlab::web)
