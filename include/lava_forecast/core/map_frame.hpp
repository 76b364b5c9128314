// The node's local map frame: the DEM's CRS moved so that its origin lies on the DEM. ROS keeps many positions in
// float32 (rviz's scene graph, PointCloud2 fields, marker vertices): at UTM's 5 100 000 m a float32 holds half a
// metre, at the few kilometres of a local frame a millimetre. The core and every file keep the DEM's CRS; only
// what the node publishes and receives in the map frame is local, shifted here and nowhere else. ROS-free.
#pragma once

#include <cmath>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// A translation of the DEM's CRS: map = crs - origin, in the CRS's unit [m]. Axes and unit stay the CRS's.
struct MapFrame {
  Vec2 origin;  ///< the map frame's (0, 0) in the DEM's CRS [m]; (0, 0): the map frame is the CRS itself

  /// The frame whose origin is the south-west corner of `dem` (its x_min, yMin()).
  static MapFrame atSouthWest(const RasterGeometry& dem) { return {{dem.x_min, dem.yMin()}}; }

  Vec2 toLocal(const Vec2& crs) const { return {crs.x - origin.x, crs.y - origin.y}; }
  Vec2 toCrs(const Vec2& local) const { return {local.x + origin.x, local.y + origin.y}; }

  /// The same grid with its corners in the other frame: its cells, rows and CRS text unchanged.
  RasterGeometry localGeometry(RasterGeometry g) const {
    g.x_min -= origin.x;
    g.y_max -= origin.y;
    return g;
  }
  RasterGeometry crsGeometry(RasterGeometry g) const {
    g.x_min += origin.x;
    g.y_max += origin.y;
    return g;
  }

  /// Whether a point given in the map frame misses `dem` (in the CRS) but would lie on it were it already in the
  /// CRS: a sender that kept the CRS's coordinates, to be told to use the CRS's frame. False for origin (0, 0).
  bool looksLikeCrs(const Vec2& given, const RasterGeometry& dem) const {
    const Vec2 p = toCrs(given);
    return !dem.contains(p.x, p.y) && dem.contains(given.x, given.y);
  }
};

}  // namespace lava
