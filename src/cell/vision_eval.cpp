#include "armlab/cell/vision_eval.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "armlab/vision/calibration_check.hpp"
#include "armlab/vision/projection.hpp"
#include "armlab/world/palette.hpp"
#include "world/seeded_random.hpp"

namespace armlab::cell {
namespace {

constexpr double kFlatCos = 0.985;  // an edge within 10 deg of vertical: the block lies flat

double wrap_quarter(double yaw) {
  // Into [-pi/4, pi/4): a cube looks the same every 90 degrees.
  double y = std::fmod(yaw + M_PI / 4.0, M_PI / 2.0);
  if (y < 0.0) y += M_PI / 2.0;
  return y - M_PI / 4.0;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

double largest(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

struct Footprint {
  double x = 0.0;
  double y = 0.0;
  double radius = 0.0;
};

}  // namespace

std::vector<VisibleBlock> visible_blocks(const camera::SnapshotTruth& truth, int* hidden) {
  struct Flat {
    std::size_t index;
    Vec3 centre;
    double side;
    double yaw;
  };
  std::vector<Flat> flat;
  int not_seen = 0;
  for (std::size_t i = 0; i < truth.blocks.size(); ++i) {
    const auto& b = truth.blocks[i];
    const Eigen::Matrix3d R = b.T_world_block.linear();
    int vertical = -1;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(R(2, a)) > kFlatCos) vertical = a;
    }
    if (vertical < 0) {
      ++not_seen;
      continue;
    }
    const Vec3 edge = R.col((vertical + 1) % 3);
    flat.push_back(
        {i, b.T_world_block.translation(), b.size_m, wrap_quarter(std::atan2(edge.y(), edge.x()))});
  }
  // Lowest first, so each block's level follows from the one under it.
  std::sort(flat.begin(), flat.end(),
            [](const Flat& a, const Flat& b) { return a.centre.z() < b.centre.z(); });
  std::vector<int> level(flat.size(), 1);
  std::vector<bool> covered(flat.size(), false);
  for (std::size_t i = 0; i < flat.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const Vec3 d = flat[i].centre - flat[j].centre;
      const double touching = 0.5 * (flat[i].side + flat[j].side);
      if (std::hypot(d.x(), d.y()) < 0.5 * std::max(flat[i].side, flat[j].side) &&
          std::abs(d.z() - touching) < 0.01) {
        level[i] = std::max(level[i], level[j] + 1);
        covered[j] = true;
      }
    }
  }
  std::vector<VisibleBlock> out;
  for (std::size_t i = 0; i < flat.size(); ++i) {
    if (covered[i]) {
      ++not_seen;
      continue;
    }
    const auto& b = truth.blocks[flat[i].index];
    out.push_back({b.name, b.colour, b.size_m, flat[i].centre + Vec3(0, 0, 0.5 * b.size_m),
                   flat[i].yaw, level[i]});
  }
  if (hidden != nullptr) *hidden = not_seen;
  return out;
}

std::vector<VisibleBlock> visible_blocks(const camera::Snapshot& snapshot, int* hidden) {
  std::vector<VisibleBlock> out = visible_blocks(snapshot.truth, hidden);
  const camera::Intrinsics& k = snapshot.frame.intrinsics;
  for (VisibleBlock& b : out) {
    const double c = std::cos(b.yaw_rad), s = std::sin(b.yaw_rad), half = 0.5 * b.side_m;
    for (const auto& [dx, dy] : {std::pair{1.0, 1.0}, {1.0, -1.0}, {-1.0, 1.0}, {-1.0, -1.0}}) {
      const Vec3 corner =
          b.top_centre_m + Vec3(half * (c * dx - s * dy), half * (s * dx + c * dy), 0.0);
      const auto px = vision::world_to_pixel(corner, k, snapshot.truth.T_world_camera);
      if (!px || px->x() < 0.0 || px->y() < 0.0 || px->x() > k.width_px - 1.0 ||
          px->y() > k.height_px - 1.0) {
        b.in_view = false;
      }
    }
  }
  return out;
}

