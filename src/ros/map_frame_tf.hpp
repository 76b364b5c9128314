// The node's local map frame (core/map_frame.hpp) in tf2's terms: the static transform crs_frame -> map_frame that
// the node serves, and transforms into the DEM's CRS for the core, which works in it.
#pragma once

#include <string>

#include <geometry_msgs/TransformStamped.h>
#include <ros/time.h>
#include <tf2/LinearMath/Transform.h>

#include "lava_forecast/core/grid_transform.hpp"
#include "lava_forecast/core/map_frame.hpp"

namespace lava::rosconv {

/// The map frame into the DEM's CRS: a translation by the origin [m].
inline tf2::Transform crsFromMap(const MapFrame& f) {
  return tf2::Transform(tf2::Quaternion::getIdentity(), tf2::Vector3(f.origin.x, f.origin.y, 0.0));
}

/// A frame into the DEM's CRS, from its transform into the map frame (tf2's, in double precision).
inline tf2::Transform crsFrom(const MapFrame& f, const tf2::Transform& to_map) { return crsFromMap(f) * to_map; }

/// The static transform the node broadcasts: parent `crs_frame`, child `map_frame`, translated by the origin, so
/// that tf2 takes a point of the map frame into the CRS's frame and back.
inline geometry_msgs::TransformStamped mapFrameTransform(const MapFrame& f, const std::string& crs_frame,
                                                         const std::string& map_frame, const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = crs_frame;
  t.child_frame_id = map_frame;
  t.transform.translation.x = f.origin.x;
  t.transform.translation.y = f.origin.y;
  t.transform.rotation.w = 1.0;
  return t;
}

/// A tf2 transform as the core's RigidTransform.
inline RigidTransform rigidFromTf(const tf2::Transform& t) {
  RigidTransform r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r.r[i][j] = t.getBasis()[i][j];
    r.t[i] = t.getOrigin()[i];
  }
  return r;
}

}  // namespace lava::rosconv
