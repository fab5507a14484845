#include "armlab/vision/colour_classifier.hpp"

#include <gtest/gtest.h>

#include "armlab/core/errors.hpp"

namespace armlab::vision {
namespace {

TEST(ColourClassifier, EachReferenceIsItsOwnClassAtAnyBrightness) {
  const ColourClassifier classifier(default_colour_classes());
  const auto& classes = classifier.classes();
  ASSERT_EQ(classes.size(), 6u);
  for (std::size_t i = 0; i < classes.size(); ++i) {
    // Dividing by the board takes the light out, but a top face in the arm's shadow is darker
    // than the board the reference came from: half and double brightness keep the class.
    for (double scale : {0.5, 1.0, 2.0}) {
      LinearColour c = classes[i].relative_to_board;
      for (double& v : c) v *= scale;
      const ColourMatch m = classifier.classify(c);
      EXPECT_EQ(m.index, static_cast<int>(i)) << classes[i].name << " x" << scale;
    }
    EXPECT_GT(classifier.classify(classes[i].relative_to_board).margin, 0.05) << classes[i].name;
  }
}

TEST(ColourClassifier, ACrushedChannelDoesNotThrowTheClassOff) {
  const ColourClassifier classifier(default_colour_classes());
  // Orange in a dim light: its blue is crushed to 0 by the black clamp, its green halved.
  const LinearColour crushed{1.3, 0.2, 0.0};
  EXPECT_EQ(classifier.classes()[classifier.classify(crushed).index].name, "orange");
  EXPECT_EQ(classifier.classes()[classifier.classify({0.9, 0.0, 0.0}).index].name, "red");
}

// Colours measured on blocks in warm scenes (over the board's colour, which has almost no blue
// there, so a block's blue is several times its centre's): the violets have a clear red share and
// no green, the oranges a little green; by plain chromaticity the inflated channel swamped that
// and they read blue and red. The shares of the channels' 0.7th powers keep the small channel
// visible. (The most extreme, blue 8 times the board's and green 0.135 of 6.3, still read wrong.)
TEST(ColourClassifier, VioletAndOrangeInWarmLightAreNotReadBlueAndRed) {
  const ColourClassifier classifier(default_colour_classes());
  auto name = [&](const LinearColour& c) {
    return classifier.classes().at(static_cast<std::size_t>(classifier.classify(c).index)).name;
  };
  for (const LinearColour& violet :
       {LinearColour{0.337, 0.0, 5.273}, LinearColour{0.378, 0.0, 6.571},
        LinearColour{0.360, 0.0, 6.298}}) {
    EXPECT_EQ(name(violet), "violet") << violet[0] << ", " << violet[1] << ", " << violet[2];
  }
  for (const LinearColour& orange :
       {LinearColour{6.303, 0.228, 0.0}, LinearColour{6.177, 0.197, 0.0},
        LinearColour{6.536, 0.229, 0.0}}) {
    EXPECT_EQ(name(orange), "orange") << orange[0] << ", " << orange[1] << ", " << orange[2];
  }
}

TEST(ColourClassifier, ReferencesThatAreNotPositiveAreRefusedWithTheName) {
  try {
    ColourClassifier bad({{"grey", {0.5, 0.0, 0.5}}});
    FAIL() << "a zero reference must be refused";
  } catch (const ArmlabError& e) {
    EXPECT_NE(std::string(e.what()).find("grey"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ColourClassifier({}), ArmlabError);
}

TEST(ColourClassifier, SrgbDecodingIsTheStandardCurve) {
  EXPECT_DOUBLE_EQ(srgb_to_linear(0), 0.0);
  EXPECT_DOUBLE_EQ(srgb_to_linear(255), 1.0);
  EXPECT_NEAR(srgb_to_linear(10), 10.0 / 255.0 / 12.92, 1e-12);  // the linear toe
  EXPECT_NEAR(srgb_to_linear(128), 0.2158605, 1e-6);             // mid grey
}

}  // namespace
}  // namespace armlab::vision
