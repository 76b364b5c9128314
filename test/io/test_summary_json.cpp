// summary.json: keys, round-trip numbers, null for non-finite values, valid JSON.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "lava_forecast/formats/summary_json.hpp"
#include "test_support.hpp"

using lava_test::jsonNumber;
using lava_test::JsonChecker;

namespace {

lava::ForecastSummary sample() {
  lava::ForecastSummary s;
  s.budget.erupted = 3000.0;
  s.budget.resident = 2990.1;
  s.budget.outflow = 9.9;
  s.particles = 1234;
  s.steps = 5678;
  s.start_time = 0.0;
  s.sim_time = 600.0;
  s.wall_time = 1.5;
  s.inundated_area = 0.1 + 0.2;  // not representable in few digits
  s.max_thickness = 2.25;
  s.dt_min = 1.0 / 3.0;
  s.dt_max = 5.0;
  s.backend = "cpu (\"2 threads\")";
  s.numerics.spacing = 7.5;
  s.numerics.particle_volume = 12.0;
  s.numerics.support = 15.0;
  s.numerics.alpha = 2.5;
  s.numerics.velocity = lava::VelocityModel::Local;
  s.numerics.kernel = lava::KernelKind::Series;
  s.numerics.cfl = 0.3;
  s.numerics.diffusion_number = 0.2;
  return s;
}

TEST(SummaryJson, HasEveryKeyAndRoundTripsNumbers) {
  const lava::ForecastSummary s = sample();
  const std::string j = lava::summaryJson(s);
  EXPECT_TRUE(JsonChecker::valid(j)) << j;
  EXPECT_EQ(jsonNumber(j, "erupted_volume_m3"), 3000.0);
  EXPECT_EQ(jsonNumber(j, "resident_volume_m3"), 2990.1);
  EXPECT_EQ(jsonNumber(j, "outflow_volume_m3"), 9.9);
  EXPECT_EQ(jsonNumber(j, "volume_relative_error"), s.budget.relativeError());
  EXPECT_EQ(jsonNumber(j, "particles"), 1234.0);
  EXPECT_EQ(jsonNumber(j, "steps"), 5678.0);
  EXPECT_EQ(jsonNumber(j, "start_time_s"), 0.0);
  EXPECT_EQ(jsonNumber(j, "sim_time_s"), 600.0);
  EXPECT_EQ(jsonNumber(j, "wall_time_s"), 1.5);
  EXPECT_EQ(jsonNumber(j, "speedup"), 400.0);
  EXPECT_EQ(jsonNumber(j, "inundated_area_m2"), 0.1 + 0.2);
  EXPECT_EQ(jsonNumber(j, "max_thickness_m"), 2.25);
  EXPECT_EQ(jsonNumber(j, "dt_min_s"), 1.0 / 3.0);
  EXPECT_EQ(jsonNumber(j, "dt_max_s"), 5.0);
  EXPECT_NE(j.find("\"backend\": \"cpu (\\\"2 threads\\\")\""), std::string::npos) << j;

  const auto num_at = j.find("\"numerics\": {");
  ASSERT_NE(num_at, std::string::npos) << j;
  const std::string num = j.substr(num_at);
  EXPECT_EQ(jsonNumber(num, "particle_spacing_m"), 7.5);
  EXPECT_EQ(jsonNumber(num, "particle_volume_m3"), 12.0);
  EXPECT_EQ(jsonNumber(num, "support_radius_m"), 15.0);
  EXPECT_EQ(jsonNumber(num, "alpha"), 2.5);
  EXPECT_EQ(jsonNumber(num, "cfl"), 0.3);
  EXPECT_EQ(jsonNumber(num, "diffusion_number"), 0.2);
  EXPECT_NE(num.find("\"velocity\": \"local\""), std::string::npos) << j;
  EXPECT_NE(num.find("\"kernel\": \"series\""), std::string::npos) << j;
}

TEST(SummaryJson, NonFiniteNumbersAreNull) {
  lava::ForecastSummary s = sample();
  s.wall_time = 0.0;  // speedup inf
  s.dt_min = std::numeric_limits<double>::quiet_NaN();
  s.max_thickness = -std::numeric_limits<double>::infinity();
  const std::string j = lava::summaryJson(s);
  EXPECT_TRUE(JsonChecker::valid(j)) << j;
  EXPECT_NE(j.find("\"speedup\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"dt_min_s\": null"), std::string::npos) << j;
  EXPECT_NE(j.find("\"max_thickness_m\": null"), std::string::npos) << j;
  EXPECT_EQ(j.find("nan"), std::string::npos) << j;
  EXPECT_EQ(j.find("inf"), std::string::npos) << j;
}

TEST(SummaryJson, DefaultSummaryIsValidJson) {
  const std::string j = lava::summaryJson(lava::ForecastSummary());
  EXPECT_TRUE(JsonChecker::valid(j)) << j;
  EXPECT_NE(j.find("\"velocity\": \"green\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"kernel\": \"exact\""), std::string::npos) << j;
}

TEST(SummaryJson, CheckerRejectsBrokenJson) {  // the checker itself must be able to fail
  EXPECT_FALSE(JsonChecker::valid("{\"a\": 1,}"));
  EXPECT_FALSE(JsonChecker::valid("{\"a\": nan}"));
  EXPECT_FALSE(JsonChecker::valid("{a: 1}"));
  EXPECT_FALSE(JsonChecker::valid("{\"a\": 1} x"));
  EXPECT_TRUE(JsonChecker::valid("{\"a\": [1, -2.5e-3, \"x\\n\", null, {}]}"));
}

}  // namespace

