#include "armlab/sim_camera/apriltag_texture.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include "armlab/core/errors.hpp"

namespace armlab::sim {
namespace {

constexpr std::uint8_t kWhite = 255;
constexpr std::uint8_t kInk = 8;

struct FamilyEntry {
  const char* name;
  apriltag_family* (*create)();
  void (*destroy)(apriltag_family*);
};

const FamilyEntry kFamilies[] = {
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
};

}  // namespace

TagFamily::TagFamily(const std::string& name) : name_(name) {
  std::string known;
  for (const auto& f : kFamilies) {
    if (name == f.name) {
      family_ = f.create();
      destroy_ = f.destroy;
      return;
    }
    known += known.empty() ? f.name : std::string(", ") + f.name;
  }
  throw ArmlabError("unknown AprilTag family '" + name + "'; known families: " + known);
}

TagFamily::~TagFamily() {
  if (family_ != nullptr) destroy_(family_);
}

int TagFamily::code_count() const {
  return static_cast<int>(family_->ncodes);
}
int TagFamily::width_at_border() const {
  return family_->width_at_border;
}
int TagFamily::total_width() const {
  return family_->total_width;
}

RenderTexture TagFamily::texture(int id, int margin_cells) const {
  if (id < 0 || id >= code_count()) {
    throw ArmlabError("tag id " + std::to_string(id) + " is not in " + name_ + " (ids 0.." +
                      std::to_string(code_count() - 1) +
                      "); fix the tag table in config/board.yaml");
  }
  if (margin_cells < 0) throw ArmlabError("tag texture margin must be >= 0 cells");
  const int total = family_->total_width;
  const int side = total + 2 * margin_cells;
  RenderTexture t;
  t.width_texels = side;
  t.height_texels = side;
  t.texels.assign(static_cast<std::size_t>(side) * side, kWhite);
  auto cell = [&](int gx, int gy) -> std::uint8_t& {
    return t.texels[static_cast<std::size_t>(gy + margin_cells) * side + (gx + margin_cells)];
  };
  // The tag proper starts dark; one ring of it is white: for a "reversed border" family
  // (tagStandard41h12) the ring of the border square itself, for a classic one (tag36h11) the ring
  // just outside the black border square.
  for (int gy = 0; gy < total; ++gy) {
    for (int gx = 0; gx < total; ++gx) cell(gx, gy) = kInk;
  }
  const int ring_width = family_->width_at_border + (family_->reversed_border ? 0 : 2);
  const int ring_start = (total - ring_width) / 2;
  for (int k = 0; k < ring_width; ++k) {
    cell(ring_start + k, ring_start) = kWhite;
    cell(ring_start + k, ring_start + ring_width - 1) = kWhite;
    cell(ring_start, ring_start + k) = kWhite;
    cell(ring_start + ring_width - 1, ring_start + k) = kWhite;
  }
  // Data bits: bit i of the layout (positions relative to the border square's first cell) is the
  // code's bit nbits-1-i, most significant first; a 1 is a white cell.
  const int border_start = (total - family_->width_at_border) / 2;
  const std::uint64_t code = family_->codes[id];
  for (std::uint32_t i = 0; i < family_->nbits; ++i) {
    const bool white = (code >> (family_->nbits - 1 - i)) & 1u;
    const int gx = static_cast<int>(family_->bit_x[i]) + border_start;
    const int gy = static_cast<int>(family_->bit_y[i]) + border_start;
    cell(gx, gy) = white ? kWhite : kInk;
  }
  return t;
}

}  // namespace armlab::sim
