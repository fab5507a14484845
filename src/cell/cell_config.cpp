#include "armlab/cell/cell_config.hpp"

#include <grp.h>

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "armlab/core/paths.hpp"

namespace armlab::cell {
namespace fs = std::filesystem;

const char* to_string(CellKind kind) {
  switch (kind) {
    case CellKind::kSim:
      return "sim";
    case CellKind::kHardware:
      return "hardware";
  }
  return "unknown";
}

const char* to_string(CameraSourceKind kind) {
  switch (kind) {
    case CameraSourceKind::kRealSense:
      return "realsense";
    case CameraSourceKind::kReplay:
      return "replay";
  }
  return "unknown";
}

namespace {

constexpr const char* kDefaultScene = "pick_n_stack";

fs::path resolve(const fs::path& folder, const fs::path& path) {
  if (path.empty() || path.is_absolute()) return path;
  return (folder / path).lexically_normal();
}

// `scene: name` is <folder>/sim/name.yaml; anything with a '/' is a file.
fs::path scene_path(const fs::path& folder, const std::string& scene) {
  if (scene.find('/') != std::string::npos) return resolve(folder, scene);
  const bool has_extension = fs::path(scene).extension() == ".yaml";
  return (folder / "sim" / (has_extension ? scene : scene + ".yaml")).lexically_normal();
}

// A section's mapping; an empty section (`safety:` with every key commented out) is no section,
// and one that is not a mapping is reported once, here, and read as none.
std::optional<config::Map> section(const std::optional<config::Value>& v) {
  if (!v || v->is_null()) return std::nullopt;
  if (!v->is_map()) {
    (void)v->map();
    return std::nullopt;
  }
  return v->map();
}

// A path; empty is an error saying what to write instead.
fs::path read_path(const config::Value& v, const fs::path& folder, const std::string& what) {
  const std::string s = v.string();
  if (v.is_scalar() && s.empty()) v.error("empty: give " + what);
  return resolve(folder, s);
}

CameraSourceConfig read_camera(config::Map& m, const fs::path& folder) {
  CameraSourceConfig c;
  const auto source = m.optional("source");
  if (source) {
    c.source = source->choice({"realsense", "replay"}) == "realsense" ? CameraSourceKind::kRealSense
                                                                      : CameraSourceKind::kReplay;
  } else {
    m.value().error(
        "missing required key 'source': give source: replay (with dir: a snapshot folder) or "
        "source: realsense");
  }
  if (const auto dir = m.optional("dir")) {
    c.replay_dir = read_path(*dir, folder, "the folder of snapshots to play");
  } else if (source && c.source == CameraSourceKind::kReplay) {
    source->error(
        "a replay needs dir: the folder of snapshots to play (one snapshot folder, or a folder of "
        "them, as `armlabd sim snapshot` writes); add dir: under camera:");
  }
  if (const auto rate = m.optional("frame_rate")) {
    c.frame_rate_hz = rate->number_in(Quantity::kFrequency, 0.1, 1000.0);
  }
  c.loop = m.boolean_or("loop", c.loop);
  if (const auto serial = m.optional("serial")) c.serial = serial->string();
  if (const auto width = m.optional("width"))
    c.width_px = static_cast<int>(width->integer_in(160, 3840));
  if (const auto height = m.optional("height"))
    c.height_px = static_cast<int>(height->integer_in(120, 2160));
  m.finish();
  return c;
}

HardwareBodyConfig read_hardware(config::Map& m, const fs::path& folder) {
  HardwareBodyConfig h;
  constexpr const char* kPortHint =
      "the arm's serial port, e.g. /dev/ttyDXL (`armlabd servo scan --port P` lists the servos on "
      "one)";
  if (const auto port = m.optional("port")) {
    h.port = port->string();
    if (port->is_scalar() && h.port.empty()) port->error(std::string("empty: give ") + kPortHint);
  } else {
    m.value().error(std::string("missing required key 'port': ") + kPortHint);
  }
  if (auto camera = section(m.optional("camera"))) {
    h.camera = read_camera(*camera, folder);
  } else {
    m.value().error(
        "missing required key 'camera': give camera: {source: replay, dir: <snapshot folder>} (or "
        "source: realsense)");
  }
  if (const auto margin = m.optional("reply_margin")) {
    h.reply_margin_s = margin->number_in(Quantity::kTime, 0.0, 0.05);
  }
  m.finish();
  return h;
}

// `web: false`, or its address, port and token; off loopback a token is required.
WebConfig read_web(const config::Value& v, const fs::path& folder) {
  WebConfig w;
  if (v.is_scalar()) {
    if (v.boolean()) return w;
    w.enabled = false;
    return w;
  }
  config::Map m = v.map();
  w.enabled = m.boolean_or("enabled", true);
  const auto address = m.optional("address");
  if (address) w.address = address->string();
  if (const auto port = m.optional("port"))
    w.port = static_cast<unsigned>(port->integer_in(0, 65535));
  w.token = m.string_or("token", "");
  if (const auto file = m.optional("token_file")) {
    // The secret kept out of armlabd.yaml, e.g. in the state folder: its first line.
    const fs::path path = read_path(*file, folder, "the file that holds the token");
    std::error_code ec;
    const auto perms = fs::status(path, ec).permissions();
    std::ifstream in(path);
    std::string token;
    std::getline(in, token);
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back())))
      token.pop_back();
    if (!w.token.empty()) {
      file->error("give web.token or web.token_file, not both");
    } else if (ec || !in) {
      file->error("cannot read " + path.string() + ": write the token there (chmod 600)");
    } else if ((perms & fs::perms::others_read) != fs::perms::none) {
      file->error(path.string() + " is readable by everyone: chmod 600 " + path.string());
    } else {
      w.token = token;
    }
  }
  if (const auto root = m.optional("root")) w.root = read_path(*root, folder, "the page's files");
  if (w.enabled && !is_loopback_address(w.address) && w.token.size() < kMinWebTokenLength) {
    (address ? *address : m.value())
        .error("the page on " + w.address + " needs web.token or web.token_file (" +
               std::to_string(kMinWebTokenLength) +
               " characters or more): every move from the page must carry it; or bind 127.0.0.1");
  }
  m.finish();
  return w;
}

