// Names of the forecast node's topics, services and parameters (relative: remap them in launch files).
#pragma once

namespace lava::topics {

// Subscribed.
constexpr const char* kTerrain = "terrain";          ///< lava_forecast/TerrainMap: DEM replacement or patch
constexpr const char* kVents = "vents";              ///< lava_forecast/VentObservation

// Published.
constexpr const char* kForecast = "forecast";        ///< lava_forecast/FlowForecast
constexpr const char* kInundation = "inundation";    ///< nav_msgs/OccupancyGrid, latched
constexpr const char* kTerrainMap = "terrain_map";   ///< lava_forecast/TerrainMap, latched: the terrain in use
constexpr const char* kMarkers = "markers";          ///< visualization_msgs/MarkerArray, latched: the last forecast
                                                     ///< (lava surface, legend, vents, isochrones, front)
constexpr const char* kTerrainMarkers = "terrain_markers";  ///< visualization_msgs/MarkerArray, latched: terrain mesh
constexpr const char* kParticles = "particles";      ///< sensor_msgs/PointCloud2: x y z thickness speed
// Diagnostics go to /diagnostics through diagnostic_updater.

// Services, private (~).
constexpr const char* kRunForecast = "run_forecast"; ///< std_srvs/Trigger: start a forecast now
constexpr const char* kReset = "reset";              ///< std_srvs/Trigger: drop vents and lava
constexpr const char* kSaveState = "save_state";     ///< std_srvs/Trigger: write the nowcast's checkpoint now

}  // namespace lava::topics
