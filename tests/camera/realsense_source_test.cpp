// The RealSense source through the real librealsense2, with no camera (issue 15): frames rendered
// by the simulator (`armlabd sim snapshot`) go into librealsense's software device, its recorder
// writes them as a .bag, and the source plays that .bag through rs2::pipeline exactly as it would
// a camera's stream: the same pixels back (RGB to BGR), depth in mm whatever the camera's unit
// (a D435's 1 mm, an L515's 0.25 mm), the stream's intrinsics, the hardware time stamps, the end.

#include "armlab/camera/realsense_source.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <librealsense2/hpp/rs_internal.hpp>
#include <librealsense2/rs.hpp>
#include <opencv2/imgproc.hpp>

#include "armlab/camera/snapshot.hpp"
#include "armlab/core/errors.hpp"
#include "support/command.hpp"
#include "support/property.hpp"
#include "support/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using armlab::camera::Frame;
using armlab::camera::GrabResult;
using armlab::camera::RealSenseOptions;
using armlab::camera::RealSenseSource;
using armlab::camera::Snapshot;
using armlab::testing::TempDir;

// Two rendered frames of two seeded scenes.
std::vector<Snapshot> rendered(const fs::path& dir) {
  std::vector<Snapshot> out;
  for (int seed : {3, 4}) {
    const fs::path to = dir / ("snap_" + std::to_string(seed));
    const auto run = armlab::testing::run_command(
        std::string(ARMLABD_PATH) + " sim snapshot --scene pick_n_stack --seed " +
        std::to_string(seed) + " --out " + to.string() + " 2>&1");
    EXPECT_EQ(run.exit_code, 0) << run.output;
    auto snap = armlab::camera::read_snapshot(to);
    EXPECT_TRUE(snap) << snap.error().message;
    if (snap) out.push_back(*snap);
  }
  return out;
}

constexpr double kFrameMs = 1000.0 / 30.0;
constexpr double kFirstStampMs = 5000.0;

void* owned_copy(const cv::Mat& m) {
  const std::size_t bytes = m.total() * m.elemSize();
  auto* copy = new std::uint8_t[bytes];
  std::memcpy(copy, m.data, bytes);
  return copy;
}
void release(void* p) {
  delete[] static_cast<std::uint8_t*>(p);
}

// The frames as a camera with depth unit `depth_unit_m` would stream them, recorded to `bag`.
void record_bag(const fs::path& bag, const std::vector<Snapshot>& frames, float depth_unit_m,
                int repeats) {
  const auto& in = frames.front().frame.intrinsics;
  rs2_intrinsics ri{in.width_px,
                    in.height_px,
                    static_cast<float>(in.cx_px),
                    static_cast<float>(in.cy_px),
                    static_cast<float>(in.fx_px),
                    static_cast<float>(in.fy_px),
                    RS2_DISTORTION_BROWN_CONRADY,
                    {static_cast<float>(in.distortion.k1), static_cast<float>(in.distortion.k2),
                     static_cast<float>(in.distortion.p1), static_cast<float>(in.distortion.p2),
                     static_cast<float>(in.distortion.k3)}};
  rs2::software_device device;
  rs2::software_sensor depth_sensor = device.add_sensor("Depth");
  rs2::software_sensor colour_sensor = device.add_sensor("Color");
  rs2::stream_profile depth_profile = depth_sensor.add_video_stream(
      {RS2_STREAM_DEPTH, 0, 0, in.width_px, in.height_px, 30, 2, RS2_FORMAT_Z16, ri});
  rs2::stream_profile colour_profile = colour_sensor.add_video_stream(
      {RS2_STREAM_COLOR, 0, 1, in.width_px, in.height_px, 30, 3, RS2_FORMAT_RGB8, ri});
  depth_sensor.add_read_only_option(RS2_OPTION_DEPTH_UNITS, depth_unit_m);
  depth_profile.register_extrinsics_to(colour_profile, {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}});
  device.register_info(RS2_CAMERA_INFO_NAME, "armlab test camera");
  device.register_info(RS2_CAMERA_INFO_SERIAL_NUMBER, "000000000042");
  device.create_matcher(RS2_MATCHER_DLR_C);

  rs2::recorder recorder(bag.string(), device);
  rs2::syncer sync;
  depth_sensor.open(depth_profile);
  colour_sensor.open(colour_profile);
  depth_sensor.start(sync);
  colour_sensor.start(sync);
  int number = 0;
  for (int r = 0; r < repeats; ++r) {
    for (const Snapshot& s : frames) {
      cv::Mat rgb;
      cv::cvtColor(s.frame.color_bgr, rgb, cv::COLOR_BGR2RGB);
      cv::Mat raw;  // the camera's counts: mm over its unit
      s.frame.depth_mm.convertTo(raw, CV_16U, armlab::camera::kDepthUnitM / depth_unit_m);
      const double stamp = kFirstStampMs + number * kFrameMs;
      // The library keeps the pixels until its writer thread is done with them: a copy of its own,
      // freed by the deleter it calls then.
      depth_sensor.on_video_frame({owned_copy(raw), release, in.width_px * 2, 2, stamp,
                                   RS2_TIMESTAMP_DOMAIN_HARDWARE_CLOCK, number, depth_profile.get(),
                                   depth_unit_m});
      colour_sensor.on_video_frame({owned_copy(rgb), release, in.width_px * 3, 3, stamp,
                                    RS2_TIMESTAMP_DOMAIN_HARDWARE_CLOCK, number,
                                    colour_profile.get(), 0.0F});
      (void)sync.wait_for_frames(2000);  // both delivered (and written) before the next
      ++number;
    }
  }
  depth_sensor.stop();
  colour_sensor.stop();
  depth_sensor.close();
  colour_sensor.close();
}

