// GDAL raster input and GeoTIFF output.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "test_support.hpp"

using lava::Grid;
using lava::InputError;
using lava::RasterGeometry;
using lava_test::ScratchDir;

namespace {

const std::string kData = std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/";
const float kNaN = std::numeric_limits<float>::quiet_NaN();

bool sameCrs(const std::string& a, const std::string& b) {
  OGRSpatialReference sa, sb;
  if (sa.SetFromUserInput(a.c_str()) != OGRERR_NONE || sb.SetFromUserInput(b.c_str()) != OGRERR_NONE) return false;
  return sa.IsSame(&sb);
}

Grid<float> sampleGrid() {
  RasterGeometry geo;
  geo.cols = 5;
  geo.rows = 4;
  geo.x_min = 561195.0;
  geo.y_max = 5119475.0;
  geo.dx = 10.0;
  geo.dy = 10.0;
  geo.crs = "EPSG:26910";
  Grid<float> g(geo);
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) g.at(c, r) = 1361.8f + 10.25f * static_cast<float>(c) + 0.001f * r;
  g.at(0, 0) = kNaN;
  g.at(3, 2) = kNaN;
  return g;
}

/// Expects an InputError whose message contains every one of `parts`.
template <class F>
void expectInputError(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

/// A GeoTIFF written with GDAL directly, for geotransforms that writeGeoTiff never produces.
void writeRawTiff(const std::string& path, const double gt[6], const std::vector<float>& data, int cols, int rows) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), cols, rows, 1, GDT_Float32, nullptr);
  ASSERT_NE(ds, nullptr);
  double t[6];
  std::copy(gt, gt + 6, t);
  ds->SetGeoTransform(t);
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, cols, rows, const_cast<float*>(data.data()), cols, rows,
                                           GDT_Float32, 0, 0, nullptr),
            CE_None);
  GDALClose(ds);
}

TEST(GeoTiff, RoundTripKeepsGeometryValuesCrsAndNoData) {
  ScratchDir dir;
  const Grid<float> g = sampleGrid();
  const std::string p = dir / "layer.tif";
  lava::writeGeoTiff(p, g);

  // The file itself: Float32, DEFLATE, NaN as the band's nodata value.
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(p.c_str(), GA_ReadOnly));
  ASSERT_NE(ds, nullptr);
  GDALRasterBand* band = ds->GetRasterBand(1);
  EXPECT_EQ(band->GetRasterDataType(), GDT_Float32);
  int has_nodata = 0;
  EXPECT_TRUE(std::isnan(band->GetNoDataValue(&has_nodata)));
  EXPECT_TRUE(has_nodata);
  const char* comp = ds->GetMetadataItem("COMPRESSION", "IMAGE_STRUCTURE");
  EXPECT_STREQ(comp ? comp : "", "DEFLATE");
  GDALClose(ds);

  const Grid<double> back = lava::readRaster(p);
  EXPECT_TRUE(back.geo.sameGrid(g.geo));
  EXPECT_TRUE(sameCrs(back.geo.crs, "EPSG:26910")) << back.geo.crs;
  EXPECT_NE(back.geo.crs.find("26910"), std::string::npos);
  ASSERT_EQ(back.data.size(), g.data.size());
  for (std::size_t i = 0; i < g.data.size(); ++i) {
    if (std::isnan(g.data[i]))
      EXPECT_TRUE(std::isnan(back.data[i])) << i;
    else
      EXPECT_EQ(back.data[i], static_cast<double>(g.data[i])) << i;
  }
}

TEST(GeoTiff, WktCrsAndNoCrs) {
  ScratchDir dir;
  Grid<float> g = sampleGrid();
  const std::string wkt = lava::readRaster(kData + "mount_st_helens_30m_crop_nodata_free.tif").geo.crs;
  ASSERT_FALSE(wkt.empty());
  g.geo.crs = wkt;
  lava::writeGeoTiff(dir / "wkt.tif", g);
  EXPECT_TRUE(sameCrs(lava::readRaster(dir / "wkt.tif").geo.crs, "EPSG:26710"));

  g.geo.crs.clear();
  lava::writeGeoTiff(dir / "none.tif", g);
  EXPECT_EQ(lava::readRaster(dir / "none.tif").geo.crs, "");
}

