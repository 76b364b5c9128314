// grid_map_msgs/GridMap into core/grid_map_layout.hpp's GridMapFields. A template over the message type: Debian
// packages no grid_map_msgs, so the node subscribes only where it is found at build time, while this conversion
// is compiled and tested here against a type with the message's fields (test/ros/test_grid_map_conversion.cpp).
#pragma once

#include "lava_forecast/core/grid_map_layout.hpp"

namespace lava::rosconv {

/// The fields of a grid_map_msgs/GridMap (or any type with its members: info.{resolution, length_x, length_y,
/// pose}, layers, data (std_msgs/Float32MultiArray), outer_start_index, inner_start_index), copied.
template <class GridMapMsg>
GridMapFields gridMapFieldsFromMsg(const GridMapMsg& m) {
  GridMapFields f;
  f.resolution = m.info.resolution;
  f.length_x = m.info.length_x;
  f.length_y = m.info.length_y;
  f.position_x = m.info.pose.position.x;
  f.position_y = m.info.pose.position.y;
  const auto& q = m.info.pose.orientation;
  f.orientation[0] = q.x;
  f.orientation[1] = q.y;
  f.orientation[2] = q.z;
  f.orientation[3] = q.w;
  f.layers.assign(m.layers.begin(), m.layers.end());
  for (const auto& a : m.data) {
    GridMapLayerData d;
    for (const auto& dim : a.layout.dim) d.dims.push_back({dim.label, dim.size, dim.stride});
    d.data_offset = a.layout.data_offset;
    d.data.assign(a.data.begin(), a.data.end());
    f.data.push_back(std::move(d));
  }
  f.outer_start_index = m.outer_start_index;
  f.inner_start_index = m.inner_start_index;
  return f;
}

}  // namespace lava::rosconv
