// A Dynamixel Protocol 2.0 client written from the e-Manual (facts/dynamixel.md), not from this
// project's codec or bus: it builds every instruction byte by byte with its own CRC-16, writes
// it to the emulator's pty with plain POSIX calls, and parses the status packets itself. What it
// checks is what issue 14 found wrong when an outside client talked to `armlabd sim servos`.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/arm_servos.hpp"
#include "armlab/servo_emulator/pty_server.hpp"
#include "support/property.hpp"

namespace armlab::sim {
namespace {

using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

// ---- The client, from the e-Manual ----

// CRC-16: polynomial 0x8005, initial 0, not reflected, no final XOR.
std::uint16_t crc16(const std::uint8_t* data, std::size_t size) {
  std::uint16_t crc = 0;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= static_cast<std::uint16_t>(data[i] << 8);
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x8005)
                           : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

void le(Bytes& out, std::uint32_t value, int size) {
  for (int i = 0; i < size; ++i) out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

std::int64_t from_le(const std::uint8_t* p, int size) {
  std::uint64_t v = 0;
  for (int i = 0; i < size; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return static_cast<std::int64_t>(v);
}

// FF FF FD 00 | ID | LEN | INST | params (stuffed) | CRC; LEN = stuffed params + 3.
Bytes instruction(std::uint8_t id, std::uint8_t inst, const Bytes& params) {
  Bytes body{inst};
  for (std::uint8_t b : params) {
    body.push_back(b);
    const std::size_t n = body.size();
    if (n >= 3 && body[n - 3] == 0xFF && body[n - 2] == 0xFF && body[n - 1] == 0xFD)
      body.push_back(0xFD);
  }
  Bytes f{0xFF, 0xFF, 0xFD, 0x00, id};
  le(f, static_cast<std::uint32_t>(body.size() + 2), 2);
  f.insert(f.end(), body.begin(), body.end());
  le(f, crc16(f.data(), f.size()), 2);
  return f;
}

constexpr std::uint8_t kBroadcast = 0xFE;
constexpr std::uint8_t kPing = 0x01, kRead = 0x02, kWrite = 0x03, kRegWrite = 0x04, kAction = 0x05;
constexpr std::uint8_t kBackup = 0x20, kSyncRead = 0x82, kFastSyncRead = 0x8A, kFastBulkRead = 0x9A;
// Status ERR numbers.
constexpr std::uint8_t kResultFail = 1, kDataRange = 4, kAccessError = 7;

Bytes read_params(std::uint16_t address, std::uint16_t length) {
  Bytes p;
  le(p, address, 2);
  le(p, length, 2);
  return p;
}

struct Status {
  std::uint8_t id = 0;
  std::uint8_t error = 0;  // the ERR byte
  Bytes params;            // after ERR, unstuffed (fast replies: as sent)
  bool crc_ok = false;
};

// Opens the pty like a serial port and speaks to it.
class Client {
 public:
  Client(const std::string& path, speed_t speed)
      : fd_(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK)) {
    EXPECT_GE(fd_, 0) << path;
    termios t{};
    ::tcgetattr(fd_, &t);
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, speed);
    ::cfsetospeed(&t, speed);
    ::tcsetattr(fd_, TCSANOW, &t);
  }
  ~Client() { ::close(fd_); }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Sends `frame`, collects up to `expected` status packets (stops early at `timeout`). Also
  // measures the time from the write to the last byte of the last packet.
  std::vector<Status> transact(const Bytes& frame, std::size_t expected,
                               std::chrono::milliseconds timeout = 200ms) {
    Bytes junk(256);
    while (::read(fd_, junk.data(), junk.size()) > 0) {
    }
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(::write(fd_, frame.data(), frame.size()), static_cast<ssize_t>(frame.size()));
    Bytes in;
    std::vector<Status> out;
    const auto deadline = start + timeout;
    while (out.size() < expected && std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, 5);
      std::array<std::uint8_t, 1024> buf{};
      const ssize_t n = ::read(fd_, buf.data(), buf.size());
      if (n <= 0) continue;
      last_byte_ = std::chrono::steady_clock::now();
      in.insert(in.end(), buf.begin(), buf.begin() + n);
      while (auto s = take_packet(in)) out.push_back(*s);
    }
    elapsed_ = last_byte_ - start;
    return out;
  }
  std::optional<Status> one(const Bytes& frame) {
    auto r = transact(frame, 1);
    if (r.empty()) return std::nullopt;
    return r[0];
  }
  std::chrono::steady_clock::duration elapsed() const { return elapsed_; }

