// armlabctl: the client of armlabd's control socket (daemon/control_server.hpp: one JSON request
// per line, one JSON reply). Each subcommand sends one request and prints the reply for people,
// or as the daemon's JSON with --json.
//
// Exit codes: 0 done, 1 the daemon refused (its message is printed), 69 (EX_UNAVAILABLE) no
// daemon on the socket or no permission to use it, 64 usage.

#include <grp.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "armlab/core/paths.hpp"

namespace {

using nlohmann::json;

constexpr int kExitRefused = 1;
constexpr int kExitUsage = 64;
constexpr int kExitUnavailable = 69;

// The socket is there but this user may not use it: name its group, which is the usual fix.
std::string permission_denied(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return "permission denied on " + path +
           " (the folder it is in may not be open to you): ask the admin";
  }
  const group* g = ::getgrgid(st.st_gid);
  const std::string name = g ? g->gr_name : std::to_string(st.st_gid);
  return "permission denied on " + path + ": are you in group " + name + "? (sudo usermod -aG " +
         name + " $USER, then log in again)";
}

// Sends one request and reads one reply line; nothing when there is no daemon (error says why).
std::optional<json> ask(const std::string& path, const json& request, std::string& error) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (fd < 0 || path.size() >= sizeof a.sun_path) {
    error = "cannot make a socket for " + path;
    if (fd >= 0) ::close(fd);
    return std::nullopt;
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  // A daemon that cannot take the connection or the request (busy, stopped) is reported, not waited
  // on forever.
  const timeval timeout{10, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EACCES || err == EPERM) {
      error = permission_denied(path);
      return std::nullopt;
    }
    if (err == EAGAIN || err == EINPROGRESS) {
      error = "armlabd on " + path +
              " did not take the connection within 10 s (busy or stuck?): see its log";
      return std::nullopt;
    }
    error = "no armlabd on " + path + " (" + std::strerror(err) +
            "): is it running (systemctl status armlabd)? --socket or $ARMLABD_SOCKET picks "
            "another path";
    return std::nullopt;
  }
  const std::string line = request.dump() + "\n";
  if (::send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size())) {
    error = "armlabd on " + path + " hung up before the request was sent";
    ::close(fd);
    return std::nullopt;
  }
  std::string reply;
  char buf[4096];
  while (reply.find('\n') == std::string::npos) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    reply.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const json parsed = json::parse(reply.substr(0, reply.find('\n')), nullptr, false);
  if (parsed.is_discarded()) {
    error = "armlabd on " + path + " gave no reply within 10 s (did it stop?)";
    return std::nullopt;
  }
  return parsed;
}

// The status reply, as lines for people.
void print_status(const json& s) {
  std::printf("%s\nsafety     %s%s\n", s.value("cell", "").c_str(), s.value("safety", "?").c_str(),
              s.value("torque", false) ? "" : " (torque off)");
  std::printf("joints     ");
  for (const auto& [name, deg] : s.at("joints_deg").items())
    std::printf("%s %.1f  ", name.c_str(), deg.get<double>());
  std::printf(
      "(deg)\ngripper    %s\nlast       %s\nbus        %llu reads, %llu timeouts, %llu write "
      "errors; %llu ticks\n",
      s.value("gripper", "?").c_str(), s.value("last_transition", "").c_str(),
      s["bus"].value("reads", 0ULL), s["bus"].value("timeouts", 0ULL),
      s["bus"].value("write_errors", 0ULL), s.value("ticks", 0ULL));
}

// "ok" and what the daemon says happened: the new state, a move's length, the move it replaced,
// how soon an e-stop was taken.
void print_done(const json& r) {
  std::string line = "ok";
  if (r.contains("safety")) line += ": " + r.value("safety", "");
  if (r.contains("duration_s")) line += " (" + std::to_string(r.value("duration_s", 0.0)) + " s)";
  if (r.contains("replaces"))
    line += ", replaces move " + std::to_string(r.value("replaces", 0U)) + " (superseded)";
  if (r.contains("latency_ms"))
    line += ", taken " + std::to_string(r.value("latency_ms", 0.0)) + " ms after it arrived";
  if (r.contains("note")) line += "; " + r.value("note", "");
  std::printf("%s\n", line.c_str());
}

int run(int argc, char** argv) {
  CLI::App app{
      "armlabctl: talk to a running armlabd (status, stop, e-stop, poses, gripper, snapshots)"};
  app.require_subcommand(1);
  std::string socket = armlab::default_socket_path().string();
  bool as_json = false;
  app.add_option("--socket", socket, "armlabd's control socket (default: " + socket + ")");
  app.add_flag("--json", as_json, "print the daemon's reply as JSON");
  // Options go before or after the subcommand alike (`armlabctl status --json`).
  app.fallthrough();

  json request;
  const auto simple = [&](const char* name, const char* help) {
    app.add_subcommand(name, help)->callback([&request, name] { request = {{"command", name}}; });
  };
  simple("status", "the arm's state: safety state, joints, gripper, bus counters");
  simple("stop", "brake the current move to rest and hold");
  simple("estop", "emergency stop: brake now; needs a reset to move again");
  simple("reset", "leave a fault or e-stop (reboots a servo with a hardware error first)");
  simple("enable", "torque on");
  simple("disable", "torque off (the arm goes limp: support it)");
  simple("blocks", "the simulated blocks' ground truth");
  std::string pose, action, dir;
  app.add_subcommand("pose", "move to a named pose")
      ->callback([&] {
        request = {{"command", "pose"}, {"name", pose}};
      })
      ->add_option("name", pose, "home or sleep")
      ->required()
      ->check(CLI::IsMember({"home", "sleep"}));
  app.add_subcommand("gripper", "open or close the gripper")
      ->callback([&] {
        request = {{"command", "gripper"}, {"action", action}};
      })
      ->add_option("action", action, "open or close")
      ->required()
      ->check(CLI::IsMember({"open", "close"}));
  app.add_subcommand("snapshot",
                     "write what the camera sees now (with the ground truth in the simulator)")
      ->callback([&] {
        request = {{"command", "snapshot"}, {"dir", std::filesystem::absolute(dir).string()}};
      })
      ->add_option("dir", dir,
                   "folder to write color.png, depth.png, intrinsics.yaml, truth.json into")
      ->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }

  std::string error;
  const auto reply = ask(socket, request, error);
  if (!reply) {
    std::cerr << "armlabctl: " << error << "\n";
    return kExitUnavailable;
  }
  if (as_json) {
    std::cout << reply->dump(2) << "\n";
  } else if (!reply->value("ok", false)) {
    std::cerr << "armlabctl: " << reply->value("error", "refused") << "\n";
  } else if (request["command"] == "status") {
    print_status(*reply);
  } else if (request["command"] == "blocks") {
    for (const auto& b : reply->at("blocks")) {
      const auto& p = b.at("position_mm");
      std::printf("%-7s %-6s at (%.1f, %.1f, %.1f) mm\n", b.value("colour", "").c_str(),
                  b.value("size", "").c_str(), p[0].get<double>(), p[1].get<double>(),
                  p[2].get<double>());
    }
  } else {
    print_done(*reply);
  }
  return reply->value("ok", false) ? 0 : kExitRefused;
}

}  // namespace

// A reply of an unexpected shape (a field missing or of another type) throws from the JSON
// library: report it and exit instead of aborting.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "armlabctl: " << e.what()
              << " (a reply of an unexpected shape: are armlabctl and armlabd the same version?)\n";
    return kExitUnavailable;
  }
}
