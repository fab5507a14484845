// armlabctl: the client of armlabd's control socket (daemon/control_server.hpp: one JSON request
// per line, one JSON reply). Each subcommand sends one request and prints the reply for people,
// or as the daemon's JSON with --json; `watch` asks for the status and the task's progress a few
// times a second and redraws them in place until Ctrl-C.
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
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "armlab/core/paths.hpp"
#include "armlab/core/units.hpp"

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

// A number or "-" when the daemon left it out (null: a figure it does not have).
std::string figure(const json& j, const char* key, const char* format) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "-";
  char text[64];
  std::snprintf(text, sizeof text, format, j[key].get<double>());
  return text;
}

void print_task_status(const json& t) {
  if (t.value("task", "").empty()) {
    std::printf("no task has run since the daemon started (armlabctl task run NAME)\n");
    return;
  }
  std::printf("task       %s (%s)\nstate      %s, %s s\n", t.value("task", "").c_str(),
              t.value("file", "").c_str(), t.value("state", "").c_str(),
              figure(t, "elapsed_s", "%.1f").c_str());
  std::printf("progress   %zu of %zu steps begun%s%s\n", t.value("steps_begun", std::size_t{0}),
              t.value("steps_planned", std::size_t{0}), t.value("step", "").empty() ? "" : ": ",
              t.value("step", "").c_str());
  std::printf("retries    %zu\n", t.value("retries", std::size_t{0}));
  for (const auto& why : t.value("retry_reasons", json::array()))
    std::printf("  %s\n", why.get<std::string>().c_str());
  if (t.contains("result")) {
    const json& r = t["result"];
    std::printf("result     %s: %s\n", r.value("outcome", "").c_str(),
                r.value("status", "").c_str());
    if (r.contains("score") && r["score"].is_object()) {
      std::printf("score      %s of %s points (%s)\n", figure(r["score"], "points", "%.0f").c_str(),
                  figure(r["score"], "max_points", "%.0f").c_str(),
                  r["score"].value("success", false) ? "event succeeded" : "event not met");
    }
  }
}

void print_stats(const json& s) {
  std::printf("%s\n", s.value("cell", "").c_str());
  const json& loop = s["loop"];
  if (loop.is_object()) {
    std::printf("loop       %s Hz of %s Hz, %llu cycles, %llu overruns\n",
                figure(loop, "achieved_rate_hz", "%.2f").c_str(),
                figure(loop, "target_rate_hz", "%.0f").c_str(), loop.value("cycles", 0ULL),
                loop.value("overruns", 0ULL));
    std::printf("cycle      p50 %s us, p99 %s us, max %s us\n",
                figure(loop["cycle_us"], "p50", "%.1f").c_str(),
                figure(loop["cycle_us"], "p99", "%.1f").c_str(),
                figure(loop["cycle_us"], "max", "%.1f").c_str());
    std::printf("wake-up    p50 %s us, p99 %s us, max %s us late\n",
                figure(loop["wake_late_us"], "p50", "%.1f").c_str(),
                figure(loop["wake_late_us"], "p99", "%.1f").c_str(),
                figure(loop["wake_late_us"], "max", "%.1f").c_str());
  } else {
    std::printf("loop       no timing (a lockstep cell)\n");
  }
  const json& bus = s["bus"];
  std::printf(
      "bus        %llu reads, %llu writes, %llu partial, %llu timeouts, %llu write errors\n",
      bus.value("reads", 0ULL), bus.value("writes", 0ULL), bus.value("partial_reads", 0ULL),
      bus.value("timeouts", 0ULL), bus.value("write_errors", 0ULL));
  std::printf("telemetry  %llu records dropped, %llu events dropped\nvision     %llu looks\n",
              s.value("telemetry_dropped", 0ULL), s.value("events_dropped", 0ULL),
              s["vision"].value("looks", 0ULL));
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
  if (s.contains("task") && s["task"].is_object()) {
    const json& t = s["task"];
    std::printf("task       %s: %s%s%s\n", t.value("task", "").c_str(),
                t.value("state", "").c_str(), t.value("step", "").empty() ? "" : ", ",
                t.value("step", "").c_str());
  }
}

volatile std::sig_atomic_t g_interrupted = 0;

