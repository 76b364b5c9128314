// core/cloud_grid: a point cloud of a known surface (a plane, a cone), with noise and outliers, grids onto the
// DEM's cells as that surface; cells with too few points, points off the DEM and broken clouds are handled by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "lava_forecast/core/cloud_grid.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"
#include "../common/raster_geometry.hpp"
#include "error_of.hpp"

using lava::CloudGrid;
using lava::CloudGridOptions;
using lava::CloudPoint;
using lava::Grid;
using lava::RasterGeometry;

using lava::testing_worlds::errorOf;

namespace {

/// 40 x 30 cells of 5 m from (1000, 2000) in the south-west: the DEM the clouds are gridded on.
RasterGeometry demGeo() { return lava_test::geo(40, 30, 1000.0, 2150.0, 5.0); }

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// `per_cell` points uniformly in every cell of `g` (c0 <= c < c1, r0 <= r < r1), z = surface + N(0, noise); a
/// share `outliers` of them replaced by returns 15-40 m above the surface (vegetation, birds) or 30 m below
/// (multipath), one in four below.
std::vector<CloudPoint> sample(const RasterGeometry& g, int c0, int c1, int r0, int r1, int per_cell,
                               const std::function<double(double, double)>& surface, double noise, double outliers,
                               unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, noise);
  std::vector<CloudPoint> pts;
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c)
      for (int k = 0; k < per_cell; ++k) {
        const double x = g.x_min + (c + u(rng)) * g.dx, y = g.y_max - (r + u(rng)) * g.dy;
        double z = surface(x, y) + n(rng);
        if (u(rng) < outliers) z = u(rng) < 0.25 ? surface(x, y) - 30.0 : surface(x, y) + 15.0 + 25.0 * u(rng);
        pts.push_back({x, y, z});
      }
  return pts;
}

double plane(double x, double y) { return 100.0 + 0.1 * (x - 1000.0) - 0.05 * (y - 2000.0); }

/// A cone whose summit (300 m) is at the DEM's centre, 0.4 m down per metre.
double cone(double x, double y) { return 300.0 - 0.4 * std::hypot(x - 1100.0, y - 2075.0); }

}  // namespace

TEST(CloudGrid, ANoisyPlaneWithOutliersGridsToThePlane) {
  const RasterGeometry d = demGeo();
  // 10% outliers: the median keeps to the plane, where the mean would be metres above it.
  const std::vector<CloudPoint> pts = sample(d, 0, d.cols, 0, d.rows, 20, plane, 0.05, 0.10);
  const CloudGrid g = lava::gridCloud(pts, d, CloudGridOptions{});
  EXPECT_TRUE(g.grid.geo.sameGrid(d));  // the cloud covers the DEM: the window is all of it
  EXPECT_EQ(g.points, pts.size());
  EXPECT_EQ(g.finite, pts.size());
  EXPECT_EQ(g.on_dem, pts.size());
  EXPECT_EQ(g.cells, d.size());
  double worst = 0.0;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c)
      worst = std::max(worst, std::abs(g.grid.at(c, r) - plane(d.cellCentreX(c), d.cellCentreY(r))));
  // Within a cell the plane spans 0.75 m; a median of 20 random points lands within a few decimetres of the
  // centre's value.
  EXPECT_LT(worst, 0.35);

  // The mean of the same points is what the median protects against.
  std::vector<double> sum(d.size(), 0.0), n(d.size(), 0.0);
  for (const CloudPoint& p : pts) {
    const std::size_t i = static_cast<std::size_t>(d.rowOf(p.y)) * d.cols + d.colOf(p.x);
    sum[i] += p.z;
    n[i] += 1;
  }
  double worst_mean = 0.0;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * d.cols + c;
      worst_mean = std::max(worst_mean, std::abs(sum[i] / n[i] - plane(d.cellCentreX(c), d.cellCentreY(r))));
    }
  EXPECT_GT(worst_mean, 3.0);
  EXPECT_EQ(g.describe(CloudGridOptions{}),
            "24000 points (24000 finite, 24000 on the terrain) gridded onto 1200 cells of 5 m (min 3 points a cell)");
}

