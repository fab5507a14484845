# What `cmake --install build [--prefix P]` puts on the arm's PC (DESTDIR is honoured throughout):
#   P/bin/armlabd, P/bin/armlabctl          the daemon and its client
#   P/lib/systemd/system/armlabd.service    the unit (systemd searches /usr/local/lib/systemd too)
#   P/lib/udev/rules.d/99-armlab-u2d2.rules the U2D2's /dev/ttyDXL and its 1 ms latency timer
#   ARMLAB_CONFIG_INSTALL_DIR (/etc/armlabd) the default config; a file already there is kept, and
#                                            the shipped one put beside it as FILE.dist
#   P/share/doc/armlabd                     the README and docs/
# scripts/install-service does the rest (the user, the state folder, enabling the unit).
include(GNUInstallDirs)
set(ARMLAB_CONFIG_INSTALL_DIR "/etc/armlabd" CACHE PATH
    "where cmake --install puts the default config (edited files there are kept)")

set(ARMLAB_BIN_DIR ${CMAKE_INSTALL_FULL_BINDIR})
set(ARMLAB_DOC_DIR ${CMAKE_INSTALL_FULL_DOCDIR})
set(ARMLAB_CONFIG_DIR ${ARMLAB_CONFIG_INSTALL_DIR})
configure_file(${PROJECT_SOURCE_DIR}/systemd/armlabd.service.in
               ${PROJECT_BINARY_DIR}/systemd/armlabd.service @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/systemd/armlabd.service DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/udev/99-armlab-u2d2.rules DESTINATION lib/udev/rules.d)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
install(CODE "set(ARMLAB_CONFIG_SOURCE \"${PROJECT_SOURCE_DIR}/config\")
set(ARMLAB_CONFIG_DEST \"${ARMLAB_CONFIG_INSTALL_DIR}\")")
install(SCRIPT ${PROJECT_SOURCE_DIR}/cmake/install_config.cmake)
