// The forecast as rviz markers: the terrain as a shaded mesh; the lava surface coloured by thickness,
// with its legend; vents with labels; arrival-time isochrones at round intervals with labels; the front at the
// horizon; a title with the forecast's UTC start and horizon; and the `flow` frame a view follows. Pure
// conversions from core types, so they are tested without a ROS master. Built in the DEM's CRS and moved into the
// local map frame last, in double: rviz holds vertices in float32.
#pragma once

#include <string>
#include <vector>

#include <geometry_msgs/TransformStamped.h>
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

/// The frame at the flow's focus (flowFrame) that config/rviz/forecast.rviz's Orbit view targets.
constexpr const char* kFlowFrame = "flow";

/// An rviz Orbit view of the focus: the camera stands `distance` from it, at azimuth `yaw` from +x and `pitch`
/// above the horizon, with a vertical field of view `fov`. The title and the legend are laid out on its screen.
struct ViewPose {
  double yaw = 1.5708;       ///< [rad]: 90 deg, from the north (into the breach of the St Helens crater)
  double pitch = 0.55;       ///< [rad]
  double distance = 2000.0;  ///< [m]
  double fov = 0.785398;     ///< [rad]
};
/// config/rviz/forecast.rviz's view (test_forecast_markers checks that the file says the same).
constexpr ViewPose kShippedView{};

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
  MapFrame map;                   ///< the frame's origin: every marker is moved into it
  ros::Time stamp;                ///< the forecast's start: Unix time in the title
  bool has_forecast = true;       ///< false: the vents before the first forecast (the title says so)
  ViewPose view = kShippedView;   ///< the view the title, legend and labels are laid out for
};

/// Where a view of the forecast looks [m] in the DEM's CRS: the centroid of the inundated cells (max thickness >=
/// threshold) at their mean surface elevation; before lava, the vents' mean; with neither, the terrain's centre.
geometry_msgs::Point flowFocus(const ForecastView& v);

/// The `child` frame at flowFocus(v) in v.frame (moved by v.map), a translation stamped v.stamp: an rviz view whose
/// Target Frame it is follows the flow as it grows.
geometry_msgs::TransformStamped flowFrame(const ForecastView& v, const std::string& child = kFlowFrame);

/// The terrain mesh (namespace "terrain"), grey by hillshade, in the map frame `map`, preceded by a DELETEALL of its
/// own namespace's topic: publish it on a latched topic of its own, as it changes only with the terrain.
visualization_msgs::MarkerArray terrainMarkers(const Terrain& terrain, const std::string& frame, const ros::Time& stamp,
                                               const MapFrame& map, std::size_t max_vertices = kTerrainVertices);

/// One forecast: DELETEALL, then namespaces "lava_surface", "legend", "vents", "vent_labels", "isochrones",
/// "isochrones_labels", "front" and "title". Lines float 2 m above the lava surface; each vent has a leader line
/// up to its label ("id: rate m3/s"). The title (the UTC start and horizon, the inundated area) and the legend
/// (swatches of the lava palette, each with its range [m]) are placed for v.view looking at flowFocus(v): the
/// title at the top of its screen, the legend at its right, on a plane between the camera and the focus so that
/// the terrain does not hide them (rviz draws text depth-tested); vent and isochrone labels move a quarter of the
/// way towards that camera, on the same screen spot. Other views see them floating near the flow.
visualization_msgs::MarkerArray forecastMarkers(const ForecastView& view);

}  // namespace rosviz
}  // namespace lava
