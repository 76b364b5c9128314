// The ground a forecast's lava covers, molten and solidified told apart: what the map, the polygons and the
// summary draw and measure. In a thermal forecast lava that came to rest below the solidus leaves the thickness
// layers and becomes part of the bed (ForecastFields::solidified_thickness); the flow field is both.
#pragma once

#include <cstdint>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {

/// Which lava covers a cell, at the `threshold` thickness [m] that counts as inundated.
struct FootprintMasks {
  Grid<std::uint8_t> flow_field;  ///< 1 where max thickness or solidified thickness >= threshold: all the lava reached
  Grid<std::uint8_t> molten;      ///< 1 where the thickness at the end >= threshold
  Grid<std::uint8_t> solidified;  ///< 1 where the solidified thickness >= threshold (none in isothermal forecasts)
};

FootprintMasks footprintMasks(const ForecastFields& f, double threshold);

/// Areas of the masks [m2].
struct FootprintAreas {
  double threshold = 0.0;   ///< [m]
  double flow_field = 0.0;  ///< [m2]
  double molten = 0.0;      ///< [m2]
  double solidified = 0.0;  ///< [m2]
};

FootprintAreas footprintAreas(const FootprintMasks& m, double threshold);

}  // namespace lava
