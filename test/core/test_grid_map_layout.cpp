// core/grid_map_layout: grid_map's layout (its first index along -x, its second along -y from the top-left corner,
// column- or row-major, centred on its pose, scrolled as a circular buffer) lands on the right cells of a north-up
// Grid; broken maps are refused by name.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/grid_map_layout.hpp"
#include "lava_forecast/core/types.hpp"
#include "error_of.hpp"

using lava::GridMapFields;
using lava::GridMapLayerData;

using lava::testing_worlds::errorOf;

namespace {

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A map of nx x ny cells of `res` centred on (px, py), one layer "elevation" of `v(buffer row, buffer column)`.
GridMapFields gridMap(int nx, int ny, double res, double px, double py, bool column_major, int start_i, int start_j,
                      const std::function<float(int, int)>& v) {
  GridMapFields m;
  m.resolution = res;
  m.length_x = nx * res;
  m.length_y = ny * res;
  m.position_x = px;
  m.position_y = py;
  m.outer_start_index = static_cast<std::uint16_t>(start_i);
  m.inner_start_index = static_cast<std::uint16_t>(start_j);
  m.layers = {"variance", "elevation"};
  GridMapLayerData d;
  const std::uint32_t n = static_cast<std::uint32_t>(nx * ny);
  const auto rows = static_cast<std::uint32_t>(nx), cols = static_cast<std::uint32_t>(ny);
  // As grid_map's matrixEigenCopyToMultiArrayMessage writes them: the outer dimension first.
  if (column_major)
    d.dims = {{"column_index", cols, n}, {"row_index", rows, rows}};
  else
    d.dims = {{"row_index", rows, n}, {"column_index", cols, cols}};
  d.data.resize(n);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) d.data[column_major ? j * nx + i : i * ny + j] = v(i, j);
  GridMapLayerData variance = d;
  for (float& x : variance.data) x = 0.01f;
  m.data = {variance, d};
  return m;
}

/// Where grid_map puts the centre of buffer cell (bi, bj) (GridMapMath's getPositionFromIndex): the top-left
/// cell's centre, minus the unwrapped index along each axis.
void gridMapPosition(const GridMapFields& m, int bi, int bj, double& x, double& y) {
  const int nx = static_cast<int>(std::lround(m.length_x / m.resolution));
  const int ny = static_cast<int>(std::lround(m.length_y / m.resolution));
  const int i = ((bi - m.outer_start_index) % nx + nx) % nx, j = ((bj - m.inner_start_index) % ny + ny) % ny;
  x = m.position_x + 0.5 * m.length_x - 0.5 * m.resolution - i * m.resolution;
  y = m.position_y + 0.5 * m.length_y - 0.5 * m.resolution - j * m.resolution;
}

}  // namespace

