// Names of the forecast node's topics, services and parameters (relative: remap them in launch files).
#pragma once

namespace lava::topics {

// Subscribed.
constexpr const char* kTerrain = "terrain";          ///< lava_forecast/TerrainMap: DEM replacement or patch
constexpr const char* kVents = "vents";              ///< lava_forecast/VentObservation
constexpr const char* kTerrainCloud = "terrain_cloud";  ///< sensor_msgs/PointCloud2: terrain points, gridded as a patch
constexpr const char* kTerrainGridMap = "terrain_grid_map";  ///< grid_map_msgs/GridMap (builds with grid_map only)
/// geometry_msgs/PointStamped from rviz's Publish Point tool: a what-if vent (with ~what_if/clicked_point_rate).
constexpr const char* kClickedPoint = "/clicked_point";

// Published.
constexpr const char* kForecast = "forecast";        ///< lava_forecast/FlowForecast
constexpr const char* kInundation = "inundation";    ///< nav_msgs/OccupancyGrid, latched
constexpr const char* kTerrainMap = "terrain_map";   ///< lava_forecast/TerrainMap, latched: the terrain in use
constexpr const char* kMarkers = "markers";          ///< visualization_msgs/MarkerArray, latched: the last forecast
                                                     ///< (lava surface, legend, vents, isochrones, front)
constexpr const char* kTerrainMarkers = "terrain_markers";  ///< visualization_msgs/MarkerArray, latched: terrain mesh
constexpr const char* kParticles = "particles";      ///< sensor_msgs/PointCloud2: x y z thickness speed
constexpr const char* kWhatIfForecast = "what_if/forecast";  ///< lava_forecast/FlowForecast of a clicked vent
constexpr const char* kWhatIfMarkers = "what_if/markers";    ///< visualization_msgs/MarkerArray, latched: the same
// Diagnostics go to /diagnostics through diagnostic_updater.

// Services, private (~).
constexpr const char* kRunForecast = "run_forecast"; ///< std_srvs/Trigger: start a forecast now
constexpr const char* kReset = "reset";              ///< std_srvs/Trigger: drop vents and lava
constexpr const char* kSaveState = "save_state";     ///< std_srvs/Trigger: write the nowcast's checkpoint now
constexpr const char* kLoadTerrain = "load_terrain"; ///< lava_forecast/LoadTerrain: a raster file as patch or DEM
constexpr const char* kLoadState = "load_state";     ///< lava_forecast/LoadState: the nowcast from a checkpoint

// Action, private (~): lava_forecast/RunForecastAction, one forecast with its own horizon, members, what-if vents
// and terrain edit; feedback while it runs, the FlowForecast as its result.
constexpr const char* kForecastAction = "run_forecast_action";
// Live settings (dynamic_reconfigure, cfg/Forecast.cfg) are served in the node's private namespace.

}  // namespace lava::topics
