// Conversions between the core types and ROS messages.
//
// Grid convention: the core Grid is in GDAL order (row 0 = northern row, origin = north-west corner); ROS maps
// (nav_msgs/OccupancyGrid, lava_forecast/TerrainMap, FlowForecast) are row-major from info.origin, the
// lower-left (south-west) corner, row 0 = southern row. Every converter here flips the rows.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <lava_forecast/FlowForecast.h>
#include <lava_forecast/TerrainMap.h>
#include <lava_forecast/VentObservation.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <tf2/LinearMath/Transform.h>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava::rosconv {

/// The core geometry of a ROS map. Throws InputError when width/height are 0, the resolution is not a positive
/// finite number, the origin is not finite, or the origin is rotated (only axis-aligned grids are supported).
RasterGeometry geometryFromInfo(const nav_msgs::MapMetaData& info);
/// info.origin at the south-west corner, identity orientation. RasterGeometry::dx is used as the resolution.
nav_msgs::MapMetaData infoFromGeometry(const RasterGeometry& g, const ros::Time& stamp = ros::Time());

/// Values in ROS order (row 0 = south) from a GDAL-order grid, and back.
std::vector<float> toRosOrder(const Grid<float>& g);
std::vector<float> toRosOrder(const Grid<double>& g);
template <class T>
Grid<T> fromRosOrder(const RasterGeometry& geo, const std::vector<float>& v);

/// The elevation grid of a TerrainMap; throws InputError naming the problem: bad geometry (see
/// geometryFromInfo), elevation length != width * height, any infinite elevation (NaN is no data), no finite
/// elevation.
Grid<double> elevationFromMsg(const lava_forecast::TerrainMap& m);
/// Terrain(elevationFromMsg(m)).
Terrain terrainFromMsg(const lava_forecast::TerrainMap& m);
lava_forecast::TerrainMap terrainToMsg(const Terrain& t, const std::string& frame, const ros::Time& stamp);

/// What a TerrainMap, already in the map frame, makes of the current terrain: a patch merged into it (patchGrid)
/// where the map overlaps it without covering it, else a replacement, which inherits the current CRS when it
/// names none. Throws InputError as elevationFromMsg does. `what` says which, for the log.
struct TerrainUpdate {
  std::shared_ptr<const Terrain> terrain;
  std::string what;
};
TerrainUpdate terrainAfter(const Terrain& current, const lava_forecast::TerrainMap& m);
/// The same from an elevation grid already checked by elevationFromMsg.
TerrainUpdate terrainAfter(const Terrain& current, Grid<double> z);

/// One vent observation, checked and moved into the map frame.
struct VentReading {
  std::string id;
  double x = 0, y = 0;  ///< position in the map frame [m]
  double rate = 0;      ///< effusion rate [m3/s]; 0 for an inactive vent
  bool active = true;
  double temperature = std::numeric_limits<double>::quiet_NaN();  ///< [K]; NaN: not observed (the message's 0)
  double rate_stddev = 0;  ///< one-sigma of the rate [m3/s] (ensembles)
};
/// Throws InputError naming the problem: an empty vent_id, a position that is not finite in the map frame, an
/// active vent's effusion rate or its stddev that is not finite and >= 0, or a temperature that is neither 0 (not observed) nor
/// finite and positive. Whether the vent lies on the map, and above the ambient temperature, is validateScene's
/// and validateVents'.
VentReading ventFromMsg(const lava_forecast::VentObservation& m, const tf2::Transform& to_map);

/// Positive-area intersection of the two extents / `outer` covers `inner` entirely.
bool overlaps(const RasterGeometry& a, const RasterGeometry& b);
bool covers(const RasterGeometry& outer, const RasterGeometry& inner);

/// `base` with the cells whose centres lie inside `patch`'s extent replaced by the patch resampled bilinearly
/// between its cell centres (clamped to the nearest centre within half a cell of the patch's edge). NaN patch
/// cells do not count: the bilinear weights are renormalised over the finite corners, and a cell with no
/// finite corner of positive weight keeps its base value. `changed` (optional) receives the number of cells written.
Grid<double> patchGrid(const Grid<double>& base, const Grid<double>& patch, std::size_t* changed = nullptr);

/// The forecast layers and budget as a message. inundation_probability is the ensemble's when one is given, else
/// 1 where max_thickness >= threshold and 0 elsewhere (one deterministic run); NaN on no data. The ensemble's
/// percentile layers, members and seed come with it. header and horizon are left to the caller.
lava_forecast::FlowForecast forecastToMsg(const ForecastFields& f, const ForecastSummary& s, double threshold,
                                          const EnsembleResult* ensemble = nullptr);

/// 100 where `thickness` >= threshold, 0 below, -1 where NaN (no data).
nav_msgs::OccupancyGrid occupancyFromThickness(const Grid<float>& thickness, double threshold,
                                               const std::string& frame, const ros::Time& stamp);
/// An ensemble's inundation probability [0..1] as 0-100 (rounded), -1 where NaN (no data).
nav_msgs::OccupancyGrid occupancyFromProbability(const Grid<float>& probability, const std::string& frame,
                                                 const ros::Time& stamp);

}  // namespace lava::rosconv
