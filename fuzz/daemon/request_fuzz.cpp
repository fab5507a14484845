// libFuzzer: the control socket's requests. The first byte picks how the rest is used:
//   0  raw bytes as one line into parse_request: it never throws; an accepted request written
//      back as JSON parses to the same request; an error's message fits one valid reply line.
//   1  a structured request built from the bytes (known and unknown commands and fields, every
//      JSON type, duplicate keys): parse_request accepts it exactly when it is well formed.
//   2  raw bytes down a real connection to a ControlServer whose handler dispatches the typed
//      request (throwing for some): every non-blank line gets one JSON reply with "ok".
// Any crash, sanitizer report, hang or broken invariant is a finding.

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "armlab/daemon/control_server.hpp"
#include "armlab/daemon/request.hpp"

namespace {

using armlab::daemon::parse_request;
using armlab::daemon::Request;
using nlohmann::json;

void require(bool condition) {
  if (!condition) std::abort();
}

json to_json(const Request& r) {
  json j = {{"command", armlab::daemon::to_string(r.command)}};
  if (r.command == Request::Command::kPose) j["name"] = armlab::daemon::to_string(r.pose);
  if (r.command == Request::Command::kGripper)
    j["action"] = r.gripper == Request::Gripper::kOpen ? "open" : "close";
  if (r.command == Request::Command::kSnapshot) j["dir"] = r.snapshot_dir;
  if (r.command == Request::Command::kTaskRun) j["task"] = r.task;
  if (r.command == Request::Command::kTeachRecord && r.teach_gripper)
    j["gripper"] = *r.teach_gripper == Request::Gripper::kOpen ? "open" : "close";
  if (r.command == Request::Command::kTeachSave) {
    j["file"] = r.teach_file;
    j["times"] = r.teach_times;
  }
  if (r.command == Request::Command::kSimHand) {
    j["joints"] = nullptr;
    if (r.hand_joints_rad) j["joints"] = *r.hand_joints_rad;
  }
  return j;
}

bool same(const Request& a, const Request& b) {
  return a.command == b.command && (a.command != Request::Command::kPose || a.pose == b.pose) &&
         (a.command != Request::Command::kGripper || a.gripper == b.gripper) &&
         a.snapshot_dir == b.snapshot_dir && a.task == b.task &&
         a.teach_gripper == b.teach_gripper && a.teach_file == b.teach_file &&
         a.teach_times == b.teach_times && a.hand_joints_rad == b.hand_joints_rad;
}

void check_line(std::string_view line) {
  const auto r = parse_request(line);
  if (r) {
    const auto again = parse_request(to_json(*r).dump());
    require(again.ok() && same(*r, *again));
  } else {
    require(!r.error().message.empty() && r.error().message.size() < 1000);
    (void)json({{"ok", false}, {"error", r.error().message}}).dump();  // throws on invalid UTF-8
  }
}

// Reads bytes off the input in order; zeros once it runs out.
struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos = 0;
  std::uint8_t next() { return pos < size ? data[pos++] : 0; }
};

json value_of(Bytes& in, int depth) {
  switch (in.next() % 8) {
    case 0:
      return nullptr;
    case 1:
      return in.next() % 2 == 0;
    case 2:
      return static_cast<int>(in.next()) - 128;
    case 3:
      return in.next() / 7.0;
    case 4: {
      static const char* words[] = {"home",   "sleep", "open",   "close",
                                    "/tmp/f", "",      "status", "x\ty"};
      return words[in.next() % 8];
    }
    case 5: {
      json a = json::array();
      for (int i = in.next() % 3; i > 0 && depth < 10; --i) a.push_back(value_of(in, depth + 1));
      return a;
    }
    case 6: {
      json o = json::object();
      for (int i = in.next() % 3; i > 0 && depth < 10; --i)
        o["k" + std::to_string(in.next() % 4)] = value_of(in, depth + 1);
      return o;
    }
    default:
      return std::string(1, static_cast<char>(in.next() & 0x7f));
  }
}

