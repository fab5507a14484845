#pragma once
// AprilTag families from libapriltag, and the printed tag as a texture the renderer can draw.
// The cells come from the family's own data (its codes and bit layout), so a rendered tag decodes
// with libapriltag. Set-up only (allocates); throws ArmlabError for an unknown family or id.

#include <string>

#include "armlab/world/render_scene.hpp"

struct apriltag_family;

namespace armlab::sim {

// Owns one libapriltag family (RAII). Known names: tagStandard41h12, tag36h11, tag25h9, tag16h5.
class TagFamily {
 public:
  explicit TagFamily(const std::string& name);
  ~TagFamily();
  TagFamily(const TagFamily&) = delete;
  TagFamily& operator=(const TagFamily&) = delete;

  const std::string& name() const { return name_; }
  int code_count() const;
  // Cells across the border square whose corners the detector returns (the tag size).
  int width_at_border() const;
  // Cells across the whole tag, data ring included.
  int total_width() const;
  // The family's handle, for a detector (apriltag_detector_add_family). Still owned here.
  apriltag_family* get() const { return family_; }

  // The printed tag: total_width() cells plus `margin_cells` of white paper on every side, one
  // texel a cell, 255 white and 8 black (printer ink), row 0 at the top of the printed image.
  RenderTexture texture(int id, int margin_cells = 1) const;

 private:
  std::string name_;
  apriltag_family* family_ = nullptr;
  void (*destroy_)(apriltag_family*) = nullptr;
};

}  // namespace armlab::sim
