// The one writer of forecast products (io/forecast_products.hpp): every product of a forecast on a DEM with a
// CRS, what is skipped (and said in the log) without one, the map placed by its world file, and summary.json's
// provenance.
#include <gtest/gtest.h>

#include <gdal_priv.h>

#include <algorithm>
#include <mutex>

#include "lava_forecast/core/log.hpp"
#include "lava_forecast/formats/summary_json.hpp"
#include "lava_forecast/io/cog_raster.hpp"
#include "lava_forecast/io/forecast_products.hpp"
#include "lava_forecast/io/gis_vectors.hpp"
#include "gis_test_support.hpp"
#include "test_support.hpp"

using namespace lava_test;

namespace {

constexpr double kStart = 1797516300.0;  // 2026-12-17T14:05:00Z

struct World {
  std::shared_ptr<lava::Terrain> terrain;
  lava::ForecastFields fields;
  lava::ForecastSummary summary;
  std::vector<lava::Vent> vents;
};

/// A forecast of a disc of lava 150 m around (562150, 5116100) on a tilted 30 x 20 grid of 10 m.
World world(const std::string& crs) {
  World w;
  lava::RasterGeometry g = utmGrid();
  g.crs = crs;
  lava::Grid<double> z(g);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) z.at(c, r) = 1000 + 0.1 * c;
  w.terrain = std::make_shared<lava::Terrain>(std::move(z));
  w.fields = fieldsWhere(
      g, [&](int c, int r) { return std::hypot(g.cellCentreX(c) - 562150, g.cellCentreY(r) - 5116100) < 80; },
      {562150, 5116100});
  w.summary.backend = "cpu";
  lava::Vent v;
  v.id = "v1";
  v.position = {562150, 5116100};
  v.rate = lava::RateSchedule::constant(20.0);
  w.vents = {v};
  return w;
}

lava::ForecastProducts products(const World& w) {
  lava::ForecastProducts p;
  p.terrain = w.terrain.get();
  p.fields = &w.fields;
  p.summary = &w.summary;
  p.vents = w.vents;
  p.start_unix = kStart;
  p.horizon = 1800;
  p.threshold = 0.1;
  p.max_map_pixels = 300;
  return p;
}

/// Collects the library's warnings while alive.
struct LogCapture {
  LogCapture() {
    lava::setLogSink([this](lava::LogLevel l, const std::string& m) {
      if (l != lava::LogLevel::Info) warnings += m + "\n";
    });
  }
  ~LogCapture() { lava::setLogSink({}); }
  std::string warnings;
};

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

}  // namespace

TEST(ForecastProducts, EveryProductOfADemWithACrs) {
  ScratchDir dir;
  const World w = world("EPSG:32610");
  LogCapture log;
  const lava::ProductReport r = lava::writeForecastProducts(dir.path().string(), products(w));
  for (const char* f : {"thickness.tif", "max_thickness.tif", "arrival_time.tif", "forecast.png", "forecast.pgw",
                        "forecast.png.aux.xml", "summary.json"}) {
    EXPECT_TRUE(has(r.written, f)) << f;
    EXPECT_TRUE(fs::exists(dir.path() / f)) << f;
  }
  if (lava::geoPackageAvailable()) EXPECT_TRUE(has(r.written, "forecast.gpkg"));
  if (!lava::kmlExtension().empty()) EXPECT_TRUE(has(r.written, "forecast.kmz"));
  EXPECT_TRUE(r.skipped.empty()) << r.skipped.front();
  EXPECT_EQ(log.warnings, "");
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_NE(e.path().filename().string()[0], '.') << "temporary file left: " << e.path();

  if (lava::cogDriverAvailable()) {  // the layers name their time and unit
    GDALAllRegister();
    std::unique_ptr<GDALDataset> ds(GDALDataset::Open((dir / "arrival_time.tif").c_str(), GDAL_OF_RASTER));
    ASSERT_TRUE(ds);
    EXPECT_STREQ(ds->GetMetadataItem("FORECAST_START_UTC"), "2026-12-17T14:05:00Z");
    EXPECT_STREQ(ds->GetMetadataItem("FORECAST_END_UTC"), "2026-12-17T14:35:00Z");
    EXPECT_STREQ(ds->GetRasterBand(1)->GetUnitType(), "s");
    EXPECT_STREQ(ds->GetRasterBand(1)->GetMetadataItem("TIME_REFERENCE"), "seconds since 2026-12-17T14:05:00Z");
    std::unique_ptr<GDALDataset> h(GDALDataset::Open((dir / "thickness.tif").c_str(), GDAL_OF_RASTER));
    EXPECT_STREQ(h->GetRasterBand(1)->GetUnitType(), "m");
    EXPECT_STREQ(h->GetMetadataItem("VALID_TIME_UTC"), "2026-12-17T14:35:00Z") << "a state at the end";
  }

  const std::string json = readText(dir / "summary.json");
  EXPECT_TRUE(JsonChecker::valid(json)) << json;
  EXPECT_EQ(jsonNumber(json, "crs_epsg"), 32610);
  EXPECT_EQ(jsonNumber(json, "forecast_start_unix_s"), kStart);
  EXPECT_NE(json.find("\"forecast_start_utc\": \"2026-12-17T14:05:00Z\""), std::string::npos);
  EXPECT_NE(json.find("\"arrival_time_reference\": \"seconds since 2026-12-17T14:05:00Z\""), std::string::npos);
  EXPECT_NE(json.find("\"terrain_sha256\": \"" + lava::terrainSha256(w.terrain->elevation()) + "\""), std::string::npos);
  EXPECT_NE(json.find("\"version\": \"" + lava::packageVersion() + "\""), std::string::npos);
  EXPECT_NE(lava::packageVersion(), "unknown");
  EXPECT_NE(json.find("\"id\": \"v1\""), std::string::npos);
  EXPECT_EQ(jsonNumber(json, "rate_m3_s"), 20.0);
}

