// io/crs: parsing and comparing CRSs, UTM zones, point transforms between datums, and warping rasters.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "../common/raster_geometry.hpp"
#include "test_support.hpp"

using lava::Crs;
using lava::CrsTransform;
using lava::Grid;
using lava::InputError;
using lava::RasterGeometry;
using lava::Vec2;

namespace {

const std::string kData = std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/";

std::string errorOf(const std::string& text) {
  try {
    Crs::parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Crs, ParsesEpsgWktAndProjAndNamesWhatItRefuses) {
  EXPECT_EQ(Crs::parse("EPSG:26710").name(), "NAD27 / UTM zone 10N");
  EXPECT_TRUE(Crs::parse("  EPSG:32610\n").isProjected());
  EXPECT_TRUE(Crs::parse("+proj=utm +zone=10 +datum=WGS84 +units=m +no_defs").isProjected());
  const std::string esri = lava_test::readText(kData + "mount_st_helens_30m_crop_nodata_free.prj");
  EXPECT_TRUE(Crs::parse(esri).isProjected());
  EXPECT_TRUE(Crs::parse(Crs::parse("EPSG:26710").wkt()).sameAs(Crs::parse("EPSG:26710")));

  for (const std::string bad : {"EPSG:999999", "not a crs", "PROJCS[\"broken\""}) {
    const std::string e = errorOf(bad);
    EXPECT_NE(e.find("invalid CRS '" + bad + "'"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(errorOf("").find("empty CRS"), std::string::npos);
  EXPECT_NE(errorOf("EPSG:5703").find("neither geographic nor projected"), std::string::npos);  // a vertical CRS
  const std::string long_text(200, 'x');
  EXPECT_LT(errorOf(long_text).size(), 200u);  // the text is shortened in the message
}

TEST(Crs, SameMeansSameDatumProjectionAndUnitsWhateverTheNames) {
  const Crs nad27 = Crs::parse("EPSG:26710");
  // The bundled DEM's .prj is ESRI WKT (NAD_1927_UTM_Zone_10N, D_North_American_1927): the same CRS.
  EXPECT_TRUE(Crs::parse(lava_test::readText(kData + "mount_st_helens_30m_crop_nodata_free.prj")).sameAs(nad27));
  EXPECT_TRUE(Crs::parse(lava::readRaster(kData + "mount_st_helens_30m_crop_nodata_free.tif").geo.crs).sameAs(nad27));
  EXPECT_FALSE(Crs::parse("EPSG:32610").sameAs(nad27));  // the same zone on WGS 84: about 200 m away
  EXPECT_FALSE(Crs::parse("EPSG:26910").sameAs(nad27));  // NAD83
  EXPECT_FALSE(Crs::parse("EPSG:32611").sameAs(Crs::parse("EPSG:32610")));
  // EPSG:4326 is latitude first, OGC:CRS84 longitude first: the same CRS once axis order is set aside.
  EXPECT_TRUE(Crs::parse("EPSG:4326").sameAs(Crs::parse("OGC:CRS84")));
  EXPECT_TRUE(lava::sameCrs("EPSG:4326", "+proj=longlat +datum=WGS84 +no_defs"));
  EXPECT_THROW(lava::sameCrs("EPSG:4326", "EPSG:nope"), InputError);
}

TEST(Crs, KindAndLinearUnit) {
  const Crs wgs84 = Crs::wgs84();
  EXPECT_TRUE(wgs84.isGeographic());
  EXPECT_FALSE(wgs84.isProjected());
  EXPECT_EQ(wgs84.linearUnitMetres(), 0.0);
  EXPECT_EQ(wgs84.unitName(), "degree");
  const Crs utm = Crs::utm(10, true);
  EXPECT_EQ(utm.name(), "WGS 84 / UTM zone 10N");
  EXPECT_FALSE(utm.isGeographic());
  EXPECT_DOUBLE_EQ(utm.linearUnitMetres(), 1.0);
  EXPECT_EQ(Crs::utm(33, false).name(), "WGS 84 / UTM zone 33S");
  EXPECT_THROW(Crs::utm(61, true), InputError);
  // NAD83(HARN) / Washington South (ftUS): US survey feet.
  const Crs feet = Crs::parse("EPSG:2927");
  EXPECT_NEAR(feet.linearUnitMetres(), 1200.0 / 3937.0, 1e-12);
  EXPECT_NE(feet.unitName().find("US survey foot"), std::string::npos) << feet.unitName();
  // In metres: the same projection, every coordinate scaled by the unit.
  const Crs metres = feet.inMetres();
  EXPECT_DOUBLE_EQ(metres.linearUnitMetres(), 1.0);
  const Vec2 ft{1100000.0, 350000.0};
  const Vec2 m = CrsTransform(feet, metres).apply(ft);
  EXPECT_NEAR(m.x, ft.x * 1200.0 / 3937.0, 1e-3);
  EXPECT_NEAR(m.y, ft.y * 1200.0 / 3937.0, 1e-3);
  EXPECT_THROW(wgs84.inMetres(), InputError);
}

TEST(Crs, UtmZones) {
  EXPECT_EQ(lava::utmZone(-122.19, 46.2), 10);  // Mount St Helens
  EXPECT_EQ(lava::utmEpsg(-122.19, 46.2), 32610);
  EXPECT_EQ(lava::utmEpsg(15.0, 37.75), 32633);    // Etna
  EXPECT_EQ(lava::utmEpsg(-155.29, 19.41), 32605); // Kilauea
  EXPECT_EQ(lava::utmEpsg(55.71, -21.24), 32740);  // Piton de la Fournaise, south
  EXPECT_EQ(lava::utmZone(-180.0, 0.0), 1);
  EXPECT_EQ(lava::utmZone(180.0, 0.0), 1);   // folded: 180 E is 180 W
  EXPECT_EQ(lava::utmZone(179.99, 0.0), 60);
  EXPECT_EQ(lava::utmZone(238.0, 46.2), 10); // 0..360 longitudes
  EXPECT_EQ(lava::utmZone(5.0, 60.0), 32);   // south-western Norway
  EXPECT_EQ(lava::utmZone(5.0, 50.0), 31);
  EXPECT_EQ(lava::utmZone(10.0, 78.0), 33);  // Svalbard
  EXPECT_EQ(lava::utmZone(40.0, 78.0), 37);
  EXPECT_THROW(lava::utmZone(0.0, 91.0), InputError);
  EXPECT_THROW(lava::utmZone(std::nan(""), 0.0), InputError);
}

TEST(CrsTransform, LonLatIsXYAndTheDatumShiftIsApplied) {
  // The crater vent of the default scene, NAD27 / UTM 10N, and the same ground point in WGS 84 (PROJ without its
  // NADCON grids: a Helmert shift, good to a few metres).
  const Vec2 nad27{562650.0, 5116370.0};
  const Vec2 lonlat = CrsTransform(Crs::parse("EPSG:26710"), Crs::wgs84()).apply(nad27);
  EXPECT_NEAR(lonlat.x, -122.18918, 1e-4);  // longitude first, although EPSG:4326 is latitude first
  EXPECT_NEAR(lonlat.y, 46.19978, 1e-4);
  const Vec2 wgs84_utm = CrsTransform(Crs::parse("EPSG:26710"), Crs::parse("EPSG:32610")).apply(nad27);
  const double shift = std::hypot(wgs84_utm.x - nad27.x, wgs84_utm.y - nad27.y);
  EXPECT_GT(shift, 150.0);  // the datum shift here is about 215 m
  EXPECT_LT(shift, 300.0);
  const Vec2 back = CrsTransform(Crs::wgs84(), Crs::parse("EPSG:26710")).apply(lonlat);
  EXPECT_NEAR(back.x, nad27.x, 0.01);
  EXPECT_NEAR(back.y, nad27.y, 0.01);
  EXPECT_THROW(CrsTransform(Crs::wgs84(), Crs::utm(10, true)).apply({std::nan(""), 0.0}), InputError);

  std::vector<Vec2> pts{nad27, {nad27.x + 30.0, nad27.y}};
  EXPECT_TRUE(CrsTransform(Crs::parse("EPSG:26710"), Crs::parse("EPSG:32610")).apply(pts));
  EXPECT_NEAR(pts[1].x - pts[0].x, 30.0, 0.05);
}

TEST(CrsTransform, TransformedExtentBoundsTheWholeBoundary) {
  RasterGeometry g = lava_test::geo(100, 100, 560000.0, 5120000.0, 30.0);
  const CrsTransform t(Crs::parse("EPSG:26710"), Crs::wgs84());
  const lava::Extent e = lava::transformedExtent(g, t);
  for (const Vec2 corner : {Vec2{g.x_min, g.yMin()}, Vec2{g.x_min, g.y_max}, Vec2{g.xMax(), g.yMin()},
                            Vec2{g.xMax(), g.y_max}, Vec2{g.x_min + 1500.0, g.y_max}}) {
    const Vec2 p = t.apply(corner);
    EXPECT_LE(e.x_min, p.x);
    EXPECT_GE(e.x_max, p.x);
    EXPECT_LE(e.y_min, p.y);
    EXPECT_GE(e.y_max, p.y);
  }
  EXPECT_NEAR((e.y_max - e.y_min) * 111200.0, 3000.0, 60.0);  // 3 km of latitude
  EXPECT_NEAR((e.x_max - e.x_min) * 111200.0 * std::cos(46.2 * M_PI / 180), 3000.0, 60.0);
}

/// A linear field z = a + b x + c y on a grid; bilinear resampling reproduces it exactly.
Grid<double> linearField(const RasterGeometry& geo) {
  Grid<double> g(geo);
  for (int r = 0; r < geo.rows; ++r)
    for (int c = 0; c < geo.cols; ++c)
      g.at(c, r) = 1000.0 + 0.5 * (geo.cellCentreX(c) - 560000.0) - 0.25 * (geo.cellCentreY(r) - 5110000.0);
  return g;
}

TEST(Warp, BilinearOntoAnotherGridKeepsNoDataAndLeavesUncoveredCellsNaN) {
  RasterGeometry src_geo = lava_test::geo(40, 40, 560000.0, 5111200.0, 30.0);
  src_geo.crs = "EPSG:32610";
  Grid<double> src = linearField(src_geo);
  src.at(20, 20) = std::numeric_limits<double>::quiet_NaN();
  // A 10 m grid shifted by 5 m, half inside the source.
  RasterGeometry dst = lava_test::geo(100, 20, 560605.0, 5110805.0, 10.0);
  dst.crs = Crs::parse("EPSG:32610").wkt();
  const Grid<double> out = lava::warpGrid(src, dst);
  ASSERT_TRUE(out.geo.sameGrid(dst));
  const Grid<double> expect = linearField(dst);
  int inside = 0, outside = 0;
  for (int r = 0; r < dst.rows; ++r)
    for (int c = 0; c < dst.cols; ++c) {
      const double x = dst.cellCentreX(c), y = dst.cellCentreY(r), v = out.at(c, r);
      const bool far_inside = x > src_geo.x_min + 30 && x < src_geo.xMax() - 30 && y > src_geo.yMin() + 30 &&
                              y < src_geo.y_max - 30;
      const bool near_hole = std::abs(x - src_geo.cellCentreX(20)) < 45 && std::abs(y - src_geo.cellCentreY(20)) < 45;
      if (x > src_geo.xMax()) {
        EXPECT_TRUE(std::isnan(v)) << c << " " << r;
        ++outside;
      } else if (far_inside && !near_hole) {
        EXPECT_NEAR(v, expect.at(c, r), 1e-6) << c << " " << r;
        ++inside;
      }
    }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 500);
  // The hole stays a hole where it alone would decide.
  const int hc = dst.colOf(src_geo.cellCentreX(20)), hr = dst.rowOf(src_geo.cellCentreY(20));
  EXPECT_FALSE(std::isnan(out.at(hc + 3, hr)));

  Grid<double> no_crs = src;
  no_crs.geo.crs.clear();
  EXPECT_THROW(lava::warpGrid(no_crs, dst), InputError);
  RasterGeometry dst_no_crs = dst;
  dst_no_crs.crs.clear();
  EXPECT_THROW(lava::warpGrid(src, dst_no_crs), InputError);
}

TEST(Warp, AcrossDatumsTheFieldMovesWithTheGround) {
  // A NAD27 grid warped to WGS 84 / UTM 10N: each value is found where its ground point went (215 m away).
  RasterGeometry src_geo = lava_test::geo(60, 60, 561700.0, 5117300.0, 30.0);
  src_geo.crs = "EPSG:26710";
  const Grid<double> src = linearField(src_geo);
  RasterGeometry dst = lava::suggestedWarpGrid(src_geo, Crs::parse("EPSG:32610"));
  EXPECT_NEAR(dst.dx, 30.0, 0.5);
  EXPECT_EQ(dst.dx, dst.dy);
  EXPECT_NEAR(std::remainder(dst.x_min, dst.dx), 0.0, 1e-6);  // whole cells
  const Grid<double> out = lava::warpGrid(src, dst);
  const CrsTransform back(Crs::parse("EPSG:32610"), Crs::parse("EPSG:26710"));
  int checked = 0;
  for (int r = 5; r < dst.rows - 5; r += 7)
    for (int c = 5; c < dst.cols - 5; c += 7) {
      const Vec2 p = back.apply({dst.cellCentreX(c), dst.cellCentreY(r)});
      const double expect = 1000.0 + 0.5 * (p.x - 560000.0) - 0.25 * (p.y - 5110000.0);
      ASSERT_FALSE(std::isnan(out.at(c, r)));
      EXPECT_NEAR(out.at(c, r), expect, 0.05);
      ++checked;
    }
  EXPECT_GT(checked, 30);
}

}  // namespace
