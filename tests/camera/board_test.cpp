#include "armlab/camera/board.hpp"

#include <gtest/gtest.h>

#include "support/property.hpp"

namespace armlab::camera {
namespace {

TEST(Board, TheShippedFileHoldsTheFourLabTags) {
  const BoardConfig b = load_board_config(armlab::testing::source_path("config/board.yaml"));
  EXPECT_EQ(b.tag_family, "tagStandard41h12");
  EXPECT_DOUBLE_EQ(b.x_min_m, -0.5);
  EXPECT_DOUBLE_EQ(b.x_max_m, 0.5);
  EXPECT_DOUBLE_EQ(b.y_min_m, -0.175);
  EXPECT_DOUBLE_EQ(b.y_max_m, 0.475);
  ASSERT_EQ(b.tags.size(), 4u);
  const Vec3 expected[4] = {
      {-0.25, -0.025, 0}, {0.25, -0.025, 0}, {0.25, 0.275, 0}, {-0.25, 0.275, 0}};
  for (int id = 1; id <= 4; ++id) {
    const TagConfig* t = b.find_tag(id);
    ASSERT_NE(t, nullptr) << "tag " << id;
    EXPECT_NEAR((t->T_world_tag.translation() - expected[id - 1]).norm(), 0.0, 1e-12)
        << "tag " << id;
    EXPECT_DOUBLE_EQ(t->size_m, 0.025);
  }
  EXPECT_EQ(b.find_tag(5), nullptr);
}

TEST(Board, CornersAreTheBorderSquareInDetectorOrder) {
  TagConfig t;
  t.size_m = 0.025;
  t.T_world_tag = make_transform(rotation_rpy(0, 0, kPi / 2), Vec3(0.1, 0.2, 0.0));
  const auto c = tag_corners_world(t);
  // Yaw 90 deg: tag x is world +y, tag y is world -x. Corner 0 is tag (-h, -h).
  EXPECT_NEAR((c[0] - Vec3(0.1125, 0.1875, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c[1] - Vec3(0.1125, 0.2125, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c[2] - Vec3(0.0875, 0.2125, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c[3] - Vec3(0.0875, 0.1875, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c[0] - c[1]).norm(), 0.025, 1e-12);
}

TEST(Board, DuplicateTagIdsAndUnknownFamiliesAreReported) {
  config::Diagnostics diag;
  auto doc = config::Document::parse(
      "board: {x: [-0.5, 0.5], y: [-0.2, 0.4]}\n"
      "tags:\n  family: tagStandard41h13\n  size: 25 mm\n  list:\n"
      "    - {id: 1, centre: [0, 0, 0]}\n    - {id: 1, centre: [0.1, 0, 0]}\n",
      "board.yaml", diag);
  config::Map root = doc.root();
  (void)read_board_config(root);
  root.finish();
  ASSERT_EQ(diag.size(), 2u);
  EXPECT_NE(diag.items()[0].str().find("tagStandard41h12"), std::string::npos)
      << diag.items()[0].str();
  EXPECT_NE(diag.items()[1].str().find("appears twice"), std::string::npos)
      << diag.items()[1].str();
  EXPECT_EQ(diag.items()[1].line, 7);
}

}  // namespace
}  // namespace armlab::camera