TEST(ForecastProducts, TheWorldFilePlacesTheMapAndGdalReadsItsCrs) {
  ScratchDir dir;
  const World w = world("EPSG:32610");
  lava::writeForecastProducts(dir.path().string(), products(w));
  GDALAllRegister();
  std::unique_ptr<GDALDataset> png(GDALDataset::Open((dir / "forecast.png").c_str(), GDAL_OF_RASTER));
  ASSERT_TRUE(png);
  double gt[6];
  ASSERT_EQ(png->GetGeoTransform(gt), CE_None) << "GDAL found no world file";
  ASSERT_TRUE(png->GetSpatialRef()) << "GDAL found no CRS beside the PNG";
  EXPECT_STREQ(png->GetSpatialRef()->GetAuthorityCode(nullptr), "32610");
  EXPECT_EQ(gt[2], 0.0);
  EXPECT_EQ(gt[4], 0.0);
  EXPECT_NEAR(gt[1], -gt[5], 1e-12);
  // The vent is drawn as an orange-red disc: the pixel the world file puts the vent on must be it.
  const double px = (562150 - gt[0]) / gt[1], py = (5116100 - gt[3]) / gt[5];
  ASSERT_GT(px, 0);
  ASSERT_GT(py, 0);
  unsigned char rgb[3];
  for (int b = 0; b < 3; ++b)
    ASSERT_EQ(png->GetRasterBand(b + 1)->RasterIO(GF_Read, static_cast<int>(px), static_cast<int>(py), 1, 1, &rgb[b],
                                                  1, 1, GDT_Byte, 0, 0, nullptr),
              CE_None);
  EXPECT_EQ(rgb[0], 255) << "pixel " << px << ", " << py << " is not the vent's orange-red";
  EXPECT_NEAR(rgb[1], 64, 2);
  EXPECT_EQ(rgb[2], 0);
}

TEST(ForecastProducts, WithoutACrsWhatCanBeIsWrittenAndTheRestIsSaid) {
  ScratchDir dir;
  const World w = world("");
  LogCapture log;
  const lava::ProductReport r = lava::writeForecastProducts(dir.path().string(), products(w));
  for (const char* f : {"thickness.tif", "arrival_time.tif", "forecast.png", "forecast.pgw", "summary.json"})
    EXPECT_TRUE(has(r.written, f)) << f;
  if (lava::geoPackageAvailable()) EXPECT_TRUE(has(r.written, "forecast.gpkg")) << "a GeoPackage needs no CRS";
  EXPECT_FALSE(fs::exists(dir / "forecast.kmz"));
  EXPECT_FALSE(fs::exists(dir / "forecast.png.aux.xml"));
  std::string skipped;
  for (const std::string& s : r.skipped) skipped += s + "\n";
  if (!lava::kmlExtension().empty()) {
    EXPECT_NE(skipped.find("forecast.kmz: the DEM has no CRS"), std::string::npos) << skipped;
    EXPECT_NE(log.warnings.find("forecast.kmz skipped: the DEM has no CRS"), std::string::npos) << log.warnings;
  }
  EXPECT_NE(skipped.find("forecast.png.aux.xml"), std::string::npos) << skipped;
  EXPECT_NE(log.warnings.find("forecast.gpkg's layers have none"), std::string::npos) << log.warnings;
  const std::string json = readText(dir / "summary.json");
  EXPECT_TRUE(JsonChecker::valid(json)) << json;
  EXPECT_TRUE(std::isnan(jsonNumber(json, "crs_epsg"))) << "no CRS: null";
}

TEST(ForecastProducts, EnsemblesAddTheirLayersMapAndClasses) {
  ScratchDir dir;
  World w = world("EPSG:32610");
  lava::EnsembleResult e;
  e.draws.resize(2);
  e.seed = 7;
  const lava::RasterGeometry& g = w.terrain->geometry();
  lava::EnsembleFields& f = e.fields;
  f.inundation_probability = lava::Grid<float>(g, 0.0f);
  for (std::size_t i = 0; i < g.size(); ++i) f.inundation_probability.data[i] = w.fields.max_thickness.data[i] > 0 ? 0.5f : 0;
  f.arrival_p10 = f.arrival_p50 = f.arrival_p90 = w.fields.arrival_time;
  f.thickness_mean = f.thickness_p90 = w.fields.thickness;
  e.summaries.resize(2);
  lava::ForecastProducts p = products(w);
  p.ensemble = &e;
  const lava::ProductReport r = lava::writeForecastProducts(dir.path().string(), p);
  for (const char* file : {"inundation_probability.tif", "arrival_time_p50.tif", "inundation_probability.png",
                           "inundation_probability.pgw"})
    EXPECT_TRUE(has(r.written, file)) << file;
  if (!lava::geoPackageAvailable()) return;
  OgrDataset ds = openVector(dir / "forecast.gpkg");
  ASSERT_TRUE(ds);
  OGRLayer* l = ds->GetLayerByName("inundation_probability");
  ASSERT_TRUE(l);
  EXPECT_EQ(l->GetFeatureCount(), 2) << "P >= 10% and P >= 50%; nothing reaches 90%";
}
