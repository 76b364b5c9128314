// The lava_sim command line: exit status and messages on bad input, and one small end-to-end forecast.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <string>

#include "lava_forecast/formats/ascii_grid.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "test_support.hpp"

using lava_test::CommandResult;
using lava_test::quote;
using lava_test::runLavaSim;
using lava_test::ScratchDir;
namespace fs = std::filesystem;

namespace {

/// A 40 x 40 plane of 10 m cells falling 10 % to the east, at UTM-like coordinates; with `nodata_cell` the
/// cell at column 5, row 5 (centre 500055, 5000345) holds no data.
std::string writePlane(const ScratchDir& dir, const std::string& name, bool nodata_cell = false) {
  lava::RasterGeometry geo;
  geo.cols = 40;
  geo.rows = 40;
  geo.x_min = 500000.0;
  geo.y_max = 5000400.0;
  geo.dx = geo.dy = 10.0;
  lava::Grid<double> g(geo);
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c) g.at(c, r) = 100.0 - 0.1 * (geo.cellCentreX(c) - geo.x_min);
  if (nodata_cell) g.at(5, 5) = NAN;
  const std::string p = dir / name;
  lava::writeAsciiGrid(p, g);
  return p;
}

const std::string kVent = "vents:\n  - {id: v1, x: 500100.0, y: 5000200.0, rate: 5.0, start: 0.0, end: 600.0}\n";

std::string scene(const std::string& terrain, const std::string& vents, const std::string& duration,
                  const std::string& extra = "") {
  return "terrain: {file: " + terrain + "}\n" + vents + "duration: " + duration + "\n" + extra;
}

class LavaSimCli : public ::testing::Test {
 protected:
  void SetUp() override {
    writePlane(dir_, "plane.asc");
    writePlane(dir_, "holes.asc", true);
  }
  CommandResult runScene(const std::string& yaml, const std::string& extra_args = "") {
    const std::string s = dir_.write("scene.yaml", yaml);
    return runLavaSim("--scene " + quote(s) + " --out " + quote(dir_ / "out") + " --quiet " + extra_args, dir_);
  }
  /// Exit status 2 and every one of `parts` in stderr, behind the "lava_sim: error: " prefix.
  void expectInputError(const CommandResult& r, std::initializer_list<std::string> parts) {
    EXPECT_EQ(r.status, 2) << "stderr: " << r.err;
    EXPECT_NE(r.err.find("lava_sim: error: "), std::string::npos) << r.err;
    for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
  }

  ScratchDir dir_;
};

TEST_F(LavaSimCli, UnknownKey) {
  expectInputError(runScene(scene("plane.asc", kVent, "600", "solver: {backend: cpu, foo: 1}\n")),
                   {"unknown key 'solver.foo'", "scene.yaml"});
  expectInputError(runScene(scene("plane.asc", kVent, "600", "colour: red\n")), {"unknown key 'colour'"});
}

TEST_F(LavaSimCli, MissingFiles) {
  expectInputError(runScene(scene("no_such_dem.tif", kVent, "600")), {"terrain file not found", "no_such_dem.tif"});
  const CommandResult r =
      runLavaSim("--scene " + quote(dir_ / "no_such_scene.yaml") + " --out " + quote(dir_ / "out"), dir_);
  expectInputError(r, {"no_such_scene.yaml"});
}

TEST_F(LavaSimCli, UnreadableTerrain) {
  dir_.write("junk.tif", "not a raster");
  expectInputError(runScene(scene("junk.tif", kVent, "600")), {"junk.tif"});
}

TEST_F(LavaSimCli, VentOutsideTheMap) {
  expectInputError(runScene(scene("plane.asc", "vents:\n  - {id: far, x: 400000.0, y: 5000200.0, rate: 5.0}\n", "600")),
                   {"far", "outside"});
  EXPECT_FALSE(fs::exists(dir_ / "out/summary.json"));
}

TEST_F(LavaSimCli, VentOnNoData) {
  expectInputError(runScene(scene("holes.asc", "vents:\n  - {id: hole, x: 500055.0, y: 5000345.0, rate: 5.0}\n", "600")),
                   {"hole", "nodata"});
}

TEST_F(LavaSimCli, NegativeRate) {
  expectInputError(runScene(scene("plane.asc", "vents:\n  - {x: 500100.0, y: 5000200.0, rate: -5.0}\n", "600")),
                   {"negative"});
}

TEST_F(LavaSimCli, NegativeDuration) { expectInputError(runScene(scene("plane.asc", kVent, "-600")), {"duration"}); }

