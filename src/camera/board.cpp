#include "armlab/camera/board.hpp"

#include <set>

#include "camera/load_config.hpp"

namespace armlab::camera {

const TagConfig* BoardConfig::find_tag(int id) const {
  for (const auto& t : tags) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

std::array<Vec3, 4> tag_corners_world(const TagConfig& tag) {
  const double h = 0.5 * tag.size_m;
  return {tag.T_world_tag * Vec3(-h, -h, 0.0), tag.T_world_tag * Vec3(h, -h, 0.0),
          tag.T_world_tag * Vec3(h, h, 0.0), tag.T_world_tag * Vec3(-h, h, 0.0)};
}

BoardConfig read_board_config(config::Map& root) {
  BoardConfig b;
  {
    config::Map m = root.required("board").map();
    const auto x = m.required("x").numbers(Quantity::kLength, 2);
    const auto y = m.required("y").numbers(Quantity::kLength, 2);
    if (x.size() == 2) {
      b.x_min_m = x[0];
      b.x_max_m = x[1];
      if (x[0] >= x[1]) m.value().error("x: the first value (min) must be below the second (max)");
    }
    if (y.size() == 2) {
      b.y_min_m = y[0];
      b.y_max_m = y[1];
      if (y[0] >= y[1]) m.value().error("y: the first value (min) must be below the second (max)");
    }
    m.finish();
  }
  config::Map tags = root.required("tags").map();
  b.tag_family =
      tags.required("family").choice({"tagStandard41h12", "tag36h11", "tag25h9", "tag16h5"});
  const double default_size = tags.required("size").number_in(Quantity::kLength, 0.001, 1.0);
  std::set<int> seen;
  for (const config::Value& item : tags.required("list").list()) {
    config::Map m = item.map();
    TagConfig t;
    t.id = static_cast<int>(m.required("id").integer_in(0, 2114));
    const Vec3 centre = m.required("centre").vec3(Quantity::kLength);
    const double yaw = m.number_or("yaw", Quantity::kAngle, 0.0);
    t.size_m = m.number_or("size", Quantity::kLength, default_size);
    t.T_world_tag = make_transform(rotation_rpy(0.0, 0.0, yaw), centre);
    if (!seen.insert(t.id).second) {
      item.error("tag id " + std::to_string(t.id) + " appears twice; each tag id must be unique");
    }
    m.finish();
    b.tags.push_back(t);
  }
  tags.finish();
  // The named regions are the task language's (planner::read_board_regions reads them).
  (void)root.optional("regions");
  return b;
}

BoardConfig load_board_config(const std::filesystem::path& path) {
  return detail::load_config_file(path, read_board_config);
}

}  // namespace armlab::camera
