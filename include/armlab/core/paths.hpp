#pragma once
// Where the daemon and its tools meet on this machine.

#include <filesystem>

namespace armlab {

// The control socket armlabd listens on and armlabctl talks to when no path is given:
// $ARMLABD_SOCKET, else $RUNTIME_DIRECTORY/armlabd.sock (systemd's RuntimeDirectory=), else
// /run/armlabd/armlabd.sock when /run/armlabd exists, else /tmp/armlabd-<uid>.sock.
std::filesystem::path default_socket_path();

}  // namespace armlab