  // Helpers for single items (fail the test on no reply or an error).
  std::int64_t read(std::uint8_t id, std::uint16_t address, int size) {
    const auto s =
        one(instruction(id, kRead, read_params(address, static_cast<std::uint16_t>(size))));
    // The Alert bit (0x80) is not an error of this read.
    EXPECT_TRUE(s && s->crc_ok && (s->error & 0x7F) == 0 &&
                s->params.size() == static_cast<std::size_t>(size))
        << "read ID " << int(id) << " @" << address;
    return s && s->params.size() == static_cast<std::size_t>(size) ? from_le(s->params.data(), size)
                                                                   : -1;
  }
  std::uint8_t write(std::uint8_t id, std::uint16_t address, std::uint32_t value, int size) {
    Bytes p;
    le(p, address, 2);
    le(p, value, size);
    const auto s = one(instruction(id, kWrite, p));
    EXPECT_TRUE(s && s->crc_ok) << "write ID " << int(id) << " @" << address;
    return s ? s->error : 0xFF;
  }

 private:
  static std::optional<Status> take_packet(Bytes& in) {
    for (;;) {
      std::size_t h = 0;
      while (h + 4 <= in.size() &&
             !(in[h] == 0xFF && in[h + 1] == 0xFF && in[h + 2] == 0xFD && in[h + 3] == 0x00))
        ++h;
      in.erase(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(h));
      if (in.size() < 7) return std::nullopt;
      const std::size_t len = in[5] | (in[6] << 8);
      if (in.size() < 7 + len) return std::nullopt;
      Status s;
      s.id = in[4];
      const std::size_t end = 7 + len;
      s.crc_ok = crc16(in.data(), end - 2) == (in[end - 2] | (in[end - 1] << 8)) && in[7] == 0x55;
      s.error = in[8];
      for (std::size_t i = 9; i + 2 < end; ++i) {
        s.params.push_back(in[i]);
        const std::size_t n = s.params.size();
        // Normal statuses are stuffed: FF FF FD FD -> FF FF FD. Fast replies (from 0xFE) are not.
        if (s.id != kBroadcast && n >= 4 && s.params[n - 4] == 0xFF && s.params[n - 3] == 0xFF &&
            s.params[n - 2] == 0xFD && s.params[n - 1] == 0xFD) {
          s.params.pop_back();
        }
      }
      in.erase(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(end));
      return s;
    }
  }

