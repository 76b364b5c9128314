// Elevation maps in grid_map's layout (ANYbotics grid_map, as elevation_mapping publishes them) on the node's
// terrain grid. grid_map stores a layer as a matrix whose first index runs along -x and whose second runs along -y
// from the map's top-left corner (its largest x and y), column-major by default, centred on info.pose, and
// scrolled as a circular buffer: buffer cell (outer_start_index, inner_start_index) is the top-left one. The core
// Grid is north-up from the north-west corner. ROS-free: GridMapFields mirrors grid_map_msgs/GridMap field for
// field, so that the conversion is tested without grid_map, which Debian does not package.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// std_msgs/Float32MultiArray.
struct GridMapLayerData {
  struct Dim {
    std::string label;  ///< "column_index" or "row_index"
    std::uint32_t size = 0;
    std::uint32_t stride = 0;
  };
  std::vector<Dim> dims;  ///< layout.dim: [outer, inner]
  std::uint32_t data_offset = 0;
  std::vector<float> data;
};

/// grid_map_msgs/GridMap (with its GridMapInfo).
struct GridMapFields {
  double resolution = 0.0;                  ///< info.resolution [m/cell]
  double length_x = 0.0, length_y = 0.0;    ///< info.length_x, info.length_y [m]
  double position_x = 0.0, position_y = 0.0;  ///< info.pose.position: the map's centre in its frame [m]
  /// info.pose.orientation (x, y, z, w); grid_map itself ignores it, so only the identity is taken.
  double orientation[4] = {0.0, 0.0, 0.0, 1.0};
  std::vector<std::string> layers;
  std::vector<GridMapLayerData> data;  ///< one per layer, in the order of `layers`
  std::uint16_t outer_start_index = 0;  ///< the buffer row of the map's top-left cell
  std::uint16_t inner_start_index = 0;  ///< the buffer column of the map's top-left cell
};

/// The layer named `layer` of `m` as a north-up Grid in the grid map's frame moved by (shift_x, shift_y) [m] (a
/// translation into the map frame), its values + shift_z [m]; NaN (grid_map's invalid cell) stays NaN, no CRS.
/// The grid has round(length_x / resolution) columns (grid_map's x) and round(length_y / resolution) rows.
/// Throws InputError naming the problem: a resolution or length that is not positive and finite, a rotated pose,
/// a layer not in `layers` (the message lists them) or more layers than data arrays, a layout that is neither
/// grid_map's column-major nor its row-major one or whose sizes are not the map's, data shorter than the layout,
/// a start index outside the map, an infinite value, no finite value.
Grid<double> gridFromGridMap(const GridMapFields& m, const std::string& layer, double shift_x = 0.0,
                             double shift_y = 0.0, double shift_z = 0.0);

}  // namespace lava
