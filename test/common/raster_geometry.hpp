// A raster geometry in one line, for tests that build small grids by hand.
#pragma once

#include "lava_forecast/core/raster.hpp"

namespace lava_test {

/// cols x rows square cells of d [m], west edge x0 [m], north edge y_max [m].
inline lava::RasterGeometry geo(int cols, int rows, double x0, double y_max, double d) {
  lava::RasterGeometry g;
  g.cols = cols;
  g.rows = rows;
  g.x_min = x0;
  g.y_max = y_max;
  g.dx = g.dy = d;
  return g;
}

}  // namespace lava_test