  int fd_ = -1;
  std::chrono::steady_clock::time_point last_byte_{};
  std::chrono::steady_clock::duration elapsed_{};
};

// ---- Rigs ----

kinematics::RobotModel rx200() {
  return kinematics::load_robot_model(armlab::testing::source_path("config/rx200.yaml"));
}

// The emulated RX200 (7 servos at the model's baud, 1 Mbps) behind a pty, Return Delay Time 0 on
// every servo as the arm's start-up sets it.
struct ArmRig {
  explicit ArmRig(const FaultConfig& faults = {})
      : server(make_bus(faults), clock), client(server.path(), B1000000) {
    if (faults.any()) return;  // the replies to these writes could be the ones a fault hits
    for (std::uint8_t id = 1; id <= 7; ++id)
      EXPECT_EQ(client.write(id, 9, 0, 1), 0) << "Return Delay Time of ID " << int(id);
  }
  static std::unique_ptr<ServoBus> make_bus(const FaultConfig& faults) {
    auto bus = std::make_unique<ServoBus>(faults);
    add_arm_servos(*bus, rx200());
    return bus;
  }
  MonotonicClock clock;
  PtyServer server;
  Client client;
};

TEST(IndependentClient, ItsCrcMatchesTheEManualVectors) {
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc16(check, sizeof check), 0xFEE8);
  EXPECT_EQ(instruction(1, kPing, {}),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01, 0x19, 0x4E}));
  EXPECT_EQ(instruction(kBroadcast, kSyncRead, Bytes{0x84, 0x00, 0x04, 0x00, 0x01, 0x02}),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x09, 0x00, 0x82, 0x84, 0x00, 0x04, 0x00, 0x01,
                   0x02, 0xCE, 0xFA}));
  EXPECT_EQ(instruction(1, kWrite, Bytes{0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00}),
            (Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x0A, 0x00, 0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD,
                   0xFD, 0x00, 0x21, 0xE7}));
}

// Fast Bulk Read: one reply from 0xFE, each part as long as its own servo's request:
// FF FF FD 00 FE LEN 55 | ERR ID DATA CRC | ... | ERR ID DATA CRC, the inner CRCs running.
TEST(IndependentClient, FastBulkReadWithADifferentLengthPerIdCarriesEachIdsOwnLength) {
  ArmRig rig;
  Client& c = rig.client;
  const std::int64_t position1 = c.read(1, 132, 4);
  const std::int64_t temperature4 = c.read(4, 146, 1);
  const std::int64_t limit2 = c.read(2, 48, 4);
  Bytes p;
  for (const auto& [id, address, length] : {std::tuple{1, 132, 4}, std::tuple{2, 48, 4},
                                            std::tuple{4, 146, 1}, std::tuple{5, 126, 10}}) {
    p.push_back(static_cast<std::uint8_t>(id));
    le(p, static_cast<std::uint32_t>(address), 2);
    le(p, static_cast<std::uint32_t>(length), 2);
  }
  const auto reply = c.one(instruction(kBroadcast, kFastBulkRead, p));
  ASSERT_TRUE(reply.has_value()) << "no reply to a fast bulk read of unequal lengths";
  EXPECT_TRUE(reply->crc_ok);
  EXPECT_EQ(reply->id, kBroadcast);
  EXPECT_EQ(reply->error, 0);
  // ID1 4 bytes, CRC, ERR, ID2 4 bytes, CRC, ERR, ID4 1 byte, CRC, ERR, ID5 10 bytes.
  const Bytes& r = reply->params;
  ASSERT_EQ(r.size(), (1 + 4 + 2 + 1) + (1 + 4 + 2 + 1) + (1 + 1 + 2 + 1) + (1 + 10));
  EXPECT_EQ(r[0], 1);
  EXPECT_EQ(from_le(&r[1], 4), position1);
  EXPECT_EQ(r[8], 2);
  EXPECT_EQ(from_le(&r[9], 4), limit2);
  EXPECT_EQ(r[16], 4);
  EXPECT_EQ(r[17], temperature4);
  EXPECT_EQ(r[21], 5);
  // Each inner CRC is the running CRC over the frame up to that part's data.
  Bytes frame{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0, 0, 0x55, reply->error};
  frame.insert(frame.end(), r.begin(), r.end());
  const std::size_t len = frame.size() - 7 + 2;
  frame[5] = static_cast<std::uint8_t>(len);
  frame[6] = static_cast<std::uint8_t>(len >> 8);
  EXPECT_EQ(from_le(&frame[9 + 5], 2), crc16(frame.data(), 9 + 5));
  EXPECT_EQ(from_le(&frame[9 + 13], 2), crc16(frame.data(), 9 + 13));
  EXPECT_EQ(from_le(&frame[9 + 18], 2), crc16(frame.data(), 9 + 18));

  // Equal lengths (fast sync read) still work.
  const auto sync = c.one(instruction(kBroadcast, kFastSyncRead, Bytes{132, 0, 4, 0, 1, 2, 4}));
  ASSERT_TRUE(sync.has_value());
  EXPECT_EQ(sync->params.size(), 8u + 8u + 5u);  // ID DATA CRC ERR, ID DATA CRC ERR, ID DATA
}