TEST(GeoTiff, WriteErrorsNameThePath) {
  ScratchDir dir;
  Grid<float> g = sampleGrid();
  const std::string missing = dir / "no/such/folder/x.tif";
  expectInputError([&] { lava::writeGeoTiff(missing, g); }, {missing});

  g.geo.crs = "not a coordinate system";
  const std::string bad_crs = dir / "bad_crs.tif";
  expectInputError([&] { lava::writeGeoTiff(bad_crs, g); }, {bad_crs, "invalid CRS"});
  EXPECT_FALSE(lava_test::fs::exists(bad_crs));

  Grid<float> empty;
  expectInputError([&] { lava::writeGeoTiff(dir / "empty.tif", empty); }, {"empty"});
}

TEST(Raster, MissingOrUnreadableFileNamesThePath) {
  ScratchDir dir;
  const std::string missing = dir / "missing.tif";
  expectInputError([&] { lava::readRaster(missing); }, {missing});
  const std::string junk = dir.write("junk.tif", "this is not a raster\n");
  expectInputError([&] { lava::readRaster(junk); }, {junk});
}

TEST(Raster, SouthUpRasterIsFlippedNorthUp) {
  ScratchDir dir;
  // Row 0 of the file is the southern row: y from 1000 upwards.
  const double gt[6] = {500.0, 2.0, 0.0, 1000.0, 0.0, 3.0};
  const std::vector<float> data = {1, 2, 3, 4, 5, 6};  // 2 cols x 3 rows
  writeRawTiff(dir / "south_up.tif", gt, data, 2, 3);
  const Grid<double> g = lava::readRaster(dir / "south_up.tif");
  EXPECT_EQ(g.geo.x_min, 500.0);
  EXPECT_EQ(g.geo.dx, 2.0);
  EXPECT_EQ(g.geo.dy, 3.0);
  EXPECT_EQ(g.geo.y_max, 1009.0);
  EXPECT_EQ(g.at(0, 0), 5.0);  // the northern row now comes first
  EXPECT_EQ(g.at(1, 0), 6.0);
  EXPECT_EQ(g.at(0, 2), 1.0);
  EXPECT_EQ(g.at(1, 1), 4.0);
}

TEST(Raster, RotatedRasterIsRefused) {
  ScratchDir dir;
  const double gt[6] = {500.0, 2.0, 0.1, 1000.0, 0.0, -2.0};
  writeRawTiff(dir / "rotated.tif", gt, {1, 2, 3, 4}, 2, 2);
  expectInputError([&] { lava::readRaster(dir / "rotated.tif"); }, {"rotated", dir / "rotated.tif"});
}

TEST(Raster, AsciiGridThroughGdalMatchesReadAsciiGrid) {
  ScratchDir dir;
  const std::string p = dir.write("small.asc",
                                  "ncols 4\nnrows 3\nxllcenter 1005\nyllcenter 2005\ncellsize 10\n"
                                  "NODATA_value -9999\n1.5 2 3 4\n5 -9999 7 8\n9 10 11 12.25\n");
  const Grid<double> a = lava::readAsciiGrid(p);
  const Grid<double> b = lava::readRaster(p);
  EXPECT_TRUE(a.geo.sameGrid(b.geo));
  EXPECT_EQ(a.geo.x_min, 1000.0);
  ASSERT_EQ(a.data.size(), b.data.size());
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    if (std::isnan(a.data[i]))
      EXPECT_TRUE(std::isnan(b.data[i])) << i;
    else
      EXPECT_EQ(a.data[i], b.data[i]) << i;
  }
  EXPECT_TRUE(std::isnan(b.at(1, 1)));
}