CellConfig read_cell_config(config::Map& root, const fs::path& folder) {
  CellConfig c = default_cell_config(folder);
  const auto cell = root.optional("cell");
  if (cell) {
    c.cell = cell->choice({"sim", "hardware"}) == "hardware" ? CellKind::kHardware : CellKind::kSim;
  }
  if (auto sim = section(root.optional("sim"))) {
    if (const auto scene = sim->optional("scene")) {
      const std::string s = scene->string();
      if (scene->is_scalar() && s.empty()) {
        scene->error("empty: give a scene name (a file in " + (folder / "sim").string() +
                     ") or a file path");
      } else {
        c.sim.scene_file = scene_path(folder, s);
      }
    }
    if (const auto seed = sim->optional("seed")) {
      c.sim.seed =
          static_cast<std::uint64_t>(seed->integer_in(0, std::numeric_limits<std::int64_t>::max()));
    }
    sim->finish();
  }
  // Read whenever it is there, so a mistake shows before the day the lab switches to hardware.
  const auto hardware_value = root.optional("hardware");
  if (auto hardware = section(hardware_value)) {
    c.hardware = read_hardware(*hardware, folder);
  } else if (c.cell == CellKind::kHardware && (!hardware_value || hardware_value->is_null())) {
    cell->error(
        "the hardware cell needs a hardware: section with port: (the arm's serial port) and "
        "camera: (see docs/config.md)");
  }
  if (auto control = section(root.optional("control"))) {
    if (const auto rate = control->optional("rate")) {
      c.control.rate_hz = rate->number_in(Quantity::kFrequency, 10.0, 1000.0);
    }
    c.control.realtime_scheduling = control->boolean_or("realtime", c.control.realtime_scheduling);
    control->finish();
  }
  if (auto safety = section(root.optional("safety"))) {
    c.safety = control::SafetyConfig::read(*safety);
  }
  // `socket:` with nothing after it is the default, as "" is.
  const auto socket = root.optional("socket");
  if (socket && !socket->is_null()) c.socket = resolve(folder, socket->string());
  const auto state = root.optional("state_dir");
  if (state && !state->is_null()) c.state_dir = resolve(folder, state->string());
  const auto group = root.optional("socket_group");
  if (group && !group->is_null() && !group->string().empty()) {
    const std::string name = group->string();
    if (const ::group* g = ::getgrnam(name.c_str())) {
      c.socket_group = name;
      c.socket_gid = static_cast<unsigned>(g->gr_gid);
    } else {
      group->error("no group \"" + name +
                   "\" on this machine: create it (scripts/install-service makes armlab), or "
                   "leave socket_group empty for the daemon's own group");
    }
  }
  if (const auto web = root.optional("web"); web && !web->is_null()) c.web = read_web(*web, folder);
  return c;
}

}  // namespace

CellConfig default_cell_config(const fs::path& config_dir) {
  CellConfig c;
  c.sim.scene_file = scene_path(config_dir, kDefaultScene);
  return c;
}