FrameMatches match_blocks(const std::vector<VisibleBlock>& truth,
                          const vision::BlockDetections& detections,
                          const std::vector<vision::ColourClass>& colours, double max_distance_m) {
  struct Pair {
    double distance;
    int t;
    int d;
  };
  std::vector<Pair> pairs;
  for (std::size_t t = 0; t < truth.size(); ++t) {
    for (std::size_t d = 0; d < detections.blocks.size(); ++d) {
      const Vec3 e = detections.blocks[d].top_centre_world_m - truth[t].top_centre_m;
      const double distance = std::hypot(e.x(), e.y());
      if (distance <= max_distance_m)
        pairs.push_back({distance, static_cast<int>(t), static_cast<int>(d)});
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.distance < b.distance; });
  std::vector<bool> t_used(truth.size(), false), d_used(detections.blocks.size(), false);
  FrameMatches out;
  for (const Pair& p : pairs) {
    if (t_used[p.t] || d_used[p.d]) continue;
    t_used[p.t] = d_used[p.d] = true;
    const VisibleBlock& t = truth[p.t];
    if (!t.in_view) {
      out.out_of_view.push_back(p.d);
      continue;
    }
    const vision::DetectedBlock& d = detections.blocks[p.d];
    BlockMatch m;
    m.truth = p.t;
    m.detection = p.d;
    m.position_error_m = (d.top_centre_world_m - t.top_centre_m).norm();
    m.yaw_error_rad = std::abs(wrap_quarter(d.yaw_rad - t.yaw_rad));
    m.colour_right = d.colour >= 0 && d.colour < static_cast<int>(colours.size()) &&
                     colours[d.colour].name == t.colour;
    m.size_right = std::abs(d.side_m - t.side_m) < 0.002;
    m.level_right = d.level == t.level;
    out.matched.push_back(m);
  }
  for (std::size_t t = 0; t < truth.size(); ++t) {
    if (!t_used[t] && truth[t].in_view) out.missed.push_back(static_cast<int>(t));
  }
  for (std::size_t d = 0; d < detections.blocks.size(); ++d) {
    if (!d_used[d]) out.false_positives.push_back(static_cast<int>(d));
  }
  return out;
}

