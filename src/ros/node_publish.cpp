// What the forecast node publishes of a forecast: the FlowForecast, the inundation grid, the particles, the files
// in ~output_dir and the markers; and the same for a what-if forecast on its own topics.

#include <chrono>
#include <string>

#include <lava_forecast/FlowForecast.h>
#include <nav_msgs/OccupancyGrid.h>

#include "forecast_node.hpp"
#include "forecast_outputs.hpp"
#include "ros_conversions.hpp"

namespace lava::rosnode {

lava_forecast::FlowForecast ForecastNode::forecastMsg(const lava::NowcastForecast& f, bool vents) const {
  const ros::Time stamp(f.start);
  lava_forecast::FlowForecast msg = lava::rosconv::forecastToMsg(f.fields, f.summary, f.threshold, frames_.map,
                                                                 f.ensemble ? &*f.ensemble : nullptr);
  if (vents) lava::rosnode::setForecastVents(msg, f, frames_.map);
  msg.header.stamp = stamp;
  msg.header.frame_id = p_.map_frame;
  msg.info.map_load_time = stamp;
  msg.horizon = f.horizon;
  return msg;
}

void ForecastNode::publishForecast(const lava::NowcastForecast& f, const lava::ForecastCycle& cycle) {
  const ros::Time stamp(f.start);
  const lava::EnsembleResult* members = f.ensemble ? &*f.ensemble : nullptr;
  const double threshold = f.threshold;
  const lava_forecast::FlowForecast msg = forecastMsg(f, true);
  // Written before publishing: a listener may stop us.
  if (!p_.output_dir.empty()) {
    try {
      const std::string dir = lava::rosnode::writeForecastFiles(
          {p_.output_dir, static_cast<int>(p_.output_keep), p_.dem_file}, f, threshold, f.horizon);
      ROS_DEBUG("forecast_node: forecast files in %s", dir.c_str());
    } catch (const std::exception& e) {
      ROS_ERROR("forecast_node: ~output_dir: %s", e.what());
    }
  }
  forecast_pub_.publish(msg);
  inundation_pub_.publish(
      members ? lava::rosconv::occupancyFromProbability(members->fields.inundation_probability, p_.map_frame, stamp,
                                                        frames_.map)
              : lava::rosconv::occupancyFromThickness(f.fields.max_thickness, threshold, p_.map_frame, stamp,
                                                      frames_.map));
  if (particles_pub_.getNumSubscribers() > 0)
    particles_pub_.publish(lava::rosnode::particleCloud(*f.driver, p_.map_frame, stamp, frames_.map));  // its start
  {
    std::lock_guard<std::mutex> lk(viz_mutex_);
    viz_fields_ = std::make_shared<const lava::ForecastFields>(f.fields);
    viz_terrain_ = f.terrain;
    viz_stamp_ = stamp;
    viz_threshold_ = threshold;
    viz_horizon_ = f.horizon;
  }
  publishMarkers();
  const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - cycle.started).count();
  const lava::ForecastSummary& summary = f.summary;
  ROS_INFO("forecast_node: forecast (%s) from t = %.3f over %g s: %zu particles, erupted %.6g m3 = resident "
           "%.6g + outflow %.6g + solidified %.6g, %.3g s wall (x%.0f real time), catch-up %.3g s, latency %.3g s",
           cycle.reason.c_str(), stamp.toSec(), f.horizon, summary.particles, summary.budget.erupted,
           summary.budget.resident, summary.budget.outflow, summary.budget.solidified, summary.wall_time, msg.speedup,
           cycle.catch_up, latency);
  if (members)
    ROS_INFO("forecast_node: ensemble of %zu members (seed %llu, %d at a time): %.3g s wall", members->draws.size(),
             static_cast<unsigned long long>(members->seed), members->threads, members->wall_time);
  status_.forecast(summary, stamp.toSec(), cycle.nowcast_time, latency, members ? members->wall_time : 0.0);
}

void ForecastNode::publishWhatIf(const lava::NowcastForecast& f, const lava::VentObservation& o) {
  const ros::Time stamp(f.start);
  const double threshold = f.threshold;
  what_if_pub_.publish(forecastMsg(f, false));
  if (what_if_markers_pub_.getNumSubscribers() > 0) {
    lava::rosviz::ForecastView v;
    v.terrain = f.terrain.get();
    v.fields = &f.fields;
    v.threshold = threshold;
    v.horizon = f.horizon;
    for (const lava::Vent& vent : f.vents) v.vents.push_back({vent.id, vent.position, vent.rate.maxRate()});
    v.frame = p_.map_frame;
    v.map = frames_.map;
    v.stamp = stamp;
    what_if_markers_pub_.publish(lava::rosviz::forecastMarkers(v));
  }
  ROS_INFO("forecast_node: what-if forecast (vent at %s, %g m3/s) from t = %.3f over %g s: erupted "
           "%.6g m3, inundated %.4g km2, %.3g s wall", where(o.vent.position).c_str(), o.rate(),
           stamp.toSec(), f.horizon, f.summary.budget.erupted, f.summary.inundated_area * 1e-6,
           f.summary.wall_time);
}

void ForecastNode::setVizVents() {
  {
    std::lock_guard<std::mutex> lk(viz_mutex_);
    viz_vents_.clear();
    for (const auto& [id, o] : inputs_.vents()) viz_vents_.push_back({id, o.vent.position, o.rate()});
  }
  // Vents may come at 10 Hz, and each rebuild copies the lava surface mesh: at most one rebuild a second from
  // here. Nothing is lost by skipping one: every accepted observation also asks for a forecast, whose markers
  // carry the vents as they are then.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_vent_markers_ < std::chrono::seconds(1)) return;
  last_vent_markers_ = now;
  publishMarkers();
}

void ForecastNode::publishMarkers() {
  std::lock_guard<std::mutex> lk(viz_mutex_);
  lava::rosviz::ForecastView v;
  const std::shared_ptr<const lava::Terrain> terrain = viz_terrain_ ? viz_terrain_ : inputs_.terrain();
  lava::ForecastFields empty;  // before the first forecast: no lava, the vents alone
  if (!viz_fields_) {
    empty.thickness = empty.max_thickness = lava::Grid<float>(terrain->geometry(), 0.0f);
    empty.arrival_time = lava::Grid<float>::filledNaN(terrain->geometry());
  }
  v.terrain = terrain.get();
  v.fields = viz_fields_ ? viz_fields_.get() : &empty;
  v.threshold = viz_threshold_;
  v.horizon = viz_horizon_;
  v.vents = viz_vents_;
  v.frame = p_.map_frame;
  v.map = frames_.map;
  v.stamp = viz_fields_ ? viz_stamp_ : ros::Time::now();
  v.has_forecast = viz_fields_ != nullptr;
  static_tf_.sendTransform(lava::rosviz::flowFrame(v));
  if (markers_pub_.getNumSubscribers() == 0) return;
  markers_pub_.publish(lava::rosviz::forecastMarkers(v));
}

}  // namespace lava::rosnode
