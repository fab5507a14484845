#pragma once
// The line rate a client set on a tty, in bits per second (0 if it cannot be read). Kept in its
// own translation unit: it needs the kernel's termios2, which clashes with <termios.h>.

#include <cstdint>

namespace armlab::sim {

std::uint32_t tty_line_baud(int fd);

}  // namespace armlab::sim
