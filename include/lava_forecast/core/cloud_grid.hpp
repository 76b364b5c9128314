// Terrain from a point cloud (a photogrammetry or lidar survey): the points gridded onto the DEM's own cells, each
// cell taking the median elevation of the points that fall in it. The median, not the mean: a few outliers in a
// cell (vegetation, a bird, a multipath return) do not move it, and a cell needs a minimum number of points before
// it is trusted at all, so that one stray return cannot become terrain. Cells without enough points keep the DEM.
// ROS-free: the node decodes a sensor_msgs/PointCloud2 into points in its map frame (the DEM's CRS) and hands the
// result to the terrain update (core/terrain_update.hpp) as a patch.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"

namespace lava {

/// One point in the map frame: x, y in the DEM's CRS [m], z the elevation in the DEM's vertical datum [m].
struct CloudPoint {
  double x = 0.0, y = 0.0, z = 0.0;
};

struct CloudGridOptions {
  /// Points a cell needs for its median to replace the DEM there, >= 1.
  int min_points = 3;
};

/// A cloud on the DEM's cells.
struct CloudGrid {
  /// The smallest window of DEM cells (aligned with them, the DEM's CRS) holding every point on the DEM: the
  /// median elevation [m] where a cell has at least min_points points, NaN elsewhere (those cells keep the DEM).
  Grid<double> grid;
  std::size_t points = 0;  ///< in the cloud
  std::size_t finite = 0;  ///< with finite x, y and z
  std::size_t on_dem = 0;  ///< finite and inside the DEM's extent
  std::size_t cells = 0;   ///< cells with a median (at least min_points points)
  /// "12000 points (11800 finite, 11500 on the terrain) gridded onto 400 cells of 30 m (min 3 points a cell)".
  std::string describe(const CloudGridOptions& o) const;
};

/// `points` gridded onto the cells of `dem` by the median z of the points in each cell (the mean of the two middle
/// values for an even count); points with a non-finite coordinate and points off the DEM are ignored. Throws
/// InputError naming the problem: options.min_points < 1, an empty cloud, no finite point, no finite point on the
/// DEM (with both extents: a cloud in the wrong frame), no cell holding min_points points.
CloudGrid gridCloud(const std::vector<CloudPoint>& points, const RasterGeometry& dem, const CloudGridOptions& options);

}  // namespace lava
