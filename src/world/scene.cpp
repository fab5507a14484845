#include "armlab/world/scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "armlab/core/units.hpp"
#include "world/seeded_random.hpp"

namespace armlab::sim {

void SceneLighting::apply_to(RenderScene& scene) const {
  scene.lights.assign(lights.begin(), lights.end());
  for (RenderLight& light : scene.lights) light.intensity *= brightness;
  scene.ambient_intensity = ambient_intensity * brightness;
  scene.ambient_colour_temperature_k = ambient_colour_temperature_k;
}

std::string describe_appearance(const SceneLighting& lighting, const RenderDepthError& depth) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(2);
  out << "brightness " << lighting.brightness;
  if (!lighting.lights.empty()) {
    const RenderLight& lamp = lighting.lights.front();
    const Vec3& d = lamp.direction_world;
    out.precision(0);
    out << ", lamp " << lamp.colour_temperature_k << " K at azimuth "
        << rad_to_deg(std::atan2(-d.y(), -d.x())) << " deg, elevation "
        << rad_to_deg(std::asin(std::clamp(-d.z(), -1.0, 1.0))) << " deg";
    out.precision(2);
    out << " (intensity " << lamp.intensity * lighting.brightness << ")";
  }
  out.precision(0);
  out << ", ambient " << lighting.ambient_colour_temperature_k << " K";
  out.precision(1);
  out << "; depth error: offset " << depth.offset_m * 1000.0 << " mm, tilt "
      << rad_to_deg(depth.tilt_x_rad) << " / " << rad_to_deg(depth.tilt_y_rad) << " deg";
  out.precision(0);
  // How far apart the error plane puts the board's near and far sides at 1 m, in the image's width.
  out << " (" << 1000.0 * std::abs(std::tan(depth.tilt_x_rad)) * 0.53 * 2.0 << " mm across at 1 m)";
  return out.str();
}

bool ArmDifferences::any() const {
  const auto nonzero = [](const std::array<double, kinematics::kNumJoints>& a) {
    return std::any_of(a.begin(), a.end(), [](double v) { return v != 0.0; });
  };
  return nonzero(link_length_offset_m) || nonzero(joint_zero_offset_rad) || nonzero(backlash_rad);
}

