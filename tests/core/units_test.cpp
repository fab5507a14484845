#include "armlab/core/units.hpp"

#include <gtest/gtest.h>

namespace armlab {
namespace {

TEST(ParseQuantity, BareNumberIsTakenAsSi) {
  auto r = parse_quantity("0.038", Quantity::kLength);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(*r, 0.038);
}

TEST(ParseQuantity, ConvertsMillimetresDegreesAndRates) {
  EXPECT_DOUBLE_EQ(*parse_quantity("38 mm", Quantity::kLength), 0.038);
  EXPECT_DOUBLE_EQ(*parse_quantity("90 deg", Quantity::kAngle), kPi / 2);
  EXPECT_DOUBLE_EQ(*parse_quantity("2 rad/s", Quantity::kAngularVelocity), 2.0);
  EXPECT_DOUBLE_EQ(*parse_quantity("-45deg", Quantity::kAngle), -kPi / 4);
  EXPECT_DOUBLE_EQ(*parse_quantity("39 g", Quantity::kMass), 0.039);
  EXPECT_DOUBLE_EQ(*parse_quantity("5 ms", Quantity::kTime), 0.005);
}

TEST(ParseQuantity, RejectsAUnitOfTheWrongKindAndNamesTheAcceptedOnes) {
  auto r = parse_quantity("90 deg", Quantity::kLength);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'deg'"), std::string::npos);
  EXPECT_NE(r.error().message.find("mm"), std::string::npos);
}

TEST(ParseQuantity, RejectsText) {
  EXPECT_FALSE(parse_quantity("fast", Quantity::kAngularVelocity).ok());
  EXPECT_FALSE(parse_quantity("", Quantity::kLength).ok());
  EXPECT_FALSE(parse_quantity("inf", Quantity::kLength).ok());
}

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(0.5), 0.5, 1e-15);
  EXPECT_NEAR(wrap_angle(-2 * kPi - 0.25), -0.25, 1e-12);
  EXPECT_NEAR(wrap_angle(10 * kPi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(wrap_angle(-7 * kPi), kPi, 1e-12);
}

}  // namespace
}  // namespace armlab

#include <random>

#include "armlab/core/fast_math.hpp"

namespace armlab {
namespace {

TEST(FastSinCos, MatchesTheLibraryAcrossManyTurns) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> small(-10.0, 10.0), large(-1e5, 1e5);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i % 2 ? small(rng) : large(rng);
    const SinCos sc = fast_sincos(x);
    worst = std::max({worst, std::abs(sc.sin - std::sin(x)), std::abs(sc.cos - std::cos(x))});
  }
  EXPECT_LT(worst, 3e-16);  // two ulps near 1
}

TEST(FastSinCos, ExactAtQuadrantBoundaries) {
  EXPECT_EQ(fast_sincos(0.0).sin, 0.0);
  EXPECT_EQ(fast_sincos(0.0).cos, 1.0);
  EXPECT_NEAR(fast_sincos(kPi / 2).sin, 1.0, 1e-16);
  EXPECT_NEAR(fast_sincos(-kPi).cos, -1.0, 1e-16);
  EXPECT_NEAR(fast_sincos(kPi / 4).sin, std::sqrt(0.5), 2e-16);
}

}  // namespace
}  // namespace armlab