sim::Scene random_vision_scene(std::uint64_t seed, const camera::BoardConfig& board) {
  // A different stream from the camera mount's, which random_camera_mount draws from `seed`; the
  // seed is hashed first, so neighbouring seeds do not give shifted copies of one stream.
  sim::SeededRandom random(sim::SeededRandom(seed ^ 0x5851F42D4C957F2Dull).next());
  sim::Scene scene;
  scene.name = "vision";
  scene.source = "random vision scene";
  scene.seed = seed;
  scene.T_world_camera = vision::random_camera_mount(seed, board);

  // Light: one lamp from a random direction up to 40 deg off vertical, warm to cool, and the
  // room's ambient; the scene's brightness log-uniform from dim (0.35) to bright (1.4), a factor
  // of 4, as the shipped scenes' `lighting.brightness` range.
  sim::SceneLighting lighting;
  const double zenith = random.uniform(5.0, 40.0) * M_PI / 180.0;
  const double azimuth = random.uniform(-M_PI, M_PI);
  sim::RenderLight lamp;
  lamp.direction_world = -Vec3(std::sin(zenith) * std::cos(azimuth),
                               std::sin(zenith) * std::sin(azimuth), std::cos(zenith));
  lamp.intensity = random.uniform(0.7, 0.9);
  lamp.colour_temperature_k = random.uniform(2700.0, 6500.0);
  lighting.lights = {lamp};
  lighting.ambient_intensity = random.uniform(0.15, 0.3);
  lighting.ambient_colour_temperature_k = random.uniform(3000.0, 6500.0);
  lighting.brightness = 0.35 * std::exp(random.uniform(0.0, std::log(4.0)));
  scene.lighting = lighting;
  // The D435's own depth error: an offset and a tilt of the depth plane (tens of mm across).
  scene.depth_error.offset_m = random.uniform(-0.015, 0.015);
  scene.depth_error.tilt_x_rad = random.uniform(-1.2, 1.2) * M_PI / 180.0;
  scene.depth_error.tilt_y_rad = random.uniform(-1.2, 1.2) * M_PI / 180.0;

  std::vector<Footprint> placed;
  // The sleeping arm and the tags stay clear (the tags are needed for calibration).
  placed.push_back({0.0, 0.0, 0.16});
  placed.push_back({0.0, 0.13, 0.09});  // the gripper of the sleeping arm (tool at y = 123 mm)
  for (const auto& tag : board.tags) {
    placed.push_back({tag.T_world_tag.translation().x(), tag.T_world_tag.translation().y(), 0.04});
  }
  auto clear_at = [&](double x, double y, double radius) {
    for (const auto& f : placed) {
      if (std::hypot(x - f.x, y - f.y) < radius + f.radius + 0.008) return false;
    }
    return true;
  };
  auto find_spot = [&](double radius, double& x, double& y) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      x = random.uniform(board.x_min_m + 0.06, board.x_max_m - 0.06);
      y = random.uniform(board.y_min_m + 0.06, board.y_max_m - 0.06);
      if (clear_at(x, y, radius)) return true;
    }
    return false;
  };
  auto random_colour = [&] { return sim::kRainbow[random.uniform_int(0, 5)]; };
  auto random_size = [&] {
    return random.unit() < 0.5 ? sim::BlockSize::kLarge : sim::BlockSize::kSmall;
  };
  auto block_at = [&](double x, double y, double z, double yaw, sim::BlockSize size) {
    sim::BlockState b;
    b.colour = random_colour();
    b.size = size;
    b.T_world_block =
        make_transform(Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(), Vec3(x, y, z));
    scene.blocks.push_back(b);
  };

  const int singles = random.uniform_int(2, 6);
  const int stacks = random.uniform_int(0, 2);
  const int pairs = random.uniform_int(0, 2);
  const int distractors = random.uniform_int(0, 2);
  for (int i = 0; i < singles; ++i) {
    const auto size = random_size();
    const double side = sim::block_side_m(size);
    double x = 0.0, y = 0.0;
    if (!find_spot(side * 0.75, x, y)) continue;
    placed.push_back({x, y, side * 0.75});
    block_at(x, y, side / 2.0, random.uniform(-M_PI, M_PI), size);
  }
  for (int i = 0; i < stacks; ++i) {
    const int height = random.uniform_int(2, 4);
    double x = 0.0, y = 0.0;
    if (!find_spot(0.038 * 0.8, x, y)) continue;
    placed.push_back({x, y, 0.038 * 0.8});
    // Larger under smaller, as a stack stays up; each level a little off and turned.
    std::vector<sim::BlockSize> sizes;
    sizes.reserve(static_cast<std::size_t>(height));
    for (int l = 0; l < height; ++l) sizes.push_back(random_size());
    std::sort(sizes.begin(), sizes.end());  // kLarge before kSmall
    double z = 0.0;
    const double base_yaw = random.uniform(-M_PI, M_PI);
    for (int l = 0; l < height; ++l) {
      const double side = sim::block_side_m(sizes[l]);
      block_at(x + random.uniform(-0.003, 0.003), y + random.uniform(-0.003, 0.003), z + side / 2.0,
               base_yaw + random.uniform(-0.25, 0.25), sizes[l]);
      z += side;
    }
  }
  for (int i = 0; i < pairs; ++i) {
    // Two flat blocks touching: the second turned 20-45 deg, its corner against the first's face.
    const auto size_a = random_size();
    const auto size_b = random_size();
    const double a = sim::block_side_m(size_a);
    const double b = sim::block_side_m(size_b);
    double x = 0.0, y = 0.0;
    if (!find_spot(a / 2.0 + b * 1.2, x, y)) continue;
    placed.push_back({x, y, a / 2.0 + b * 1.2});
    const double yaw = random.uniform(-M_PI, M_PI);
    const double turn = random.uniform(20.0, 45.0) * M_PI / 180.0;
    const double reach = 0.5 * b * (std::abs(std::cos(turn)) + std::abs(std::sin(turn)));
    const double d = a / 2.0 + reach + 0.0005;
    block_at(x, y, a / 2.0, yaw, size_a);
    block_at(x + d * std::cos(yaw), y + d * std::sin(yaw), b / 2.0, yaw + turn, size_b);
  }
  for (int i = 0; i < distractors; ++i) {
    sim::DistractorState o;
    o.shape = random.unit() < 0.5 ? sim::DistractorShape::kCylinder : sim::DistractorShape::kArch;
    o.colour = random_colour();
    const double radius = sim::footprint_radius_m(o.shape);
    double x = 0.0, y = 0.0;
    if (!find_spot(radius, x, y)) continue;
    placed.push_back({x, y, radius});
    o.T_world_object = make_transform(
        Eigen::AngleAxisd(random.uniform(-M_PI, M_PI), Vec3::UnitZ()).toRotationMatrix(),
        Vec3(x, y, sim::kDistractorHeight_m / 2.0));
    scene.distractors.push_back(o);
  }
  return scene;
}

