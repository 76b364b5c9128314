// The forecast as rviz markers: the terrain as a shaded mesh; the lava surface coloured by thickness,
// with its legend; vents with labels; arrival-time isochrones at round intervals with labels; the front at the
// horizon. Pure conversions from core types, so they are tested without a ROS master. Built in the DEM's CRS and
// moved into the local map frame last, in double: rviz holds vertices in float32.
#pragma once

#include <string>
#include <vector>

#include <ros/time.h>
#include <visualization_msgs/MarkerArray.h>

#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {
namespace rosviz {

/// Vertex budgets: rviz draws a few 1e5 triangles smoothly; the St Helens crop has 1.5e5 cells.
constexpr std::size_t kTerrainVertices = 60000;
constexpr std::size_t kLavaVertices = 60000;

struct VentLabel {
  std::string id;
  Vec2 position;  ///< [m]
  double rate;    ///< [m3/s]
};

/// What one forecast's markers are built from.
struct ForecastView {
  const Terrain* terrain = nullptr;
  const ForecastFields* fields = nullptr;  ///< on the terrain's grid
  double threshold = 0.1;                  ///< inundation thickness [m]: the front's and the mesh's edge
  double horizon = 0.0;                    ///< forecast length [s]: isochrones run up to it
  std::vector<VentLabel> vents;  ///< positions in the DEM's CRS, as the terrain's
  std::string frame = "map";
  MapFrame map;                  ///< the frame's origin: every marker is moved into it
  ros::Time stamp;
};

/// The terrain mesh (namespace "terrain"), grey by hillshade, in the map frame `map`, preceded by a DELETEALL of its
/// own namespace's topic: publish it on a latched topic of its own, as it changes only with the terrain.
visualization_msgs::MarkerArray terrainMarkers(const Terrain& terrain, const std::string& frame, const ros::Time& stamp,
                                               const MapFrame& map, std::size_t max_vertices = kTerrainVertices);

/// One forecast: DELETEALL, then namespaces "lava_surface", "legend", "vents", "vent_labels", "isochrones",
/// "isochrones_labels" and "front". Lines and labels float 2 m above the lava surface.
visualization_msgs::MarkerArray forecastMarkers(const ForecastView& view);

}  // namespace rosviz
}  // namespace lava
