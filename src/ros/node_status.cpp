#include "node_status.hpp"

#include "lava_forecast/core/log.hpp"

#include <sstream>

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <ros/console.h>

namespace lava::rosnode {

void logCoreToRosconsole() {
  setLogSink([](LogLevel level, const std::string& m) {
    if (level == LogLevel::Info) ROS_INFO("forecast_node: %s", m.c_str());
    else if (level == LogLevel::Warn) ROS_WARN("forecast_node: %s", m.c_str());
    else ROS_ERROR("forecast_node: %s", m.c_str());
  });
}

void NodeStatus::accepted(const std::string& input) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++accepted_[input];
}

void NodeStatus::rejected(const std::string& input, const std::string& why) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++rejected_[input];
  last_rejection_ = input + ": " + why;
  last_rejection_wall_ = ros::WallTime::now();
}

void NodeStatus::flooded(const std::string& input, const char* what, double rate, const char* param) {
  const ros::WallTime now = ros::WallTime::now();
  std::lock_guard<std::mutex> lk(mutex_);
  ++rejected_[input];
  ++flood_dropped_[input];
  const std::size_t n = ++flood_unlogged_[input];
  std::ostringstream why;
  why << input << ": message flood: more than ~" << param << " = " << rate << " " << what << " a second";
  last_rejection_ = why.str();
  last_rejection_wall_ = now;
  ros::WallTime& last = flood_logged_[input];
  if ((now - last).toSec() >= 1.0) {
    ROS_WARN("forecast_node: %s rejected: message flood: %zu dropped since the last warning (%zu in all), more "
             "than ~%s = %g a second",
             what, n, flood_dropped_[input], param, rate);
    flood_unlogged_[input] = 0;
    last = now;
  }
}

void NodeStatus::failed(const std::string& why) {
  std::lock_guard<std::mutex> lk(mutex_);
  ++failed_;
  last_failed_ = true;
  last_failure_ = why;
}

void NodeStatus::forecast(const ForecastSummary& summary, double stamp, double nowcast_time, double latency,
                          double ensemble_wall) {
  std::lock_guard<std::mutex> lk(mutex_);
  last_ensemble_wall_ = ensemble_wall;
  ++forecasts_;
  last_failed_ = false;
  last_summary_ = summary;
  last_latency_ = latency;
  last_stamp_ = stamp;
  nowcast_time_ = nowcast_time;
}

void NodeStatus::settings(double horizon, int members) {
  std::lock_guard<std::mutex> lk(mutex_);
  horizon_ = horizon;
  members_ = members;
}

std::size_t NodeStatus::count(const std::map<std::string, std::size_t>& m, const char* key) const {
  const auto it = m.find(key);
  return it == m.end() ? 0 : it->second;
}

void NodeStatus::diagnose(diagnostic_updater::DiagnosticStatusWrapper& st) {
  std::lock_guard<std::mutex> lk(mutex_);
  std::size_t rejected = 0;
  for (const auto& kv : rejected_) rejected += kv.second;
  const bool recent_reject = rejected > 0 && (ros::WallTime::now() - last_rejection_wall_).toSec() < 10.0;
  // How far the newest forecast still reaches beyond now [s]; negative once reality has overtaken it.
  const double lead = last_stamp_ + horizon_ - ros::Time::now().toSec();
  using diagnostic_msgs::DiagnosticStatus;
  if (last_failed_) st.summary(DiagnosticStatus::ERROR, "forecast failed: " + last_failure_);
  else if (recent_reject) st.summary(DiagnosticStatus::ERROR, "input rejected: " + last_rejection_);
  else if (forecasts_ == 0) st.summary(DiagnosticStatus::OK, "waiting for the first forecast");
  else if (lead < 0) {  // the newest forecast no longer looks ahead of the flow: the node cannot keep up
    std::ostringstream m;
    m << "falling behind: the last forecast ended " << -lead << " s ago (ROS time)";
    st.summary(DiagnosticStatus::WARN, m.str());
  } else st.summary(DiagnosticStatus::OK, "forecasting");
  st.add("forecasts", forecasts_);
  st.add("failed forecasts", failed_);
  st.add("accepted terrain maps", count(accepted_, "terrain"));
  st.add("accepted vent observations", count(accepted_, "vent"));
  st.add("rejected inputs", rejected);
  st.add("rejected terrain maps", count(rejected_, "terrain"));
  st.add("rejected vent observations", count(rejected_, "vent"));
  st.add("vent observations dropped (flood)", count(flood_dropped_, "vent"));
  st.add("terrain maps dropped (flood)", count(flood_dropped_, "terrain"));
  st.add("last rejection", last_rejection_);
  st.add("horizon [s]", horizon_);
  if (forecasts_ == 0) return;
  st.add("last forecast stamp [s]", last_stamp_);
  st.add("nowcast time [s]", nowcast_time_);
  st.add("backend", last_summary_.backend);
  st.add("particles", last_summary_.particles);
  st.add("forecast wall time [s]", last_summary_.wall_time);
  if (members_ > 0) {
    st.add("ensemble members", members_);
    st.add("ensemble seed", std::to_string(seed_));
    st.add("ensemble wall time [s]", last_ensemble_wall_);
  }
  st.add("speedup [x real time]", last_summary_.wall_time > 0 ? last_summary_.sim_time / last_summary_.wall_time : 0.0);
  st.add("latency [s]", last_latency_);
  st.add("forecast lead [s]", lead);
  st.add("erupted volume [m3]", last_summary_.budget.erupted);
  st.add("volume budget relative error", last_summary_.budget.relativeError());
}

}  // namespace lava::rosnode