VisionScore::VisionScore(std::vector<std::string> colour_names)
    : colours_(std::move(colour_names)),
      confusion_(colours_.size(), std::vector<int>(colours_.size() + 1, 0)) {}

void VisionScore::add(const std::vector<VisibleBlock>& truth,
                      const vision::BlockDetections& detections, const FrameMatches& matches) {
  truth_ += static_cast<std::size_t>(
      std::count_if(truth.begin(), truth.end(), [](const VisibleBlock& b) { return b.in_view; }));
  reported_ += detections.blocks.size() - matches.out_of_view.size();
  false_positives_ += matches.false_positives.size();
  for (const BlockMatch& m : matches.matched) {
    ++detected_;
    colour_right_ += m.colour_right ? 1 : 0;
    size_right_ += m.size_right ? 1 : 0;
    level_right_ += m.level_right ? 1 : 0;
    position_mm_.push_back(m.position_error_m * 1000.0);
    yaw_deg_.push_back(m.yaw_error_rad * 180.0 / M_PI);
    const auto t = std::find(colours_.begin(), colours_.end(), truth[m.truth].colour);
    const int d = detections.blocks[m.detection].colour;
    if (t != colours_.end()) {
      const auto row = static_cast<std::size_t>(t - colours_.begin());
      const std::size_t column = d >= 0 && d < static_cast<int>(colours_.size())
                                     ? static_cast<std::size_t>(d)
                                     : colours_.size();
      ++confusion_[row][column];
    }
  }
}

void VisionScore::add_calibration(double camera_position_error_m, double tag_error_m) {
  camera_mm_.push_back(camera_position_error_m * 1000.0);
  tag_mm_.push_back(tag_error_m * 1000.0);
}

void VisionScore::add_frame_time(double ms) {
  frame_ms_.push_back(ms);
}

nlohmann::json VisionScore::json(int scenes) const {
  using nlohmann::json;
  auto ratio = [](std::size_t a, std::size_t b) {
    return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b);
  };
  json confusion = json::object();
  for (std::size_t i = 0; i < colours_.size(); ++i) {
    json row = json::object();
    for (std::size_t j = 0; j < colours_.size(); ++j) {
      if (confusion_[i][j] != 0) row[colours_[j]] = confusion_[i][j];
    }
    if (confusion_[i][colours_.size()] != 0) row["none"] = confusion_[i][colours_.size()];
    confusion[colours_[i]] = row;
  }
  return json{
      {"scenes", scenes},
      {"blocks",
       {{"truth", truth_},
        {"detected", detected_},
        {"detection_rate", ratio(detected_, truth_)},
        {"false_positives", false_positives_},
        {"false_positive_rate", ratio(false_positives_, reported_)},
        {"position_error_mm",
         {{"mean", mean(position_mm_)},
          {"p95", percentile(position_mm_, 0.95)},
          {"max", largest(position_mm_)}}},
        {"yaw_error_deg", {{"p95", percentile(yaw_deg_, 0.95)}, {"max", largest(yaw_deg_)}}},
        {"colour_accuracy", ratio(colour_right_, detected_)},
        {"size_accuracy", ratio(size_right_, detected_)},
        {"level_accuracy", ratio(level_right_, detected_)},
        {"confusion", confusion}}},
      {"calibration",
       {{"camera_position_error_mm",
         {{"median", percentile(camera_mm_, 0.5)}, {"max", largest(camera_mm_)}}},
        {"tag_error_mm", {{"max", largest(tag_mm_)}}}}},
      {"time_ms_per_frame",
       {{"median", percentile(frame_ms_, 0.5)}, {"p95", percentile(frame_ms_, 0.95)}}}};
}

}  // namespace armlab::cell
