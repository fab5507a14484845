// Named regions of the board (config/board.yaml) and of a task file: boxes, half-planes and tag
// surrounds, written as a list of {name: ..., <shape>: ...}.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>

#include "armlab/planner/task_file.hpp"
#include "planner/task_reading.hpp"

namespace armlab::planner {

bool contains(const Region& region, const Vec2& xy_m) {
  if (const auto* b = std::get_if<BoxRegion>(&region.shape)) {
    return xy_m.x() >= b->x_min_m && xy_m.x() <= b->x_max_m && xy_m.y() >= b->y_min_m &&
           xy_m.y() <= b->y_max_m;
  }
  if (const auto* h = std::get_if<HalfPlaneRegion>(&region.shape)) {
    return (xy_m - h->point_m).dot(h->normal) >= 0.0;
  }
  const auto& t = std::get<TagSurroundRegion>(region.shape);
  return (xy_m - t.centre_m).norm() <= t.radius_m;
}

namespace detail {

Where where_of(const config::Value& v) {
  return Where{v.path(), v.line(), v.column()};
}

const TaskContext::Tag* find_tag(const std::vector<TaskContext::Tag>& tags,
                                 const config::Value& v) {
  if (v.is_missing()) return nullptr;
  const std::string s = v.is_scalar() ? v.string() : std::string();
  int id = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), id);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size()) {
    (void)v.integer();  // reports what was expected
    return nullptr;
  }
  for (const auto& t : tags) {
    if (t.id == id) return &t;
  }
  std::string known;
  for (const auto& t : tags) known += (known.empty() ? "" : ", ") + std::to_string(t.id);
  v.error("no tag " + std::to_string(id) + " on the board (config/board.yaml has " +
          (known.empty() ? std::string("none") : known) + ")");
  return nullptr;
}

namespace {

Vec2 vec2(const config::Value& v) {
  const auto xy = v.numbers(Quantity::kLength, 2);
  return Vec2(xy[0], xy[1]);
}

Region read_region(const config::Value& item, const std::vector<TaskContext::Tag>& tags) {
  config::Map m = item.map();
  Region r;
  r.where = where_of(item);
  r.name = m.required("name").string();
  auto box = m.optional("box");
  auto half = m.optional("half_plane");
  auto tag = m.optional("tag");
  auto radius = m.optional("radius");
  const int shapes = (box ? 1 : 0) + (half ? 1 : 0) + (tag ? 1 : 0);
  if (item.is_map() && shapes != 1) {
    item.error(std::string(shapes ? "more than one shape" : "no shape") +
               ": a region is exactly one of box: {x: [min, max], y: [min, max]}, "
               "half_plane: {point: [x, y], normal: [nx, ny]}, or tag: ID with radius:");
  }
  if (box) {
    config::Map b = box->map();
    const auto x = b.required("x").numbers(Quantity::kLength, 2);
    const auto y = b.required("y").numbers(Quantity::kLength, 2);
    b.finish();
    if (x[0] >= x[1] || y[0] >= y[1]) box->error("each range is [min, max] with min below max");
    r.shape = BoxRegion{x[0], x[1], y[0], y[1]};
  } else if (half) {
    config::Map h = half->map();
    HalfPlaneRegion p;
    p.point_m = vec2(h.required("point"));
    const auto normal = h.required("normal");
    const auto n = normal.numbers(Quantity::kDimensionless, 2);
    h.finish();
    const Vec2 nv(n[0], n[1]);
    if (!normal.is_missing() && normal.is_list() &&
        !(nv.norm() > 1e-9 && std::isfinite(nv.norm()))) {
      normal.error("the normal must be a non-zero direction [nx, ny] pointing into the region");
    } else if (nv.norm() > 1e-9 && std::isfinite(nv.norm())) {
      p.normal = nv.normalized();
    }
    r.shape = p;
  } else if (tag) {
    TagSurroundRegion t;
    if (radius) {
      t.radius_m = radius->number_in(Quantity::kLength, 0.001, 1.0);
    } else {
      item.error("a tag region needs radius: (the disc around the tag's centre)");
    }
    if (const auto* found = find_tag(tags, *tag)) {
      t.tag_id = found->id;
      t.centre_m = Vec2(found->centre_m.x(), found->centre_m.y());
    }
    r.shape = t;
  }
  m.finish();
  return r;
}

}  // namespace

std::vector<Region> read_regions(const config::Value& list,
                                 const std::vector<TaskContext::Tag>& tags,
                                 const std::vector<Region>& existing, bool from_task) {
  std::vector<Region> out;
  std::set<std::string> seen;
  for (const auto& r : existing) seen.insert(r.name);
  for (const config::Value& item : list.list()) {
    Region r = read_region(item, tags);
    r.from_task = from_task;
    if (r.name.empty()) continue;
    if (!seen.insert(r.name).second) {
      item.error(
          "region '" + r.name + "' is defined twice" +
          (from_task ? std::string(" (the board or this task has it already)") : std::string()) +
          ": give it another name");
      continue;
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace detail

std::vector<Region> read_board_regions(config::Map& root,
                                       const std::vector<TaskContext::Tag>& tags) {
  auto list = root.optional("regions");
  if (!list) return {};
  return detail::read_regions(*list, tags, {}, false);
}

std::vector<Region> load_board_regions(const std::filesystem::path& board_yaml,
                                       const std::vector<TaskContext::Tag>& tags,
                                       config::Diagnostics& diagnostics) {
  auto doc = config::Document::load_file(board_yaml, diagnostics);
  config::Map root = doc.root();
  return read_board_regions(root, tags);
}

}  // namespace armlab::planner
