armlab_test(NAME web_test
  SOURCES web_server_test.cpp web_page_test.cpp metrics_text_test.cpp
  DEPS armlab::web)
# The DevTools client the page's test drives Chromium with: checked against local pages.
armlab_test(NAME headless_browser_test
  SOURCES headless_browser_test.cpp
  DEPS armlab_test_browser
  TIMEOUT 300
  SERIAL)
