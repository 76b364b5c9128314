// What the node makes of a forecast besides its message: the particle cloud and the files in ~output_dir.
#pragma once

#include <string>

#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>

#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/nowcaster.hpp"

namespace lava::rosnode {

/// The driver's particles: x y z thickness speed (float32; z = bed + thickness), and temperature [K] when the
/// lava is thermal.
sensor_msgs::PointCloud2 particleCloud(const ForecastDriver& d, const std::string& frame, const ros::Time& stamp);

/// The forecast's files (io/forecast_products.hpp) in `dir`: its summary.json carries the start (ROS time)
/// `stamp_s` and `horizon_s` [s] ahead of the solver's summary. Throws what writing throws.
void writeForecastFiles(const std::string& dir, const NowcastForecast& f, double threshold, double horizon);

}  // namespace lava::rosnode
