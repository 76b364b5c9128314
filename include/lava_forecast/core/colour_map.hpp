// Colours shared by every picture of a forecast (rviz markers, PNG maps): one lava palette for thickness and one
// hillshade for the terrain, so that the operator reads the same colour as the same depth everywhere.
#pragma once

#include <cstdint>

#include "lava_forecast/core/raster.hpp"

namespace lava {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// Lava palette for a thickness h [m] on the scale [0, h_max] [m]: deep red through orange to pale yellow. Every
/// colour is red-dominant (r >= 150, r > g, b < 130), which is what picture tests look for.
Rgb thicknessColour(double h, double h_max);

/// Round top of a colour scale for thicknesses up to h [m]: 1, 2 or 5 x 10^n, at least h.
double niceScaleTop(double h);
/// niceScaleTop of a thickness raster's largest finite value [m]: the scale every picture of it uses.
double thicknessScaleTop(const Grid<float>& thickness);

/// Hillshade [0, 1] of cell (c, r): light from the north-west (azimuth 315 deg), 45 deg above the horizon,
/// with Horn's 3 x 3 gradient. Neighbours with no data (or off the grid) count as the cell itself; a cell with
/// no data gives NaN.
double hillshade(const Grid<double>& z, int c, int r);

}  // namespace lava