// A recording played to its end through the source: the source, and every frame it gave.
struct Playback {
  std::unique_ptr<RealSenseSource> source;
  std::vector<Frame> frames;
};

Playback play(const fs::path& bag) {
  RealSenseOptions o;
  o.playback = bag;
  o.playback_real_time = false;
  Playback p{std::make_unique<RealSenseSource>(o), {}};
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  armlab::TimePoint now{0};
  while (std::chrono::steady_clock::now() < until) {
    Frame f;
    now += armlab::from_seconds(0.001);
    const GrabResult r = p.source->grab(now, f);
    if (r == GrabResult::kEnd) break;
    EXPECT_NE(r, GrabResult::kError) << p.source->last_error();
    if (r == GrabResult::kFrame)
      p.frames.push_back(std::move(f));
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return p;
}

// Two seeded scenes rendered, recorded as a camera with `depth_unit_m` streams them (`repeats`
// times over) and played back.
struct RoundTrip {
  std::vector<Snapshot> recorded;
  fs::path bag;
  Playback played;
};
RoundTrip round_trip(const fs::path& dir, float depth_unit_m, int repeats) {
  RoundTrip t;
  t.recorded = rendered(dir);
  if (t.recorded.size() != 2) return t;
  t.bag = dir / "camera.bag";
  record_bag(t.bag, t.recorded, depth_unit_m, repeats);
  t.played = play(t.bag);
  return t;
}

// Which rendered frame this is, by its hardware time stamp.
const Snapshot& recorded_for(const Frame& f, const std::vector<Snapshot>& frames) {
  const auto n = static_cast<long>(std::lround((f.device_time_ms - kFirstStampMs) / kFrameMs));
  return frames[static_cast<std::size_t>(n) % frames.size()];
}

int differing_pixels(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  return cv::countNonZero(diff.reshape(1));
}

void expect_frames_as_recorded(const std::vector<Frame>& played,
                               const std::vector<Snapshot>& frames, int depth_tolerance_mm) {
  ASSERT_GE(played.size(), 2U);
  std::uint64_t last_sequence = 0;
  for (const Frame& f : played) {
    const Snapshot& s = recorded_for(f, frames);
    EXPECT_GT(f.sequence, last_sequence);
    last_sequence = f.sequence;
    EXPECT_EQ(f.intrinsics.width_px, s.frame.intrinsics.width_px);
    EXPECT_NEAR(f.intrinsics.fx_px, s.frame.intrinsics.fx_px, 1e-3);
    EXPECT_NEAR(f.intrinsics.cy_px, s.frame.intrinsics.cy_px, 1e-3);
    EXPECT_EQ(differing_pixels(f.color_bgr, s.frame.color_bgr), 0) << "colour changed";
    cv::Mat diff;
    cv::absdiff(f.depth_mm, s.frame.depth_mm, diff);
    double worst = 0.0;
    cv::minMaxLoc(diff, nullptr, &worst);
    EXPECT_LE(worst, depth_tolerance_mm) << "depth changed";
    // Both frames show a board about a metre below the camera.
    EXPECT_GT(f.depth_mm.at<std::uint16_t>(f.depth_mm.rows / 2, f.depth_mm.cols / 2), 500);
  }
}

TEST(RealSenseSource, ABagOfRenderedFramesPlaysBackAsTheCameraWouldStreamThem) {
  TempDir dir("armlab_rs_bag");
  // 16 pairs: the source keeps the newest frame, so a test machine slow to take them drops some
  // (one of 6 pairs came through on a loaded CI machine); enough arrive to check.
  const RoundTrip t = round_trip(dir.path, 0.001F, 8);
  ASSERT_EQ(t.recorded.size(), 2U);
  const std::vector<Snapshot>& frames = t.recorded;
  const fs::path& bag = t.bag;
  const std::vector<Frame>& played = t.played.frames;
  const RealSenseSource* source = t.played.source.get();
  expect_frames_as_recorded(played, frames, 0);
  EXPECT_EQ(source->info().name, "armlab test camera");
  EXPECT_EQ(source->info().serial, "000000000042");
  EXPECT_NEAR(source->info().depth_unit_m, 0.001, 1e-9);
  EXPECT_EQ(source->stats().frames, played.size());
  EXPECT_LE(played.size(), 16U);

  // The commands on the same recording: what the camera reports, and its frames as snapshots the
  // replay source and `armlabd detect` read back.
  const auto info = armlab::testing::run_command(
      std::string(ARMLABD_PATH) + " camera info --playback " + bag.string() + " 2>&1");
  EXPECT_EQ(info.exit_code, 0) << info.output;
  EXPECT_NE(info.output.find("armlab test camera, serial 000000000042"), std::string::npos)
      << info.output;
  EXPECT_NE(
      info.output.find("fx: " + std::to_string(frames[0].frame.intrinsics.fx_px).substr(0, 6)),
      std::string::npos)
      << info.output;
  const auto record = armlab::testing::run_command(
      std::string(ARMLABD_PATH) + " camera record " + (dir.path / "rec").string() +
      " --frames 2 --playback " + bag.string() + " 2>&1");
  EXPECT_EQ(record.exit_code, 0) << record.output;
  const auto again = armlab::camera::read_snapshot(dir.path / "rec" / "frame_00001");
  ASSERT_TRUE(again) << again.error().message << record.output;
  EXPECT_EQ(
      differing_pixels(again->frame.color_bgr, recorded_for(again->frame, frames).frame.color_bgr),
      0);
}

TEST(RealSenseSource, AnL515sQuarterMillimetreDepthComesOutInMillimetres) {
  TempDir dir("armlab_rs_l515");
  const RoundTrip t = round_trip(dir.path, 0.00025F, 2);
  ASSERT_EQ(t.recorded.size(), 2U);
  EXPECT_NEAR(t.played.source->info().depth_unit_m, 0.00025, 1e-9);
  expect_frames_as_recorded(t.played.frames, t.recorded, 0);
}

TEST(RealSenseSource, AMissingRecordingIsRefusedWithWhatItWanted) {
  RealSenseOptions o;
  o.playback = "/nonexistent/run.bag";
  try {
    RealSenseSource source(o);
    ADD_FAILURE() << "a missing .bag was accepted";
  } catch (const armlab::ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/run.bag: no such file"), std::string::npos)
        << e.what();
  }
}

}  // namespace
