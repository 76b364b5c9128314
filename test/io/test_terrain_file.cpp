// io/map_georef's readIncomingRaster and placeMap for terrain files (the node's ~load_terrain): a GeoTIFF in
// another CRS lands on its twin's cells, a file loaded as a patch never replaces the DEM, elevations in feet become
// metres, and a missing, unreadable, empty, CRS-less or misplaced file is refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include <gdal_priv.h>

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

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

const lava::Terrain& dem() {
  static const lava::Terrain t(lava::readRaster(kAsc));
  return t;
}

/// `cols` x `rows` DEM cells from DEM cell (c0, r0), the DEM + `raise` [m] there, in the DEM's CRS (NAD27 / UTM 10N).
Grid<float> demWindow(int c0, int r0, int cols, int rows, double raise) {
  const RasterGeometry& d = dem().geometry();
  RasterGeometry g = d;
  g.cols = cols;
  g.rows = rows;
  g.x_min = d.x_min + c0 * d.dx;
  g.y_max = d.y_max - r0 * d.dy;
  g.crs = "EPSG:26710";
  Grid<float> p(g);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) p.at(c, r) = static_cast<float>(dem().elevation().at(c0 + c, r0 + r) + raise);
  return p;
}

PlacedMap load(const std::string& path, bool replace, const RasterGeometry& onto = dem().geometry()) {
  return lava::placeMap(lava::readIncomingRaster(path, replace), onto, TerrainCrsOptions{});
}

/// DEM cells raised by more than 50 m once `p` is applied, and the bounding box of their columns and rows.
struct Raised {
  std::size_t cells = 0;
  int c0 = 1 << 30, c1 = -1, r0 = 1 << 30, r1 = -1;
};
Raised raised(const PlacedMap& p) {
  const lava::TerrainUpdate u = lava::terrainAfter(dem(), p.grid, p.role);
  Raised out;
  const Grid<double>& a = u.terrain->elevation();
  EXPECT_TRUE(a.geo.sameGrid(dem().geometry()));
  for (int r = 0; r < a.geo.rows; ++r)
    for (int c = 0; c < a.geo.cols; ++c)
      if (a.at(c, r) - dem().elevation().at(c, r) > 50.0) {
        ++out.cells;
        out.c0 = std::min(out.c0, c), out.c1 = std::max(out.c1, c);
        out.r0 = std::min(out.r0, r), out.r1 = std::max(out.r1, r);
      }
  return out;
}

}  // namespace

TEST(TerrainFile, AWgs84UtmGeoTiffPatchesTheCellsOfItsNad27Twin) {
  ScratchDir dir;
  const RasterGeometry& d = dem().geometry();
  const int c0 = d.colOf(kBumpX) - 10, r0 = d.rowOf(kBumpY) - 10;
  const std::string nad27 = dir / "survey_nad27.tif", wgs84 = dir / "survey_wgs84.tif";
  lava::writeGeoTiff(nad27, demWindow(c0, r0, 20, 20, 100.0));
  lava_test::gdalwarp(nad27, wgs84, {"-overwrite", "-t_srs", "EPSG:32610", "-r", "bilinear", "-of", "GTiff"});

  const PlacedMap twin = load(nad27, false);
  EXPECT_EQ(twin.role, MapRole::Patch);
  const Raised a = raised(twin);
  EXPECT_EQ(a.cells, 400u);
  EXPECT_EQ(a.c0, c0);
  EXPECT_EQ(a.r0, r0);

  const PlacedMap w = load(wgs84, false);
  EXPECT_EQ(w.role, MapRole::Patch);
  EXPECT_TRUE(has(w.note, "warped from WGS 84 / UTM zone 10N")) << w.note;
  const Raised b = raised(w);
  EXPECT_LE(std::abs(b.c0 - c0), 1);
  EXPECT_LE(std::abs(b.r0 - r0), 1);
  EXPECT_LE(std::abs(b.c1 - a.c1), 1);
  EXPECT_NEAR(static_cast<double>(b.cells), 400.0, 100.0);
}

