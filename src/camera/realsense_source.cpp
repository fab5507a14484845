#include "armlab/camera/realsense_source.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <librealsense2/rs.hpp>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "armlab/core/errors.hpp"

namespace armlab::camera {
namespace {

std::string info_of(const rs2::device& device, rs2_camera_info what) {
  return device.supports(what) ? device.get_info(what) : std::string();
}

Intrinsics intrinsics_of(const rs2_intrinsics& in) {
  Intrinsics out;
  out.width_px = in.width;
  out.height_px = in.height;
  out.fx_px = in.fx;
  out.fy_px = in.fy;
  out.cx_px = in.ppx;
  out.cy_px = in.ppy;
  // librealsense's Brown-Conrady coefficients are OpenCV's, in OpenCV's order.
  out.distortion = {in.coeffs[0], in.coeffs[1], in.coeffs[2], in.coeffs[3], in.coeffs[4]};
  return out;
}

bool any_coefficient(const rs2_intrinsics& in) {
  for (float c : in.coeffs) {
    if (c != 0.0F) return true;
  }
  return false;
}

}  // namespace

struct RealSenseSource::Impl {
  RealSenseOptions options;
  rs2::context context;
  rs2::pipeline pipeline{context};
  rs2::align align{RS2_STREAM_COLOR};
  Intrinsics intrinsics;
  RealSenseInfo info;
  std::string error;
  std::uint64_t sequence = 0;
  std::atomic<std::uint64_t> frames{0}, dropped{0}, unsynced{0}, disconnects{0}, reconnects{0};
  bool lost = false;
  // Set from librealsense's thread when a camera comes or goes; grab() looks what went.
  std::atomic<bool> devices_changed{false};
  TimePoint next_reconnect{0};
  bool playback = false;
  std::chrono::steady_clock::time_point started;

  void start() {
    rs2::config config;
    if (!options.playback.empty()) {
      config.enable_device_from_file(options.playback.string(), /*repeat_playback=*/false);
    } else {
      if (!options.serial.empty()) config.enable_device(options.serial);
      config.enable_stream(RS2_STREAM_COLOR, options.width_px, options.height_px, RS2_FORMAT_RGB8,
                           options.rate_hz);
      config.enable_stream(RS2_STREAM_DEPTH, options.width_px, options.height_px, RS2_FORMAT_Z16,
                           options.rate_hz);
    }
    const rs2::pipeline_profile profile = pipeline.start(config);
    started = std::chrono::steady_clock::now();
    const rs2::device device = profile.get_device();
    playback = device.is<rs2::playback>();
    if (playback) device.as<rs2::playback>().set_real_time(options.playback_real_time);
    info.name = info_of(device, RS2_CAMERA_INFO_NAME);
    info.serial = info_of(device, RS2_CAMERA_INFO_SERIAL_NUMBER);
    info.firmware = info_of(device, RS2_CAMERA_INFO_FIRMWARE_VERSION);
    info.usb_type = info_of(device, RS2_CAMERA_INFO_USB_TYPE_DESCRIPTOR);
    for (const rs2::sensor& sensor : device.query_sensors()) {
      if (const auto depth = sensor.as<rs2::depth_sensor>())
        info.depth_unit_m = depth.get_depth_scale();
    }
    const auto colour = profile.get_stream(RS2_STREAM_COLOR).as<rs2::video_stream_profile>();
    if (colour.format() != RS2_FORMAT_RGB8 && colour.format() != RS2_FORMAT_BGR8) {
      throw ArmlabError(std::string("RealSense: the colour stream is ") +
                        rs2_format_to_string(colour.format()) + ", not RGB8 or BGR8");
    }
    const rs2_intrinsics in = colour.get_intrinsics();
    intrinsics = intrinsics_of(in);
    info.distortion_model = rs2_distortion_to_string(in.model);
    info.intrinsics_note.clear();
    if (any_coefficient(in) && in.model != RS2_DISTORTION_BROWN_CONRADY &&
        in.model != RS2_DISTORTION_MODIFIED_BROWN_CONRADY) {
      info.intrinsics_note = std::string("the colour stream's lens model is ") +
                             info.distortion_model +
                             ", not Brown-Conrady: its coefficients are taken as Brown-Conrady; "
                             "calibrate the intrinsics (armlabd calibrate intrinsics) to be sure";
      intrinsics.distortion = {};
    }
  }

  // Whether the camera that streamed (its serial) is plugged in.
  bool present() {
    for (const rs2::device& d : context.query_devices()) {
      if (info_of(d, RS2_CAMERA_INFO_SERIAL_NUMBER) == info.serial) return true;
    }
    return false;
  }

