#include "armlab/sim_camera/apriltag_texture.hpp"

#include <apriltag/apriltag.h>
#include <gtest/gtest.h>

#include "armlab/core/errors.hpp"

namespace armlab::sim {
namespace {

// Compares our cells (drawn from the family's codes and bit layout) with the library's own
// rendering of the same tag, apriltag_to_image (0 black, 255 white).
void expect_same_as_library(const std::string& family_name, int id) {
  TagFamily family(family_name);
  const RenderTexture t = family.texture(id, 0);
  image_u8_t* im = apriltag_to_image(family.get(), id);
  ASSERT_EQ(im->width, t.width_texels);
  ASSERT_EQ(im->height, t.height_texels);
  int differences = 0;
  for (int y = 0; y < im->height; ++y) {
    for (int x = 0; x < im->width; ++x) {
      const bool library_white = im->buf[y * im->stride + x] > 127;
      const bool ours_white = t.texels[static_cast<std::size_t>(y) * t.width_texels + x] > 127;
      differences += library_white != ours_white ? 1 : 0;
    }
  }
  image_u8_destroy(im);
  EXPECT_EQ(differences, 0) << family_name << " id " << id;
}

TEST(TagFamily, TagStandard41h12CellsMatchTheLibrarysRendering) {
  for (int id : {0, 1, 2, 3, 4, 8, 100, 1000, 2114}) expect_same_as_library("tagStandard41h12", id);
}

TEST(TagFamily, ClassicBorderFamiliesMatchToo) {
  for (int id : {0, 1, 586}) expect_same_as_library("tag36h11", id);
  for (int id : {0, 29}) expect_same_as_library("tag16h5", id);
}

TEST(TagFamily, ReportsItsGeometry) {
  TagFamily f("tagStandard41h12");
  EXPECT_EQ(f.width_at_border(), 5);
  EXPECT_EQ(f.total_width(), 9);
  EXPECT_EQ(f.code_count(), 2115);
  const RenderTexture t = f.texture(1, 1);
  EXPECT_EQ(t.width_texels, 11);
  // The paper margin is white all round.
  for (int k = 0; k < 11; ++k) {
    EXPECT_EQ(t.texels[k], 255);
    EXPECT_EQ(t.texels[10 * 11 + k], 255);
  }
}

TEST(TagFamily, UnknownFamiliesAndIdsAreRefusedNamingTheChoices) {
  try {
    TagFamily f("tag41h12");
    FAIL();
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("tagStandard41h12"), std::string::npos) << e.what();
  }
  TagFamily f("tagStandard41h12");
  EXPECT_THROW((void)f.texture(2115), ArmlabError);
  EXPECT_THROW((void)f.texture(-1), ArmlabError);
}

}  // namespace
}  // namespace armlab::sim