TEST(IndependentClient, TheWholeTableUpToIndirectData56ReadsWithReservedAddressesAsZero) {
  ArmRig rig;
  Client& c = rig.client;
  const auto upto147 = c.one(instruction(2, kRead, read_params(0, 148)));
  ASSERT_TRUE(upto147.has_value());
  EXPECT_EQ(upto147->error, 0) << "a block read of 0..147 (Backup Ready) is refused";
  EXPECT_EQ(upto147->params.size(), 148u);
  const auto all = c.one(instruction(2, kRead, read_params(0, 662)));
  ASSERT_TRUE(all.has_value());
  ASSERT_EQ(all->error, 0);
  ASSERT_EQ(all->params.size(), 662u);
  const Bytes& t = all->params;
  for (std::size_t a : {14, 15, 19, 28, 30, 40,  56,  62,  66,  67,  71,
                        75, 86, 92, 97, 99, 148, 160, 167, 252, 300, 577}) {
    EXPECT_EQ(t[a], 0) << "reserved address " << a;
  }
  EXPECT_EQ(from_le(&t[168], 2), 224);  // Indirect Address 1 -> Indirect Data 1
  EXPECT_EQ(from_le(&t[222], 2), 251);  // Indirect Address 28
  EXPECT_EQ(from_le(&t[578], 2), 634);  // Indirect Address 29
  EXPECT_EQ(from_le(&t[632], 2), 661);  // Indirect Address 56
  EXPECT_EQ(c.read(2, 147, 1), 0);      // Backup Ready: nothing stored yet
  EXPECT_EQ(c.read(2, 661, 1), 0);      // Indirect Data 56
  const auto past = c.one(instruction(2, kRead, read_params(660, 4)));
  ASSERT_TRUE(past.has_value());
  EXPECT_EQ(past->error, kDataRange);
}

TEST(IndependentClient, IndirectDataReadsAndWritesTheAddressesItPointsAt) {
  ArmRig rig;
  Client& c = rig.client;
  // Indirect Address 1..4 -> Present Position (132..135); 29 -> Present Temperature (146).
  for (std::uint16_t i = 0; i < 4; ++i)
    EXPECT_EQ(c.write(4, static_cast<std::uint16_t>(168 + 2 * i), 132u + i, 2), 0);
  EXPECT_EQ(c.write(4, 578, 146, 2), 0);
  EXPECT_EQ(c.read(4, 224, 4), c.read(4, 132, 4));
  EXPECT_EQ(c.read(4, 634, 1), c.read(4, 146, 1));
  // Indirect Address 5..8 -> Goal Position: writing Indirect Data 5..8 moves the goal.
  for (std::uint16_t i = 0; i < 4; ++i)
    EXPECT_EQ(c.write(4, static_cast<std::uint16_t>(176 + 2 * i), 116u + i, 2), 0);
  EXPECT_EQ(c.write(4, 228, 2100, 4), 0);
  EXPECT_EQ(c.read(4, 116, 4), 2100);
  EXPECT_EQ(c.read(4, 228, 4), 2100);
  // Half an item through indirect data is refused, as it is directly; so is an address
  // outside 64..661.
  EXPECT_EQ(c.write(4, 228, 7, 1), 5);  // Data Length Error
  EXPECT_EQ(c.write(4, 170, 700, 2), kDataRange);
  // The goal's own rules hold through indirect data: outside the position limits -> Data Limit.
  EXPECT_EQ(c.write(4, 228, 5000, 4), 6);
  EXPECT_EQ(c.read(4, 116, 4), 2100);
}

