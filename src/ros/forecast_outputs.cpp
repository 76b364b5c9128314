#include "forecast_outputs.hpp"

#include <cmath>
#include <sstream>

#include <sensor_msgs/point_cloud2_iterator.h>

#include "lava_forecast/io/forecast_archive.hpp"
#include "lava_forecast/io/forecast_products.hpp"

namespace lava::rosnode {

sensor_msgs::PointCloud2 particleCloud(const ForecastDriver& d, const std::string& frame, const ros::Time& stamp,
                                       const MapFrame& map) {
  const ParticleSet p = d.particles();
  sensor_msgs::PointCloud2 cloud;
  cloud.header.frame_id = frame;
  cloud.header.stamp = stamp;
  sensor_msgs::PointCloud2Modifier mod(cloud);
  // Thermal lava carries a sixth field, its core temperature [K]; isothermal lava has none to show.
  const bool thermal = !p.T.empty();
  using sensor_msgs::PointField;
  if (thermal)
    mod.setPointCloud2Fields(6, "x", 1, PointField::FLOAT32, "y", 1, PointField::FLOAT32, "z", 1, PointField::FLOAT32,
                             "thickness", 1, PointField::FLOAT32, "speed", 1, PointField::FLOAT32,
                             "temperature", 1, PointField::FLOAT32);
  else
    mod.setPointCloud2Fields(5, "x", 1, PointField::FLOAT32, "y", 1, PointField::FLOAT32, "z", 1, PointField::FLOAT32,
                             "thickness", 1, PointField::FLOAT32, "speed", 1, PointField::FLOAT32);
  mod.resize(p.size());
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z"), h(cloud, "thickness"),
      s(cloud, "speed");
  if (thermal) {
    sensor_msgs::PointCloud2Iterator<float> T(cloud, "temperature");
    for (std::size_t i = 0; i < p.size(); ++i, ++T) *T = static_cast<float>(p.T[i]);
  }
  const Terrain& t = d.terrain();
  for (std::size_t i = 0; i < p.size(); ++i, ++x, ++y, ++z, ++h, ++s) {
    const double bed = t.valid(p.x[i], p.y[i]) ? t.height(p.x[i], p.y[i]) : 0.0;
    const Vec2 local = map.toLocal({p.x[i], p.y[i]});  // in double: float32 keeps millimetres only locally
    *x = static_cast<float>(local.x);
    *y = static_cast<float>(local.y);
    *z = static_cast<float>(bed + p.h[i]);
    *h = static_cast<float>(p.h[i]);
    *s = static_cast<float>(std::hypot(p.ux[i], p.uy[i]));
  }
  return cloud;
}

void setForecastVents(lava_forecast::FlowForecast& msg, const NowcastForecast& f, const MapFrame& map) {
  for (const Vent& v : f.vents) {
    geometry_msgs::Point p;
    const Vec2 local = map.toLocal(v.position);
    p.x = local.x;
    p.y = local.y;
    p.z = f.terrain && f.terrain->valid(v.position.x, v.position.y) ? f.terrain->height(v.position.x, v.position.y) : 0.0;
    msg.vent_ids.push_back(v.id);
    msg.vent_positions.push_back(p);
    msg.vent_rates.push_back(v.rate.maxRate());  // the node's vents erupt at one observed rate each
    msg.vent_rate_stddevs.push_back(v.rate_stddev);
  }
}

std::string writeForecastFiles(const ForecastArchiveSettings& archive, const NowcastForecast& f, double threshold,
                               double horizon) {
  ForecastProducts p;
  p.terrain = f.terrain.get();
  p.fields = &f.fields;
  p.ensemble = f.ensemble ? &*f.ensemble : nullptr;
  p.summary = &f.summary;
  p.vents = f.vents;  // the vents this forecast ran with, not the newest ones
  p.threshold = threshold;
  p.horizon = horizon;
  p.start_unix = ros::Time(f.start).toSec();  // as the message's header.stamp
  p.dem_file = archive.dem_file;
  // The ROS side of the forecast: its start (ROS time) and horizon, ahead of the solver's summary.
  std::ostringstream head;
  head.precision(17);
  head << "  \"stamp_s\": " << p.start_unix << ",\n  \"horizon_s\": " << horizon;
  p.summary_head = head.str();
  return archiveForecast(archive.root, p.start_unix, archive.keep,
                         [&](const std::string& dir) { writeForecastProducts(dir, p); });
}

}  // namespace lava::rosnode
