// Conversions between the core types and ROS messages.
//
// Grid convention: the core Grid is in GDAL order (row 0 = northern row, origin = north-west corner); ROS maps
// (nav_msgs/OccupancyGrid, lava_forecast/TerrainMap, FlowForecast) are row-major from info.origin, the
// lower-left (south-west) corner, row 0 = southern row. Every converter here flips the rows.
//
// Frames: the core works in the DEM's CRS; what the node publishes is in its local map frame (core/map_frame.hpp),
// so every converter of an output takes the MapFrame and moves positions by it. Inputs are moved into the CRS by
// the transform they are given (map_frame_tf.hpp's crsFrom).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <lava_forecast/FlowForecast.h>
#include <lava_forecast/TerrainMap.h>
#include <lava_forecast/VentObservation.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/LinearMath/Transform.h>

#include "lava_forecast/core/cloud_grid.hpp"
#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/map_georef.hpp"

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
/// The map as it arrived, for io/map_georef.hpp's placeMap: elevationFromMsg(m) (its crs in geo.crs), the vertical
/// datum and the replace flag. Throws as elevationFromMsg does.
IncomingMap incomingMapFromMsg(const lava_forecast::TerrainMap& m);
/// The terrain in the map frame `map` (its corner moved there), with the DEM's crs: the CRS whose axes and unit the
/// map frame has.
lava_forecast::TerrainMap terrainToMsg(const Terrain& t, const std::string& frame, const ros::Time& stamp,
                                       const MapFrame& map);

/// One vent observation in the DEM's CRS, at `time` [s]: the message's temperature 0 (not observed) becomes NaN.
/// Its position is moved by `to_crs` (its frame into the DEM's CRS). A geographic observation is placed by
/// `from_wgs84` (WGS 84 longitude/latitude into the DEM's CRS) and ignores `to_crs`; without `from_wgs84` (the DEM
/// names no CRS) it is refused, as is a latitude or longitude off the globe.
/// Otherwise throws InputError only for an active vent's temperature of NaN, which the message cannot mean (0 is
/// "not observed"); the values are checked by the nowcast's inputs (core/nowcaster.hpp, checkObservation), once.
VentObservation ventFromMsg(const lava_forecast::VentObservation& m, const tf2::Transform& to_crs, double time,
                            const CrsTransform* from_wgs84 = nullptr);

/// The points of a sensor_msgs/PointCloud2 in the DEM's CRS: its x, y and z fields (FLOAT32 or FLOAT64, in the
/// message's byte order, at any offsets within point_step, rows padded to any row_step) moved by `to_crs`
/// (rotation and translation, in double: a float32 cloud in a local frame keeps its precision in UTM). Points with
/// a NaN or infinite coordinate are kept (gridCloud skips them), whatever is_dense says. Throws InputError naming
/// the problem: no x, y or z field, a field of another datatype or with count > 1, a field that overruns
/// point_step, row_step < width * point_step, data shorter than height * row_step.
std::vector<CloudPoint> cloudPointsFromMsg(const sensor_msgs::PointCloud2& m, const tf2::Transform& to_crs);

/// The forecast layers and budget as a message. inundation_probability is the ensemble's when one is given, else
/// 1 where max_thickness >= threshold and 0 elsewhere (one deterministic run); NaN on no data. The ensemble's
/// percentile layers, members and seed come with it. info.origin is in the map frame `map`. header and horizon
/// are left to the caller.
lava_forecast::FlowForecast forecastToMsg(const ForecastFields& f, const ForecastSummary& s, double threshold,
                                          const MapFrame& map, const EnsembleResult* ensemble = nullptr);

/// 100 where `thickness` >= threshold, 0 below, -1 where NaN (no data); info.origin in the map frame `map`.
nav_msgs::OccupancyGrid occupancyFromThickness(const Grid<float>& thickness, double threshold,
                                               const std::string& frame, const ros::Time& stamp, const MapFrame& map);
/// An ensemble's inundation probability [0..1] as 0-100 (rounded), -1 where NaN (no data); info.origin in `map`.
nav_msgs::OccupancyGrid occupancyFromProbability(const Grid<float>& probability, const std::string& frame,
                                                 const ros::Time& stamp, const MapFrame& map);

}  // namespace lava::rosconv
