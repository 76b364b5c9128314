// Where a TerrainMap lands (src/ros/terrain_frames): in the local map frame, the CRS's frame and a translated tf2
// frame on the same DEM cells; in a frame tf2 turns and lifts, resampled onto the DEM cells the turn says, lifted; a
// map in another CRS only in the CRS's frame; CRS coordinates sent as local ones refused with a hint.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "lava_forecast/core/types.hpp"
#include "terrain_frames.hpp"

namespace {

namespace rc = lava::rosconv;
using lava::RasterGeometry;

constexpr double kPi = 3.14159265358979323846;
const tf2::Transform kId = tf2::Transform::getIdentity();

/// 100 x 100 cells of 30 m in NAD27 / UTM 10N, its south-west corner at (557955, 5108085).
RasterGeometry dem() {
  RasterGeometry g;
  g.cols = g.rows = 100;
  g.dx = g.dy = 30.0;
  g.x_min = 557955.0;
  g.y_max = 5108085.0 + 3000.0;
  g.crs = "EPSG:26710";
  return g;
}

rc::NodeFrames frames() {
  rc::NodeFrames f;
  f.map = lava::MapFrame::atSouthWest(dem());
  return f;
}

/// cols x rows cells of 30 m from (x0, y0) in `frame`, elevation 1000 + 10 * (ROS index), in the DEM's CRS.
lava_forecast::TerrainMap map(const std::string& frame, double x0, double y0, int cols = 4, int rows = 3,
                              const std::string& crs = "EPSG:26710") {
  lava_forecast::TerrainMap m;
  m.header.frame_id = frame;
  m.info.resolution = 30.0f;
  m.info.width = cols;
  m.info.height = rows;
  m.info.origin.position.x = x0;
  m.info.origin.position.y = y0;
  m.info.origin.orientation.w = 1.0;
  for (int i = 0; i < cols * rows; ++i) m.elevation.push_back(1000.0f + 10.0f * i);
  m.crs = crs;
  return m;
}

std::string errorOf(const lava_forecast::TerrainMap& m, const tf2::Transform& to_map = tf2::Transform::getIdentity()) {
  try {
    rc::placeTerrainMsg(m, to_map, frames(), dem(), {});
  } catch (const lava::InputError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(TerrainFrames, LocalCrsAndTranslatedFramesLandOnTheSameCells) {
  // DEM cells 10 .. 13 east, 20 .. 22 north of the south-west corner.
  const double lx = 10 * 30.0, ly = 20 * 30.0, ux = 557955.0 + lx, uy = 5108085.0 + ly;
  const tf2::Transform site(tf2::Quaternion::getIdentity(), tf2::Vector3(lx - 100.0, ly + 50.0, 5.0));
  const lava::PlacedMap local = rc::placeTerrainMsg(map("map", lx, ly), kId, frames(), dem(), {});
  EXPECT_EQ(local.grid.geo.x_min, ux);
  EXPECT_EQ(local.grid.geo.yMin(), uy);
  EXPECT_EQ(local.grid.geo.cols, 4);
  EXPECT_DOUBLE_EQ(local.grid.at(0, 2), 1000.0);  // GDAL row 2: the southern row, ROS index 0
  for (const lava::PlacedMap& p : {rc::placeTerrainMsg(map("", lx, ly), kId, frames(), dem(), {}),
                                   rc::placeTerrainMsg(map("utm", ux, uy), kId, frames(), dem(), {}),
                                   rc::placeTerrainMsg(map("site", 100.0, -50.0), site, frames(), dem(), {})}) {
    EXPECT_DOUBLE_EQ(p.grid.geo.x_min, ux);
    EXPECT_DOUBLE_EQ(p.grid.geo.y_max, local.grid.geo.y_max);
    ASSERT_EQ(p.grid.data.size(), local.grid.data.size());
  }
  const lava::PlacedMap lifted = rc::placeTerrainMsg(map("site", 100.0, -50.0), site, frames(), dem(), {});
  for (std::size_t i = 0; i < lifted.grid.data.size(); ++i)
    EXPECT_DOUBLE_EQ(lifted.grid.data[i], local.grid.data[i] + 5.0);  // tf's z offset
  EXPECT_TRUE(has(lifted.note, "lifted 5 m")) << lifted.note;
}

TEST(TerrainFrames, ATurnedAndLiftedFrameResamplesOntoTheDemCells) {
  // The frame 'survey' is turned 90 degrees counter-clockwise and lifted 20 m; its map's cell (col 3, row 1 of ROS
  // order) has centre (105, 45) there, i.e. (-45, 105) turned, (1455, 1305) once moved: DEM cell (48, 43) from the
  // south-west corner.
  lava_forecast::TerrainMap m = map("survey", 0.0, 0.0, 6, 4);
  for (float& v : m.elevation) v = 1500.0f;
  m.elevation[1 * 6 + 3] = 1600.0f;
  tf2::Quaternion q;
  q.setRPY(0, 0, kPi / 2);
  const tf2::Transform to_map(q, tf2::Vector3(1500.0, 1200.0, 20.0));
  EXPECT_TRUE(rc::needsTf(m, frames(), dem()));
  const lava::PlacedMap p = rc::placeTerrainMsg(m, to_map, frames(), dem(), {});
  const RasterGeometry& g = p.grid.geo;
  EXPECT_EQ(g.cols, 4);  // 6 x 4 cells turned: 4 x 6, on the DEM's lattice
  EXPECT_EQ(g.rows, 6);
  EXPECT_DOUBLE_EQ(std::remainder(g.x_min - 557955.0, 30.0), 0.0);
  EXPECT_EQ(g.crs, "EPSG:26710");
  const double cx = 557955.0 + 48.5 * 30.0, cy = 5108085.0 + 43.5 * 30.0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const bool marked = std::abs(g.cellCentreX(c) - cx) < 1e-6 && std::abs(g.cellCentreY(r) - cy) < 1e-6;
      EXPECT_NEAR(p.grid.at(c, r), marked ? 1620.0 : 1520.0, 1e-6) << "cell " << c << ", " << r;
    }
  EXPECT_TRUE(has(p.note, "turned 90 degrees from 'survey'")) << p.note;
  EXPECT_TRUE(has(p.note, "lifted 20 m")) << p.note;
}

TEST(TerrainFrames, AnotherCrsComesInTheCrsFrameOnly) {
  // WGS 84 / UTM 10N over the DEM (the datum shift is some 200 m: the map still overlaps it).
  const lava_forecast::TerrainMap wgs = map("map", 557955.0 + 1500.0, 5108085.0 + 1500.0, 4, 3, "EPSG:32610");
  EXPECT_FALSE(rc::needsTf(wgs, frames(), dem()));
  EXPECT_TRUE(has(errorOf(wgs), "must come in 'utm' (~crs_frame) or with an empty frame_id, not in 'map'"))
      << errorOf(wgs);
  lava_forecast::TerrainMap site = wgs;
  site.header.frame_id = "site";
  EXPECT_FALSE(rc::needsTf(site, frames(), dem()));  // no transform moves it: refused at once
  EXPECT_TRUE(has(errorOf(site), "not in 'site'")) << errorOf(site);
  for (const char* frame : {"utm", ""}) {
    lava_forecast::TerrainMap ok = wgs;
    ok.header.frame_id = frame;
    EXPECT_EQ(errorOf(ok), "") << frame;
  }
}

TEST(TerrainFrames, CrsCoordinatesSentAsLocalOnesAreTold) {
  const std::string e = errorOf(map("map", 557955.0 + 600.0, 5108085.0 + 600.0));
  EXPECT_TRUE(has(e, "does not overlap the terrain")) << e;
  EXPECT_TRUE(has(e, "look like the DEM's CRS: send such a map in 'utm'")) << e;
  EXPECT_FALSE(has(errorOf(map("map", -5000.0, 600.0)), "look like")) << "off the DEM in either frame";
  EXPECT_FALSE(rc::needsTf(map("map", 0, 0), frames(), dem()));
  EXPECT_FALSE(rc::needsTf(map("", 0, 0), frames(), dem()));
  EXPECT_FALSE(rc::needsTf(map("utm", 0, 0), frames(), dem()));
  EXPECT_TRUE(rc::needsTf(map("site", 0, 0, 4, 3, ""), frames(), dem()));
}
