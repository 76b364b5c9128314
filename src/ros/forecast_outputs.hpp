// What the node makes of a forecast besides its layers: the vents it ran with, the particle cloud and the files in
// ~output_dir.
#pragma once

#include <string>

#include <lava_forecast/FlowForecast.h>
#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>

#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/nowcaster.hpp"

namespace lava::rosnode {

/// The driver's particles: x y z thickness speed (float32; x, y in the map frame `map`, z = bed + thickness), and
/// temperature [K] when the lava is thermal.
sensor_msgs::PointCloud2 particleCloud(const ForecastDriver& d, const std::string& frame, const ros::Time& stamp,
                                       const MapFrame& map);

/// Fills the message's vent arrays with the vents `f` ran with: ids, positions (in the map frame `map`; z = the
/// terrain's elevation, 0 off it), rates [m3/s] and rate stddevs [m3/s].
void setForecastVents(lava_forecast::FlowForecast& msg, const NowcastForecast& f, const MapFrame& map);

/// What the node's archive of forecasts is: its folder and how many forecasts it keeps (0: all).
struct ForecastArchiveSettings {
  std::string root;
  int keep = 0;
  std::string dem_file;  ///< the node's ~dem_file, for summary.json's provenance
};

/// The forecast's files (io/forecast_products.hpp) in a new folder of the archive (io/forecast_archive.hpp), named
/// by the forecast's start in UTC (ROS time read as Unix time): its summary.json carries the start (ROS time)
/// `stamp_s` and `horizon_s` [s] ahead of the solver's summary. Returns the folder. Throws what writing throws.
std::string writeForecastFiles(const ForecastArchiveSettings& archive, const NowcastForecast& f, double threshold,
                               double horizon);

}  // namespace lava::rosnode
