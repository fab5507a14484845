// `armlabd servo scan|read|write`: what people reach for when the arm "cannot find ID 4".
// scan pings every baud rate asked for (broadcast ping, or every ID one by one with --each-id)
// and prints ID, model, firmware and baud; read and write reach one control-table item by
// address or by name ("Present Position", present_position).

#include <cctype>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "armlab/core/clock.hpp"
#include "armlab/dynamixel/bus.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/dynamixel/scan.hpp"
#include "armlab/dynamixel/serial_transport.hpp"
#include "commands.hpp"

namespace armlab::daemon {
namespace {

namespace dx = dynamixel;

struct PortOptions {
  std::string port = "/dev/ttyUSB0";
  std::string baud = "1000000";
};

void add_port_options(CLI::App* cmd, PortOptions& o, bool allow_all) {
  cmd->add_option("--port", o.port, "serial device of the bus (U2D2, or the emulator's pty)")
      ->capture_default_str();
  cmd->add_option("--baud", o.baud,
                  allow_all ? "bits per second, a comma list, or 'all' (every X430 rate)"
                            : "bits per second")
      ->capture_default_str();
}

// "all", "1000000", "57600,1000000" -> rates; empty and a message on a bad entry.
std::vector<std::uint32_t> parse_bauds(const std::string& text) {
  if (text == "all") return {dx::kBaudRates.begin(), dx::kBaudRates.end()};
  std::vector<std::uint32_t> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      const unsigned long v = std::stoul(item);
      if (!dx::baud_register(static_cast<std::uint32_t>(v))) throw std::invalid_argument(item);
      out.push_back(static_cast<std::uint32_t>(v));
    } catch (const std::exception&) {
      std::cerr << "armlabd: --baud: '" << item
                << "' is not an X430 rate (9600, 57600, 115200, 1000000, 2000000, 3000000, "
                   "4000000, 4500000) or 'all'\n";
      return {};
    }
  }
  return out;
}

std::string baud_text(std::uint32_t baud) {
  char buf[32];
  if (baud % 1000000 == 0) {
    std::snprintf(buf, sizeof buf, "%u Mbps", baud / 1000000);
  } else if (baud == 4500000) {
    std::snprintf(buf, sizeof buf, "4.5 Mbps");
  } else {
    std::snprintf(buf, sizeof buf, "%u baud", baud);
  }
  return buf;
}

std::string describe(const dx::BusResult& r) {
  std::string s(dx::to_string(r.error));
  if (r.error == dx::BusError::kServoError) s += ": " + std::string(dx::to_string(r.servo_error()));
  if (r.alert()) s += " (Alert: a hardware error is latched; read Hardware Error Status)";
  return s;
}

void print_servo(std::uint8_t id, const dx::PingReply& reply, std::uint32_t baud) {
  std::printf("ID %3u  %-12s (model %5u)  firmware %3u  %s\n", id,
              std::string(dx::model_name(reply.model_number)).c_str(), reply.model_number,
              reply.firmware, baud_text(baud).c_str());
}

int run_scan(const PortOptions& o, bool each_id) {
  const std::vector<std::uint32_t> bauds = parse_bauds(o.baud);
  if (bauds.empty()) return kExitUsage;
  MonotonicClock clock;
  dx::SerialOptions serial;
  serial.baud = bauds.front();
  dx::SerialTransport port(o.port, serial, clock);
  if (!port.info().warning.empty()) std::cerr << "warning: " << port.info().warning << "\n";
  dx::Bus bus(port);
  std::fprintf(stderr, "scanning %s at %zu baud rate(s)%s ...\n", o.port.c_str(), bauds.size(),
               each_id ? ", every ID" : "");
  const std::vector<dx::FoundServo> servos = dx::scan(bus, bauds, each_id);
  for (const dx::FoundServo& s : servos) {
    print_servo(s.id, dx::PingReply{s.model_number, s.firmware}, s.baud);
  }
  const std::size_t found = servos.size();
  if (found == 0) {
    std::cerr << "no servo answered on " << o.port
              << ". Check the power (12 V) and the cable; try --baud all, and --each-id if "
                 "servos share an ID.\n";
    return kExitFailure;
  }
  return kExitOk;
}

// What `servo read|write` addresses: a known item, or a raw address and length.
struct Target {
  std::uint16_t address = 0;
  std::uint8_t size = 0;
  const dx::ControlItem* item = nullptr;
};

std::optional<Target> resolve(const std::string& what, std::optional<dx::Model> model, int length) {
  Target t;
  const bool numeric = !what.empty() && what.find_first_not_of("0123456789") == std::string::npos;
  if (numeric) {
    t.address = static_cast<std::uint16_t>(std::stoul(what));
    if (model) t.item = dx::find_item(t.address, *model);
  } else {
    if (!model) {
      std::cerr << "armlabd: the servo's model is not an X430 I know: give an address, not a "
                   "name\n";
      return std::nullopt;
    }
    t.item = dx::find_item(what, *model);
    if (t.item == nullptr) {
      std::cerr << "armlabd: no item '" << what << "' on the " << dx::model_name(*model)
                << "; did you mean '" << dx::nearest_item_name(what) << "'?\n";
      return std::nullopt;
    }
    t.address = t.item->address;
  }
  t.size = t.item ? t.item->size : 0;
  if (length > 0) t.size = static_cast<std::uint8_t>(length);
  if (t.size != 1 && t.size != 2 && t.size != 4) {
    std::cerr << "armlabd: address " << t.address
              << " is not the start of a known item: give --length 1, 2 or 4\n";
    return std::nullopt;
  }
  return t;
}