TEST_F(LavaSimCli, BadUsage) {
  CommandResult r = runLavaSim("", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("usage: lava_sim"), std::string::npos) << r.err;

  r = runLavaSim("--scene x.yaml", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out is required"), std::string::npos) << r.err;

  r = runLavaSim("--scene x.yaml --out o --frobnicate", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown argument '--frobnicate'"), std::string::npos) << r.err;

  r = runLavaSim("--scene x.yaml --out o --backend gpu", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown backend 'gpu'"), std::string::npos) << r.err;

  r = runLavaSim("--scene", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("needs a value"), std::string::npos) << r.err;

  r = runLavaSim("--help", dir_);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("usage: lava_sim"), std::string::npos) << r.out;
}

#ifndef LAVA_HAVE_CUDA
TEST_F(LavaSimCli, CudaBackendWithoutCudaIsAnInputError) {
  CommandResult r = runScene(scene("plane.asc", kVent, "600"), "--backend cuda");
  expectInputError(r, {});
  std::transform(r.err.begin(), r.err.end(), r.err.begin(), [](unsigned char c) { return std::tolower(c); });
  EXPECT_NE(r.err.find("cuda"), std::string::npos) << r.err;
}
#endif

/// Depends on the CPU solver: 5 m3/s for 600 s down the plane, then the budget in summary.json against the
/// thickness layer.
TEST_F(LavaSimCli, EndToEndInclinedPlane) {
  const std::string s = dir_.write("scene.yaml", scene("plane.asc", kVent, "600", "solver: {backend: cpu}\n"));
  const std::string out = dir_ / "out/nested";
  const CommandResult r = runLavaSim("--scene " + quote(s) + " --out " + quote(out), dir_);
  ASSERT_EQ(r.status, 0) << "stdout: " << r.out << "\nstderr: " << r.err;
  EXPECT_NE(r.out.find(out), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("erupted"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("[lava_sim] [####################] sim 00:10:00 / 00:10:00  100%"), std::string::npos)
      << r.err;  // progress, one line per call (no terminal), the last one full

  for (const char* f : {"thickness.tif", "max_thickness.tif", "arrival_time.tif", "forecast.png", "summary.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  EXPECT_EQ(lava_test::readText(out + "/forecast.png").substr(1, 3), "PNG");

  const std::string json = lava_test::readText(out + "/summary.json");
  EXPECT_TRUE(lava_test::JsonChecker::valid(json)) << json;
  const double erupted = lava_test::jsonNumber(json, "erupted_volume_m3");
  const double resident = lava_test::jsonNumber(json, "resident_volume_m3");
  const double outflow = lava_test::jsonNumber(json, "outflow_volume_m3");
  EXPECT_NEAR(erupted, 3000.0, 3000.0 * 1e-6);
  EXPECT_NEAR(resident + outflow, erupted, erupted * 1e-6);
  EXPECT_GT(resident, 0.0);

  const lava::Grid<double> h = lava::readRaster(out + "/thickness.tif");
  const lava::Grid<double> hmax = lava::readRaster(out + "/max_thickness.tif");
  const lava::Grid<double> arrival = lava::readRaster(out + "/arrival_time.tif");
  const lava::Grid<double> dem = lava::readRaster(dir_ / "plane.asc");
  EXPECT_TRUE(h.geo.sameGrid(dem.geo));
  EXPECT_TRUE(hmax.geo.sameGrid(dem.geo));
  EXPECT_TRUE(arrival.geo.sameGrid(dem.geo));
  double sum = 0.0;
  for (std::size_t i = 0; i < h.data.size(); ++i) {
    if (std::isnan(h.data[i])) continue;
    EXPECT_GE(h.data[i], 0.0);
    sum += h.data[i];
    if (!std::isnan(arrival.data[i])) {
      EXPECT_GE(arrival.data[i], 0.0);
      EXPECT_LE(arrival.data[i], 600.0);
    }
  }
  EXPECT_NEAR(sum * h.geo.cellArea(), resident, resident * 1e-6);
}

TEST_F(LavaSimCli, EnsembleWritesItsLayersAndSeeds) {
  const std::string s = dir_.write(
      "scene.yaml",
      scene("plane.asc", "vents:\n  - {id: v1, x: 500100.0, y: 5000200.0, rate: 5.0, end: 300.0, rate_stddev: 1.0}\n",
            "300", "solver: {backend: cpu}\nensemble: {members: 3, seed: 9, viscosity_log10_stddev: 0.2}\n"));
  const std::string out = dir_ / "out";
  const CommandResult r = runLavaSim("--scene " + quote(s) + " --out " + quote(out), dir_);
  ASSERT_EQ(r.status, 0) << "stdout: " << r.out << "\nstderr: " << r.err;
  EXPECT_NE(r.out.find("ensemble: 3 members, seed 9"), std::string::npos) << r.out;
  const lava::Grid<double> dem = lava::readRaster(dir_ / "plane.asc");
  for (const char* f : {"inundation_probability", "arrival_time_p10", "arrival_time_p50", "arrival_time_p90",
                        "thickness_mean", "thickness_p90"}) {
    const lava::Grid<double> g = lava::readRaster(out + "/" + f + ".tif");
    EXPECT_TRUE(g.geo.sameGrid(dem.geo)) << f;
  }
  const lava::Grid<double> p = lava::readRaster(out + "/inundation_probability.tif");
  EXPECT_GT(*std::max_element(p.data.begin(), p.data.end()), 0.99);
  for (double v : p.data) EXPECT_TRUE(v == 0.0 || std::abs(v - 1.0 / 3) < 1e-6 || std::abs(v - 2.0 / 3) < 1e-6 ||
                                      v == 1.0) << v;
  EXPECT_EQ(lava_test::readText(out + "/inundation_probability.png").substr(1, 3), "PNG");
  const std::string json = lava_test::readText(out + "/summary.json");
  EXPECT_TRUE(lava_test::JsonChecker::valid(json)) << json;
  EXPECT_NE(json.find("\"member_seeds\": [\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"seed\": \"9\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"batched\": false"), std::string::npos) << "CPU members are never batched: " << json;
}

}  // namespace

namespace {

TEST_F(LavaSimCli, StartArchiveAndKeep) {
  const std::string s = dir_.write("scene.yaml", scene("plane.asc", kVent, "120", "solver: {backend: cpu}\n"));
  const std::string out = dir_ / "archive";
  auto run = [&](const std::string& start) {
    return runLavaSim("--scene " + quote(s) + " --out " + quote(out) + " --start " + start + " --archive --keep 2",
                      dir_);
  };
  for (const char* start : {"2026-12-17T14:05:00Z", "2026-12-17T14:15:00Z", "2026-12-17T14:25:00Z"}) {
    const CommandResult r = run(start);
    ASSERT_EQ(r.status, 0) << "stdout: " << r.out << "\nstderr: " << r.err;
  }
  EXPECT_FALSE(fs::exists(fs::path(out) / "2026-12-17T14-05-00Z")) << "--keep 2 kept three";
  EXPECT_TRUE(fs::exists(fs::path(out) / "2026-12-17T14-15-00Z/summary.json"));
  ASSERT_TRUE(fs::is_symlink(fs::path(out) / "latest"));
  EXPECT_EQ(fs::read_symlink(fs::path(out) / "latest"), "2026-12-17T14-25-00Z");
  const std::string json = lava_test::readText(out + "/latest/summary.json");
  EXPECT_NE(json.find("\"forecast_start_utc\": \"2026-12-17T14:25:00Z\""), std::string::npos) << json;
  EXPECT_EQ(lava_test::jsonNumber(json, "horizon_s"), 120.0);
  // The ASCII grid has no CRS: the KMZ is skipped, saying so, the rest is written.
  const CommandResult r = run("2026-12-17T14:35:00Z");
  EXPECT_NE(r.err.find("forecast.kmz skipped: the DEM has no CRS"), std::string::npos) << r.err;
  for (const char* f : {"thickness.tif", "forecast.png", "forecast.pgw", "forecast.gpkg", "summary.json"})
    EXPECT_TRUE(fs::exists(fs::path(out) / "latest" / f)) << f;
  EXPECT_FALSE(fs::exists(fs::path(out) / "latest/forecast.kmz"));
}

TEST_F(LavaSimCli, BadStartAndKeepAreUsageErrors) {
  CommandResult r = runLavaSim("--scene x.yaml --out o --start yesterday", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--start: 'yesterday' is not a UTC time"), std::string::npos) << r.err;
  r = runLavaSim("--scene x.yaml --out o --keep 3", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--keep needs --archive"), std::string::npos) << r.err;
  r = runLavaSim("--scene x.yaml --out o --archive --keep -1", dir_);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--keep needs a number"), std::string::npos) << r.err;
}

}  // namespace
