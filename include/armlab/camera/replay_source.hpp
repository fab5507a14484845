#pragma once
// A frame source that plays back snapshots (snapshot.hpp): either one snapshot directory, or a
// directory whose subdirectories are snapshots, played in name order. Frame i is due at
// start + i / rate; grab(now) gives the newest due frame not given yet and kEnd after the last
// (or starts over when looping). Frame times are the replay times, so a replay is a step
// function of the clock it is given.

#include <filesystem>
#include <string>
#include <vector>

#include "armlab/camera/frame_source.hpp"

namespace armlab::camera {

struct ReplayOptions {
  double rate_hz = 30.0;
  bool loop = false;
  TimePoint start{0};
};

class ReplaySource final : public FrameSource {
 public:
  // Lists the snapshots and reads the first one's intrinsics. Throws ArmlabError (naming the
  // path) when there is no snapshot there or the first one cannot be read.
  explicit ReplaySource(const std::filesystem::path& path, ReplayOptions options = {});

  const Intrinsics& intrinsics() const override { return intrinsics_; }
  [[nodiscard]] GrabResult grab(TimePoint now, Frame& out) override;
  const std::string& last_error() const override { return error_; }

  std::size_t frame_count() const { return dirs_.size(); }

 private:
  std::vector<std::filesystem::path> dirs_;
  ReplayOptions options_;
  Intrinsics intrinsics_;
  std::size_t next_ = 0;  // index of the next frame to give (counts past the end when looping)
  std::uint64_t sequence_ = 0;
  std::string error_;
};

}  // namespace armlab::camera
