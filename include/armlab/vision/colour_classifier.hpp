#pragma once
// Block colours that hold under the lighting range: every frame measures the board's own grey as
// the white reference (the board is the one surface whose colour is known and that is in every
// frame), divides each block's linear colour by it channel by channel, and classifies the result
// against the colour classes' reference reflectances (relative to the board) by the nearest
// centre in chromaticity (each channel's share, of the channels' 0.7th powers) plus a lightness
// term. Dividing by the board takes out the light's brightness and colour temperature; chromaticity
// stays put when the camera's black clamp crushes a weak channel in dim light.
//
// Units: colours are linear RGB (sRGB decoded), [0, 1]. Realtime-safe after construction (no
// allocation in classify()).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace armlab::vision {

using LinearColour = std::array<double, 3>;  // r, g, b (linear, not sRGB)

struct ColourClass {
  std::string name;                // "red", ...
  LinearColour relative_to_board;  // the block's linear colour divided by the board's
};

// The lab's six block colours in rainbow order, measured on the simulated cell
// (`armlabd eval vision --fit-colours` prints them for another camera or paint).
std::vector<ColourClass> default_colour_classes();

struct ColourMatch {
  int index = -1;         // into the classes, -1 when there are none
  double distance = 0.0;  // to the nearest centre
  double margin = 0.0;    // second-nearest distance minus the nearest: small means unsure
};

class ColourClassifier {
 public:
  // Throws ArmlabError for no classes or a non-positive reference.
  explicit ColourClassifier(std::vector<ColourClass> classes);

  // `relative`: a block's linear colour divided by the board's.
  ColourMatch classify(const LinearColour& relative) const;
  const std::vector<ColourClass>& classes() const { return classes_; }

  // The feature the distance is measured in, after the smallest channel (the highlight) is taken
  // off: each of r and g's share of the channels' 0.7th powers (a weak channel, which tells
  // orange from red and violet from blue, stays visible when another is inflated by a board with
  // little of it in warm light), and lightness weight * log(r + g + b); exposed for tests.
  static std::array<double, 3> feature(const LinearColour& relative);

 private:
  std::vector<ColourClass> classes_;
  std::vector<std::array<double, 3>> centres_;
};

// sRGB 8-bit to linear [0, 1] (the standard curve), through a table.
double srgb_to_linear(std::uint8_t value);

}  // namespace armlab::vision