TEST(IndependentClient, RegisteredInstructionReadsOneFromRegWriteUntilAction) {
  ArmRig rig;
  Client& c = rig.client;
  EXPECT_EQ(c.read(5, 69, 1), 0);
  Bytes p;
  le(p, 108, 2);
  le(p, 25, 4);
  const auto reg = c.one(instruction(5, kRegWrite, p));
  ASSERT_TRUE(reg.has_value());
  EXPECT_EQ(reg->error, 0);
  EXPECT_EQ(c.read(5, 69, 1), 1);
  EXPECT_EQ(c.read(5, 108, 4), 0);
  const auto act = c.one(instruction(5, kAction, {}));
  ASSERT_TRUE(act.has_value());
  EXPECT_EQ(act->error, 0);
  EXPECT_EQ(c.read(5, 69, 1), 0);
  EXPECT_EQ(c.read(5, 108, 4), 25);
}

TEST(IndependentClient, ControlTableBackupStoresAndRestoresWithBackupReady) {
  ArmRig rig;
  Client& c = rig.client;
  const Bytes store{0x01, 'C', 'T', 'R', 'L'};
  const Bytes restore{0x02, 'C', 'T', 'R', 'L'};
  auto backup = [&](std::uint8_t id, const Bytes& p) {
    const auto s = c.one(instruction(id, kBackup, p));
    EXPECT_TRUE(s && s->crc_ok);
    return s ? s->error : std::uint8_t{0xFF};
  };
  EXPECT_EQ(backup(6, restore), kResultFail);  // nothing stored yet
  EXPECT_EQ(c.write(6, 84, 700, 2), 0);        // Position P Gain
  EXPECT_EQ(c.write(6, 48, 3000, 4), 0);       // Max Position Limit (EEPROM)
  EXPECT_EQ(c.write(6, 168, 132, 2), 0);       // Indirect Address 1
  EXPECT_EQ(backup(6, store), 0);
  EXPECT_EQ(c.read(6, 147, 1), 1);  // Backup Ready
  EXPECT_EQ(c.write(6, 84, 100, 2), 0);
  EXPECT_EQ(c.write(6, 48, 4000, 4), 0);
  EXPECT_EQ(c.write(6, 168, 224, 2), 0);
  EXPECT_EQ(backup(6, restore), 0);
  EXPECT_EQ(c.read(6, 84, 2), 700);
  EXPECT_EQ(c.read(6, 48, 4), 3000);
  EXPECT_EQ(c.read(6, 168, 2), 132);
  // With torque on it is refused, as EEPROM writes are.
  EXPECT_EQ(c.write(6, 64, 1, 1), 0);
  EXPECT_EQ(backup(6, store), kAccessError);
  EXPECT_EQ(c.read(7, 147, 1), 0);  // every servo has its own backup area
}

