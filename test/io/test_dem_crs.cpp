// io/dem_crs: the base DEM brought into metres (degrees warped to UTM, feet converted) and vents given by
// latitude/longitude placed on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/dem_crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "../common/raster_geometry.hpp"
#include "gdal_warp_tool.hpp"
#include "test_support.hpp"
#include "../core/error_of.hpp"

using lava::Crs;
using lava::CrsTransform;
using lava::Grid;
using lava::InputError;
using lava::Vec2;
using lava_test::ScratchDir;

using lava::testing_worlds::errorOf;

namespace {

const std::string& kAsc = lava_test::kBundledAsc;

/// The default scene's crater vent (NAD27 / UTM 10N) and the same ground point in WGS 84, from
/// `gdaltransform -s_srs EPSG:26710 -t_srs EPSG:4326` (PROJ 9.1 without NADCON grids: a Helmert shift).
const Vec2 kCraterNad27{562650.0, 5116370.0};
const Vec2 kCraterLonLat{-122.18918439, 46.19978273};

/// The bundled DEM as `gdalwarp -t_srs EPSG:4326` makes it (as Copernicus and SRTM DEMs come).
std::string demInDegrees(const ScratchDir& dir) {
  const std::string out = dir / "dem_4326.tif";
  lava_test::gdalwarp(kAsc, out, {"-t_srs", "EPSG:4326", "-r", "bilinear", "-of", "GTiff"});
  return out;
}

TEST(MetricDem, ADemInDegreesIsWarpedToItsUtmZoneInMetres) {
  ScratchDir dir;
  const std::string path = demInDegrees(dir);
  ASSERT_LT(lava::readRaster(path).geo.dx, 0.001);  // degrees, as the file holds them
  const lava::MetricDem dem = lava::readMetricDem(path);
  const lava::RasterGeometry& g = dem.grid.geo;
  EXPECT_TRUE(Crs::parse(g.crs).sameAs(Crs::parse("EPSG:32610"))) << Crs::parse(g.crs).name();
  EXPECT_GT(g.dx, 25.0);  // about the 30 m of the original
  EXPECT_LT(g.dx, 35.0);
  EXPECT_EQ(g.dx, g.dy);
  EXPECT_NE(dem.note.find("in degrees"), std::string::npos) << dem.note;
  EXPECT_NE(dem.note.find("WGS 84 / UTM zone 10N"), std::string::npos) << dem.note;
  EXPECT_NEAR(g.xMax() - g.x_min, 9510.0, 600.0);  // the original's 9.5 km x 13.8 km
  EXPECT_NEAR(g.y_max - g.yMin(), 13770.0, 600.0);

  // The ground is where it was: heights at the same ground points agree with the original (two bilinear
  // resamplings on slopes up to 45 degrees: metres, not the tens a 215 m datum error would give).
  const lava::Terrain original(lava::readRaster(kAsc));
  const lava::Terrain warped(dem.grid);
  const CrsTransform to_nad27(Crs::parse("EPSG:32610"), Crs::parse("EPSG:26710"));
  std::vector<double> diff;
  for (int r = 20; r < g.rows - 20; r += 9)
    for (int c = 20; c < g.cols - 20; c += 9) {
      const Vec2 p{g.cellCentreX(c), g.cellCentreY(r)};
      const Vec2 q = to_nad27.apply(p);
      if (!warped.valid(p.x, p.y) || !original.valid(q.x, q.y)) continue;
      diff.push_back(std::abs(warped.height(p.x, p.y) - original.height(q.x, q.y)));
    }
  ASSERT_GT(diff.size(), 1000u);
  std::sort(diff.begin(), diff.end());
  EXPECT_LT(diff[diff.size() / 2], 2.0);
  EXPECT_LT(diff[diff.size() * 95 / 100], 10.0);
}

TEST(MetricDem, AVentByLatLonIsPlacedOnItsUtmTwinsCell) {
  // On the bundled DEM (NAD27 / UTM 10N): the same cell as the vent given in map coordinates.
  const lava::MetricDem nad27 = lava::readMetricDem(kAsc);
  std::vector<lava::Vent> vents(2);
  vents[0].id = "lonlat";
  vents[0].lonlat = kCraterLonLat;
  vents[0].position = {std::nan(""), std::nan("")};
  vents[1].id = "xy";
  vents[1].position = kCraterNad27;
  lava::placeVents(vents, nad27.grid.geo);
  const lava::RasterGeometry& g = nad27.grid.geo;
  EXPECT_LE(std::abs(g.colOf(vents[0].position.x) - g.colOf(kCraterNad27.x)), 1);
  EXPECT_LE(std::abs(g.rowOf(vents[0].position.y) - g.rowOf(kCraterNad27.y)), 1);
  EXPECT_LT(std::hypot(vents[0].position.x - kCraterNad27.x, vents[0].position.y - kCraterNad27.y), 15.0);
  EXPECT_EQ(vents[1].position.x, kCraterNad27.x);  // given in map coordinates: untouched
  // Read as NAD27 longitude/latitude (the datum ignored), the point would land about 90 m (3 cells) off: this test
  // tells them apart.
  const Vec2 wrong = CrsTransform(Crs::parse("EPSG:4267"), Crs::parse("EPSG:26710")).apply(kCraterLonLat);
  EXPECT_GT(std::hypot(wrong.x - kCraterNad27.x, wrong.y - kCraterNad27.y), 60.0);

  // On the DEM warped from degrees to WGS 84 / UTM 10N: the same ground point, within one cell.
  ScratchDir dir;
  const lava::MetricDem utm = lava::readMetricDem(demInDegrees(dir));
  std::vector<lava::Vent> v2(1);
  v2[0].id = "lonlat";
  v2[0].lonlat = kCraterLonLat;
  lava::placeVents(v2, utm.grid.geo);
  const Vec2 back = CrsTransform(Crs::parse("EPSG:32610"), Crs::parse("EPSG:26710")).apply(v2[0].position);
  EXPECT_LT(std::hypot(back.x - kCraterNad27.x, back.y - kCraterNad27.y), utm.grid.geo.dx);
  const lava::Terrain t(utm.grid), t0(nad27.grid);
  EXPECT_NEAR(t.height(v2[0].position.x, v2[0].position.y), t0.height(kCraterNad27.x, kCraterNad27.y), 5.0);
}

TEST(MetricDem, AVentByLatLonNeedsADemWithACrs) {
  Grid<double> z(lava_test::geo(10, 10, 0.0, 100.0, 10.0), 1.0);
  std::vector<lava::Vent> vents(1);
  vents[0].id = "v1";
  vents[0].lonlat = kCraterLonLat;
  const std::string e = errorOf([&] { lava::placeVents(vents, z.geo); });
  EXPECT_NE(e.find("vent 'v1'"), std::string::npos) << e;
  EXPECT_NE(e.find("names no CRS"), std::string::npos) << e;
  // Not placed: validateVents refuses it by name instead of taking NaN or degrees as a position.
  lava::Scene s;
  s.vents = vents;
  s.vents[0].position = {std::nan(""), std::nan("")};
  s.vents[0].rate = lava::RateSchedule::constant(1.0);
  const std::string v = errorOf([&] { lava::validateVents(s, lava::Terrain(z)); });
  EXPECT_NE(v.find("has not been placed on the map"), std::string::npos) << v;
}

TEST(MetricDem, ADemInFeetIsConvertedWhenItsElevationUnitIsKnown) {
  // NAD83(HARN) / Washington South (ftUS), cells of 100 ft, elevations in feet.
  lava::RasterGeometry geo = lava_test::geo(20, 10, 1100000.0, 350000.0, 100.0);
  geo.crs = "EPSG:2927";
  const Grid<double> feet(geo, 1000.0);
  const double ft_us = 1200.0 / 3937.0;
  const lava::MetricDem m = lava::metricDem(feet, "ft", "feet.tif");
  EXPECT_NEAR(m.grid.geo.dx, 100.0 * ft_us, 1e-9);
  EXPECT_NEAR(m.grid.geo.x_min, 1100000.0 * ft_us, 1e-6);
  EXPECT_NEAR(m.grid.data[0], 304.8, 1e-9);  // international feet, as the band says
  EXPECT_DOUBLE_EQ(Crs::parse(m.grid.geo.crs).linearUnitMetres(), 1.0);
  EXPECT_NE(m.note.find("converted to metres"), std::string::npos) << m.note;
  // The same ground: the converted grid's corner is where the original's was.
  const Vec2 corner = CrsTransform(Crs::parse("EPSG:2927"), Crs::parse(m.grid.geo.crs)).apply({geo.x_min, geo.y_max});
  EXPECT_NEAR(corner.x, m.grid.geo.x_min, 1e-3);
  EXPECT_NEAR(corner.y, m.grid.geo.y_max, 1e-3);
  EXPECT_NEAR(lava::metricDem(feet, "metre", "feet.tif").grid.data[0], 1000.0, 0.0);

  std::string e = errorOf([&] { lava::metricDem(feet, "", "feet.tif"); });
  EXPECT_NE(e.find("feet.tif"), std::string::npos) << e;
  EXPECT_NE(e.find("names no elevation unit"), std::string::npos) << e;
  e = errorOf([&] { lava::metricDem(feet, "furlong", "feet.tif"); });
  EXPECT_NE(e.find("elevation unit 'furlong'"), std::string::npos) << e;
}

TEST(MetricDem, ADemWithoutCrsIsTakenAsMetresUnlessItLooksLikeDegrees) {
  const Grid<double> metres(lava_test::geo(10, 10, 500000.0, 5000100.0, 10.0), 1.0);
  const lava::MetricDem m = lava::metricDem(metres, "", "plane.asc");
  EXPECT_TRUE(m.grid.geo.sameGrid(metres.geo));
  EXPECT_NE(m.note.find("names no CRS"), std::string::npos) << m.note;
  const Grid<double> degrees(lava_test::geo(300, 300, -122.3, 46.3, 0.0003), 1.0);
  const std::string e = errorOf([&] { lava::metricDem(degrees, "", "srtm.asc"); });
  EXPECT_NE(e.find("srtm.asc"), std::string::npos) << e;
  EXPECT_NE(e.find("look like degrees"), std::string::npos) << e;
  const Grid<double> projected_m(lava_test::geo(10, 10, 500000.0, 5000100.0, 10.0), 1.0);
  Grid<double> utm = projected_m;
  utm.geo.crs = "EPSG:32610";
  EXPECT_TRUE(lava::metricDem(utm, "", "utm.tif").note.empty());
  utm.geo.crs = "EPSG:bogus";
  EXPECT_NE(errorOf([&] { lava::metricDem(utm, "", "utm.tif"); }).find("invalid CRS 'EPSG:bogus'"), std::string::npos);
}

}  // namespace