namespace {

constexpr double kPlacementMargin_m = 0.006;  // gap kept between random blocks' bounding circles
constexpr int kPlacementAttempts = 2000;

// A circle on the board: a block's footprint (its bounding circle) or an area kept clear.
struct Circle {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.0;
};

double footprint_radius(BlockSize size) {
  return block_side_m(size) * std::sqrt(0.5);
}

Transform block_pose(double x, double y, double z, double yaw) {
  return make_transform(rotation_rpy(0.0, 0.0, yaw), Vec3(x, y, z));
}

BlockColour read_colour(const config::Value& value) {
  const std::string word =
      value.choice({"red", "orange", "yellow", "green", "blue", "violet", "purple"});
  return colour_from_name(word).value_or(BlockColour::kRed);
}

BlockSize read_size(const config::Value& value) {
  return size_from_name(value.choice({"large", "small"})).value_or(BlockSize::kLarge);
}

std::array<double, kinematics::kNumJoints> read_joint_array(config::Map& map, std::string_view key,
                                                            Quantity quantity) {
  std::array<double, kinematics::kNumJoints> out{};
  if (auto value = map.optional(key)) {
    const auto numbers = value->numbers(quantity, kinematics::kNumJoints);
    if (numbers.size() == out.size()) std::copy(numbers.begin(), numbers.end(), out.begin());
  }
  return out;
}

void read_fixed_blocks(const config::Value& list, Scene& scene, std::vector<Circle>& placed) {
  for (const auto& item : list.list()) {
    config::Map block = item.map();
    BlockState state;
    state.colour = read_colour(block.required("colour"));
    state.size = read_size(block.required("size"));
    const double side = block_side_m(state.size);
    const config::Value position = block.required("position");
    const auto xyz = position.numbers(Quantity::kLength);
    if (!position.is_missing() && xyz.size() != 2 && xyz.size() != 3) {
      position.error("expected [x, y] (on the board) or [x, y, z] (the block's centre)");
    }
    const double x = xyz.size() >= 2 ? xyz[0] : 0.0;
    const double y = xyz.size() >= 2 ? xyz[1] : 0.0;
    const double z = xyz.size() == 3 ? xyz[2] : side / 2.0;
    const double yaw = block.number_or("yaw", Quantity::kAngle, 0.0);
    state.T_world_block = block_pose(x, y, z, yaw);
    block.finish();
    scene.blocks.push_back(state);
    placed.push_back({x, y, footprint_radius(state.size)});
  }
}

// distractors: [{shape: cylinder|arch, colour: red, position: [x, y], yaw: 0}], standing on the
// board.
void read_distractors(const config::Value& list, Scene& scene, std::vector<Circle>& placed) {
  for (const auto& item : list.list()) {
    config::Map object = item.map();
    DistractorState state;
    state.shape = shape_from_name(object.required("shape").choice({"cylinder", "arch"}))
                      .value_or(DistractorShape::kCylinder);
    state.colour = read_colour(object.required("colour"));
    const auto xy = object.required("position").numbers(Quantity::kLength, 2);
    const double yaw = object.number_or("yaw", Quantity::kAngle, 0.0);
    object.finish();
    if (xy.size() != 2) continue;
    state.T_world_object = block_pose(xy[0], xy[1], kDistractorHeight_m / 2.0, yaw);
    scene.distractors.push_back(state);
    placed.push_back({xy[0], xy[1], footprint_radius_m(state.shape)});
  }
}

const SceneRegion* find_region(const Scene& scene, const std::string& name) {
  for (const auto& region : scene.regions) {
    if (region.name == name) return &region;
  }
  return nullptr;
}

bool clear_of(double x, double y, double radius, const std::vector<Circle>& placed,
              const std::vector<Circle>& keep_out) {
  for (const auto& p : placed) {
    if (std::hypot(x - p.x_m, y - p.y_m) < radius + p.radius_m + kPlacementMargin_m) return false;
  }
  for (const auto& k : keep_out) {
    if (std::hypot(x - k.x_m, y - k.y_m) < radius + k.radius_m) return false;
  }
  return true;
}

// One random_blocks entry: draws the blocks, groups them into stacks and places the stacks.
void place_random_group(const config::Value& item, Scene& scene, SeededRandom& random,
                        std::vector<Circle>& placed, const std::vector<Circle>& keep_out) {
  config::Map group = item.map();
  const config::Value region_value = group.required("region");
  const std::string region_name = region_value.string();
  const SceneRegion* region = find_region(scene, region_name);
  if (!region_value.is_missing() && region == nullptr) {
    std::vector<std::string> names;
    for (const auto& r : scene.regions) names.push_back(r.name);
    std::string message = "no region named '" + region_name + "' in this scene's regions";
    const std::string near = config::nearest(region_name, names);
    if (!near.empty()) message += " (did you mean '" + near + "'?)";
    region_value.error(message);
  }

  int count_min = 1;
  int count_max = 1;
  const config::Value count = group.required("count");
  if (count.is_list()) {
    const auto bounds = count.numbers(Quantity::kDimensionless, 2);
    if (bounds.size() == 2) {
      count_min = static_cast<int>(bounds[0]);
      count_max = static_cast<int>(bounds[1]);
    }
    if (count_min < 1 || count_max < count_min || count_max > 40) {
      count.error("expected [min, max] with 1 <= min <= max <= 40");
      count_min = count_max = 1;
    }
  } else if (!count.is_missing()) {
    count_min = count_max = static_cast<int>(count.integer_in(1, 40));
  }

  std::vector<BlockSize> sizes{BlockSize::kLarge};
  if (auto value = group.optional("sizes")) {
    sizes.clear();
    for (const auto& s : value->list()) sizes.push_back(read_size(s));
    if (sizes.empty()) {
      value->error("expected at least one size (large, small)");
      sizes.push_back(BlockSize::kLarge);
    }
  }
  std::vector<BlockColour> colours;
  if (auto value = group.optional("colours")) {
    for (const auto& c : value->list()) colours.push_back(read_colour(c));
  }
  if (colours.empty()) {
    for (int c = 0; c < kNumBlockColours; ++c) colours.push_back(static_cast<BlockColour>(c));
  }
  const int stack_up_to = static_cast<int>(
      group.optional("stack_up_to") ? group.required("stack_up_to").integer_in(1, 8) : 1);
  const bool random_yaw = group.boolean_or("random_yaw", true);
  group.finish();
  if (region == nullptr) return;

  const int n = random.uniform_int(count_min, count_max);
  std::vector<BlockColour> deck = colours;
  random.shuffle(deck);
  std::vector<BlockState> blocks;
  for (int i = 0; i < n; ++i) {
    BlockState b;
    b.colour = deck[static_cast<std::size_t>(i) % deck.size()];
    b.size =
        sizes[static_cast<std::size_t>(random.uniform_int(0, static_cast<int>(sizes.size()) - 1))];
    blocks.push_back(b);
  }

  std::size_t next = 0;
  while (next < blocks.size()) {
    const int remaining = static_cast<int>(blocks.size() - next);
    const int height = random.uniform_int(1, std::min(stack_up_to, remaining));
    auto first = blocks.begin() + static_cast<std::ptrdiff_t>(next);
    auto last = first + height;
    // Large blocks at the bottom: a large block on a small one is not a stack anybody builds.
    std::stable_sort(first, last, [](const BlockState& a, const BlockState& b) {
      return a.size == BlockSize::kLarge && b.size == BlockSize::kSmall;
    });
    const double radius = footprint_radius(first->size);
    bool done = false;
    for (int attempt = 0; attempt < kPlacementAttempts && !done; ++attempt) {
      const double x = random.uniform(region->min_x_m + radius, region->max_x_m - radius);
      const double y = random.uniform(region->min_y_m + radius, region->max_y_m - radius);
      if (!clear_of(x, y, radius, placed, keep_out)) continue;
      const double yaw = random_yaw ? random.uniform(-kPi / 4.0, kPi / 4.0) : 0.0;
      double z = 0.0;
      for (auto it = first; it != last; ++it) {
        const double side = block_side_m(it->size);
        it->T_world_block = block_pose(x, y, z + side / 2.0, yaw);
        z += side;
      }
      placed.push_back({x, y, radius});
      done = true;
    }
    if (!done) {
      std::ostringstream msg;
      msg << "could not place " << n << " blocks apart in region '" << region->name << "' after "
          << kPlacementAttempts << " tries: make the region larger or the count smaller";
      item.error(msg.str());
      return;
    }
    next += static_cast<std::size_t>(height);
  }
  scene.blocks.insert(scene.blocks.end(), blocks.begin(), blocks.end());
}

void read_regions(config::Map& root, Scene& scene) {
  auto value = root.optional("regions");
  if (!value) return;
  for (const auto& item : value->list()) {
    config::Map r = item.map();
    SceneRegion region;
    region.name = r.required("name").string();
    const auto lo = r.required("min").numbers(Quantity::kLength, 2);
    const auto hi = r.required("max").numbers(Quantity::kLength, 2);
    r.finish();
    if (lo.size() != 2 || hi.size() != 2) continue;
    if (hi[0] <= lo[0] || hi[1] <= lo[1]) {
      item.error("max must be greater than min in x and y");
      continue;
    }
    region.min_x_m = lo[0];
    region.min_y_m = lo[1];
    region.max_x_m = hi[0];
    region.max_y_m = hi[1];
    scene.regions.push_back(region);
  }
}

// FNV-1a of a key: each randomised field draws from its own stream of the scene's seed, so adding
// a random field to a file leaves the others (and the blocks) as they were.
std::uint64_t key_hash(std::string_view key) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : key) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

