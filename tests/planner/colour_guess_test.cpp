// Which block a step takes for a colour none reads as: the misread one of a colour read too often,
// never a block plainly its own colour, never one when the colour is simply absent.

#include "armlab/planner/colour_guess.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "armlab/vision/colour_classifier.hpp"

namespace armlab::planner {
namespace {

// The shipped classes' centres, by colour (the classifier's order is the rainbow's).
ColourCentres shipped_centres() {
  ColourCentres centres;
  const auto classes = vision::default_colour_classes();
  for (std::size_t k = 0; k < classes.size(); ++k)
    centres[k] = vision::ColourClassifier::feature(classes[k].relative_to_board);
  return centres;
}

// A colour `share` of the way from `from`'s reference to `to`'s (linear, relative to the board).
ColourFeature between(Colour from, Colour to, double share) {
  const auto classes = vision::default_colour_classes();
  const auto& a = classes[static_cast<std::size_t>(from)].relative_to_board;
  const auto& b = classes[static_cast<std::size_t>(to)].relative_to_board;
  vision::LinearColour c{};
  for (std::size_t k = 0; k < 3; ++k) c[k] = a[k] + share * (b[k] - a[k]);
  return vision::ColourClassifier::feature(c);
}

const std::vector<Colour> kRainbow{Colour::kRed,   Colour::kOrange, Colour::kYellow,
                                   Colour::kGreen, Colour::kBlue,   Colour::kViolet};

// Six blocks, one of each colour, read plainly; `tweak` changes them.
std::vector<ColourReading> rainbow() {
  std::vector<ColourReading> out;
  for (std::size_t k = 0; k < kRainbow.size(); ++k)
    out.push_back({k, kRainbow[k], between(kRainbow[k], kRainbow[k], 0.0)});
  return out;
}

TEST(GuessMissingColours, OfTwoBlueReadingsTheOneNearerVioletIsTakenForTheMissingViolet) {
  auto blocks = rainbow();
  // The violet block (index 5) in shade, read blue: most of the way to blue.
  blocks[5].colour = Colour::kBlue;
  blocks[5].feature = between(Colour::kViolet, Colour::kBlue, 0.6);
  const auto guessed = guess_missing_colours(blocks, kRainbow, shipped_centres());
  ASSERT_EQ(guessed.size(), 1u);
  EXPECT_EQ(guessed.begin()->first, 5u);
  EXPECT_EQ(guessed.begin()->second, Colour::kViolet);

  // Listed the other way round, the same block.
  std::swap(blocks[4], blocks[5]);
  const auto again = guess_missing_colours(blocks, kRainbow, shipped_centres());
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again.begin()->first, 5u);
}

TEST(GuessMissingColours, TwoPlainBlueBlocksGiveNoneUpForAVioletThatIsNotThere) {
  auto blocks = rainbow();
  blocks[5].colour = Colour::kBlue;
  blocks[5].feature = between(Colour::kBlue, Colour::kBlue, 0.0);
  EXPECT_TRUE(guess_missing_colours(blocks, kRainbow, shipped_centres()).empty());
}

TEST(GuessMissingColours, AMissingColourWithNoColourReadTwiceStaysMissing) {
  auto blocks = rainbow();
  blocks.pop_back();  // no violet block, and every other colour once
  EXPECT_TRUE(guess_missing_colours(blocks, kRainbow, shipped_centres()).empty());
}

TEST(GuessMissingColours, ABlockWithoutItsColourEvidenceIsNotTaken) {
  auto blocks = rainbow();
  blocks[5].colour = Colour::kBlue;
  blocks[5].feature.reset();
  blocks[4].feature.reset();
  EXPECT_TRUE(guess_missing_colours(blocks, kRainbow, shipped_centres()).empty());
}

TEST(GuessMissingColours, TwoMissingColoursEachTakeTheirOwnMisreadBlock) {
  auto blocks = rainbow();
  blocks[1].colour = Colour::kRed;  // orange in shade
  blocks[1].feature = between(Colour::kOrange, Colour::kRed, 0.6);
  blocks[5].colour = Colour::kBlue;  // violet in shade
  blocks[5].feature = between(Colour::kViolet, Colour::kBlue, 0.6);
  const auto guessed = guess_missing_colours(blocks, kRainbow, shipped_centres());
  ASSERT_EQ(guessed.size(), 2u);
  EXPECT_EQ(guessed.at(1), Colour::kOrange);
  EXPECT_EQ(guessed.at(5), Colour::kViolet);
}

}  // namespace
}  // namespace armlab::planner
