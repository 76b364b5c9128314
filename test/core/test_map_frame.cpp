// core/map_frame: the node's local map frame is the DEM's CRS moved to the DEM's south-west corner; points and grid
// corners go there and back unchanged in double, keep millimetres in float32 where UTM coordinates lose decimetres,
// and a point sent in the map frame with the CRS's coordinates is told apart.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/map_frame.hpp"
#include "../common/raster_geometry.hpp"

using lava::MapFrame;
using lava::RasterGeometry;
using lava::Vec2;

namespace {

/// The bundled Mount St Helens DEM: 317 x 459 cells of 30 m, north-west corner (557955, 5121855) in UTM 10N.
RasterGeometry helens() { return lava_test::geo(317, 459, 557955.0, 5121855.0, 30.0); }

const Vec2 kCrater{562650.0, 5116370.0};  // the crater floor [m, UTM]

}  // namespace

TEST(MapFrame, OriginIsTheSouthWestCorner) {
  const MapFrame f = MapFrame::atSouthWest(helens());
  EXPECT_EQ(f.origin.x, 557955.0);
  EXPECT_EQ(f.origin.y, 5108085.0);  // 5121855 - 459 * 30
  const RasterGeometry local = f.localGeometry(helens());
  EXPECT_EQ(local.x_min, 0.0);
  EXPECT_EQ(local.yMin(), 0.0);
  EXPECT_EQ(local.xMax(), 317 * 30.0);
  EXPECT_EQ(local.y_max, 459 * 30.0);
  EXPECT_TRUE(f.crsGeometry(local).sameGrid(helens()));
  const Vec2 c = f.toLocal(kCrater);
  EXPECT_EQ(c.x, 4695.0);
  EXPECT_EQ(c.y, 8285.0);
  EXPECT_EQ(f.toCrs(c).x, kCrater.x);
  EXPECT_EQ(f.toCrs(c).y, kCrater.y);
}

TEST(MapFrame, GivenOriginAndTheCrsItself) {
  const MapFrame f{{560000.0, 5110000.0}};
  EXPECT_EQ(f.toLocal(kCrater).x, 2650.0);
  EXPECT_EQ(f.toLocal(kCrater).y, 6370.0);
  const MapFrame crs;  // origin (0, 0): the map frame is the CRS
  EXPECT_EQ(crs.toLocal(kCrater).x, kCrater.x);
  EXPECT_TRUE(crs.localGeometry(helens()).sameGrid(helens()));
}

TEST(MapFrame, Float32KeepsMillimetresLocallyAndNotInUtm) {
  const MapFrame f = MapFrame::atSouthWest(helens());
  double worst_local = 0, worst_utm = 0;
  for (int k = 0; k < 1000; ++k) {  // points over the DEM at odd millimetres
    const Vec2 p{557955.0 + 9.5107 * k + 0.0013 * (k % 7), 5108085.0 + 13.7003 * k + 0.0029 * (k % 11)};
    const Vec2 l = f.toLocal(p);
    const Vec2 back = f.toCrs(Vec2{static_cast<float>(l.x), static_cast<float>(l.y)});
    worst_local = std::max({worst_local, std::abs(back.x - p.x), std::abs(back.y - p.y)});
    worst_utm = std::max({worst_utm, std::abs(static_cast<float>(p.x) - p.x), std::abs(static_cast<float>(p.y) - p.y)});
  }
  EXPECT_LT(worst_local, 1e-3);  // a float32 of under 14 km: half a millimetre at most
  EXPECT_GT(worst_utm, 0.1);     // a float32 of 5 100 000 m: a quarter of a metre
}

TEST(MapFrame, CrsCoordinatesInTheMapFrameAreTold) {
  const MapFrame f = MapFrame::atSouthWest(helens());
  EXPECT_TRUE(f.looksLikeCrs(kCrater, helens()));             // UTM sent as local: lands 5000 km off, would be on it
  EXPECT_FALSE(f.looksLikeCrs(f.toLocal(kCrater), helens()));  // a local point on the DEM
  EXPECT_FALSE(f.looksLikeCrs({-50.0, 20.0}, helens()));      // off the DEM either way
  EXPECT_FALSE(MapFrame().looksLikeCrs(kCrater, helens()));   // the map frame is the CRS: nothing to tell
}