// Every factory default the emulator shows, against the e-Manual's XM430-W350 and XL430-W250
// tables. [f] marks the defaults facts/dynamixel.md states; the rest are the e-Manual tables'.
TEST(IndependentClient, EveryDefaultIsTheEManuals) {
  MonotonicClock clock;
  auto bus = std::make_unique<ServoBus>();
  ServoConfig xm;  // as a servo leaves the factory: ID 1, 57600 baud
  bus->add(xm);
  ServoConfig xl;
  xl.model = Model::kXl430W250;
  xl.id = 2;  // the only change: two servos cannot share ID 1
  bus->add(xl);
  PtyServer server(std::move(bus), clock);
  Client c(server.path(), B57600);
  struct Default {
    std::uint16_t address;
    int size;
    std::int64_t xm;
    std::int64_t xl;
    const char* name;
  };
  const Default defaults[] = {
      {0, 2, 1020, 1060, "Model Number [f]"},
      {8, 1, 1, 1, "Baud Rate [f]"},
      {9, 1, 250, 250, "Return Delay Time [f]"},
      {10, 1, 0, 0, "Drive Mode"},
      {11, 1, 3, 3, "Operating Mode [f]"},
      {12, 1, 255, 255, "Secondary ID [f]"},
      {13, 1, 2, 2, "Protocol Type"},
      {20, 4, 0, 0, "Homing Offset"},
      {24, 4, 10, 10, "Moving Threshold"},
      {31, 1, 80, 72, "Temperature Limit [f]"},
      {32, 2, 160, 140, "Max Voltage Limit"},
      {34, 2, 95, 60, "Min Voltage Limit"},
      {36, 2, 885, 885, "PWM Limit"},
      {38, 2, 1193, 0, "Current Limit (XM only; the XL reads 0 there)"},
      {44, 4, 200, 265, "Velocity Limit"},
      {48, 4, 4095, 4095, "Max Position Limit"},
      {52, 4, 0, 0, "Min Position Limit"},
      {63, 1, 0x34, 0x34, "Shutdown [f]"},
      {64, 1, 0, 0, "Torque Enable"},
      {65, 1, 0, 0, "LED"},
      {68, 1, 2, 2, "Status Return Level [f]"},
      {69, 1, 0, 0, "Registered Instruction"},
      {70, 1, 0, 0, "Hardware Error Status"},
      {76, 2, 1920, 1000, "Velocity I Gain"},
      {78, 2, 100, 100, "Velocity P Gain"},
      {80, 2, 0, 4000, "Position D Gain [f]"},
      {82, 2, 0, 0, "Position I Gain"},
      {84, 2, 800, 640, "Position P Gain [f]"},
      {88, 2, 0, 0, "Feedforward 2nd Gain"},
      {90, 2, 0, 0, "Feedforward 1st Gain"},
      {98, 1, 0, 0, "Bus Watchdog"},
      {108, 4, 0, 0, "Profile Acceleration"},
      {112, 4, 0, 0, "Profile Velocity"},
      {122, 1, 0, 0, "Moving"},
      {147, 1, 0, 0, "Backup Ready"},
  };
  for (std::uint8_t id : {1, 2}) {
    const auto all = c.one(instruction(id, kRead, read_params(0, 662)));
    ASSERT_TRUE(all && all->error == 0 && all->params.size() == 662u) << "ID " << int(id);
    const Bytes& t = all->params;
    EXPECT_EQ(t[7], id);
    for (const Default& d : defaults) {
      EXPECT_EQ(from_le(&t[d.address], d.size), id == 1 ? d.xm : d.xl)
          << d.name << " on ID " << int(id);
    }
    for (std::size_t n = 0; n < 56; ++n) {
      const std::size_t address = n < 28 ? 168 + 2 * n : 578 + 2 * (n - 28);
      const std::size_t data = n < 28 ? 224 + n : 634 + (n - 28);
      EXPECT_EQ(from_le(&t[address], 2), static_cast<std::int64_t>(data))
          << "Indirect Address " << n + 1;
    }
  }
}

// A 7-ID sync read of Present Position at 1 Mbps, Return Delay Time 0: 21 request bytes and seven
// 15-byte replies, 126 bytes of 10 bits: 1.26 ms of line. A fast sync read: 21 + 64 bytes, 0.85 ms.
TEST(IndependentClient, RepliesTakeTheWireTimeByDefault) {
  ArmRig rig;
  Client& c = rig.client;
  const Bytes sync = instruction(kBroadcast, kSyncRead, Bytes{132, 0, 4, 0, 1, 2, 3, 4, 5, 6, 7});
  const Bytes fast =
      instruction(kBroadcast, kFastSyncRead, Bytes{132, 0, 4, 0, 1, 2, 3, 4, 5, 6, 7});
  auto shortest = [&](const Bytes& frame, std::size_t replies) {
    auto best = std::chrono::steady_clock::duration::max();
    for (int i = 0; i < 20; ++i) {
      const auto r = c.transact(frame, replies);
      EXPECT_EQ(r.size(), replies);
      for (std::size_t k = 0; k < r.size() && replies > 1; ++k)
        EXPECT_EQ(r[k].id, k + 1) << "replies in ID order";
      best = std::min(best, c.elapsed());
    }
    return best;
  };
  EXPECT_GE(shortest(sync, 7), 1260us);
  EXPECT_GE(shortest(fast, 1), 850us);
}