// `armlabctl watch`: the status and the task's progress, redrawn in place (ANSI: home, clear) at
// `hz`, until Ctrl-C. A daemon that goes away is said, and watch ends with 69.
int watch(const std::string& socket, double hz) {
  std::signal(SIGINT, [](int) { g_interrupted = 1; });
  std::signal(SIGTERM, [](int) { g_interrupted = 1; });
  const bool tty = ::isatty(STDOUT_FILENO) != 0;
  while (g_interrupted == 0) {
    std::string error;
    const auto status = ask(socket, {{"command", "status"}}, error);
    const auto task = status ? ask(socket, {{"command", "task_status"}}, error) : std::nullopt;
    if (!status || !task) {
      std::fprintf(stderr, "armlabctl watch: %s\n", error.c_str());
      return kExitUnavailable;
    }
    if (tty) std::printf("\033[H\033[2J");
    print_status(*status);
    std::printf("\n");
    print_task_status(*task);
    const json lines = task->value("lines", json::array());
    for (std::size_t i = lines.size() > 8 ? lines.size() - 8 : 0; i < lines.size(); ++i) {
      std::printf("  [%7.2f s] %s\n", lines[i].value("at_s", 0.0),
                  lines[i].value("what", "").c_str());
    }
    if (!tty) std::printf("--\n");
    std::fflush(stdout);
    ::usleep(static_cast<useconds_t>(1e6 / hz));
  }
  return 0;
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
      "armlabctl: talk to a running armlabd (status, stop, e-stop, poses, gripper, tasks, world, "
      "stats, watch)"};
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
  simple("world", "the blocks the camera sees (the world model, as of its last look)");
  simple("stats", "loop rate, jitter and overruns, bus counters, dropped telemetry");
  double watch_hz = 4.0;
  bool watching = false;
  app.add_subcommand("watch", "the status and the task's progress, live, until Ctrl-C")
      ->callback([&] { watching = true; })
      ->add_option("--rate", watch_hz, "redraws a second (default 4)")
      ->check(CLI::Range(0.2, 30.0));
  std::string task_file;
  CLI::App* task = app.add_subcommand("task", "run, follow and cancel tasks");
  task->require_subcommand(1);
  task->add_subcommand("run", "run a task file, or a shipped task by name (checked first)")
      ->callback([&] {
        // A file is sent as an absolute path: the daemon's working folder is not ours.
        std::error_code ec;
        const bool file = std::filesystem::is_regular_file(task_file, ec);
        request = {{"command", "task_run"},
                   {"task", file ? std::filesystem::absolute(task_file).string() : task_file}};
      })
      ->add_option("task", task_file, "a task file, or a name from armlabctl task list")
      ->required();
  task->add_subcommand("status", "the running or last task: step, progress, retries, time")
      ->callback([&] {
        request = {{"command", "task_status"}};
      });
  task->add_subcommand("cancel", "stop the running task: the arm brakes to rest and holds")
      ->callback([&] {
        request = {{"command", "task_cancel"}};
      });
  task->add_subcommand("list", "the shipped tasks and the recent runs")->callback([&] {
    request = {{"command", "task_list"}};
  });

  // Teach and repeat: the joints limp, a person moves the arm, waypoints are kept, then saved as
  // a task that replays them.
  CLI::App* teach = app.add_subcommand("teach", "teach by hand: waypoints recorded, then replayed");
  teach->require_subcommand(1);
  bool confirmed = false;
  auto* start = teach->add_subcommand(
      "start", "the joints go limp (the gripper keeps its hold): from the sleep pose only");
  start->add_flag("--yes", confirmed, "do not ask: I am holding the arm");
  start->callback([&] { request = {{"command", "teach_start"}}; });
  std::string teach_gripper;
  teach->add_subcommand("record", "keep the arm's pose as the next waypoint")
      ->callback([&] {
        request = {{"command", "teach_record"}};
        if (!teach_gripper.empty()) request["gripper"] = teach_gripper;
      })
      ->add_option("--gripper", teach_gripper, "the fingers open or close there (and now)")
      ->check(CLI::IsMember({"open", "close"}));
  std::string teach_file;
  int teach_times = 1;
  auto* save = teach->add_subcommand(
      "save", "write the waypoints and a task that replays them (a name goes to the state folder)");
  save->add_option("file", teach_file, "a name, or a path the daemon may write")->required();
  save->add_option("--times", teach_times, "the task replays them this many times (default 1)")
      ->check(CLI::Range(1, 1000));
  save->callback([&] {
    std::error_code ec;
    const bool path = teach_file.find('/') != std::string::npos;
    request = {{"command", "teach_save"},
               {"file", path ? std::filesystem::absolute(teach_file, ec).string() : teach_file},
               {"times", teach_times}};
  });
  teach->add_subcommand("stop", "torque on: the arm holds where it is")->callback([&] {
    request = {{"command", "teach_stop"}};
  });
  std::vector<double> hand_deg;
  bool hand_release = false;
  auto* hand = app.add_subcommand(
      "sim-hand", "simulator: a hand moves the limp arm to these joints (deg), as a person would");
  hand->add_option("joints", hand_deg, "waist shoulder elbow wrist_angle wrist_rotate (deg)")
      ->expected(5);
  hand->add_flag("--release", hand_release, "let go of the arm");
  hand->callback([&] {
    json joints = nullptr;
    if (!hand_release) {
      joints = json::array();
      for (double d : hand_deg) joints.push_back(armlab::deg_to_rad(d));
    }
    request = {{"command", "sim_hand"}, {"joints", joints}};
  });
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

  if (watching) return watch(socket, watch_hz);
  if (request.value("command", "") == "teach_start" && !confirmed) {
    std::fprintf(stderr,
                 "armlabctl teach start: the arm's joints go limp: it will fall where nothing "
                 "holds it.\nHold it (it rests at the sleep pose), keep clear of its path, and "
                 "type yes to go on: ");
    std::string answer;
    if (!std::getline(std::cin, answer) || answer != "yes") {
      std::fprintf(stderr, "\nnot started (--yes skips this question)\n");
      return kExitUsage;
    }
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
  } else if (request["command"] == "task_status") {
    print_task_status(*reply);
  } else if (request["command"] == "task_run") {
    std::printf("started %s (%s): %zu steps; armlabctl task status (or watch) follows it\n",
                reply->value("task", "").c_str(), reply->value("file", "").c_str(),
                reply->value("steps_planned", std::size_t{0}));
  } else if (request["command"] == "task_list") {
    std::printf("shipped (%s):\n", reply->value("tasks_dir", "").c_str());
    for (const auto& name : reply->at("shipped"))
      std::printf("  %s\n", name.get<std::string>().c_str());
    std::printf("recent (%s):\n", reply->value("results", "").c_str());
    for (const auto& r : reply->at("recent")) {
      std::printf("  %s  %-14s %-8s %s%s\n", r.value("started_at", "").c_str(),
                  r.value("task", "").c_str(), r.value("outcome", "").c_str(),
                  r["points"].is_number() ? (figure(r, "points", "%.0f") + "/" +
                                             figure(r, "max_points", "%.0f") + " points, ")
                                                .c_str()
                                          : "",
                  r.value("status", "").c_str());
    }
  } else if (request["command"] == "world") {
    const json& blocks = reply->at("blocks");
    if (reply->contains("note"))
      std::printf("%s\n", reply->value("note", "").c_str());
    else
      std::printf("%zu blocks, from %llu looks (the last %s s ago)\n", blocks.size(),
                  reply->value("looks", 0ULL), figure(*reply, "age_s", "%.1f").c_str());
    for (const auto& b : blocks) {
      const auto& p = b.at("top_centre_m");
      std::printf("#%-3d %-7s %4.0f mm  top at (%.1f, %.1f, %.1f) mm  level %d%s\n",
                  b.value("id", 0), b.value("colour", "").c_str(), b.value("side_m", 0.0) * 1e3,
                  p[0].get<double>() * 1e3, p[1].get<double>() * 1e3, p[2].get<double>() * 1e3,
                  b.value("level", 0), b.value("hidden", false) ? " (hidden)" : "");
    }
  } else if (request["command"] == "stats") {
    print_stats(*reply);
  } else if (request["command"] == "teach_record") {
    std::printf("waypoint %zu:", reply->value("waypoint", std::size_t{0}));
    for (const auto& d : reply->at("joints_deg")) std::printf(" %.1f", d.get<double>());
    std::printf(" deg%s%s\n", reply->contains("gripper") ? ", gripper " : "",
                reply->value("gripper", "").c_str());
  } else if (request["command"] == "teach_save") {
    std::printf("%zu waypoints in %s; the task %s replays them %d time(s): armlabctl task run %s\n",
                reply->value("count", std::size_t{0}), reply->value("waypoints", "").c_str(),
                reply->value("task", "").c_str(), reply->value("times", 1),
                reply->value("task", "").c_str());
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
