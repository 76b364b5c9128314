// Unit tests of src/ros/ros_conversions: row order, geometry, patches, occupancy, input checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "lava_forecast/core/types.hpp"
#include "ros_conversions.hpp"
#include "../common/raster_geometry.hpp"

namespace {

using lava::Grid;
using lava::RasterGeometry;
namespace rc = lava::rosconv;

using lava_test::geo;

lava_forecast::TerrainMap map3x2() {
  // ROS order, row 0 = south: south row 1 2 3, north row 4 5 6.
  lava_forecast::TerrainMap m;
  m.header.frame_id = "map";
  m.info.width = 3;
  m.info.height = 2;
  m.info.resolution = 10.0f;
  m.info.origin.position.x = 100.0;
  m.info.origin.position.y = 200.0;
  m.info.origin.orientation.w = 1.0;
  m.elevation = {1, 2, 3, 4, 5, 6};
  m.crs = "EPSG:26710";
  return m;
}

TEST(RosConversions, TerrainMapRowsAreFlippedIntoGdalOrder) {
  const Grid<double> g = rc::elevationFromMsg(map3x2());
  EXPECT_EQ(g.geo.cols, 3);
  EXPECT_EQ(g.geo.rows, 2);
  EXPECT_DOUBLE_EQ(g.geo.x_min, 100.0);
  EXPECT_DOUBLE_EQ(g.geo.yMin(), 200.0);
  EXPECT_DOUBLE_EQ(g.geo.y_max, 220.0);
  EXPECT_EQ(g.geo.crs, "EPSG:26710");
  EXPECT_DOUBLE_EQ(g.at(0, 0), 4.0);  // GDAL row 0 = north
  EXPECT_DOUBLE_EQ(g.at(2, 1), 3.0);
  lava::Terrain t(g);
  EXPECT_DOUBLE_EQ(t.height(105.0, 215.0), 4.0);  // north-west cell centre
  EXPECT_DOUBLE_EQ(t.height(125.0, 205.0), 3.0);  // south-east cell centre
}

TEST(RosConversions, TerrainRoundTrip) {
  const lava_forecast::TerrainMap in = map3x2();
  const lava_forecast::TerrainMap out = rc::terrainToMsg(rc::terrainFromMsg(in), "map", ros::Time(5.0), {});
  EXPECT_EQ(out.elevation, in.elevation);
  EXPECT_EQ(out.info.width, 3u);
  EXPECT_EQ(out.info.height, 2u);
  EXPECT_DOUBLE_EQ(out.info.origin.position.x, 100.0);
  EXPECT_DOUBLE_EQ(out.info.origin.position.y, 200.0);
  EXPECT_EQ(out.crs, "EPSG:26710");
  // In a map frame whose origin is the grid's corner, the corner is (0, 0); the CRS stays the one of its axes.
  const lava::MapFrame local{{100.0, 200.0}};
  const lava_forecast::TerrainMap l = rc::terrainToMsg(rc::terrainFromMsg(in), "map", ros::Time(5.0), local);
  EXPECT_EQ(l.elevation, in.elevation);
  EXPECT_DOUBLE_EQ(l.info.origin.position.x, 0.0);
  EXPECT_DOUBLE_EQ(l.info.origin.position.y, 0.0);
  EXPECT_EQ(l.crs, "EPSG:26710");
}

TEST(RosConversions, BadMapsAreRejected) {
  lava_forecast::TerrainMap m = map3x2();
  m.elevation.pop_back();
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();
  m.info.resolution = 0.0f;
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();
  m.info.resolution = -1.0f;
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();
  for (float& z : m.elevation) z = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();  // one infinite value among finite ones: rejected, naming the cell
  m.elevation[4] = -std::numeric_limits<float>::infinity();
  try {
    rc::elevationFromMsg(m);
    ADD_FAILURE() << "an infinite elevation was accepted";
  } catch (const lava::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1 infinite value(s), the first at row 1, column 1"), std::string::npos) << e.what();
  }
  m = map3x2();
  m.info.origin.orientation.z = std::sin(0.25);
  m.info.origin.orientation.w = std::cos(0.25);
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();
  m.info.width = 0;
  m.elevation.clear();
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
  m = map3x2();  // a side that does not fit an int, with a length that matches modulo 2^32
  m.info.width = 0x80000000u;
  m.info.height = 1;
  EXPECT_THROW(rc::elevationFromMsg(m), lava::InputError);
}

TEST(RosConversions, TerrainAfterPatchesOrReplaces) {
  const lava::Terrain base(rc::elevationFromMsg(map3x2()));  // x 100..130, y 200..220
  lava_forecast::TerrainMap patch = map3x2();
  patch.info.width = patch.info.height = 1;
  patch.info.origin.position.x = 110.0;  // over the middle southern cell
  patch.elevation = {50};
  const lava::TerrainUpdate p = lava::terrainAfter(base, rc::elevationFromMsg(patch));
  EXPECT_EQ(p.terrain->geometry().cols, 3);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(1, 1), 50.0);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(0, 1), 1.0);
  EXPECT_NE(p.what.find("updated 1 cells"), std::string::npos) << p.what;

  lava_forecast::TerrainMap wide = map3x2();  // covers the base: a replacement, which keeps the base's CRS
  wide.info.origin.position.x = 0.0;
  wide.info.width = 20;
  wide.elevation.assign(40, 7.0f);
  wide.crs.clear();
  const lava::TerrainUpdate r = lava::terrainAfter(base, rc::elevationFromMsg(wide));
  EXPECT_EQ(r.terrain->geometry().cols, 20);
  EXPECT_EQ(r.terrain->geometry().crs, "EPSG:26710");
  EXPECT_NE(r.what.find("replaced"), std::string::npos) << r.what;
}

