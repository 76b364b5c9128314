// core/terrain_update: patches resampled onto the current DEM, overlap and cover, patch or replacement.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"
#include "../common/raster_geometry.hpp"

namespace {

using lava::Grid;
using lava::RasterGeometry;

using lava_test::geo;

TEST(TerrainUpdate, TerrainAfterPatchesOrReplaces) {
  Grid<double> z(geo(3, 2, 100.0, 220.0, 10.0), 1.0);
  z.geo.crs = "EPSG:26710";
  const lava::Terrain base(z);
  Grid<double> patch(geo(1, 1, 110.0, 210.0, 10.0), 50.0);  // over the middle southern cell
  const lava::TerrainUpdate p = lava::terrainAfter(base, patch);
  EXPECT_EQ(p.terrain->geometry().cols, 3);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(1, 1), 50.0);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(0, 1), 1.0);
  EXPECT_NE(p.what.find("updated 1 cells"), std::string::npos) << p.what;

  Grid<double> wide(geo(20, 2, 0.0, 220.0, 10.0), 7.0);  // covers the base: a replacement, which keeps its CRS
  const lava::TerrainUpdate r = lava::terrainAfter(base, wide);
  EXPECT_EQ(r.terrain->geometry().cols, 20);
  EXPECT_EQ(r.terrain->geometry().crs, "EPSG:26710");
  EXPECT_NE(r.what.find("replaced"), std::string::npos) << r.what;
}

TEST(TerrainUpdate, AMapThatMissesTheTerrainIsRefusedUnlessItIsAReplacement) {
  Grid<double> z(geo(3, 2, 100.0, 220.0, 10.0), 1.0);
  const lava::Terrain base(z);
  Grid<double> away(geo(2, 2, 500.0, 220.0, 10.0), 3.0);
  for (const lava::MapRole role : {lava::MapRole::Auto, lava::MapRole::Patch}) {
    try {
      lava::terrainAfter(base, away, role);
      ADD_FAILURE() << "a map that misses the terrain was taken";
    } catch (const lava::InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("does not overlap the terrain"), std::string::npos) << m;
      EXPECT_NE(m.find("x 500 .. 520"), std::string::npos) << m;  // both extents named
      EXPECT_NE(m.find("x 100 .. 130"), std::string::npos) << m;
    }
  }
  EXPECT_EQ(lava::terrainAfter(base, away, lava::MapRole::Replacement).terrain->geometry().x_min, 500.0);
}

TEST(TerrainUpdate, TheRoleDecidesOverTheExtent) {
  Grid<double> z(geo(3, 2, 100.0, 220.0, 10.0), 1.0);
  const lava::Terrain base(z);
  // Exactly the terrain's grid: by its extent a replacement, as a Patch merged (its NaN cells keep the terrain).
  Grid<double> same(z.geo, 5.0);
  same.at(0, 0) = std::nan("");
  const lava::TerrainUpdate p = lava::terrainAfter(base, same, lava::MapRole::Patch);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(p.terrain->elevation().at(1, 0), 5.0);
  EXPECT_NE(p.what.find("patch"), std::string::npos) << p.what;
  const lava::TerrainUpdate r = lava::terrainAfter(base, same, lava::MapRole::Auto);
  EXPECT_TRUE(std::isnan(r.terrain->elevation().at(0, 0)));
  // A small map inside it, as a Replacement: the new terrain.
  Grid<double> small(geo(1, 1, 110.0, 210.0, 10.0), 50.0);
  EXPECT_EQ(lava::terrainAfter(base, small, lava::MapRole::Replacement).terrain->geometry().cols, 1);
}

TEST(TerrainUpdate, PatchResamplesBilinearlyOntoTheBaseGrid) {
  Grid<double> base(geo(10, 10, 0.0, 100.0, 10.0), 1.0);
  // A 20 m patch over x 20..60, y 40..80, elevation = x (bilinear reproduces linear fields exactly).
  Grid<double> patch(geo(2, 2, 20.0, 80.0, 20.0));
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c) patch.at(c, r) = patch.geo.cellCentreX(c);
  std::size_t changed = 0;
  const Grid<double> out = lava::patchGrid(base, patch, &changed);
  EXPECT_EQ(changed, 16u);
  for (int r = 0; r < 10; ++r) {
    for (int c = 0; c < 10; ++c) {
      const double x = base.geo.cellCentreX(c), y = base.geo.cellCentreY(r);
      if (x > 20 && x < 60 && y > 40 && y < 80)
        EXPECT_DOUBLE_EQ(out.at(c, r), std::clamp(x, 30.0, 50.0)) << c << " " << r;
      else
        EXPECT_DOUBLE_EQ(out.at(c, r), 1.0) << c << " " << r;
    }
  }
  EXPECT_TRUE(lava::overlaps(base.geo, patch.geo));
  EXPECT_FALSE(lava::covers(patch.geo, base.geo));
  EXPECT_FALSE(lava::overlaps(base.geo, geo(2, 2, 200.0, 80.0, 20.0)));
}

TEST(TerrainUpdate, PatchSkipsNoData) {
  Grid<double> base(geo(2, 1, 0.0, 10.0, 10.0), 7.0);
  Grid<double> patch = Grid<double>::filledNaN(geo(2, 1, 0.0, 10.0, 10.0));
  patch.at(1, 0) = 3.0;
  std::size_t changed = 0;
  const Grid<double> out = lava::patchGrid(base, patch, &changed);
  EXPECT_EQ(changed, 1u);
  EXPECT_DOUBLE_EQ(out.at(0, 0), 7.0);
  EXPECT_DOUBLE_EQ(out.at(1, 0), 3.0);
}

}  // namespace
