// lava_sim on a DEM in degrees with a vent given by latitude/longitude: the DEM becomes metres, the vent erupts
// where its UTM twin does, and the forecast runs at its usual speed; and the refusals that keep degrees from
// being read as metres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <string>

#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "gdal_warp_tool.hpp"
#include "test_support.hpp"

using lava_test::CommandResult;
using lava_test::quote;
using lava_test::runLavaSim;
using lava_test::ScratchDir;

namespace {

const std::string& kAsc = lava_test::kBundledAsc;

/// The crater vent: NAD27 / UTM 10N, and in WGS 84 (gdaltransform -s_srs EPSG:26710 -t_srs EPSG:4326).
const char* const kVentXY = "{id: crater, x: 562650.0, y: 5116370.0, rate: 50.0}";
const char* const kVentLatLon = "{id: crater, lat: 46.19978273, lon: -122.18918439, rate: 50.0}";

std::string scene(const std::string& terrain, const std::string& vent, const std::string& duration = "600") {
  return "terrain: {file: " + terrain + "}\nvents:\n  - " + vent + "\nduration: " + duration +
         "\nsolver: {backend: cpu}\n";
}

/// The largest "ETA hh:mm:ss" of lava_sim's progress lines [s]; -1 when there is none.
double largestEta(const std::string& err) {
  const std::regex eta("ETA (\\d+):(\\d\\d):(\\d\\d)");
  double worst = -1.0;
  for (auto it = std::sregex_iterator(err.begin(), err.end(), eta); it != std::sregex_iterator(); ++it)
    worst = std::max(worst, 3600.0 * std::stod((*it)[1]) + 60.0 * std::stod((*it)[2]) + std::stod((*it)[3]));
  return worst;
}

/// The cell size of lava_sim's "terrain ...: W x H cells of D m" line [m]; NaN when missing.
double reportedCell(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex("cells of ([0-9.e+-]+) m, "))) return NAN;
  return std::stod(m[1]);
}

/// Thickness-weighted centre of the lava in thickness.tif, in NAD27 / UTM 10N [m].
lava::Vec2 lavaCentre(const std::string& out_dir) {
  const lava::Grid<double> h = lava::readRaster(out_dir + "/thickness.tif");
  double sx = 0, sy = 0, s = 0;
  for (int r = 0; r < h.geo.rows; ++r)
    for (int c = 0; c < h.geo.cols; ++c) {
      const double v = h.at(c, r);
      if (!(v > 0)) continue;
      sx += v * h.geo.cellCentreX(c);
      sy += v * h.geo.cellCentreY(r);
      s += v;
    }
  EXPECT_GT(s, 0.0) << out_dir;
  const lava::Vec2 p{sx / s, sy / s};
  return lava::CrsTransform(lava::Crs::parse(h.geo.crs), lava::Crs::parse("EPSG:26710")).apply(p);
}

TEST(LavaSimCrs, ADemInDegreesWithALatLonVentForecastsLikeItsUtmTwin) {
  ScratchDir dir;
  const std::string degrees = dir / "dem_4326.tif";
  lava_test::gdalwarp(kAsc, degrees, {"-t_srs", "EPSG:4326", "-r", "bilinear", "-of", "GTiff"});

  const CommandResult utm = runLavaSim("--scene " + quote(dir.write("utm.yaml", scene(kAsc, kVentXY))) + " --out " +
                                           quote(dir / "utm"), dir);
  ASSERT_EQ(utm.status, 0) << utm.out << utm.err;
  const CommandResult geo = runLavaSim("--scene " + quote(dir.write("geo.yaml", scene(degrees, kVentLatLon))) +
                                           " --out " + quote(dir / "geo"), dir);
  ASSERT_EQ(geo.status, 0) << geo.out << geo.err;

  // The DEM in degrees became metres, with a line saying so; the vent's placement is reported.
  EXPECT_NE(geo.out.find("is in degrees (WGS 84): warped to WGS 84 / UTM zone 10N (EPSG:32610)"), std::string::npos)
      << geo.out;
  EXPECT_NE(geo.out.find("vent 'crater' at latitude 46.199783, longitude -122.189184 lies at"), std::string::npos)
      << geo.out;
  EXPECT_NEAR(reportedCell(utm.out), 30.0, 1e-9) << utm.out;
  EXPECT_NEAR(reportedCell(geo.out), 30.0, 5.0) << geo.out;
  // A forecast of 10 min that runs in seconds (read as metres, the same DEM promised 27 000 hours).
  EXPECT_GE(largestEta(geo.err), 0.0) << geo.err;
  EXPECT_LT(largestEta(geo.err), 600.0) << geo.err;

  // The same pond on the crater floor: both erupted the same volume, centred on the same ground within a cell.
  const std::string ju = lava_test::readText(dir / "utm/summary.json"), jg = lava_test::readText(dir / "geo/summary.json");
  EXPECT_NEAR(lava_test::jsonNumber(jg, "erupted_volume_m3"), lava_test::jsonNumber(ju, "erupted_volume_m3"), 1e-6 * 30000);
  const lava::Vec2 cu = lavaCentre(dir / "utm"), cg = lavaCentre(dir / "geo");
  EXPECT_LT(std::hypot(cu.x - cg.x, cu.y - cg.y), 30.0) << cu.x << " " << cu.y << " / " << cg.x << " " << cg.y;
  EXPECT_LT(std::hypot(cu.x - 562650.0, cu.y - 5116370.0), 100.0);
}

TEST(LavaSimCrs, LatLonOnADemWithoutCrsAndOffTheMapAreRefusedByName) {
  ScratchDir dir;
  // The bundled grid without its .prj: no CRS, so nothing can place a latitude/longitude on it.
  const std::string bare = dir / "bare.asc";
  {
    std::ifstream in(kAsc, std::ios::binary);
    std::ofstream(bare, std::ios::binary) << in.rdbuf();
  }
  CommandResult r = runLavaSim("--scene " + quote(dir.write("a.yaml", scene(bare, kVentLatLon))) + " --out " +
                                   quote(dir / "a") + " --quiet", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("vent 'crater'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the DEM names no CRS"), std::string::npos) << r.err;

  // A vent in lat/lon 20 km west of the map: the usual clear error, with its latitude and longitude.
  r = runLavaSim("--scene " +
                     quote(dir.write("b.yaml", scene(kAsc, "{id: west, lat: 46.2, lon: -122.45, rate: 5.0}"))) +
                     " --out " + quote(dir / "b") + " --quiet", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("vent 'west' (latitude 46.2, longitude -122.45 [deg])"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is outside the map"), std::string::npos) << r.err;
}

}  // namespace
