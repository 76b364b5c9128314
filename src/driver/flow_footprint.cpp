#include "lava_forecast/driver/flow_footprint.hpp"

namespace lava {

FootprintMasks footprintMasks(const ForecastFields& f, double threshold) {
  const RasterGeometry& g = f.max_thickness.geo;
  FootprintMasks m{Grid<std::uint8_t>(g, 0), Grid<std::uint8_t>(g, 0), Grid<std::uint8_t>(g, 0)};
  const bool thermal = f.solidified_thickness.data.size() == g.size();
  for (std::size_t i = 0; i < g.size(); ++i) {
    // NaN (no data) compares false: never inundated.
    const bool rock = thermal && f.solidified_thickness.data[i] >= threshold;
    m.molten.data[i] = f.thickness.data[i] >= threshold;
    m.solidified.data[i] = rock;
    m.flow_field.data[i] = rock || f.max_thickness.data[i] >= threshold || m.molten.data[i];
  }
  return m;
}

FootprintAreas footprintAreas(const FootprintMasks& m, double threshold) {
  FootprintAreas a;
  a.threshold = threshold;
  std::size_t flow = 0, molten = 0, rock = 0;
  for (std::size_t i = 0; i < m.flow_field.data.size(); ++i) {
    flow += m.flow_field.data[i];
    molten += m.molten.data[i];
    rock += m.solidified.data[i];
  }
  const double cell = m.flow_field.geo.cellArea();
  a.flow_field = flow * cell;
  a.molten = molten * cell;
  a.solidified = rock * cell;
  return a;
}

}  // namespace lava
