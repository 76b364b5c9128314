#include "lava_forecast/core/cloud_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {


std::string CloudGrid::describe(const CloudGridOptions& o) const {
  std::ostringstream s;
  s << points << " points (" << finite << " finite, " << on_dem << " on the terrain) gridded onto " << cells
    << " cells of " << grid.geo.dx << " m (min " << o.min_points << " points a cell)";
  return s.str();
}

CloudGrid gridCloud(const std::vector<CloudPoint>& points, const RasterGeometry& dem, const CloudGridOptions& o) {
  if (o.min_points < 1)
    throw InputError("the minimum number of cloud points a cell needs must be >= 1 (got " +
                     std::to_string(o.min_points) + ")");
  CloudGrid out;
  out.points = points.size();
  if (points.empty()) throw InputError("the point cloud holds no points");

  // Each point on the DEM as (DEM cell index, z), with the extent of the finite points for the messages.
  std::vector<std::pair<std::size_t, double>> cell_z;
  cell_z.reserve(points.size());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  int c_min = dem.cols, c_max = -1, r_min = dem.rows, r_max = -1;
  for (const CloudPoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    ++out.finite;
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
    if (!dem.contains(p.x, p.y)) continue;
    // contains() admits the extent's own edges on one side each; the clamps keep those on their edge cell.
    const int c = std::clamp(dem.colOf(p.x), 0, dem.cols - 1), r = std::clamp(dem.rowOf(p.y), 0, dem.rows - 1);
    c_min = std::min(c_min, c);
    c_max = std::max(c_max, c);
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
    cell_z.emplace_back(static_cast<std::size_t>(r) * dem.cols + c, p.z);
  }
  out.on_dem = cell_z.size();
  if (out.finite == 0)
    throw InputError("the point cloud's " + std::to_string(out.points) +
                     " points are all NaN or infinite: no point has a finite x, y and z");
  if (out.on_dem == 0)
    throw InputError("none of the point cloud's " + std::to_string(out.finite) + " finite points lies on the terrain: "
                     "they span x " + numberText(x0) + " .. " + numberText(x1) + ", y " + numberText(y0) + " .. " + numberText(y1) +
                     ", the terrain x " + numberText(dem.x_min) + " .. " + numberText(dem.xMax()) + ", y " + numberText(dem.yMin()) +
                     " .. " + numberText(dem.y_max) + " (is the cloud in the right frame?)");

  RasterGeometry w = dem;
  w.x_min = dem.x_min + c_min * dem.dx;
  w.y_max = dem.y_max - r_min * dem.dy;
  w.cols = c_max - c_min + 1;
  w.rows = r_max - r_min + 1;
  out.grid = Grid<double>::filledNaN(w);

  // Sorted by cell, then by z: each cell's points are one run, already in order for its median.
  std::sort(cell_z.begin(), cell_z.end());
  std::size_t densest = 0;
  for (std::size_t a = 0; a < cell_z.size();) {
    std::size_t b = a;
    while (b < cell_z.size() && cell_z[b].first == cell_z[a].first) ++b;
    const std::size_t n = b - a;
    densest = std::max(densest, n);
    if (n >= static_cast<std::size_t>(o.min_points)) {
      const std::size_t mid = a + n / 2;
      const double median = n % 2 ? cell_z[mid].second : 0.5 * (cell_z[mid - 1].second + cell_z[mid].second);
      const int c = static_cast<int>(cell_z[a].first % dem.cols), r = static_cast<int>(cell_z[a].first / dem.cols);
      out.grid.at(c - c_min, r - r_min) = median;
      ++out.cells;
    }
    a = b;
  }
  if (out.cells == 0)
    throw InputError("no terrain cell holds " + std::to_string(o.min_points) + " of the point cloud's " +
                     std::to_string(out.on_dem) + " points on the terrain (the densest cell holds " +
                     std::to_string(densest) + "): the cloud is too sparse for cells of " + numberText(dem.dx) +
                     " m (~terrain/cloud_min_points sets the minimum)");
  return out;
}

}  // namespace lava
