#pragma once
// A frame source over librealsense2 (its C++ API, rs2::pipeline): colour and depth of a RealSense
// (D435 at 640x480, 30 Hz by default; an L515 at 1280x720 works too), depth aligned to colour
// (rs2::align) and scaled to millimetres whatever the camera's depth unit (0.001 m on a D435,
// 0.00025 m on an L515), the colour stream's own intrinsics and distortion in every frame, and the
// camera's hardware time stamp beside the cell's time. Or a recording: `playback` plays a .bag
// through the same pipeline, exactly as a camera would deliver it.
//
// grab() takes the newest frameset the pipeline holds (older ones are dropped and counted), so it
// never falls behind; the camera thread (cell/camera_thread.hpp) calls it into the frame pool.
// Unplugged: grab() reports the loss (kError, last_error() says what to do) and, every
// `reconnect_period_s`, looks for the camera again; once it is back the stream resumes.
//
// Built only when CMake finds librealsense2 (ARMLAB_HAVE_REALSENSE); this header needs none of
// it. Not realtime (the library allocates); one thread calls grab().

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "armlab/camera/frame_source.hpp"

namespace armlab::camera {

struct RealSenseOptions {
  int width_px = 640;
  int height_px = 480;
  int rate_hz = 30;
  std::string serial;              // empty: the first RealSense found
  std::filesystem::path playback;  // a .bag to play instead of a camera
  bool playback_real_time = true;  // false: as fast as grab() takes the frames
  // true: grab() skips to the newest frameset (vision wants now, not then); false: every frameset
  // in order, as far as the pipeline's queue keeps them (a recording wants all).
  bool newest_only = true;
  double reconnect_period_s = 1.0;  // after an unplug, how often to look for the camera again
};

struct RealSenseInfo {
  std::string name;  // "Intel RealSense D435"
  std::string serial;
  std::string firmware;
  std::string usb_type;  // "3.2"; a D435 on USB 2 delivers fewer modes
  double depth_unit_m = 0.001;
  std::string distortion_model;  // as librealsense names it ("Brown Conrady", ...)
  // Non-empty when the colour stream's lens model is not the Brown-Conrady this project uses;
  // then calibrate the intrinsics instead (armlabd calibrate intrinsics).
  std::string intrinsics_note;
};

struct RealSenseStats {
  std::uint64_t frames = 0;       // framesets handed out
  std::uint64_t dropped = 0;      // framesets superseded before grab() came
  std::uint64_t unsynced = 0;     // framesets whose depth and colour were half a period apart
  std::uint64_t disconnects = 0;  // the camera went away
  std::uint64_t reconnects = 0;   // and came back
};

class RealSenseSource final : public FrameSource {
 public:
  // Starts the pipeline. Throws ArmlabError when no camera (or not the one with `serial`) is
  // found, the mode is not offered, or the recording cannot be read; the message says what to do.
  explicit RealSenseSource(const RealSenseOptions& options = {});
  ~RealSenseSource() override;
  RealSenseSource(const RealSenseSource&) = delete;
  RealSenseSource& operator=(const RealSenseSource&) = delete;

  const Intrinsics& intrinsics() const override;
  [[nodiscard]] GrabResult grab(TimePoint now, Frame& out) override;
  const std::string& last_error() const override;

  const RealSenseInfo& info() const;
  RealSenseStats stats() const;

  // The librealsense version this was built with ("2.56.5").
  static std::string library_version();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::camera
