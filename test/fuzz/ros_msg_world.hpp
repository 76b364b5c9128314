// What the ROS message fuzz targets share: the bytes as roscpp would hand them over, and a small map for the
// node's checks to run against.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <ros/serialization.h>

#include "lava_forecast/core/terrain.hpp"

namespace lava_fuzz {

/// Deserialises `data` the way roscpp does before a callback runs. False where roscpp would drop the message:
/// the bytes end before the message does (ros::serialization::StreamOverrunException). `bounded` first checks
/// the declared lengths of the message's arrays against the bytes left, since roscpp's vector reader resizes to
/// the declared length before it checks, which would make a 4-byte length allocate up to 16 GB.
template <class M, class Bounded>
bool deserialize(const std::uint8_t* data, std::size_t size, M& m, Bounded&& bounded) {
  try {
    ros::serialization::IStream s(const_cast<std::uint8_t*>(data), static_cast<std::uint32_t>(size));
    if (!bounded(s)) return false;
    ros::serialization::IStream again(const_cast<std::uint8_t*>(data), static_cast<std::uint32_t>(size));
    ros::serialization::deserialize(again, m);
    return true;
  } catch (const ros::serialization::StreamOverrunException&) {
    return false;
  }
}

/// The map the node is running on: 32 x 32 cells of 10 m, a cone centred at (160, 160) [m], one nodata corner.
inline lava::Terrain fuzzWorld() {
  lava::RasterGeometry g;
  g.cols = g.rows = 32;
  g.dx = g.dy = 10.0;
  g.x_min = 0.0;
  g.y_max = 320.0;
  lava::Grid<double> z(g);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      z.at(c, r) = 500.0 - 0.4 * std::hypot(g.cellCentreX(c) - 160.0, g.cellCentreY(r) - 160.0);
  z.at(0, 0) = NAN;
  return lava::Terrain(std::move(z));
}

}  // namespace lava_fuzz