TEST(CloudGrid, AConeSurveyPatchesItsCellsAndLeavesTheRestOfTheDem) {
  const RasterGeometry d = demGeo();
  const lava::Terrain flat(Grid<double>(d, 50.0));
  // A survey of the summit: cells 10..29 x 5..24, 12 points a cell, noise 0.1 m, 5% outliers; a few cells along
  // its east edge get only 2 points, fewer than the minimum.
  std::vector<CloudPoint> pts = sample(d, 10, 30, 5, 25, 12, cone, 0.1, 0.05);
  const std::vector<CloudPoint> sparse = sample(d, 30, 31, 5, 25, 2, cone, 0.0, 0.0, 11);
  pts.insert(pts.end(), sparse.begin(), sparse.end());
  const CloudGrid g = lava::gridCloud(pts, d, CloudGridOptions{3});
  EXPECT_EQ(g.grid.geo.cols, 21);
  EXPECT_EQ(g.grid.geo.rows, 20);
  EXPECT_DOUBLE_EQ(g.grid.geo.x_min, d.x_min + 10 * d.dx);
  EXPECT_DOUBLE_EQ(g.grid.geo.y_max, d.y_max - 5 * d.dy);
  EXPECT_EQ(g.cells, 20u * 20u);
  for (int r = 0; r < 20; ++r) EXPECT_TRUE(std::isnan(g.grid.at(20, r))) << "row " << r;

  // Through the terrain update as a patch: surveyed cells on the cone, all others (the sparse column too) as
  // they were.
  const lava::TerrainUpdate u = lava::terrainAfter(flat, g.grid, lava::MapRole::Patch);
  const Grid<double>& z = u.terrain->elevation();
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      const bool surveyed = c >= 10 && c < 30 && r >= 5 && r < 25;
      const double want = surveyed ? cone(d.cellCentreX(c), d.cellCentreY(r)) : 50.0;
      // Within a 5 m cell the cone drops 2.8 m at most; near its summit, the cell's median lies below the centre.
      EXPECT_NEAR(z.at(c, r), want, surveyed ? 0.8 : 0.0) << "cell " << c << ", " << r;
    }
  // With a minimum of 2 the sparse column is taken too.
  EXPECT_EQ(lava::gridCloud(pts, d, CloudGridOptions{2}).cells, 21u * 20u);
}

TEST(CloudGrid, TheMedianOfAnEvenCountIsTheMeanOfItsMiddlePair) {
  const RasterGeometry d = demGeo();
  const double x = d.cellCentreX(3), y = d.cellCentreY(4);
  const std::vector<CloudPoint> pts = {{x, y, 10.0}, {x, y, 1.0}, {x, y, 1000.0}, {x, y, 12.0}};
  const CloudGrid g = lava::gridCloud(pts, d, CloudGridOptions{1});
  EXPECT_EQ(g.grid.geo.cols, 1);
  EXPECT_EQ(g.grid.geo.rows, 1);
  EXPECT_DOUBLE_EQ(g.grid.at(0, 0), 11.0);
  EXPECT_EQ(g.cells, 1u);
}

