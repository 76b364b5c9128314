// Regular north-up rasters: the DEM and every output layer share this geometry.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace lava {

/// North-up grid geometry, GDAL order: row 0 is the northern row, column 0 the western one.
/// Cell (c, r) covers x in [x_min + c dx, x_min + (c+1) dx] and y in [y_max - (r+1) dy, y_max - r dy].
struct RasterGeometry {
  int cols = 0;
  int rows = 0;
  double x_min = 0.0;  ///< western edge of column 0 [m]
  double y_max = 0.0;  ///< northern edge of row 0 [m]
  double dx = 1.0;     ///< cell width [m/cell]
  double dy = 1.0;     ///< cell height [m/cell], positive
  std::string crs;     ///< WKT or "EPSG:n"; empty when the input carried none

  double xMax() const { return x_min + cols * dx; }
  double yMin() const { return y_max - rows * dy; }
  double cellArea() const { return dx * dy; }  ///< [m2]
  std::size_t size() const { return static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows); }
  double cellCentreX(int c) const { return x_min + (c + 0.5) * dx; }
  double cellCentreY(int r) const { return y_max - (r + 0.5) * dy; }
  bool contains(double x, double y) const { return x >= x_min && x < xMax() && y > yMin() && y <= y_max; }
  /// Column and row of the cell holding (x, y); undefined outside the extent.
  int colOf(double x) const { return static_cast<int>(std::floor((x - x_min) / dx)); }
  int rowOf(double y) const { return static_cast<int>(std::floor((y_max - y) / dy)); }
  bool sameGrid(const RasterGeometry& o) const {
    return cols == o.cols && rows == o.rows && x_min == o.x_min && y_max == o.y_max && dx == o.dx && dy == o.dy;
  }
};

/// A layer of values on a RasterGeometry, row-major from the north-west corner. NaN means no data.
template <class T>
struct Grid {
  RasterGeometry geo;
  std::vector<T> data;

  Grid() = default;
  explicit Grid(const RasterGeometry& g, T fill = T(0)) : geo(g), data(g.size(), fill) {}
  T& at(int c, int r) { return data[static_cast<std::size_t>(r) * geo.cols + c]; }
  const T& at(int c, int r) const { return data[static_cast<std::size_t>(r) * geo.cols + c]; }
  static Grid filledNaN(const RasterGeometry& g) { return Grid(g, std::numeric_limits<T>::quiet_NaN()); }
};

}  // namespace lava
