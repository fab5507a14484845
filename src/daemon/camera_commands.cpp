// `armlabd camera info` and `armlabd camera record DIR --frames N`: the RealSense as armlabd sees
// it (its name, serial, firmware, USB, depth unit, the colour stream's intrinsics and distortion,
// as camera.yaml takes them), and a run of its frames written as snapshot folders, which the
// replay source and `armlabd detect` read back offline. Also make_camera_source(): the source
// `armlabd run` opens for `camera: realsense`. Built without librealsense2, each says so and how
// to get it.

#include <cstdio>
#include <iostream>
#include <thread>

#include "armlab/camera/snapshot.hpp"
#include "armlab/core/clock.hpp"
#include "armlab/core/errors.hpp"
#include "commands.hpp"
#ifdef ARMLAB_HAVE_REALSENSE
#include "armlab/camera/realsense_source.hpp"
#endif

namespace armlab::daemon {
namespace fs = std::filesystem;

namespace {

[[maybe_unused]] constexpr const char* kNotBuilt =
    "this armlabd was built without librealsense2, so it has no RealSense source: install "
    "librealsense2 (Intel's packages, or from source into /opt/librealsense: see the README, "
    "\"Installing on the arm's PC\"), then configure and build again (the build says \"RealSense "
    "source: on\")";

struct CameraOptions {
  std::string serial;
  std::string playback;
  int width = 640;
  int height = 480;
  int rate = 30;
  std::string dir;
  int frames = 30;
};

#ifdef ARMLAB_HAVE_REALSENSE
camera::RealSenseOptions realsense_options(const CameraOptions& o) {
  camera::RealSenseOptions r;
  r.serial = o.serial;
  r.playback = o.playback;
  r.width_px = o.width;
  r.height_px = o.height;
  r.rate_hz = o.rate;
  r.playback_real_time = false;  // a recording gives every frame, however long each takes here
  r.newest_only = false;
  return r;
}

int camera_info(const CameraOptions& o) {
  camera::RealSenseSource source(realsense_options(o));
  const camera::RealSenseInfo& i = source.info();
  const camera::Intrinsics& in = source.intrinsics();
  std::printf("%s, serial %s, firmware %s, USB %s (librealsense %s)\n", i.name.c_str(),
              i.serial.c_str(), i.firmware.c_str(), i.usb_type.empty() ? "-" : i.usb_type.c_str(),
              camera::RealSenseSource::library_version().c_str());
  std::printf("depth unit %.5f m (frames are scaled to mm)\n", i.depth_unit_m);
  std::printf("colour lens model: %s\n", i.distortion_model.c_str());
  if (!i.intrinsics_note.empty()) std::printf("note: %s\n", i.intrinsics_note.c_str());
  std::printf(
      "\n# camera.yaml's intrinsics, as this camera reports them for %dx%d:\n"
      "intrinsics:\n  width: %d\n  height: %d\n  fx: %.4f\n  fy: %.4f\n  cx: %.4f\n  cy: %.4f\n"
      "  distortion: [%.6g, %.6g, %.6g, %.6g, %.6g]  # k1 k2 p1 p2 k3\n",
      in.width_px, in.height_px, in.width_px, in.height_px, in.fx_px, in.fy_px, in.cx_px, in.cy_px,
      in.distortion.k1, in.distortion.k2, in.distortion.p1, in.distortion.p2, in.distortion.k3);
  return kExitOk;
}

int camera_record(const CameraOptions& o) {
  camera::RealSenseSource source(realsense_options(o));
  const MonotonicClock clock;
  camera::Snapshot snap;
  int written = 0;
  const TimePoint give_up =
      clock.now() + from_seconds(10.0 + o.frames / static_cast<double>(o.rate));
  while (written < o.frames) {
    const camera::GrabResult got = source.grab(clock.now(), snap.frame);
    if (got == camera::GrabResult::kEnd) break;
    if (got == camera::GrabResult::kError) {
      std::cerr << "armlabd camera record: " << source.last_error() << "\n";
      return kExitFailure;
    }
    if (got == camera::GrabResult::kNotReady) {
      if (clock.now() > give_up) {
        std::cerr << "armlabd camera record: no frame for 10 s; " << written << " written\n";
        return kExitFailure;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d", written);
    snap.truth.scene = "realsense " + source.info().serial;
    if (const Status st = camera::write_snapshot(fs::path(o.dir) / name, snap); !st) {
      std::cerr << "armlabd camera record: " << st.error().message << "\n";
      return kExitCantCreate;
    }
    ++written;
  }
  const camera::RealSenseStats s = source.stats();
  std::printf("%d frames written to %s (%llu framesets dropped while writing)\n", written,
              o.dir.c_str(), static_cast<unsigned long long>(s.dropped));
  return written > 0 ? kExitOk : kExitFailure;
}
#else
int camera_info(const CameraOptions&) {
  std::cerr << "armlabd camera info: " << kNotBuilt << "\n";
  return kExitConfig;
}
int camera_record(const CameraOptions&) {
  std::cerr << "armlabd camera record: " << kNotBuilt << "\n";
  return kExitConfig;
}
#endif

void add_source_options(CLI::App& cmd, CameraOptions& o) {
  cmd.add_option("--serial", o.serial, "the camera's serial number (default: the first found)");
  cmd.add_option("--playback", o.playback, "play this .bag instead of a camera");
  cmd.add_option("--width", o.width, "colour and depth width (default 640)")
      ->check(CLI::Range(160, 3840));
  cmd.add_option("--height", o.height, "colour and depth height (default 480)")
      ->check(CLI::Range(120, 2160));
  cmd.add_option("--rate", o.rate, "frames a second (default 30)")->check(CLI::Range(1, 300));
}

}  // namespace

std::unique_ptr<camera::FrameSource> make_realsense_source(const cell::CameraSourceConfig& c,
                                                           const fs::path& file) {
#ifdef ARMLAB_HAVE_REALSENSE
  camera::RealSenseOptions r;
  r.serial = c.serial;
  r.width_px = c.width_px;
  r.height_px = c.height_px;
  r.rate_hz = static_cast<int>(std::lround(c.frame_rate_hz));
  return std::make_unique<camera::RealSenseSource>(r);
#else
  throw ConfigError({{file.string(), 0, 0, "hardware.camera.source", kNotBuilt}});
#endif
}

bool realsense_built() {
#ifdef ARMLAB_HAVE_REALSENSE
  return true;
#else
  return false;
#endif
}

void add_camera_commands(CLI::App& app, int& exit_code) {
  auto* camera = app.add_subcommand("camera", "the RealSense: what it reports, and recordings");
  camera->require_subcommand(1);
  auto o = std::make_shared<CameraOptions>();
  auto* info = camera->add_subcommand(
      "info", "the camera's name, serial, firmware, depth unit and intrinsics (camera.yaml's)");
  add_source_options(*info, *o);
  info->callback([o, &exit_code] { exit_code = camera_info(*o); });
  auto* record = camera->add_subcommand(
      "record", "write the camera's frames as snapshot folders (the replay source reads them)");
  add_source_options(*record, *o);
  record->add_option("dir", o->dir, "the folder for frame_00000, frame_00001, ...")->required();
  record->add_option("--frames", o->frames, "how many frames (default 30)")
      ->check(CLI::Range(1, 100000));
  record->callback([o, &exit_code] { exit_code = camera_record(*o); });
}

}  // namespace armlab::daemon
