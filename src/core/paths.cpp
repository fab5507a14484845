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

}  // namespace armlab
