// TerrainMap and VentObservation in other CRSs, through the node's conversions (src/ros/ros_conversions) and
// io/map_georef: a WGS 84 / UTM patch and a vent by latitude/longitude land where their NAD27 twins do.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/map_georef.hpp"
#include "ros_conversions.hpp"

namespace {

namespace rc = lava::rosconv;
using lava::Grid;

const std::string kDem =
    std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif";
const double kVentX = 562650.0, kVentY = 5116370.0;  // the crater floor, NAD27 / UTM 10N
/// The same ground point in WGS 84 (gdaltransform -s_srs EPSG:26710 -t_srs EPSG:4326).
const double kVentLon = -122.18918439, kVentLat = 46.19978273;

const lava::Terrain& dem() {
  static const lava::Terrain t(lava::readRaster(kDem));
  return t;
}

/// 30 x 30 DEM cells around the vent with a 100 m bump on it (sigma 60 m), NAD27 / UTM 10N.
Grid<double> twin() {
  const lava::RasterGeometry& d = dem().geometry();
  lava::RasterGeometry g = d;
  const int c0 = d.colOf(kVentX) - 15, r0 = d.rowOf(kVentY) - 15;
  g.cols = g.rows = 30;
  g.x_min = d.x_min + c0 * d.dx;
  g.y_max = d.y_max - r0 * d.dy;
  Grid<double> p(g);
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 30; ++c)
      p.at(c, r) = dem().elevation().at(c0 + c, r0 + r) +
                   100.0 * std::exp(-(std::pow(g.cellCentreX(c) - kVentX, 2) + std::pow(g.cellCentreY(r) - kVentY, 2)) /
                                    (2 * 60.0 * 60.0));
  return p;
}

/// The cell where a message's bump tops out once the node has placed and patched it onto the DEM.
std::pair<int, int> bumpCell(const lava_forecast::TerrainMap& m) {
  const lava::PlacedMap placed = lava::placeMap(rc::incomingMapFromMsg(m), dem().geometry(), {});
  const lava::TerrainUpdate u = lava::terrainAfter(dem(), placed.grid, placed.role);
  std::pair<int, int> best{-1, -1};
  double top = -1e300;
  for (int r = 0; r < dem().geometry().rows; ++r)
    for (int c = 0; c < dem().geometry().cols; ++c) {
      const double d = u.terrain->elevation().at(c, r) - dem().elevation().at(c, r);
      if (d > top) top = d, best = {c, r};
    }
  return best;
}

TEST(GeorefConversions, TheMessagesCrsDatumAndReplaceFlagReachTheIncomingMap) {
  lava_forecast::TerrainMap m = rc::terrainToMsg(lava::Terrain(twin()), "map", ros::Time(1.0), {});
  m.crs = "EPSG:32610";
  m.vertical_datum = "NAVD88";
  m.replace = true;
  const lava::IncomingMap in = rc::incomingMapFromMsg(m);
  EXPECT_EQ(in.grid.geo.crs, "EPSG:32610");
  EXPECT_EQ(in.vertical_datum, "NAVD88");
  EXPECT_TRUE(in.replace);
  EXPECT_EQ(in.grid.geo.cols, 30);
}

TEST(GeorefConversions, AWgs84UtmTerrainMapPatchesTheCellsOfItsNad27Twin) {
  const Grid<double> nad27 = twin();
  const lava::RasterGeometry& d = dem().geometry();
  const lava_forecast::TerrainMap twin_msg = rc::terrainToMsg(lava::Terrain(nad27), "map", ros::Time(1.0), {});
  const std::pair<int, int> expect = bumpCell(twin_msg);
  EXPECT_EQ(expect, std::make_pair(d.colOf(kVentX), d.rowOf(kVentY)));

  // The survey as a WGS 84 / UTM 10N tool delivers it: its own grid, 215 m from the NAD27 one.
  Grid<double> wgs84 = lava::warpGrid(nad27, lava::suggestedWarpGrid(nad27.geo, lava::Crs::parse("EPSG:32610")));
  lava_forecast::TerrainMap m = rc::terrainToMsg(lava::Terrain(wgs84), "map", ros::Time(1.0), {});
  m.crs = "EPSG:32610";
  const std::pair<int, int> got = bumpCell(m);
  EXPECT_LE(std::abs(got.first - expect.first), 1);
  EXPECT_LE(std::abs(got.second - expect.second), 1);
  // Taken as if it were in the DEM's CRS, it would land about 7 cells away.
  m.crs = d.crs;
  const std::pair<int, int> wrong = bumpCell(m);
  EXPECT_GE(std::hypot(wrong.first - expect.first, wrong.second - expect.second), 5.0);
}

TEST(GeorefConversions, AVentByLatitudeLongitudeLandsOnItsUtmTwinsCell) {
  const lava::CrsTransform from_wgs84(lava::Crs::wgs84(), lava::Crs::parse(dem().geometry().crs));
  lava_forecast::VentObservation v;
  v.vent_id = "crater";
  v.effusion_rate = 20.0;
  v.active = true;
  v.geographic = true;
  v.latitude = kVentLat;
  v.longitude = kVentLon;
  v.position.x = 1e6;  // not used
  // A geographic position ignores the frame's transform: it is absolute.
  const tf2::Transform shift(tf2::Quaternion::getIdentity(), tf2::Vector3(100.0, 200.0, 0.0));
  const lava::VentObservation o = rc::ventFromMsg(v, shift, 3.0, &from_wgs84);
  const lava::RasterGeometry& d = dem().geometry();
  EXPECT_EQ(d.colOf(o.vent.position.x), d.colOf(kVentX));
  EXPECT_EQ(d.rowOf(o.vent.position.y), d.rowOf(kVentY));
  EXPECT_LT(std::hypot(o.vent.position.x - kVentX, o.vent.position.y - kVentY), 15.0);
  EXPECT_TRUE(o.vent.givenByLonLat());
  EXPECT_DOUBLE_EQ(o.vent.lonlat.y, kVentLat);

  auto error = [&](const lava_forecast::VentObservation& m, const lava::CrsTransform* t) -> std::string {
    try {
      rc::ventFromMsg(m, shift, 3.0, t);
    } catch (const lava::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error(v, nullptr).find("the DEM names no CRS"), std::string::npos) << error(v, nullptr);
  lava_forecast::VentObservation off = v;
  off.latitude = 95.0;
  EXPECT_NE(error(off, &from_wgs84).find("off the globe"), std::string::npos) << error(off, &from_wgs84);
  off = v;
  off.longitude = std::nan("");
  EXPECT_NE(error(off, &from_wgs84).find("off the globe"), std::string::npos);
  // Not geographic: the transform is not used, the frame's is.
  lava_forecast::VentObservation xy = v;
  xy.geographic = false;
  xy.position.x = 1.0;
  EXPECT_DOUBLE_EQ(rc::ventFromMsg(xy, shift, 3.0, &from_wgs84).vent.position.x, 101.0);
}

}  // namespace