TEST(RosConversions, VentObservationsAreMovedIntoTheMapFrame) {
  lava_forecast::VentObservation v;
  v.vent_id = "crater";
  v.position.x = 1.0;
  v.position.y = 2.0;
  v.effusion_rate = 20.0;
  v.effusion_rate_stddev = 4.0;
  v.active = true;
  const tf2::Transform shift(tf2::Quaternion::getIdentity(), tf2::Vector3(100.0, 200.0, 0.0));
  const lava::VentObservation r = rc::ventFromMsg(v, shift, 7.0);
  EXPECT_EQ(r.vent.id, "crater");
  EXPECT_DOUBLE_EQ(r.vent.position.x, 101.0);
  EXPECT_DOUBLE_EQ(r.vent.position.y, 202.0);
  EXPECT_DOUBLE_EQ(r.rate(), 20.0);
  EXPECT_DOUBLE_EQ(r.vent.rate_stddev, 4.0);
  EXPECT_DOUBLE_EQ(r.time, 7.0);
  EXPECT_TRUE(r.active);
  EXPECT_NO_THROW(lava::checkObservation(r));
  // Temperature: the message's default 0 means not observed (NaN in the core); NaN itself means nothing.
  EXPECT_TRUE(std::isnan(r.vent.temperature));
  const tf2::Transform id = tf2::Transform::getIdentity();
  lava_forecast::VentObservation b = v;
  b.temperature = 1400.0;
  EXPECT_DOUBLE_EQ(rc::ventFromMsg(b, id, 0.0).vent.temperature, 1400.0);
  b.temperature = std::nan("");
  EXPECT_THROW(rc::ventFromMsg(b, id, 0.0), lava::InputError);
  b.active = false;  // a stopped vent's temperature is not read
  EXPECT_FALSE(rc::ventFromMsg(b, id, 0.0).active);
  // The values are the core's to check (test/core/test_nowcaster.cpp), once.
  b = v;
  b.effusion_rate = -1.0;
  EXPECT_THROW(lava::checkObservation(rc::ventFromMsg(b, id, 0.0)), lava::InputError);
}

TEST(RosConversions, OccupancyFromThickness) {
  Grid<float> h(geo(2, 2, 0.0, 20.0, 10.0));
  h.at(0, 0) = 0.5f;                                      // north-west
  h.at(1, 0) = std::numeric_limits<float>::quiet_NaN();   // north-east
  h.at(0, 1) = 0.05f;                                     // south-west
  h.at(1, 1) = 0.1f;                                      // south-east
  const nav_msgs::OccupancyGrid g = rc::occupancyFromThickness(h, 0.1, "map", ros::Time(1.0), {});
  ASSERT_EQ(g.data.size(), 4u);
  EXPECT_EQ(g.data[0], 0);    // south-west
  EXPECT_EQ(g.data[1], 100);  // south-east, at the threshold
  EXPECT_EQ(g.data[2], 100);  // north-west
  EXPECT_EQ(g.data[3], -1);   // north-east, no data
  EXPECT_DOUBLE_EQ(g.info.origin.position.y, 0.0);
  const nav_msgs::OccupancyGrid l = rc::occupancyFromThickness(h, 0.1, "map", ros::Time(1.0), {{-5.0, 30.0}});
  EXPECT_EQ(l.data, g.data);
  EXPECT_DOUBLE_EQ(l.info.origin.position.x, 5.0);
  EXPECT_DOUBLE_EQ(l.info.origin.position.y, -30.0);
}

