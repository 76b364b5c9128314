// The forecast node's private parameters: one list of the node's own (frames, horizon, inputs, outputs), and the
// scene's option sections (lava, thermal, solver, output, ensemble) read by the scene YAML parser
// (io/scene_yaml.hpp), so that keys, defaults, ranges and messages are the CLI's.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <xmlrpcpp/XmlRpcValue.h>

#include "lava_forecast/core/cloud_grid.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/map_georef.hpp"

namespace lava::rosnode {

struct NodeParams {
  /// The options of every forecast; duration = horizon, no vents.
  Scene scene;
  std::string dem_file;        ///< empty: the bundled DEM
  std::string map_frame = "map";  ///< local: the DEM's CRS less map_origin (core/map_frame.hpp)
  std::string crs_frame = "utm";  ///< the DEM's CRS itself, parent of map_frame in tf2; differs from map_frame
  /// ~map_origin [x, y]: the map frame's origin in the DEM's CRS [m]; unset: the DEM's south-west corner.
  std::optional<Vec2> map_origin;
  std::string output_dir;      ///< empty: no files; else the forecast archive's root (io/forecast_archive.hpp)
  double output_keep = 48.0;   ///< forecast folders kept in output_dir, a whole number; 0 = all
  double horizon = 21600.0;          ///< [s]
  double forecast_period = 600.0;    ///< [s]; 0 = only on changes
  double max_future_stamp = 5.0;     ///< [s]
  double max_past_stamp = 3600.0;    ///< older stamps take effect now (driver/stamp_check.hpp) [s]; 0 = no limit
  double max_vent_rate = 100.0;      ///< [1/s]; <= 0 = no limit
  double max_terrain_rate = 10.0;    ///< [1/s]; <= 0 = no limit
  /// The nowcast's checkpoint (driver/checkpoint.hpp): restored at start when the file exists, written every
  /// checkpoint_interval of wall time after a forecast, on ~save_state and on shutdown; empty = none.
  std::string checkpoint_file;
  double checkpoint_interval = 300.0;  ///< [s] of wall time; <= 0 = only on ~save_state and shutdown
  /// ~terrain/assume_dem_crs, ~terrain/vertical_datum, ~terrain/vertical_offset [m]: how maps' CRSs and vertical
  /// datums are checked against the DEM's (io/map_georef.hpp).
  TerrainCrsOptions terrain;
  /// ~terrain/cloud_min_points: points a DEM cell needs before a sensor_msgs/PointCloud2 sets it (core/cloud_grid.hpp).
  CloudGridOptions cloud;
  /// ~terrain/grid_map_layer: the layer of a grid_map_msgs/GridMap that holds the elevation (builds with grid_map).
  std::string grid_map_layer = "elevation";
  /// ~terrain/tf_wait [s] of wall time: how long a TerrainMap waits for its frame's transform at its stamp.
  double tf_wait = 5.0;
  /// ~what_if/clicked_point_rate [m3/s]: the effusion rate of a what-if vent at an rviz /clicked_point; 0 = off.
  double what_if_rate = 0.0;
  /// Parameters that neither list knows, as the node names them ("~solver/cfll"): ignored, to be warned about.
  std::vector<std::string> unknown;
};

/// The parameters from the node's private namespace as one XmlRpc struct (ros::param::get of the namespace; an
/// invalid value reads as no parameters). Node-only parameters keep their defaults; ~backend, ~arrival_threshold
/// and ~monitor_interval are the scene's solver.backend, output.arrival_threshold and output.monitor_interval;
/// ~lava, ~thermal, ~solver and ~ensemble are the scene's sections, with the node's own defaults where they
/// differ (thermal off unless ~thermal/enabled, thermal mu0 = ~lava/viscosity, reference temperature = eruption
/// temperature, ~solver/wall_budget = ~forecast_period unless ~solver/particle_spacing is set). Throws
/// InputError naming the parameter ('~solver/cfl') and `source`. ~terrain/* and ~what_if/* are the node's own too:
/// booleans, strings and numbers, each checked for its range.
NodeParams nodeParams(const XmlRpc::XmlRpcValue& tree, const std::string& source);

}  // namespace lava::rosnode
