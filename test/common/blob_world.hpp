// A forecast with a known answer, for the picture tests (PNG map, rviz markers): a cone of lava on a 10 m grid,
// `peak` [m] thick at `centre` and thinning linearly to zero at `radius` [m], which arrived `seconds_per_m`
// after leaving the centre; the bed is `bed(x, y)` [m].
#pragma once

#include <cmath>
#include <functional>
#include <memory>

#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava_test {

struct BlobWorld {
  std::shared_ptr<lava::Terrain> terrain;
  lava::ForecastFields fields;
};

inline BlobWorld blobWorld(int cols, int rows, lava::Vec2 centre, double radius, double peak, double seconds_per_m,
                           const std::function<double(double, double)>& bed) {
  lava::RasterGeometry g;
  g.cols = cols;
  g.rows = rows;
  g.y_max = 10.0 * rows;
  g.dx = g.dy = 10.0;
  lava::Grid<double> z(g);
  BlobWorld w;
  w.fields.thickness = w.fields.max_thickness = lava::Grid<float>(g, 0.0f);
  w.fields.arrival_time = lava::Grid<float>::filledNaN(g);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double x = g.cellCentreX(c), y = g.cellCentreY(r), d = std::hypot(x - centre.x, y - centre.y);
      z.at(c, r) = bed(x, y);
      if (peak > 0 && d < radius) {
        w.fields.thickness.at(c, r) = w.fields.max_thickness.at(c, r) = static_cast<float>(peak * (1 - d / radius));
        w.fields.arrival_time.at(c, r) = static_cast<float>(seconds_per_m * d);
      }
    }
  w.terrain = std::make_shared<lava::Terrain>(std::move(z));
  return w;
}

}  // namespace lava_test
