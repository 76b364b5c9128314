// io/map_georef: terrain maps in another CRS (WGS 84 / UTM, degrees) land where their NAD27 twins do; maps that
// name no CRS, miss the DEM, carry an invalid CRS or another vertical datum are refused by name.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/map_georef.hpp"
#include "../common/raster_geometry.hpp"
#include "gdal_warp_tool.hpp"
#include "test_support.hpp"
#include "../core/error_of.hpp"

using lava::Grid;
using lava::IncomingMap;
using lava::InputError;
using lava::MapRole;
using lava::PlacedMap;
using lava::RasterGeometry;
using lava::TerrainCrsOptions;
using lava_test::ScratchDir;

using lava::testing_worlds::errorOf;

namespace {

const std::string& kAsc = lava_test::kBundledAsc;
const double kBumpX = 562650.0, kBumpY = 5116370.0;  // the crater floor, NAD27 / UTM 10N

/// The bundled DEM (NAD27 / UTM 10N, its .prj in ESRI WKT).
const lava::Terrain& dem() {
  static const lava::Terrain t(lava::readRaster(kAsc));
  return t;
}

/// A survey of the crater on 40 x 40 DEM cells: the DEM with a 100 m bump (sigma 60 m) on the crater floor, in
/// NAD27 / UTM 10N.
Grid<float> craterTwin() {
  const RasterGeometry& d = dem().geometry();
  RasterGeometry g = d;
  const int c0 = d.colOf(kBumpX) - 20, r0 = d.rowOf(kBumpY) - 20;
  g.cols = g.rows = 40;
  g.x_min = d.x_min + c0 * d.dx;
  g.y_max = d.y_max - r0 * d.dy;
  g.crs = "EPSG:26710";
  Grid<float> p(g);
  for (int r = 0; r < 40; ++r)
    for (int c = 0; c < 40; ++c) {
      const double x = g.cellCentreX(c), y = g.cellCentreY(r);
      const double bump = 100.0 * std::exp(-(std::pow(x - kBumpX, 2) + std::pow(y - kBumpY, 2)) / (2 * 60.0 * 60.0));
      p.at(c, r) = static_cast<float>(dem().elevation().at(c0 + c, r0 + r) + bump);
    }
  return p;
}

/// The twin as another tool would deliver it: gdalwarp -t_srs `crs` of its GeoTIFF.
Grid<double> twinIn(const std::string& crs, const ScratchDir& dir) {
  const std::string nad27 = dir / "twin_nad27.tif", out = dir / "twin_out.tif";
  lava::writeGeoTiff(nad27, craterTwin());
  lava_test::gdalwarp(nad27, out, {"-overwrite", "-t_srs", crs, "-r", "bilinear", "-of", "GTiff"});
  return lava::readRaster(out);
}

IncomingMap incoming(Grid<double> g, bool replace = false, const std::string& datum = "") {
  IncomingMap m;
  m.grid = std::move(g);
  m.replace = replace;
  m.vertical_datum = datum;
  return m;
}

struct Landing {
  int col = -1, row = -1;  ///< the DEM cell the bump's top lands on
  std::size_t raised = 0;  ///< cells raised by more than 50 m
};
/// Where the bump of a map lands once the map is placed and patched onto the DEM.
Landing land(IncomingMap m, PlacedMap* placed_out = nullptr) {
  const PlacedMap placed = lava::placeMap(std::move(m), dem().geometry(), TerrainCrsOptions{});
  if (placed_out) *placed_out = placed;
  const lava::TerrainUpdate u = lava::terrainAfter(dem(), placed.grid, placed.role);
  Landing l;
  double top = -1e300;
  const Grid<double>& a = u.terrain->elevation();
  const Grid<double>& b = dem().elevation();
  for (int r = 0; r < a.geo.rows; ++r)
    for (int c = 0; c < a.geo.cols; ++c) {
      const double d = a.at(c, r) - b.at(c, r);
      if (d > 50.0) ++l.raised;
      if (d > top) top = d, l.col = c, l.row = r;
    }
  return l;
}

TEST(MapGeoref, AWgs84UtmPatchLandsOnTheCellsOfItsNad27Twin) {
  ScratchDir dir;
  Grid<float> twin_f = craterTwin();
  Grid<double> twin(twin_f.geo);
  for (std::size_t i = 0; i < twin.data.size(); ++i) twin.data[i] = twin_f.data[i];
  const Landing expect = land(incoming(twin));
  const RasterGeometry& d = dem().geometry();
  EXPECT_EQ(expect.col, d.colOf(kBumpX));
  EXPECT_EQ(expect.row, d.rowOf(kBumpY));

  const Grid<double> wgs84 = twinIn("EPSG:32610", dir);  // what photogrammetry tools write
  ASSERT_NEAR(wgs84.geo.x_min - twin.geo.x_min, -93.0, 15.0);  // the datum shift: its grid lies 215 m away
  PlacedMap placed;
  const Landing l = land(incoming(wgs84), &placed);
  EXPECT_EQ(placed.role, MapRole::Patch);
  EXPECT_NE(placed.note.find("warped from WGS 84 / UTM zone 10N"), std::string::npos) << placed.note;
  EXPECT_LE(std::abs(l.col - expect.col), 1);
  EXPECT_LE(std::abs(l.row - expect.row), 1);
  EXPECT_NEAR(static_cast<double>(l.raised), static_cast<double>(expect.raised), 0.25 * expect.raised);

  // Its CRS ignored (the WGS 84 coordinates read as NAD27), the same survey lands 7 cells off.
  Grid<double> relabelled = wgs84;
  relabelled.geo.crs = "EPSG:26710";
  const Landing wrong = land(incoming(relabelled));
  EXPECT_GE(std::hypot(wrong.col - expect.col, wrong.row - expect.row), 5.0);
}

TEST(MapGeoref, AMapInDegreesIsWarpedNeverTakenAsMetres) {
  ScratchDir dir;
  const Grid<double> degrees = twinIn("EPSG:4326", dir);
  ASSERT_LT(degrees.geo.dx, 0.001);
  PlacedMap placed;
  const Landing l = land(incoming(degrees), &placed);
  EXPECT_EQ(placed.role, MapRole::Patch);
  EXPECT_NE(placed.note.find("in degrees"), std::string::npos) << placed.note;
  const RasterGeometry& d = dem().geometry();
  EXPECT_LE(std::abs(l.col - d.colOf(kBumpX)), 1);
  EXPECT_LE(std::abs(l.row - d.rowOf(kBumpY)), 1);
  EXPECT_TRUE(placed.grid.geo.dx == d.dx && lava::sameCrs(placed.grid.geo.crs, d.crs));  // on DEM cells

  // Sent as a replacement: a grid in the DEM's CRS with cells of metres.
  const PlacedMap r = lava::placeMap(incoming(degrees, true), d, TerrainCrsOptions{});
  EXPECT_EQ(r.role, MapRole::Replacement);
  EXPECT_TRUE(lava::sameCrs(r.grid.geo.crs, d.crs));
  EXPECT_NEAR(r.grid.geo.dx, 30.0, 6.0);
  EXPECT_NEAR(r.grid.geo.cols * r.grid.geo.dx, 1200.0, 200.0);
}

TEST(MapGeoref, AMapInAnotherCrsThatCoversTheDemReplacesIt) {
  RasterGeometry small = lava_test::geo(10, 10, kBumpX - 150.0, kBumpY + 150.0, 30.0);
  small.crs = dem().geometry().crs;
  RasterGeometry big = lava_test::geo(40, 40, 562000.0, 5117000.0, 30.0);  // WGS 84 / UTM 10N, 1.2 km square
  big.crs = "EPSG:32610";
  const PlacedMap p = lava::placeMap(incoming(Grid<double>(big, 1500.0)), small, TerrainCrsOptions{});
  EXPECT_EQ(p.role, MapRole::Replacement);
  EXPECT_TRUE(lava::sameCrs(p.grid.geo.crs, small.crs));
  EXPECT_NEAR(p.grid.geo.dx, 30.0, 0.5);
}

TEST(MapGeoref, APatchThatMissesTheDemIsRefusedUnlessItIsAReplacement) {
  const RasterGeometry& d = dem().geometry();
  // 20 km east of the DEM, in WGS 84 / UTM 10N.
  RasterGeometry east = lava_test::geo(10, 10, 590000.0, 5116000.0, 30.0);
  east.crs = "EPSG:32610";
  std::string e = errorOf([&] { lava::placeMap(incoming(Grid<double>(east, 1000.0)), d, TerrainCrsOptions{}); });
  EXPECT_NE(e.find("off the terrain"), std::string::npos) << e;
  EXPECT_NE(e.find("must say so (replace: true)"), std::string::npos) << e;
  EXPECT_EQ(lava::placeMap(incoming(Grid<double>(east, 1000.0), true), d, TerrainCrsOptions{}).role,
            MapRole::Replacement);
  // In the DEM's own CRS: placed as it is, and refused as a patch by terrainAfter.
  RasterGeometry same = east;
  same.crs = d.crs;
  const PlacedMap p = lava::placeMap(incoming(Grid<double>(same, 1000.0)), d, TerrainCrsOptions{});
  EXPECT_EQ(p.role, MapRole::Auto);
  EXPECT_TRUE(p.note.empty());
  e = errorOf([&] { lava::terrainAfter(dem(), p.grid, p.role); });
  EXPECT_NE(e.find("does not overlap the terrain"), std::string::npos) << e;
  const PlacedMap r = lava::placeMap(incoming(Grid<double>(same, 1000.0), true), d, TerrainCrsOptions{});
  EXPECT_EQ(lava::terrainAfter(dem(), r.grid, r.role).terrain->geometry().x_min, 590000.0);
}

TEST(MapGeoref, AMapWithoutCrsTakesTheDemsOnlyWhenToldTo) {
  const RasterGeometry& d = dem().geometry();
  RasterGeometry g = lava_test::geo(5, 5, 562500.0, 5116500.0, 30.0);
  std::string e = errorOf([&] { lava::placeMap(incoming(Grid<double>(g, 1.0)), d, TerrainCrsOptions{}); });
  EXPECT_NE(e.find("the map names no CRS"), std::string::npos) << e;
  EXPECT_NE(e.find("~terrain/assume_dem_crs"), std::string::npos) << e;
  TerrainCrsOptions o;
  o.assume_dem_crs = true;
  const PlacedMap p = lava::placeMap(incoming(Grid<double>(g, 1.0)), d, o);
  EXPECT_EQ(p.grid.geo.crs, d.crs);
  EXPECT_EQ(p.role, MapRole::Auto);

  // A DEM without a CRS cannot place a map that names one.
  RasterGeometry bare = d;
  bare.crs.clear();
  g.crs = "EPSG:32610";
  e = errorOf([&] { lava::placeMap(incoming(Grid<double>(g, 1.0)), bare, o); });
  EXPECT_NE(e.find("the DEM names no CRS"), std::string::npos) << e;
}

TEST(MapGeoref, AnInvalidCrsStringIsRefusedByItsText) {
  RasterGeometry g = lava_test::geo(5, 5, 562500.0, 5116500.0, 30.0);
  for (const std::string bad : {"EPSG:0", "UTM 10N please", "GEOGCS[\"broken\""}) {
    g.crs = bad;
    const std::string e = errorOf([&] { lava::placeMap(incoming(Grid<double>(g, 1.0)), dem().geometry(), {}); });
    EXPECT_NE(e.find("invalid CRS '" + bad + "'"), std::string::npos) << bad << ": " << e;
  }
}

TEST(MapGeoref, AnotherVerticalDatumNeedsAnOffset) {
  RasterGeometry g = lava_test::geo(5, 5, 562500.0, 5116500.0, 30.0);
  g.crs = "EPSG:26710";
  TerrainCrsOptions o;
  o.vertical_datum = "NGVD29";
  std::string e = errorOf([&] { lava::placeMap(incoming(Grid<double>(g, 100.0), false, "NAVD88"), dem().geometry(), o); });
  EXPECT_NE(e.find("vertical datum 'NAVD88' differs from the DEM's 'NGVD29'"), std::string::npos) << e;
  EXPECT_NE(e.find("~terrain/vertical_offset"), std::string::npos) << e;
  o.vertical_offset = -1.1;
  const PlacedMap p = lava::placeMap(incoming(Grid<double>(g, 100.0), false, "NAVD88"), dem().geometry(), o);
  EXPECT_DOUBLE_EQ(p.grid.data[0], 98.9);
  EXPECT_NE(p.note.find("-1.1 m added"), std::string::npos) << p.note;
  // The same datum however it is written, or no datum on either side: nothing is added.
  EXPECT_DOUBLE_EQ(lava::placeMap(incoming(Grid<double>(g, 100.0), false, "ngvd 29"), dem().geometry(), o).grid.data[0], 100.0);
  EXPECT_DOUBLE_EQ(lava::placeMap(incoming(Grid<double>(g, 100.0)), dem().geometry(), o).grid.data[0], 100.0);
  o.vertical_datum.clear();
  EXPECT_DOUBLE_EQ(lava::placeMap(incoming(Grid<double>(g, 100.0), false, "NAVD88"), dem().geometry(), o).grid.data[0], 100.0);
}

}  // namespace