TEST(RosConversions, ForecastLayersAndBudget) {
  lava::ForecastFields f;
  const RasterGeometry g = geo(1, 2, 0.0, 20.0, 10.0);
  f.thickness = Grid<float>(g);
  f.max_thickness = Grid<float>(g);
  f.arrival_time = Grid<float>::filledNaN(g);
  f.thickness.at(0, 0) = 0.2f;  // north
  f.max_thickness.at(0, 0) = 0.3f;
  f.arrival_time.at(0, 0) = 12.0f;
  lava::ForecastSummary s;
  s.budget.erupted = 10.0;
  s.budget.resident = 6.0;
  s.budget.outflow = 4.0;
  s.particles = 3;
  s.sim_time = 100.0;
  s.wall_time = 2.0;
  const lava_forecast::FlowForecast m = rc::forecastToMsg(f, s, 0.1, {{-100.0, 5.0}});
  EXPECT_DOUBLE_EQ(m.info.origin.position.x, 100.0);  // the grid's corner (0, 0) in a frame whose origin is (-100, 5)
  EXPECT_DOUBLE_EQ(m.info.origin.position.y, -5.0);
  ASSERT_EQ(m.thickness.size(), 2u);
  EXPECT_FLOAT_EQ(m.thickness[1], 0.2f);  // ROS row 1 = north
  EXPECT_FLOAT_EQ(m.max_thickness[1], 0.3f);
  EXPECT_FLOAT_EQ(m.arrival_time[1], 12.0f);
  EXPECT_TRUE(std::isnan(m.arrival_time[0]));
  EXPECT_FLOAT_EQ(m.inundation_probability[1], 1.0f);
  EXPECT_FLOAT_EQ(m.inundation_probability[0], 0.0f);
  EXPECT_DOUBLE_EQ(m.erupted_volume, 10.0);
  EXPECT_DOUBLE_EQ(m.resident_volume, 6.0);
  EXPECT_DOUBLE_EQ(m.outflow_volume, 4.0);
  EXPECT_EQ(m.particles, 3u);
  EXPECT_DOUBLE_EQ(m.speedup, 50.0);
  EXPECT_TRUE(m.surface_temperature.empty()) << "isothermal fields have no thermal layers";
  EXPECT_TRUE(m.solidified_thickness.empty());
  f.surface_temperature = Grid<float>::filledNaN(g);
  f.surface_temperature.at(0, 0) = 1350.0f;
  f.solidified_thickness = Grid<float>(g);
  f.solidified_thickness.at(0, 1) = 0.7f;  // south
  s.budget.resident = 5.0;
  s.budget.solidified = 1.0;
  const lava_forecast::FlowForecast t = rc::forecastToMsg(f, s, 0.1, {});
  ASSERT_EQ(t.surface_temperature.size(), 2u);
  EXPECT_FLOAT_EQ(t.surface_temperature[1], 1350.0f);
  EXPECT_TRUE(std::isnan(t.surface_temperature[0]));
  ASSERT_EQ(t.solidified_thickness.size(), 2u);
  EXPECT_FLOAT_EQ(t.solidified_thickness[0], 0.7f);
  EXPECT_DOUBLE_EQ(t.solidified_volume, 1.0);
  EXPECT_DOUBLE_EQ(t.erupted_volume, t.resident_volume + t.outflow_volume + t.solidified_volume);
  EXPECT_EQ(t.ensemble_members, 0u);
  EXPECT_TRUE(t.arrival_time_p50.empty());
  // An ensemble's probability replaces the deterministic 0/1, and its layers come along.
  lava::EnsembleResult e;
  e.seed = 77;
  e.draws.resize(4);
  e.fields.inundation_probability = Grid<float>(g);
  e.fields.inundation_probability.at(0, 0) = 0.75f;
  for (Grid<float>* l : {&e.fields.arrival_p10, &e.fields.arrival_p50, &e.fields.arrival_p90, &e.fields.thickness_mean,
                         &e.fields.thickness_p90})
    *l = Grid<float>::filledNaN(g);
  e.fields.arrival_p50.at(0, 0) = 30.0f;
  const lava_forecast::FlowForecast p = rc::forecastToMsg(f, s, 0.1, {}, &e);
  EXPECT_EQ(p.ensemble_members, 4u);
  EXPECT_EQ(p.ensemble_seed, 77u);
  ASSERT_EQ(p.inundation_probability.size(), 2u);
  EXPECT_FLOAT_EQ(p.inundation_probability[1], 0.75f);
  EXPECT_FLOAT_EQ(p.inundation_probability[0], 0.0f);
  ASSERT_EQ(p.arrival_time_p50.size(), 2u);
  EXPECT_FLOAT_EQ(p.arrival_time_p50[1], 30.0f);
  EXPECT_EQ(p.thickness_p90.size(), 2u);
  const nav_msgs::OccupancyGrid o =
      rc::occupancyFromProbability(e.fields.inundation_probability, "map", ros::Time(5), {});
  ASSERT_EQ(o.data.size(), 2u);
  EXPECT_EQ(o.data[1], 75);
  EXPECT_EQ(o.data[0], 0);
}

}  // namespace