// A number within [lo, hi], or `{random: [a, b]}` with lo <= a <= b <= hi, drawn uniformly from the
// scene's seed (stream `key`, draw `draw` of it).
double ranged_number(const config::Value& value, Quantity quantity, double lo, double hi,
                     std::uint64_t seed, std::string_view key, int draw = 0) {
  if (!value.is_map()) return value.number_in(quantity, lo, hi);
  config::Map m = value.map();
  const config::Value range = m.required("random");
  const auto bounds = range.numbers(quantity, 2);
  m.finish();
  if (bounds.size() != 2) return lo;
  if (!(lo <= bounds[0] && bounds[0] <= bounds[1] && bounds[1] <= hi)) {
    std::ostringstream msg;
    msg << "expected {random: [a, b]} with " << lo << " <= a <= b <= " << hi << " (SI units)";
    range.error(msg.str());
    return lo;
  }
  SeededRandom random(seed ^ key_hash(key));
  double v = random.uniform(bounds[0], bounds[1]);
  for (int i = 0; i < draw; ++i) v = random.uniform(bounds[0], bounds[1]);
  return v;
}

// lighting: {lights: [{direction: [x, y, z], intensity: 0.8, colour_temperature_k: 5000}],
//            ambient_intensity: 0.25, ambient_colour_temperature_k: 5000,
//            brightness: 1, colour_temperature: 5000, light_azimuth: 30 deg, light_elevation: 70
//            deg}
// The last four may each be {random: [lo, hi]}; colour_temperature sets every light and the
// ambient, azimuth (from +x towards +y, where the lamp is) and elevation set the first light's.
void read_lighting(const config::Value& value, std::uint64_t seed, SceneLighting& lighting) {
  config::Map l = value.map();
  if (auto lights = l.optional("lights")) {
    lighting.lights.clear();
    for (const auto& item : lights->list()) {
      config::Map m = item.map();
      RenderLight light;
      const config::Value direction = m.required("direction");
      const Vec3 d = direction.vec3(Quantity::kDimensionless);
      if (!direction.is_missing() && d.norm() < 1e-9)
        direction.error("the direction must not be zero");
      if (d.norm() >= 1e-9) light.direction_world = d.normalized();
      if (m.has("intensity"))
        light.intensity = m.required("intensity").number_in(Quantity::kDimensionless, 0.0, 10.0);
      if (m.has("colour_temperature_k")) {
        light.colour_temperature_k =
            m.required("colour_temperature_k").number_in(Quantity::kDimensionless, 1000.0, 20000.0);
      }
      m.finish();
      lighting.lights.push_back(light);
    }
    if (static_cast<int>(lighting.lights.size()) > kMaxRenderLights)
      lights->error("at most " + std::to_string(kMaxRenderLights) + " lights are drawn");
  }
  if (l.has("ambient_intensity")) {
    lighting.ambient_intensity =
        l.required("ambient_intensity").number_in(Quantity::kDimensionless, 0.0, 10.0);
  }
  if (l.has("ambient_colour_temperature_k")) {
    lighting.ambient_colour_temperature_k =
        l.required("ambient_colour_temperature_k")
            .number_in(Quantity::kDimensionless, 1000.0, 20000.0);
  }
  if (auto v = l.optional("brightness"))
    lighting.brightness =
        ranged_number(*v, Quantity::kDimensionless, 0.05, 10.0, seed, "brightness");
  if (auto v = l.optional("colour_temperature")) {
    const double kelvin =
        ranged_number(*v, Quantity::kDimensionless, 1000.0, 20000.0, seed, "colour_temperature");
    for (RenderLight& light : lighting.lights) light.colour_temperature_k = kelvin;
    lighting.ambient_colour_temperature_k = kelvin;
  }
  const auto azimuth = l.optional("light_azimuth");
  const auto elevation = l.optional("light_elevation");
  if ((azimuth || elevation) && !lighting.lights.empty()) {
    const Vec3& d = lighting.lights.front().direction_world;
    double az = std::atan2(-d.y(), -d.x());
    double el = std::asin(std::clamp(-d.z(), -1.0, 1.0));
    if (azimuth)
      az = ranged_number(*azimuth, Quantity::kAngle, -2.0 * kPi, 2.0 * kPi, seed, "light_azimuth");
    if (elevation)
      el = ranged_number(*elevation, Quantity::kAngle, 5.0 * kPi / 180.0, kPi / 2.0, seed,
                         "light_elevation");
    // The light travels from the lamp (at azimuth az, elevation el seen from the board) down.
    lighting.lights.front().direction_world =
        -Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  }
  l.finish();
}