TEST(GridMapLayout, ASmallMapLandsCellByCell) {
  // 2 cells along x, 3 along y, 1 m, centred on (10, 20); buffer values 0..5 in column-major order. Buffer
  // (0, 0) is grid_map's top-left cell: the largest x and y, the north-east cell of the north-up grid.
  const GridMapFields m =
      gridMap(2, 3, 1.0, 10.0, 20.0, true, 0, 0, [](int i, int j) { return static_cast<float>(j * 2 + i); });
  const lava::Grid<double> g = lava::gridFromGridMap(m, "elevation");
  ASSERT_EQ(g.geo.cols, 2);
  ASSERT_EQ(g.geo.rows, 3);
  EXPECT_DOUBLE_EQ(g.geo.x_min, 9.0);
  EXPECT_DOUBLE_EQ(g.geo.y_max, 21.5);
  EXPECT_TRUE(g.geo.crs.empty());
  EXPECT_DOUBLE_EQ(g.at(1, 0), 0.0);  // north-east
  EXPECT_DOUBLE_EQ(g.at(0, 0), 1.0);  // one step along -x: west
  EXPECT_DOUBLE_EQ(g.at(1, 1), 2.0);  // one step along -y: south
  EXPECT_DOUBLE_EQ(g.at(0, 1), 3.0);
  EXPECT_DOUBLE_EQ(g.at(1, 2), 4.0);
  EXPECT_DOUBLE_EQ(g.at(0, 2), 5.0);

  // Scrolled one row along x: buffer row 1 is now the top-left.
  GridMapFields s = m;
  s.outer_start_index = 1;
  const lava::Grid<double> h = lava::gridFromGridMap(s, "elevation");
  EXPECT_DOUBLE_EQ(h.at(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(h.at(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(h.at(1, 2), 5.0);

  // Moved into the map frame by tf's translation, z included.
  const lava::Grid<double> t = lava::gridFromGridMap(m, "elevation", 100.0, -50.0, 2.5);
  EXPECT_DOUBLE_EQ(t.geo.x_min, 109.0);
  EXPECT_DOUBLE_EQ(t.geo.y_max, -28.5);
  EXPECT_DOUBLE_EQ(t.at(0, 2), 7.5);
}

TEST(GridMapLayout, EveryCellLandsWhereGridMapPutsIt) {
  // A tilted plane sampled where grid_map places each buffer cell, for both storage orders and a scrolled buffer:
  // each cell of the grid must hold the plane at its own centre.
  const auto plane = [](double x, double y) { return 1000.0 + 0.5 * (x - 562000.0) - 0.25 * (y - 5116000.0); };
  for (bool column_major : {true, false})
    for (auto start : {std::pair<int, int>{0, 0}, {3, 0}, {0, 5}, {7, 11}}) {
      GridMapFields m = gridMap(12, 17, 0.5, 562003.0, 5116004.0, column_major, start.first, start.second,
                                [](int, int) { return 0.0f; });
      GridMapLayerData& d = m.data[1];
      for (int bi = 0; bi < 12; ++bi)
        for (int bj = 0; bj < 17; ++bj) {
          double x, y;
          gridMapPosition(m, bi, bj, x, y);
          d.data[column_major ? bj * 12 + bi : bi * 17 + bj] = static_cast<float>(plane(x, y));
        }
      const lava::Grid<double> g = lava::gridFromGridMap(m, "elevation");
      ASSERT_EQ(g.geo.cols, 12);
      ASSERT_EQ(g.geo.rows, 17);
      double worst = 0.0;
      for (int r = 0; r < g.geo.rows; ++r)
        for (int c = 0; c < g.geo.cols; ++c)
          worst = std::max(worst, std::abs(g.at(c, r) - plane(g.geo.cellCentreX(c), g.geo.cellCentreY(r))));
      EXPECT_LT(worst, 1e-3) << (column_major ? "column-major" : "row-major") << ", start " << start.first << ", "
                             << start.second;
    }
}

TEST(GridMapLayout, BrokenMapsAreRefusedByName) {
  const GridMapFields good = gridMap(4, 3, 0.2, 0.0, 0.0, true, 0, 0, [](int, int) { return 1.0f; });
  ASSERT_NO_THROW(lava::gridFromGridMap(good, "elevation"));
  const auto err = [](const GridMapFields& m, const std::string& layer = "elevation") {
    return errorOf([&] { lava::gridFromGridMap(m, layer); });
  };
  EXPECT_TRUE(has(err(good, "elevation_inpainted"),
                  "no layer 'elevation_inpainted' (its layers: 'variance', 'elevation'"))
      << err(good, "elevation_inpainted");
  GridMapFields m = good;
  m.resolution = 0.0;
  EXPECT_TRUE(has(err(m), "resolution must be a positive number")) << err(m);
  m = good;
  m.length_y = -1.0;
  EXPECT_TRUE(has(err(m), "length_y must be a positive number")) << err(m);
  m = good;
  m.orientation[2] = std::sin(0.3), m.orientation[3] = std::cos(0.3);
  EXPECT_TRUE(has(err(m), "pose is rotated")) << err(m);
  m = good;
  m.data.pop_back();
  EXPECT_TRUE(has(err(m), "names 2 layers but holds 1 data arrays")) << err(m);
  m = good;
  m.data[1].dims[0].label = "rows";
  EXPECT_TRUE(has(err(m), "layout labels 'rows', 'row_index'")) << err(m);
  m = good;
  m.data[1].dims.pop_back();
  EXPECT_TRUE(has(err(m), "a layout of 1 dimensions")) << err(m);
  m = good;
  m.length_x = 1.0;  // 5 cells of 0.2 m, the layer holds 4
  EXPECT_TRUE(has(err(m), "is 4 x 3 cells, the map's lengths and resolution make 5 x 3")) << err(m);
  m = good;
  m.data[1].data.resize(11);
  EXPECT_TRUE(has(err(m), "holds 11 values, its layout needs 12")) << err(m);
  m = good;
  m.inner_start_index = 3;
  EXPECT_TRUE(has(err(m), "start index (0, 3) lies outside its 4 x 3 cells")) << err(m);
  m = good;
  m.data[1].data[5] = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(has(err(m), "infinite value")) << err(m);
  m = good;
  for (float& v : m.data[1].data) v = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(has(err(m), "holds no finite value")) << err(m);
  // NaN cells are no data, kept as NaN.
  m = good;
  m.data[1].data[0] = std::numeric_limits<float>::quiet_NaN();
  const lava::Grid<double> g = lava::gridFromGridMap(m, "elevation");
  EXPECT_TRUE(std::isnan(g.at(3, 0)));  // buffer (0, 0): the north-east cell
  EXPECT_DOUBLE_EQ(g.at(0, 0), 1.0);
}
