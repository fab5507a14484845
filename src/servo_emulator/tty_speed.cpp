#include "tty_speed.hpp"

#include <asm/termbits.h>
#include <sys/ioctl.h>

namespace armlab::sim {

std::uint32_t tty_line_baud(int fd) {
  struct termios2 t {};
  if (ioctl(fd, TCGETS2, &t) != 0) return 0;
  return t.c_ospeed;
}

}  // namespace armlab::sim
