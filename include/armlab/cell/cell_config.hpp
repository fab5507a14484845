#pragma once
// The daemon config file, <config>/armlabd.yaml: which body `armlabd run` drives (the simulated
// cell or the real arm), the real arm's serial port and camera, the control rate, the safety limits
// and fault policy, the control socket and the state directory. docs/config.md describes every
// key.
//
// Reading only checks the file itself (types, ranges, words, unknown and duplicate keys, what a
// `cell: hardware` needs), every problem as "file:line:column: key.path: what is wrong". Whether
// the port, the replay folder or the scene exist is for whoever opens them at start.
//
// Relative paths in the file (sim.scene as a file, hardware.camera.dir, socket, state_dir) are
// resolved against the file's folder, so a checkout's config/ runs from anywhere.
//
// Not realtime-safe (allocates); used at start-up and by `armlabd check-config`.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "armlab/control/safety.hpp"
#include "armlab/core/config.hpp"

namespace armlab::cell {

// Which body `armlabd run` drives.
enum class CellKind : std::uint8_t {
  kSim,       // the simulated cell: MuJoCo behind emulated servos on a pty, the rendered camera
  kHardware,  // the real arm on a serial port and a camera frame source
};

enum class CameraSourceKind : std::uint8_t {
  kRealSense,  // a RealSense through librealsense2 (its frame source is a later issue)
  kReplay,     // recorded snapshots played back (camera/replay_source.hpp)
};

const char* to_string(CellKind kind);
const char* to_string(CameraSourceKind kind);

// The simulated body.
struct SimBodyConfig {
  // The scene file: `scene: name` means <config>/sim/name.yaml; a value with a '/' is a file
  // (relative to the config file's folder).
  std::filesystem::path scene_file;
  std::optional<std::uint64_t> seed;  // overrides the scene's seed
};

// The real arm's camera.
struct CameraSourceConfig {
  CameraSourceKind source = CameraSourceKind::kReplay;
  std::filesystem::path replay_dir;  // replay: a snapshot folder or a folder of them
  double frame_rate_hz = 30.0;       // frames per second (of the cell's clock, for a replay)
  bool loop = true;                  // replay: start over after the last frame (a daemon runs on)
  std::string serial;                // realsense: which camera (empty: the first found)
  int width_px = 640;                // realsense: the colour and depth resolution
  int height_px = 480;
};

// The real body. The baud rate and servo IDs are the arm's (rx200.yaml), not here.
struct HardwareBodyConfig {
  std::string port;  // the U2D2's serial device, e.g. /dev/ttyDXL (kept as written)
  CameraSourceConfig camera;
  // Reply timeout slack on top of the wire time and the adapter's latency timer: servos answer
  // within microseconds; the emulator on a pty (`armlabd sim servos`) is a thread that a busy
  // machine may delay by a few ms.
  double reply_margin_s = 0.002;
};

struct ControlConfig {
  double rate_hz = 200.0;
  bool realtime_scheduling = true;  // SCHED_FIFO and mlockall for the control thread when allowed
};

// The live page and /metrics (`web:` in armlabd.yaml; `web: false` turns it off).
struct WebConfig {
  bool enabled = true;
  std::string address = "127.0.0.1";  // loopback unless a token is set
  unsigned port = 8080;               // 0: any free port (the log says which)
  std::string token;                  // needed by every move when bound off loopback
  std::filesystem::path root;         // the page's files; empty: default_web_root()
};

struct CellConfig {
  CellKind cell = CellKind::kSim;
  SimBodyConfig sim;
  // Present when the file has a hardware section (always when cell is kHardware).
  std::optional<HardwareBodyConfig> hardware;
  ControlConfig control;
  control::SafetyConfig safety;
  std::filesystem::path socket;     // empty: armlab::default_socket_path() (core/paths.hpp)
  std::filesystem::path state_dir;  // empty: default_state_dir(); snapshots, telemetry, results
  std::string socket_group;         // the control socket's group (empty: the daemon's own)
  std::optional<unsigned> socket_gid;
  WebConfig web;
  std::filesystem::path file;  // the file read (empty: the built-in defaults)
};

// The defaults when there is no armlabd.yaml: cell sim, scene pick_n_stack from config_dir/sim/.
CellConfig default_cell_config(const std::filesystem::path& config_dir);

// Reads armlabd.yaml. Throws config::ConfigError holding every diagnostic.
CellConfig load_cell_config(const std::filesystem::path& file);
// The same, adding every problem to `diagnostics` instead of throwing (check-config).
CellConfig load_cell_config(const std::filesystem::path& file, config::Diagnostics& diagnostics);
// From text, for tests; `name` is the file name in diagnostics and its folder is where relative
// paths are resolved. Throws config::ConfigError.
CellConfig parse_cell_config(const std::string& text, const std::string& name);
CellConfig parse_cell_config(const std::string& text, const std::string& name,
                             config::Diagnostics& diagnostics);

// config_dir/armlabd.yaml when it exists, else default_cell_config(config_dir): the file is
// optional, and without it `armlabd run` drives the simulated cell. Throws config::ConfigError.
CellConfig load_cell_config_in(const std::filesystem::path& config_dir);

// What `armlabd run` with this config would find missing on this machine, for the body it selects:
// cell sim, the scene file; cell hardware, the port (a character device) and a replay's folder.
// Each diagnostic names the file and key (no line: the config holds values, not places) and what
// to do. check-config reports them; the opener at start checks again (things change).
std::vector<ConfigDiagnostic> check_paths(const CellConfig& config);

// Where state goes when state_dir is empty: $STATE_DIRECTORY (systemd's StateDirectory=), else
// runs/ in the working directory.
std::filesystem::path default_state_dir();

// One line for check-config and the start-up log: "cell sim, scene .../pick_n_stack.yaml, ...".
std::string describe(const CellConfig& config);

}  // namespace armlab::cell