CellConfig parse_cell_config(const std::string& text, const std::string& name,
                             config::Diagnostics& diagnostics) {
  const auto doc = config::Document::parse(text, name, diagnostics);
  config::Map root = doc.root();
  CellConfig c = read_cell_config(root, fs::path(name).parent_path());
  root.finish();
  c.file = name;
  return c;
}

CellConfig parse_cell_config(const std::string& text, const std::string& name) {
  config::Diagnostics diagnostics;
  CellConfig c = parse_cell_config(text, name, diagnostics);
  diagnostics.throw_if_any();
  return c;
}

CellConfig load_cell_config(const fs::path& file, config::Diagnostics& diagnostics) {
  // Absolute, so the paths it resolves stay right if the working directory changes later.
  const fs::path absolute = fs::absolute(file).lexically_normal();
  const auto doc = config::Document::load_file(file, diagnostics);
  config::Map root = doc.root();
  CellConfig c = read_cell_config(root, absolute.parent_path());
  root.finish();
  c.file = file;
  return c;
}

CellConfig load_cell_config(const fs::path& file) {
  config::Diagnostics diagnostics;
  CellConfig c = load_cell_config(file, diagnostics);
  diagnostics.throw_if_any();
  return c;
}

CellConfig load_cell_config_in(const fs::path& config_dir) {
  const fs::path file = config_dir / "armlabd.yaml";
  if (!fs::exists(file)) return default_cell_config(fs::absolute(config_dir).lexically_normal());
  return load_cell_config(file);
}

namespace {

// The scene names in a folder (its .yaml files), for a suggestion.
std::vector<std::string> scene_names(const fs::path& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (e.path().extension() == ".yaml") names.push_back(e.path().stem().string());
  }
  return names;
}

}  // namespace

std::vector<ConfigDiagnostic> check_paths(const CellConfig& c) {
  std::vector<ConfigDiagnostic> out;
  const auto add = [&](const char* key, std::string message) {
    out.push_back(ConfigDiagnostic{c.file.string(), 0, 0, key, std::move(message)});
  };
  std::error_code ec;
  if (c.cell == CellKind::kSim && !fs::is_regular_file(c.sim.scene_file, ec)) {
    const fs::path folder = c.sim.scene_file.parent_path();
    std::string message = "no scene file " + c.sim.scene_file.string() + ": the scenes are the " +
                          ".yaml files in " + folder.string();
    const std::string near = config::nearest(c.sim.scene_file.stem().string(), scene_names(folder));
    if (!near.empty()) message += " (did you mean '" + near + "'?)";
    add("sim.scene", message);
  }
  if (c.cell == CellKind::kHardware && c.hardware) {
    const fs::path port = c.hardware->port;
    if (!fs::exists(port, ec)) {
      add("hardware.port", "no device " + port.string() +
                               ": is the U2D2 plugged in and powered? (ls -l /dev/serial/by-id/ "
                               "lists the serial adapters)");
    } else if (!fs::is_character_file(port, ec)) {
      add("hardware.port", port.string() +
                               " is not a serial device (a character device): give the U2D2's "
                               "port, e.g. /dev/ttyDXL or /dev/ttyUSB0");
    }
    const CameraSourceConfig& camera = c.hardware->camera;
    if (camera.source == CameraSourceKind::kReplay && !fs::is_directory(camera.replay_dir, ec)) {
      add("hardware.camera.dir", "no folder " + camera.replay_dir.string() +
                                     ": give a snapshot folder or a folder of them (`armlabd sim "
                                     "snapshot --out DIR` writes one)");
    }
  }
  return out;
}

fs::path default_state_dir() {
  if (const char* d = std::getenv("STATE_DIRECTORY"); d && *d) return d;
  return fs::current_path() / "runs";
}

std::string describe(const CellConfig& c) {
  std::ostringstream s;
  s << "cell " << to_string(c.cell);
  if (c.cell == CellKind::kSim) {
    s << ", scene " << c.sim.scene_file.string();
    if (c.sim.seed) s << " (seed " << *c.sim.seed << ")";
  }
  if (c.hardware) {
    s << ", hardware: port " << c.hardware->port << ", camera "
      << to_string(c.hardware->camera.source);
    if (c.hardware->camera.source == CameraSourceKind::kReplay) {
      s << " " << c.hardware->camera.replay_dir.string() << " at "
        << c.hardware->camera.frame_rate_hz << " Hz"
        << (c.hardware->camera.loop ? ", looping" : "");
    }
  }
  s << ", control " << c.control.rate_hz << " Hz"
    << (c.control.realtime_scheduling ? " realtime" : "") << ", socket "
    << (c.socket.empty() ? "default" : c.socket.string()) << ", state "
    << (c.state_dir.empty() ? "default" : c.state_dir.string());
  return s.str();
}

}  // namespace armlab::cell
