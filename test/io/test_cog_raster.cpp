// Layers as Cloud-Optimized GeoTIFFs (io/cog_raster.hpp): GDAL's COG layout checks pass, the file is tiled with
// overviews, and says what it holds (description, unit, time reference, CRS) and its values are the grid's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>

#include <gdal_priv.h>

#include "lava_forecast/io/cog_raster.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "gis_test_support.hpp"
#include "test_support.hpp"

using namespace lava_test;

namespace {

/// 600 x 400 cells of a smooth field with a NaN corner: big enough for two overview levels of 256 px tiles.
lava::Grid<float> field() {
  lava::Grid<float> g(utmGrid(600, 400), 0.0f);
  for (int r = 0; r < g.geo.rows; ++r)
    for (int c = 0; c < g.geo.cols; ++c)
      g.at(c, r) = (c < 20 && r < 20) ? NAN : static_cast<float>(std::sin(c / 30.0) * std::cos(r / 40.0) + 2.0);
  return g;
}

const lava::BandInfo kArrival{"time the lava first reached the arrival threshold [s since 2026-12-17T14:05:00Z]", "s",
                              {{"TIME_REFERENCE", "seconds since 2026-12-17T14:05:00Z"}}};

std::unique_ptr<GDALDataset> open(const std::string& path) {
  GDALAllRegister();
  return std::unique_ptr<GDALDataset>(GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
}

}  // namespace

TEST(Cog, PassesGdalsCogLayoutChecks) {
  if (!lava::cogDriverAvailable()) GTEST_SKIP() << "this GDAL build has no COG driver";
  ScratchDir dir;
  const std::string path = dir / "arrival_time.tif";
  lava::writeCog(path, field(), kArrival, {{"FORECAST_START_UTC", "2026-12-17T14:05:00Z"}});
  // GDAL's validator (osgeo_utils), where Debian's python3-gdal is installed: IFDs before the data, tiles in order,
  // overviews smallest last.
  const std::string validator =
      "/usr/bin/python3 -c 'import osgeo_utils.samples.validate_cloud_optimized_geotiff' 2>/dev/null";
  if (std::system(validator.c_str()) == 0) {
    const std::string cmd = "/usr/bin/python3 -m osgeo_utils.samples.validate_cloud_optimized_geotiff -q '" + path + "'";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << "GDAL's COG validator refuses " << path;
  } else {
    std::cout << "[ INFO ] python3-gdal's COG validator is not installed: the layout is checked through GDAL only\n";
  }
  auto ds = open(path);
  ASSERT_TRUE(ds);
  EXPECT_STREQ(ds->GetMetadataItem("LAYOUT", "IMAGE_STRUCTURE"), "COG");
  EXPECT_STREQ(ds->GetMetadataItem("COMPRESSION", "IMAGE_STRUCTURE"), "DEFLATE");
  GDALRasterBand* b = ds->GetRasterBand(1);
  int bx = 0, by = 0;
  b->GetBlockSize(&bx, &by);
  EXPECT_EQ(bx, 256);
  EXPECT_EQ(by, 256);
  ASSERT_EQ(b->GetOverviewCount(), 2) << "600 x 400 cells: overviews of 300 x 200 and 150 x 100";
  EXPECT_EQ(b->GetOverview(0)->GetXSize(), 300);
  EXPECT_EQ(b->GetOverview(1)->GetXSize(), 150);
  // Averaged, the NaN corner left out: an overview cell of four finite cells is their mean.
  float full[4], over = 0;
  ASSERT_EQ(b->RasterIO(GF_Read, 100, 100, 2, 2, full, 2, 2, GDT_Float32, 0, 0, nullptr), CE_None);
  ASSERT_EQ(b->GetOverview(0)->RasterIO(GF_Read, 50, 50, 1, 1, &over, 1, 1, GDT_Float32, 0, 0, nullptr), CE_None);
  EXPECT_NEAR(over, (full[0] + full[1] + full[2] + full[3]) / 4, 1e-6);
}

TEST(Cog, SaysWhatItHoldsAndKeepsTheValues) {
  if (!lava::cogDriverAvailable()) GTEST_SKIP() << "this GDAL build has no COG driver";
  ScratchDir dir;
  const std::string path = dir / "arrival_time.tif";
  const lava::Grid<float> g = field();
  lava::writeCog(path, g, kArrival, {{"FORECAST_START_UTC", "2026-12-17T14:05:00Z"}, {"FORECAST_HORIZON_S", "1800"}});
  auto ds = open(path);
  ASSERT_TRUE(ds);
  EXPECT_STREQ(ds->GetMetadataItem("FORECAST_START_UTC"), "2026-12-17T14:05:00Z");
  EXPECT_STREQ(ds->GetMetadataItem("FORECAST_HORIZON_S"), "1800");
  GDALRasterBand* b = ds->GetRasterBand(1);
  EXPECT_EQ(std::string(b->GetDescription()), kArrival.description);
  EXPECT_STREQ(b->GetUnitType(), "s");
  EXPECT_STREQ(b->GetMetadataItem("TIME_REFERENCE"), "seconds since 2026-12-17T14:05:00Z");
  int has_nodata = 0;
  EXPECT_TRUE(std::isnan(b->GetNoDataValue(&has_nodata)));
  EXPECT_TRUE(has_nodata);
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  ASSERT_TRUE(srs);
  EXPECT_STREQ(srs->GetAuthorityCode(nullptr), "32610");

  const lava::Grid<double> back = lava::readRaster(path);  // the project's own reader
  ASSERT_TRUE(back.geo.sameGrid(g.geo));
  for (std::size_t i = 0; i < g.data.size(); ++i) {
    if (std::isnan(g.data[i])) EXPECT_TRUE(std::isnan(back.data[i])) << i;
    else ASSERT_EQ(static_cast<float>(back.data[i]), g.data[i]) << i;
  }
}

TEST(Cog, WithoutACrsItIsStillWrittenAndABadCrsIsRefused) {
  if (!lava::cogDriverAvailable()) GTEST_SKIP() << "this GDAL build has no COG driver";
  ScratchDir dir;
  lava::Grid<float> g = field();
  g.geo.crs.clear();
  lava::writeCog(dir / "a.tif", g, kArrival, {});
  auto ds = open(dir / "a.tif");
  ASSERT_TRUE(ds);
  EXPECT_EQ(ds->GetSpatialRef(), nullptr);
  g.geo.crs = "not a crs";
  EXPECT_THROW(lava::writeCog(dir / "b.tif", g, kArrival, {}), lava::InputError);
}