TEST(TerrainFile, APatchNeverReplacesTheDemAndAReplacementDoes) {
  ScratchDir dir;
  // A small DEM inside a raster that covers it: loaded as a patch it keeps the DEM's grid, as a replacement it
  // becomes the terrain.
  RasterGeometry small = lava_test::geo(10, 10, kBumpX - 150.0, kBumpY + 150.0, 30.0);
  small.crs = dem().geometry().crs;
  const lava::Terrain small_dem(Grid<double>(small, 0.0));
  const std::string wide = dir / "wide.tif";
  const RasterGeometry& d = dem().geometry();
  lava::writeGeoTiff(wide, demWindow(d.colOf(kBumpX) - 20, d.rowOf(kBumpY) - 20, 40, 40, 0.0));

  const PlacedMap p = load(wide, false, small);
  EXPECT_EQ(p.role, MapRole::Patch);
  const lava::TerrainUpdate up = lava::terrainAfter(small_dem, p.grid, p.role);
  EXPECT_TRUE(up.terrain->geometry().sameGrid(small));
  EXPECT_NEAR(up.terrain->height(kBumpX, kBumpY), dem().height(kBumpX, kBumpY), 5.0);  // was 0 m

  const PlacedMap r = load(wide, true, small);
  EXPECT_EQ(r.role, MapRole::Replacement);
  EXPECT_EQ(lava::terrainAfter(small_dem, r.grid, r.role).terrain->geometry().cols, 40);

  // In another CRS the same holds: a patch is warped onto the DEM's cells, not onto a grid of its own.
  const std::string wide_wgs84 = dir / "wide_wgs84.tif";
  lava_test::gdalwarp(wide, wide_wgs84, {"-overwrite", "-t_srs", "EPSG:32610", "-r", "bilinear", "-of", "GTiff"});
  const PlacedMap pw = load(wide_wgs84, false, small);
  EXPECT_EQ(pw.role, MapRole::Patch);
  EXPECT_TRUE(pw.grid.geo.sameGrid(small));
  EXPECT_EQ(load(wide_wgs84, true, small).role, MapRole::Replacement);

  lava::IncomingMap both = lava::readIncomingRaster(wide, true);
  both.patch = true;
  EXPECT_TRUE(has(errorOf([&] { lava::placeMap(both, small, TerrainCrsOptions{}); }), "both as a replacement and"));
}

TEST(TerrainFile, ElevationsInFeetBecomeMetres) {
  ScratchDir dir;
  const std::string path = dir / "feet.tif";
  Grid<float> g = demWindow(100, 100, 4, 4, 0.0);
  for (float& z : g.data) z = 1000.0f;
  lava::writeGeoTiff(path, g);
  const auto setUnit = [&](const char* unit) {
    GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_Update));
    ASSERT_NE(ds, nullptr);
    ds->GetRasterBand(1)->SetUnitType(unit);
    GDALClose(ds);
  };
  setUnit("ft");
  const lava::IncomingMap m = lava::readIncomingRaster(path, false);
  EXPECT_NEAR(m.grid.data[0], 304.8, 1e-9);
  EXPECT_TRUE(m.patch);
  EXPECT_FALSE(m.replace);
  setUnit("furlong");
  const std::string e = errorOf([&] { lava::readIncomingRaster(path, false); });
  EXPECT_TRUE(has(e, "elevation unit 'furlong' is neither metres nor feet")) << e;
}

TEST(TerrainFile, BadFilesAreRefusedByName) {
  ScratchDir dir;
  std::string e = errorOf([&] { lava::readIncomingRaster("", false); });
  EXPECT_TRUE(has(e, "no terrain file named")) << e;
  e = errorOf([&] { lava::readIncomingRaster(dir / "nowhere.tif", false); });
  EXPECT_TRUE(has(e, "no terrain file '" + (dir / "nowhere.tif") + "': it does not exist")) << e;
  e = errorOf([&] { lava::readIncomingRaster(dir.path().string(), false); });
  EXPECT_TRUE(has(e, "is not a regular file")) << e;
  const std::string junk = dir.write("junk.tif", "this is no raster\n");
  e = errorOf([&] { lava::readIncomingRaster(junk, false); });
  EXPECT_TRUE(has(e, "cannot read raster '" + junk + "'")) << e;
  EXPECT_TRUE(has(e, "not recognized as a supported file format")) << e;  // GDAL's own reason

  Grid<float> holes = demWindow(100, 100, 4, 4, 0.0);
  for (float& z : holes.data) z = NAN;
  const std::string empty = dir / "empty.tif";
  lava::writeGeoTiff(empty, holes);
  e = errorOf([&] { lava::readIncomingRaster(empty, false); });
  EXPECT_TRUE(has(e, "holds no finite elevation")) << e;

  // No CRS in the file: refused by placeMap (unless ~terrain/assume_dem_crs).
  Grid<float> bare = demWindow(100, 100, 4, 4, 0.0);
  bare.geo.crs.clear();
  const std::string no_crs = dir / "no_crs.tif";
  lava::writeGeoTiff(no_crs, bare);
  e = errorOf([&] { load(no_crs, false); });
  EXPECT_TRUE(has(e, "the map names no CRS")) << e;

  // A raster that misses the DEM: refused as a patch (by terrainAfter in the DEM's CRS, by placeMap in another).
  Grid<float> east = demWindow(0, 0, 4, 4, 0.0);
  east.geo.x_min += 50000.0;
  const std::string far = dir / "far.tif";
  lava::writeGeoTiff(far, east);
  const PlacedMap p = load(far, false);
  e = errorOf([&] { lava::terrainAfter(dem(), p.grid, p.role); });
  EXPECT_TRUE(has(e, "does not overlap the terrain")) << e;
  const std::string far_wgs84 = dir / "far_wgs84.tif";
  lava_test::gdalwarp(far, far_wgs84, {"-overwrite", "-t_srs", "EPSG:32610", "-of", "GTiff"});
  e = errorOf([&] { load(far_wgs84, false); });
  EXPECT_TRUE(has(e, "off the terrain")) << e;
}