TEST(CloudGrid, PointsOffTheDemOrNotFiniteAreIgnored) {
  const RasterGeometry d = demGeo();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<CloudPoint> pts = sample(d, 0, 2, 0, 2, 5, plane, 0.0, 0.0);
  const std::size_t on = pts.size();
  pts.push_back({d.x_min - 1.0, d.y_max - 1.0, 5.0});  // just west of the DEM
  pts.push_back({d.xMax() + 50.0, d.yMin() - 50.0, 5.0});
  pts.push_back({nan, d.y_max - 1.0, 5.0});
  pts.push_back({d.x_min + 1.0, d.y_max - 1.0, inf});
  const CloudGrid g = lava::gridCloud(pts, d, CloudGridOptions{});
  EXPECT_EQ(g.points, on + 4);
  EXPECT_EQ(g.finite, on + 2);
  EXPECT_EQ(g.on_dem, on);
  EXPECT_EQ(g.cells, 4u);
  EXPECT_EQ(g.grid.geo.cols, 2);  // the window holds the points on the DEM only
  EXPECT_EQ(g.grid.geo.rows, 2);
  EXPECT_NEAR(g.grid.at(0, 0), plane(d.cellCentreX(0), d.cellCentreY(0)), 0.4);

  // Points on the DEM's outer edges belong to its edge cells.
  const std::vector<CloudPoint> edges = {{d.x_min, d.y_max, 1.0}, {d.xMax() - 1e-9, d.yMin() + 1e-9, 2.0}};
  const CloudGrid e = lava::gridCloud(edges, d, CloudGridOptions{1});
  EXPECT_EQ(e.cells, 2u);
  EXPECT_TRUE(e.grid.geo.sameGrid(d));
  EXPECT_DOUBLE_EQ(e.grid.at(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(e.grid.at(d.cols - 1, d.rows - 1), 2.0);
}

TEST(CloudGrid, BrokenCloudsAreRefusedByName) {
  const RasterGeometry d = demGeo();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(has(errorOf([&] { lava::gridCloud({}, d, CloudGridOptions{}); }), "the point cloud holds no points"));

  const std::vector<CloudPoint> all_nan(500, CloudPoint{nan, nan, nan});
  const std::string e_nan = errorOf([&] { lava::gridCloud(all_nan, d, CloudGridOptions{}); });
  EXPECT_TRUE(has(e_nan, "500 points are all NaN or infinite")) << e_nan;

  // A cloud in the wrong frame: kilometres away. Both extents are named.
  std::vector<CloudPoint> away = sample(d, 0, 5, 0, 5, 4, plane, 0.0, 0.0);
  for (CloudPoint& p : away) p.x += 5000.0;
  const std::string e_off = errorOf([&] { lava::gridCloud(away, d, CloudGridOptions{}); });
  EXPECT_TRUE(has(e_off, "none of the point cloud's 100 finite points lies on the terrain")) << e_off;
  EXPECT_TRUE(has(e_off, "the terrain x 1000 .. 1200, y 2000 .. 2150")) << e_off;
  EXPECT_TRUE(has(e_off, "x 6000")) << e_off;

  // Too sparse for the minimum everywhere.
  const std::vector<CloudPoint> sparse = sample(d, 0, 10, 0, 10, 2, plane, 0.0, 0.0);
  const std::string e_sparse = errorOf([&] { lava::gridCloud(sparse, d, CloudGridOptions{3}); });
  EXPECT_TRUE(has(e_sparse, "no terrain cell holds 3 of the point cloud's 200 points")) << e_sparse;
  EXPECT_TRUE(has(e_sparse, "the densest cell holds 2")) << e_sparse;

  EXPECT_TRUE(has(errorOf([&] { lava::gridCloud(sparse, d, CloudGridOptions{0}); }), "must be >= 1"));
}

TEST(CloudGrid, CellsWithoutEnoughPointsKeepTheDemOnAnyCellSize) {
  // 0.7 m cells at a UTM-like origin: cell centres x_min + (c + 0.5) dx fall a rounding error off the patch's,
  // and a sparse cell beside a surveyed one must still keep the DEM, not take its neighbour's median.
  const RasterGeometry d = lava_test::geo(30, 30, 562000.1, 5116021.3, 0.7);
  const lava::Terrain flat(Grid<double>(d, 50.0));
  std::vector<CloudPoint> pts;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      const int n = (c + r) % 2 ? 1 : 4;  // a chequerboard of surveyed and sparse cells
      for (int k = 0; k < n; ++k) pts.push_back({d.cellCentreX(c) + 0.1 * k - 0.15, d.cellCentreY(r), 60.0 + c});
    }
  const CloudGrid g = lava::gridCloud(pts, d, CloudGridOptions{3});
  EXPECT_EQ(g.cells, d.size() / 2);
  const Grid<double> z = lava::terrainAfter(flat, g.grid, lava::MapRole::Patch).terrain->elevation();
  std::size_t wrong = 0;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      const double want = (c + r) % 2 ? 50.0 : 60.0 + c;
      if (std::abs(z.at(c, r) - want) > 1e-9) ++wrong;
    }
  EXPECT_EQ(wrong, 0u);
}
