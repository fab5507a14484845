#pragma once
// Where the daemon and its tools meet on this machine.

#include <cstddef>
#include <filesystem>
#include <string_view>

namespace armlab {

// The control socket armlabd listens on and armlabctl talks to when no path is given:
// $ARMLABD_SOCKET, else $RUNTIME_DIRECTORY/armlabd.sock (systemd's RuntimeDirectory=), else
// /run/armlabd/armlabd.sock when /run/armlabd exists, else /tmp/armlabd-<uid>.sock.
std::filesystem::path default_socket_path();

// The web page's files when armlabd.yaml names none: ../web from the executable's folder (the
// build tree's bin/, where scripts/setup puts three.js), else ../share/armlabd/web from it
// (installed); empty when neither holds an index.html.
std::filesystem::path default_web_root();

// True for an address only this machine reaches: 127.0.0.0/8 written as four numbers, ::1, or
// localhost. The page is served elsewhere only with a token of kMinWebTokenLength or more.
bool is_loopback_address(std::string_view address);
inline constexpr std::size_t kMinWebTokenLength = 16;

}  // namespace armlab