TEST(SummaryJson, ProvenanceNamesTheDemTheVentsAndTheTimes) {
  lava::Provenance p;
  p.version = "0.1.0";
  p.start_unix = 1797516300.0;  // 2026-12-17T14:05:00Z
  p.horizon = 1800;
  p.dem_file = "/data/dem \"x\".tif";
  p.dem_file_sha256 = "ab";
  p.terrain_sha256 = "cd";
  p.dem_epsg = 32610;
  p.dem_crs_wkt = "PROJCRS[\"WGS 84 / UTM zone 10N\"]";
  p.grid.cols = 3;
  p.grid.rows = 2;
  p.grid.dx = p.grid.dy = 30;
  lava::Vent a, b;
  a.id = "a";
  a.position = {1, 2};
  a.rate = lava::RateSchedule::constant(50);
  a.temperature = 1400;
  b.id = "b";
  b.rate.points = {{0, 10}, {3600, 80}};
  p.vents = {a, b};
  p.footprint = {0.1, 900, 600, 300};
  const std::string j = lava::summaryJson(sample(), nullptr, nullptr, &p);
  EXPECT_TRUE(JsonChecker::valid(j)) << j;
  EXPECT_NE(j.find("\"forecast_start_utc\": \"2026-12-17T14:05:00Z\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"forecast_end_utc\": \"2026-12-17T14:35:00Z\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"arrival_time_reference\": \"seconds since 2026-12-17T14:05:00Z\""), std::string::npos) << j;
  EXPECT_EQ(jsonNumber(j, "crs_epsg"), 32610);
  EXPECT_NE(j.find("\"file\": \"/data/dem \\\"x\\\".tif\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"vents\": [\n"), std::string::npos) << j;
  EXPECT_NE(j.find("\"id\": \"b\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"rate_m3_s\": 80"), std::string::npos) << "a schedule's peak: " << j;
  EXPECT_EQ(jsonNumber(j, "temperature_k"), 1400);
  EXPECT_EQ(jsonNumber(j, "flow_field_area_m2"), 900);
  EXPECT_EQ(jsonNumber(j, "molten_at_end_area_m2"), 600);
  EXPECT_EQ(jsonNumber(j, "solidified_area_m2"), 300);
  p.vents.clear();
  p.dem_epsg = 0;
  const std::string none = lava::summaryJson(sample(), nullptr, nullptr, &p);
  EXPECT_TRUE(JsonChecker::valid(none)) << none;
  EXPECT_NE(none.find("\"vents\": []"), std::string::npos) << none;
  EXPECT_TRUE(std::isnan(jsonNumber(none, "crs_epsg")));
}

TEST(SummaryJson, TerrainChecksumDependsOnEveryElevationAndNotOnNanPayloads) {
  lava::RasterGeometry g;
  g.cols = 2;
  g.rows = 2;
  lava::Grid<double> z(g, 100.0);
  z.data[3] = std::numeric_limits<double>::quiet_NaN();
  const std::string h = lava::terrainSha256(z);
  EXPECT_EQ(h.size(), 64u);
  z.data[3] = -std::numeric_limits<double>::quiet_NaN();  // another NaN: the same no data
  EXPECT_EQ(lava::terrainSha256(z), h);
  z.data[0] = std::nextafter(100.0, 101.0);
  EXPECT_NE(lava::terrainSha256(z), h);
}
