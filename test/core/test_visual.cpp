// The shared pictures' building blocks: lava palette, hillshade and the decimated meshes.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/colour_map.hpp"
#include "lava_forecast/core/raster_mesh.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

TEST(ColourMap, LavaPaletteIsRedDominantAndBrightensWithThickness) {
  double last = -1;
  for (double h = 0; h <= 12; h += 0.25) {
    const Rgb c = thicknessColour(h, 10.0);
    EXPECT_GE(c.r, 150) << h;
    EXPECT_GT(c.r, c.g) << h;
    EXPECT_LT(c.b, 130) << h;
    const double brightness = c.r + c.g + c.b;
    EXPECT_GE(brightness, last) << "h = " << h << " m";
    last = brightness;
  }
  const Rgb top = thicknessColour(10.0, 10.0), over = thicknessColour(50.0, 10.0), nan = thicknessColour(NAN, 10.0);
  EXPECT_EQ(top.g, over.g);  // clamped at the top of the scale
  EXPECT_EQ(nan.r, thicknessColour(0.0, 10.0).r);
  EXPECT_DOUBLE_EQ(niceScaleTop(3.7), 5.0);
  EXPECT_DOUBLE_EQ(niceScaleTop(0.012), 0.02);
  EXPECT_DOUBLE_EQ(niceScaleTop(20.0), 20.0);
  RasterGeometry g;
  g.cols = 2;
  g.rows = 1;
  Grid<float> h(g);
  h.at(0, 0) = 3.2f;
  h.at(1, 0) = NAN;
  EXPECT_DOUBLE_EQ(thicknessScaleTop(h), 5.0) << "NaN cells are no data, not the peak";
}

TEST(ColourMap, HillshadeLightsSlopesFacingTheNorthWest) {
  // Planes facing west (z rising to the east... falls to the west), east, and flat: Lambert against light from
  // azimuth 315 deg, altitude 45 deg.
  auto shade = [](double gx, double gy) {
    auto t = makeTerrain(5, 5, 10.0, 0.0, 0.0, [=](double x, double y) { return gx * x + gy * y; });
    return hillshade(t->elevation(), 2, 2);
  };
  EXPECT_NEAR(shade(0, 0), std::sin(M_PI / 4), 1e-12);
  EXPECT_GT(shade(0.5, -0.5), shade(0, 0)) << "a slope falling to the north-west faces the light";
  EXPECT_LT(shade(-0.5, 0.5), shade(0, 0)) << "a slope falling to the south-east faces away";
  // A 45-degree slope falling straight towards the light is lit head-on.
  EXPECT_NEAR(shade(std::sqrt(0.5), -std::sqrt(0.5)), 1.0, 1e-9);
  auto holes = makeTerrain(5, 5, 10.0, 0.0, 0.0, [](double x, double) { return x < 10 ? NAN : 0.0; });
  EXPECT_TRUE(std::isnan(hillshade(holes->elevation(), 0, 2)));
  EXPECT_NEAR(hillshade(holes->elevation(), 1, 2), std::sin(M_PI / 4), 1e-12) << "a nodata neighbour counts as flat";
}

TEST(RasterMesh, TerrainMeshIsDecimatedWithinBudgetAndSkipsNodata) {
  auto t = makeTerrain(101, 81, 10.0, 0.0, 0.0, [](double x, double y) { return x > 500 && y > 400 ? NAN : 0.01 * x; });
  const TriangleMesh full = terrainMesh(*t, 1u << 20);
  // No data on columns 50-100 (centres x > 500 m) and rows 0-40 (y > 400 m): 51 x 41 cells.
  EXPECT_EQ(full.vertices.size(), 101u * 81 - 51u * 41);  // every cell with data is a vertex
  // Quads (i, j) join cells i..i+1, j..j+1: those with i >= 49 and j <= 40 touch no data.
  EXPECT_EQ(full.triangleCount(), 2u * (100 * 80 - 51 * 41)) << "quads touching nodata are left out";
  const TriangleMesh small = terrainMesh(*t, 1000);
  EXPECT_LE(small.vertices.size(), 1000u);
  EXPECT_GT(small.vertices.size(), 250u) << "decimated more than needed";
  for (std::size_t k = 0; k < full.triangles.size(); k += 3) {  // counter-clockwise seen from above
    const auto &a = full.vertices[full.triangles[k]], &b = full.vertices[full.triangles[k + 1]],
               &c = full.vertices[full.triangles[k + 2]];
    ASSERT_GT((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x), 0.0) << "triangle " << k / 3;
  }
}

TEST(RasterMesh, LavaSurfaceKeepsThinFlowsAndDrapesItsEdge) {
  auto t = makeTerrain(100, 100, 1.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Grid<float> h(t->geometry(), 0.0f);
  h.at(37, 51) = 0.5f;  // one thin cell that a stride of 4 would step over
  const TriangleMesh m = lavaSurfaceMesh(*t, h, 0.1, 1000);
  ASSERT_GT(m.triangleCount(), 0u) << "the thin flow vanished between decimated nodes";
  double top = 0;
  int on_bed = 0;
  for (std::uint32_t k : m.triangles) {
    const auto& v = m.vertices[k];
    top = std::max(top, v.value);
    if (v.value == 0) {
      ++on_bed;
      EXPECT_NEAR(v.z, t->height(v.x, v.y), 1e-9);
    }
  }
  EXPECT_FLOAT_EQ(top, 0.5f);
  EXPECT_GT(on_bed, 0) << "the surface's edge must come down to the bed";
  EXPECT_EQ(lavaSurfaceMesh(*t, Grid<float>(t->geometry(), 0.0f), 0.1, 1000).triangleCount(), 0u);
}