// --faults corrupt=P is per reply, as drop=P is; corrupt_byte=P is per byte.
TEST(IndependentClient, CorruptIsAChancePerReply) {
  auto bad_replies = [](const char* text) {
    const Result<FaultConfig> faults = parse_faults(text);
    EXPECT_TRUE(faults.ok());
    ArmRig rig(*faults);
    int bad = 0;
    for (int i = 0; i < 400; ++i) {
      const auto s = rig.client.transact(instruction(1, kPing, {}), 1, 20ms);
      if (s.empty() || !s[0].crc_ok) ++bad;
    }
    return bad;
  };
  const int per_reply = bad_replies("corrupt=5%,seed=3");
  EXPECT_GT(per_reply, 6);  // 20 expected of 400
  EXPECT_LT(per_reply, 40);
  const int per_byte = bad_replies("corrupt_byte=5%,seed=3");
  EXPECT_GT(per_byte, 160);  // 1 - 0.95^14 = 51 %: 205 expected
}

// The shoulder (ID 2) and its shadow (ID 3, mounted mirrored) turn one shaft: a goal for ID 3
// alone makes them fight; both currents rise to stall and overload trips, as on the arm.
TEST(IndependentClient, CommandingTheShadowAloneFightsTheShoulder) {
  ArmRig rig;
  Client& c = rig.client;
  EXPECT_EQ(c.write(2, 64, 1, 1), 0);
  EXPECT_EQ(c.write(3, 64, 1, 1), 0);
  const std::int64_t start2 = c.read(2, 132, 4);
  const std::int64_t start3 = c.read(3, 132, 4);
  EXPECT_EQ(c.write(3, 116, static_cast<std::uint32_t>(start3 + 600), 4), 0);
  std::this_thread::sleep_for(300ms);
  const auto current = [&](std::uint8_t id) {
    return static_cast<std::int16_t>(c.read(id, 126, 2));
  };
  EXPECT_GT(std::abs(current(2)), 400) << "ID 2 holds against ID 3";
  EXPECT_GT(std::abs(current(3)), 400) << "ID 3 pushes against ID 2";
  // ID 2 pushes back only as far as the shaft has moved from its goal: the shaft stops about
  // 140 counts (full drive at Position P Gain 800) short of ID 3's goal, 600 counts away.
  EXPECT_LT(std::abs(c.read(2, 132, 4) - start2), 300) << "neither wins: the shaft stays near";
  EXPECT_LT(std::abs(c.read(3, 132, 4) - start3), 300);
  bool overload = false;
  for (int i = 0; i < 60 && !overload; ++i) {
    std::this_thread::sleep_for(100ms);
    overload = (c.read(2, 70, 1) & 0x20) != 0 || (c.read(3, 70, 1) & 0x20) != 0;
  }
  EXPECT_TRUE(overload) << "stalled against each other, one of them trips overload";
  const auto ping2 = c.one(instruction(2, kPing, {}));
  const auto ping3 = c.one(instruction(3, kPing, {}));
  ASSERT_TRUE(ping2 && ping3);
  EXPECT_TRUE((ping2->error & 0x80) != 0 || (ping3->error & 0x80) != 0)
      << "the Alert bit says so in every status";
}

}  // namespace
}  // namespace armlab::sim
