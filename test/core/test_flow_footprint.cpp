// The ground the lava covers (driver/flow_footprint.hpp): the flow field is everything the lava reached, molten
// or turned to rock; the threshold is inclusive; no data is never covered.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/driver/flow_footprint.hpp"

using namespace lava;

TEST(FlowFootprint, FlowFieldIsMoltenAndSolidifiedLavaTogether) {
  RasterGeometry g;
  g.cols = 5;
  g.rows = 1;
  g.dx = g.dy = 10;
  ForecastFields f;
  // cells: passed and drained | molten at the end | rock | at the threshold | no data
  f.thickness.geo = f.max_thickness.geo = f.solidified_thickness.geo = g;
  f.thickness.data = {0.0f, 2.0f, 0.0f, 0.1f, NAN};
  f.max_thickness.data = {1.0f, 2.0f, 0.0f, 0.1f, NAN};
  f.solidified_thickness.data = {0.0f, 0.5f, 3.0f, 0.0f, NAN};
  const FootprintMasks m = footprintMasks(f, 0.1);
  EXPECT_EQ(m.flow_field.data, (std::vector<std::uint8_t>{1, 1, 1, 1, 0}));
  EXPECT_EQ(m.molten.data, (std::vector<std::uint8_t>{0, 1, 0, 1, 0}));
  EXPECT_EQ(m.solidified.data, (std::vector<std::uint8_t>{0, 1, 1, 0, 0}));
  const FootprintAreas a = footprintAreas(m, 0.1);
  EXPECT_DOUBLE_EQ(a.flow_field, 400.0);
  EXPECT_DOUBLE_EQ(a.molten, 200.0);
  EXPECT_DOUBLE_EQ(a.solidified, 200.0);

  f.solidified_thickness = Grid<float>();  // isothermal: no rock layer at all
  const FootprintMasks iso = footprintMasks(f, 0.1);
  EXPECT_EQ(iso.flow_field.data, (std::vector<std::uint8_t>{1, 1, 0, 1, 0}));
  EXPECT_EQ(footprintAreas(iso, 0.1).solidified, 0.0);
}