// camera: {depth_offset: 5 mm, depth_tilt: [0.5 deg, -0.3 deg]}; each may be {random: [lo, hi]}
// (the tilt's two angles drawn apart from one range).
void read_camera_errors(const config::Value& value, std::uint64_t seed, RenderDepthError& error) {
  config::Map c = value.map();
  constexpr double kMaxOffsetM = 0.1;
  constexpr double kMaxTiltRad = 5.0 * kPi / 180.0;
  if (auto v = c.optional("depth_offset"))
    error.offset_m =
        ranged_number(*v, Quantity::kLength, -kMaxOffsetM, kMaxOffsetM, seed, "depth_offset");
  if (auto v = c.optional("depth_tilt")) {
    if (v->is_map()) {
      error.tilt_x_rad =
          ranged_number(*v, Quantity::kAngle, -kMaxTiltRad, kMaxTiltRad, seed, "depth_tilt", 0);
      error.tilt_y_rad =
          ranged_number(*v, Quantity::kAngle, -kMaxTiltRad, kMaxTiltRad, seed, "depth_tilt", 1);
    } else {
      const auto xy = v->numbers(Quantity::kAngle, 2);
      if (xy.size() == 2) {
        for (double a : xy) {
          if (std::abs(a) > kMaxTiltRad) v->error("each depth tilt must be within +-5 deg");
        }
        error.tilt_x_rad = xy[0];
        error.tilt_y_rad = xy[1];
      }
    }
  }
  c.finish();
}

