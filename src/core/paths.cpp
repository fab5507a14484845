#include "armlab/core/paths.hpp"

#include <unistd.h>

#include <cstdlib>
#include <string>

namespace armlab {

std::filesystem::path default_socket_path() {
  namespace fs = std::filesystem;
  if (const char* s = std::getenv("ARMLABD_SOCKET"); s && *s) return s;
  if (const char* d = std::getenv("RUNTIME_DIRECTORY"); d && *d)
    return fs::path(d) / "armlabd.sock";
  if (fs::is_directory("/run/armlabd")) return "/run/armlabd/armlabd.sock";
  return fs::temp_directory_path() / ("armlabd-" + std::to_string(::getuid()) + ".sock");
}

std::filesystem::path default_web_root() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path up = exe.parent_path().parent_path();  // (the build tree's bin/, or a prefix's)
  for (const fs::path& root : {up / "web", up / "share" / "armlabd" / "web"}) {
    if (fs::is_regular_file(root / "index.html", ec)) return root;
  }
  return {};
}

bool is_loopback_address(std::string_view address) {
  if (address == "localhost" || address == "::1") return true;
  // Four numbers 0-255 separated by dots, the first 127.
  int parts = 0;
  int first = -1;
  std::size_t i = 0;
  while (i <= address.size()) {
    std::size_t j = i;
    int value = 0;
    while (j < address.size() && j - i < 3 && address[j] >= '0' && address[j] <= '9')
      value = value * 10 + (address[j++] - '0');
    if (j == i || value > 255 || (j < address.size() && address[j] != '.')) return false;
    if (parts++ == 0) first = value;
    i = j + 1;
  }
  return parts == 4 && first == 127;
}

}  // namespace armlab
