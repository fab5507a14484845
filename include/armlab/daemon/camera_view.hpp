#pragma once
// What the page draws over the camera image: the newest look's frame and, as data in that frame's
// pixels, what vision made of it (the tags found and where the calibration puts them, the blocks
// of the world model as outlines, the arm's mask, the board's grid). The page draws these itself,
// so the JPEG is the camera's own picture and each overlay can be switched off. Projected here,
// through the lens model, so the page needs no camera maths. Not realtime (allocates).

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "armlab/camera/board.hpp"
#include "armlab/camera/frame.hpp"
#include "armlab/cell/cell_vision.hpp"

namespace armlab::daemon {

struct CameraView {
  std::uint64_t look = 0;  // CellVision::looks() when it was taken
  camera::Frame frame;
  nlohmann::json overlay;  // docs/web.md, "/api/view"
};

// The view of `vision`'s newest frame (copied), at `time_s` of the cell's clock.
std::shared_ptr<const CameraView> make_camera_view(const cell::CellVision& vision,
                                                   const camera::BoardConfig& board, double time_s);

// The frame as the page shows it: the colour image, or the depth coloured near-red to far-blue
// over the board's range of depths; JPEG.
std::string camera_jpeg(const camera::Frame& frame, bool depth, int quality = 80);

}  // namespace armlab::daemon