TEST(Raster, BundledCropAsciiAndGeoTiffAgree) {
  const Grid<double> asc = lava::readAsciiGrid(kData + "mount_st_helens_30m_crop_nodata_free.asc");
  const Grid<double> gdal_asc = lava::readRaster(kData + "mount_st_helens_30m_crop_nodata_free.asc");
  const Grid<double> tif = lava::readRaster(kData + "mount_st_helens_30m_crop_nodata_free.tif");
  EXPECT_TRUE(asc.geo.sameGrid(gdal_asc.geo));
  EXPECT_TRUE(asc.geo.sameGrid(tif.geo));
  EXPECT_EQ(asc.data, gdal_asc.data);
  EXPECT_EQ(asc.data, tif.data);
  EXPECT_TRUE(sameCrs(gdal_asc.geo.crs, tif.geo.crs));
}

TEST(Raster, BundledCropGeometryCrsAndRange) {
  const Grid<double> g = lava::readRaster(kData + "mount_st_helens_30m_crop_nodata_free.tif");
  EXPECT_EQ(g.geo.cols, 317);
  EXPECT_EQ(g.geo.rows, 459);
  EXPECT_EQ(g.geo.dx, 30.0);
  EXPECT_EQ(g.geo.dy, 30.0);
  EXPECT_EQ(g.geo.x_min, 557955.0);
  EXPECT_EQ(g.geo.y_max, 5121855.0);
  EXPECT_FALSE(g.geo.crs.empty());
  EXPECT_TRUE(sameCrs(g.geo.crs, "EPSG:26710")) << g.geo.crs;
  double lo = 1e9, hi = -1e9;
  for (double v : g.data) {
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_EQ(lo, 694.0);
  EXPECT_EQ(hi, 2543.0);
}

TEST(Raster, BundledFullDemNoDataBecomesNaN) {
  const Grid<double> g = lava::readRaster(kData + "mount_st_helens_30m.tif");
  EXPECT_EQ(g.geo.cols, 327);
  EXPECT_EQ(g.geo.rows, 468);
  EXPECT_EQ(g.geo.x_min, 557805.0);
  EXPECT_EQ(g.geo.y_max, 5122005.0);
  std::size_t nan = 0;
  double lo = 1e9, hi = -1e9;
  for (double v : g.data) {
    if (std::isnan(v)) {
      ++nan;
      continue;
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  // The README gives 2.7 % of cells as nodata (-32767); none of it may leak through as an elevation.
  EXPECT_GT(nan, g.data.size() / 50);
  EXPECT_LT(nan, g.data.size() / 25);
  EXPECT_EQ(lo, 682.0);
  EXPECT_EQ(hi, 2543.0);
}

TEST(Raster, LoadTerrainKeepsTheGrid) {
  const lava::Terrain t = lava::loadTerrain(kData + "mount_st_helens_30m_crop_nodata_free.tif");
  EXPECT_EQ(t.geometry().cols, 317);
  EXPECT_EQ(t.geometry().rows, 459);
  EXPECT_EQ(t.validCells(), 317u * 459u);
  EXPECT_EQ(t.minElevation(), 694.0);
  EXPECT_EQ(t.maxElevation(), 2543.0);
}

}  // namespace

TEST(Raster, UsgsDemReadsLikeItsGeoTiffConversion) {
  // The GeoTIFF was made from this .dem by gdal_translate (data/README.md): same posts, same nodata.
  const Grid<double> dem = lava::readRaster(kData + "SainteHelens.dem");
  const Grid<double> tif = lava::readRaster(kData + "mount_st_helens_30m.tif");
  EXPECT_TRUE(dem.geo.sameGrid(tif.geo)) << dem.geo.cols << "x" << dem.geo.rows << " at " << dem.geo.x_min << ", "
                                         << dem.geo.y_max;
  ASSERT_EQ(dem.data.size(), tif.data.size());
  for (std::size_t i = 0; i < dem.data.size(); ++i) {
    if (std::isnan(tif.data[i])) ASSERT_TRUE(std::isnan(dem.data[i])) << "cell " << i;
    else ASSERT_EQ(dem.data[i], tif.data[i]) << "cell " << i;
  }
  EXPECT_FALSE(dem.geo.crs.empty());
}