  // Once a reconnect period: the camera back, the pipeline restarted on it. False (and `error`
  // says why) while it is not.
  bool try_reconnect(TimePoint now) {
    if (now < next_reconnect) return false;
    next_reconnect = now + from_seconds(options.reconnect_period_s);
    if (!present()) {
      error = "RealSense " + info.serial + ": unplugged (or reset); looking for it again every " +
              std::to_string(options.reconnect_period_s) + " s: check its USB cable (a USB 3 port)";
      return false;
    }
    try {
      pipeline = rs2::pipeline(context);
      start();
    } catch (const std::exception& e) {
      error = std::string("RealSense: the camera is back but does not start yet: ") + e.what();
      return false;
    }
    lost = false;
    error.clear();
    ++reconnects;
    return true;
  }
};

RealSenseSource::RealSenseSource(const RealSenseOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  const bool file = !options.playback.empty();
  if (file && !std::filesystem::is_regular_file(options.playback)) {
    throw ArmlabError("RealSense playback " + options.playback.string() +
                      ": no such file (a .bag written by librealsense's recorder)");
  }
  if (!file && impl_->context.query_devices().size() == 0) {
    throw ArmlabError(
        "no RealSense camera found: is it plugged in, into a USB 3 port (lsusb lists Intel "
        "8086:0b07 for a D435), and may this user use it (Intel's udev rules, groups video and "
        "plugdev)?");
  }
  try {
    impl_->start();
  } catch (const rs2::error& e) {
    throw ArmlabError(std::string("RealSense: cannot start ") +
                      (file ? "the playback of " + options.playback.string()
                            : "colour and depth at " + std::to_string(options.width_px) + "x" +
                                  std::to_string(options.height_px) + ", " +
                                  std::to_string(options.rate_hz) + " Hz" +
                                  (options.serial.empty() ? "" : " on " + options.serial)) +
                      ": " + e.what() + " (" + e.get_failed_function() +
                      "); check the mode is one the camera offers (armlabd camera info)");
  }
  // librealsense calls this from its own thread when a camera comes or goes: only a flag, so
  // that thread never touches the pipeline grab() uses.
  Impl* impl = impl_.get();
  impl_->context.set_devices_changed_callback(
      [impl](rs2::event_information&) { impl->devices_changed = true; });
}

RealSenseSource::~RealSenseSource() {
  try {
    impl_->pipeline.stop();
  } catch (const rs2::error&) {
    // Stopped already (unplugged, or a playback at its end).
  }
}

const Intrinsics& RealSenseSource::intrinsics() const {
  return impl_->intrinsics;
}
const std::string& RealSenseSource::last_error() const {
  return impl_->error;
}
const RealSenseInfo& RealSenseSource::info() const {
  return impl_->info;
}

RealSenseStats RealSenseSource::stats() const {
  return {impl_->frames.load(), impl_->dropped.load(), impl_->unsynced.load(),
          impl_->disconnects.load(), impl_->reconnects.load()};
}

std::string RealSenseSource::library_version() {
  return RS2_API_VERSION_STR;
}

GrabResult RealSenseSource::grab(TimePoint now, Frame& out) {
  Impl& s = *impl_;
  if (s.devices_changed.exchange(false) && !s.lost && !s.playback && !s.present()) {
    s.lost = true;
    ++s.disconnects;
    try {
      s.pipeline.stop();
    } catch (const rs2::error&) {
    }
    s.next_reconnect = now;  // say so at once
  }
  if (s.lost && !s.try_reconnect(now)) return GrabResult::kError;
  rs2::frameset newest;
  std::uint64_t got = 0;
  try {
    for (rs2::frameset fs; s.pipeline.poll_for_frames(&fs);) {
      newest = fs;
      ++got;
      if (!s.options.newest_only) break;
    }
  } catch (const rs2::error& e) {
    s.error = std::string("RealSense: ") + e.what();
    return GrabResult::kError;
  }
  if (got == 0) {
    // A playback that has stopped is at its end; (right after start() it may not have begun).
    if (s.playback &&
        (s.frames > 0 || std::chrono::steady_clock::now() - s.started > std::chrono::seconds(2)) &&
        s.pipeline.get_active_profile().get_device().as<rs2::playback>().current_status() ==
            RS2_PLAYBACK_STATUS_STOPPED) {
      return GrabResult::kEnd;
    }
    return GrabResult::kNotReady;
  }
  s.dropped += got - 1;
  const rs2::frameset aligned = s.align.process(newest);
  const rs2::video_frame colour = aligned.get_color_frame();
  const rs2::depth_frame depth = aligned.get_depth_frame();
  if (!colour || !depth) {
    s.error = "RealSense: a frameset without colour or depth (the streams are not in sync yet)";
    return GrabResult::kNotReady;
  }
  // A pair that the pipeline's syncer matched across frame periods (a stream that stalled, or the
  // first frames) would put one moment's depth under another's colour: skipped, and counted.
  const double apart_ms = std::abs(colour.get_timestamp() - depth.get_timestamp());
  if (apart_ms > 0.5 * 1000.0 / std::max(1, s.options.rate_hz)) {
    ++s.unsynced;
    return GrabResult::kNotReady;
  }
  const Intrinsics& in = s.intrinsics;
  if (colour.get_width() != in.width_px || colour.get_height() != in.height_px ||
      depth.get_width() != in.width_px || depth.get_height() != in.height_px) {
    s.error = "RealSense: a frame of another size than the stream's intrinsics";
    return GrabResult::kError;
  }
  out.allocate(in);
  const cv::Mat colour_in(in.height_px, in.width_px, CV_8UC3, const_cast<void*>(colour.get_data()),
                          static_cast<std::size_t>(colour.get_stride_in_bytes()));
  if (colour.get_profile().format() == RS2_FORMAT_RGB8)
    cv::cvtColor(colour_in, out.color_bgr, cv::COLOR_RGB2BGR);
  else
    colour_in.copyTo(out.color_bgr);
  const cv::Mat depth_in(in.height_px, in.width_px, CV_16UC1, const_cast<void*>(depth.get_data()),
                         static_cast<std::size_t>(depth.get_stride_in_bytes()));
  const double to_mm = depth.get_units() / kDepthUnitM;
  if (std::abs(to_mm - 1.0) < 1e-6)
    depth_in.copyTo(out.depth_mm);
  else
    depth_in.convertTo(out.depth_mm, CV_16U, to_mm);  // (rounds to the nearest mm)
  out.intrinsics = in;
  out.time = now;
  out.sequence = ++s.sequence;
  out.device_time_ms = colour.get_timestamp();
  ++s.frames;
  return GrabResult::kFrame;
}

}  // namespace armlab::camera