void check_structured(Bytes in) {
  static const char* commands[] = {"status",   "stop",        "estop",   "reset",    "enable",
                                   "disable",  "pose",        "gripper", "snapshot", "blocks",
                                   "task_run", "task_status", "world",   "stauts",   ""};
  static const char* fields[] = {"name", "action", "dir", "nmae", "command", "task"};
  constexpr std::size_t kCommandCount = std::size(commands);
  const std::string command = commands[in.next() % kCommandCount];
  std::string line = "{\"command\":" + json(command).dump();
  bool well_formed = command != "stauts" && !command.empty();
  const char* needed = command == "pose"       ? "name"
                       : command == "gripper"  ? "action"
                       : command == "snapshot" ? "dir"
                       : command == "task_run" ? "task"
                                               : nullptr;
  bool has_needed = false;
  for (int i = in.next() % 4; i > 0; --i) {
    const std::string field = fields[in.next() % std::size(fields)];
    const json value = value_of(in, 1);
    line += "," + json(field).dump() + ":" + value.dump();
    if (field == "command" || (needed && field == needed && has_needed) || !needed ||
        field != needed) {
      well_formed = false;  // a duplicate, a second copy, or a field this command does not take
      continue;
    }
    has_needed = true;
    const bool good =
        value.is_string() &&
        (field == "name" ? (value == "home" || value == "sleep")
         : field == "action"
             ? (value == "open" || value == "close")
             : !value.get<std::string>().empty() && value.get<std::string>().size() <= 4096 &&
                   value.get<std::string>().find('\0') == std::string::npos);
    well_formed = well_formed && good;
  }
  line += "}";
  if (needed && !has_needed) well_formed = false;
  const auto r = parse_request(line);
  require(r.ok() == well_formed);
  check_line(line);
}

// A server and one client connection, made once.
struct Link {
  std::unique_ptr<armlab::daemon::ControlServer> server;
  int client = -1;
  Link() {
    armlab::daemon::ControlServerOptions options;
    options.requests_per_second = 1e9;
    options.request_burst = 1e9;
    options.requests_per_round = 64;
    const std::string path = "/tmp/armlab_request_fuzz_" + std::to_string(::getpid()) + ".sock";
    server = std::make_unique<armlab::daemon::ControlServer>(path, options);
    client = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    require(::connect(client, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0);
  }
};

json dispatch(const Request& r, armlab::daemon::SteadyTime, const armlab::daemon::Requester&) {
  switch (r.command) {
    case Request::Command::kSnapshot:
      if (r.snapshot_dir.size() % 3 == 0) throw std::runtime_error("disk full: " + r.snapshot_dir);
      return {{"ok", true}, {"dir", r.snapshot_dir}};
    case Request::Command::kPose:
      return {{"ok", true}, {"name", armlab::daemon::to_string(r.pose)}};
    case Request::Command::kBlocks:
      throw 42;
    default:
      return {{"ok", true}, {"command", armlab::daemon::to_string(r.command)}};
  }
}

void check_server(const std::uint8_t* data, std::size_t size) {
  static Link link;
  std::string bytes(reinterpret_cast<const char*>(data), size);
  bytes += '\n';
  std::size_t expected = 0;
  for (std::size_t start = 0, eol; (eol = bytes.find('\n', start)) != std::string::npos;
       start = eol + 1) {
    const std::string_view line(bytes.data() + start, eol - start);
    if (line.find_first_not_of(" \t\r") != std::string_view::npos) ++expected;
  }
  require(::send(link.client, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
          static_cast<ssize_t>(bytes.size()));
  std::string replies;
  std::size_t got = 0;
  for (int round = 0; got < expected; ++round) {
    require(round < 10000);  // a hang
    link.server->poll(std::chrono::milliseconds(1), dispatch);
    char buf[65536];
    const ssize_t n = ::recv(link.client, buf, sizeof buf, MSG_DONTWAIT);
    if (n > 0) replies.append(buf, static_cast<std::size_t>(n));
    for (std::size_t eol; (eol = replies.find('\n')) != std::string::npos;) {
      const json reply = json::parse(replies.substr(0, eol), nullptr, false);
      require(reply.is_object() && reply.contains("ok"));
      replies.erase(0, eol + 1);
      ++got;
    }
  }
  require(got == expected && replies.empty());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0] % 3;
  ++data;
  --size;
  if (mode == 0) check_line(std::string_view(reinterpret_cast<const char*>(data), size));
  if (mode == 1) check_structured(Bytes{data, size});
  if (mode == 2 && size < 60000) check_server(data, size);
  return 0;
}