std::string item_text(const Target& t) {
  if (t.item == nullptr) return "address " + std::to_string(t.address);
  return std::string(t.item->name) + " (" + std::to_string(t.address) + ", " +
         std::to_string(t.item->size) + " bytes, " +
         (t.item->area == dx::Area::kEeprom ? "EEPROM" : "RAM") +
         (t.item->writable() ? "" : ", read-only") + ")";
}

struct ItemCommand {
  PortOptions port;
  int id = 1;
  std::string what;
  std::string value;
  int length = 0;
};

int run_item(const ItemCommand& c, bool write) {
  const std::vector<std::uint32_t> bauds = parse_bauds(c.port.baud);
  if (bauds.size() != 1) {
    if (!bauds.empty()) std::cerr << "armlabd: --baud: give one rate for read and write\n";
    return kExitUsage;
  }
  if (c.id < 0 || c.id > dx::kMaxServoId) {
    std::cerr << "armlabd: ID " << c.id << " is outside 0..252\n";
    return kExitUsage;
  }
  const auto id = static_cast<std::uint8_t>(c.id);
  MonotonicClock clock;
  dx::SerialOptions serial;
  serial.baud = bauds.front();
  dx::SerialTransport port(c.port.port, serial, clock);
  dx::Bus bus(port);
  dx::PingReply ping;
  const dx::BusResult pr = bus.ping(id, &ping);
  if (!pr.ok()) {
    std::cerr << "armlabd: ID " << c.id << " does not answer at " << baud_text(bauds.front())
              << " on " << c.port.port << " (" << describe(pr)
              << "). Run `armlabd servo scan --baud all` to see what is there.\n";
    return kExitFailure;
  }
  const auto model = dx::model_from_number(ping.model_number);
  const auto target = resolve(c.what, model, c.length);
  if (!target) return kExitUsage;
  if (!write) {
    std::int64_t value = 0;
    const bool is_signed = target->item != nullptr && target->item->is_signed;
    const dx::BusResult r = bus.read_value(id, target->address, target->size, value, is_signed);
    if (!r.ok()) {
      std::cerr << "armlabd: reading " << item_text(*target) << " of ID " << c.id << ": "
                << describe(r) << "\n";
      return kExitFailure;
    }
    // "= 100 x 0.229 rpm" for scaled units, "= 2048 counts" for plain ones.
    std::string unit = target->item ? std::string(target->item->unit) : "";
    if (!unit.empty())
      unit = (std::isdigit(static_cast<unsigned char>(unit[0])) ? " x " : " ") + unit;
    std::printf("ID %d %s = %lld%s\n", c.id, item_text(*target).c_str(),
                static_cast<long long>(value), unit.c_str());
    return kExitOk;
  }
  if (target->item != nullptr && !target->item->writable()) {
    std::cerr << "armlabd: " << item_text(*target) << " is read-only\n";
    return kExitUsage;
  }
  long long value = 0;
  try {
    std::size_t used = 0;
    value = std::stoll(c.value, &used, 0);
    if (used != c.value.size()) throw std::invalid_argument(c.value);
  } catch (const std::exception&) {
    std::cerr << "armlabd: VALUE '" << c.value << "' is not an integer (register units)\n";
    return kExitUsage;
  }
  const dx::BusResult r =
      bus.write_value(id, target->address, target->size, static_cast<std::uint32_t>(value));
  if (!r.ok()) {
    std::cerr << "armlabd: writing " << value << " to " << item_text(*target) << " of ID " << c.id
              << ": " << describe(r) << "\n";
    if (r.servo_error() == dx::ServoError::kAccess && target->item &&
        target->item->area == dx::Area::kEeprom) {
      std::cerr << "  EEPROM items can be written only with torque off: armlabd servo write "
                << c.id << " torque_enable 0\n";
    }
    return kExitFailure;
  }
  std::printf("ID %d %s := %lld\n", c.id, item_text(*target).c_str(), value);
  return kExitOk;
}

}  // namespace

void add_servo_commands(CLI::App& app, int& exit_code) {
  CLI::App* servo = app.add_subcommand("servo", "find, read and write Dynamixel servos");
  servo->require_subcommand(1);

  struct ScanOptions {
    PortOptions port;
    bool each_id = false;
  };
  auto scan_opts = std::make_shared<ScanOptions>();
  CLI::App* scan =
      servo->add_subcommand("scan", "list every servo on a port (ID, model, firmware, baud)");
  add_port_options(scan, scan_opts->port, true);
  scan->add_flag("--each-id", scan_opts->each_id,
                 "ping IDs 0..252 one by one instead of one broadcast ping (slower)");
  scan->callback(
      [scan_opts, &exit_code] { exit_code = run_scan(scan_opts->port, scan_opts->each_id); });

  for (const bool write : {false, true}) {
    auto opts = std::make_shared<ItemCommand>();
    CLI::App* cmd =
        servo->add_subcommand(write ? "write" : "read", write ? "write one control-table item"
                                                              : "read one control-table item");
    add_port_options(cmd, opts->port, false);
    cmd->add_option("ID", opts->id, "servo ID")->required();
    cmd->add_option("ITEM", opts->what, "address or name (e.g. 116 or goal_position)")->required();
    if (write) cmd->add_option("VALUE", opts->value, "value in register units")->required();
    cmd->add_option("--length", opts->length,
                    "bytes (1, 2 or 4) for an address that starts no known item");
    cmd->callback([opts, write, &exit_code] { exit_code = run_item(*opts, write); });
  }
}

}  // namespace armlab::daemon