Scene read_scene(config::Map root, const std::string& source, std::optional<std::uint64_t> seed) {
  Scene scene;
  scene.source = source;
  scene.name = root.required("name").string();
  scene.event = root.string_or("event", "");
  if (!scene.event.empty()) {
    root.required("event").choice(
        {"pick_n_sort", "pick_n_stack", "line_em_up", "stack_em_high", "to_the_sky"});
  }
  if (auto level = root.optional("level")) scene.level = static_cast<int>(level->integer_in(1, 3));
  const std::uint64_t file_seed =
      root.optional("seed")
          ? static_cast<std::uint64_t>(root.required("seed").integer_in(0, INT64_MAX))
          : 1;
  scene.seed = seed.value_or(file_seed);

  scene.T_world_camera = make_transform(rotation_rpy(kPi, 0.0, 0.0), Vec3(0.0, 0.15, 1.0));
  if (auto camera = root.optional("T_world_camera"))
    scene.T_world_camera = config::read_transform(*camera);

  if (auto lighting = root.optional("lighting"))
    read_lighting(*lighting, scene.seed, scene.lighting);
  if (auto camera = root.optional("camera"))
    read_camera_errors(*camera, scene.seed, scene.depth_error);

  if (auto diff = root.optional("arm_differences")) {
    config::Map d = diff->map();
    scene.arm_differences.link_length_offset_m =
        read_joint_array(d, "link_length_offsets", Quantity::kLength);
    scene.arm_differences.joint_zero_offset_rad =
        read_joint_array(d, "joint_zero_offsets", Quantity::kAngle);
    scene.arm_differences.backlash_rad = read_joint_array(d, "backlash", Quantity::kAngle);
    for (double b : scene.arm_differences.backlash_rad) {
      if (b < 0.0) d.value().error("backlash must not be negative");
    }
    d.finish();
  }

  read_regions(root, scene);

  std::vector<Circle> keep_out;
  if (auto value = root.optional("keep_out")) {
    for (const auto& item : value->list()) {
      config::Map k = item.map();
      const auto centre = k.required("centre").numbers(Quantity::kLength, 2);
      const double radius = k.required("radius").number_in(Quantity::kLength, 0.0, 2.0);
      k.finish();
      if (centre.size() == 2) keep_out.push_back({centre[0], centre[1], radius});
    }
  }

  std::vector<Circle> placed;
  if (auto blocks = root.optional("blocks")) read_fixed_blocks(*blocks, scene, placed);
  if (auto distractors = root.optional("distractors"))
    read_distractors(*distractors, scene, placed);
  if (auto groups = root.optional("random_blocks")) {
    SeededRandom random(scene.seed);
    for (const auto& item : groups->list())
      place_random_group(item, scene, random, placed, keep_out);
  }
  root.finish();
  return scene;
}

}  // namespace

Scene load_scene(const std::filesystem::path& path, std::optional<std::uint64_t> seed,
                 config::Diagnostics& diagnostics) {
  auto doc = config::Document::load_file(path, diagnostics);
  if (!doc.parsed()) return Scene{};
  return read_scene(doc.root(), path.string(), seed);
}

Scene parse_scene(const std::string& text, const std::string& name,
                  std::optional<std::uint64_t> seed, config::Diagnostics& diagnostics) {
  auto doc = config::Document::parse(text, name, diagnostics);
  if (!doc.parsed()) return Scene{};
  return read_scene(doc.root(), name, seed);
}

}  // namespace armlab::sim
