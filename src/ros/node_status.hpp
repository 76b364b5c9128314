// What the forecast node reports on /diagnostics: counts of inputs accepted, rejected and dropped by a flood
// gate, the last rejection, and the last forecast's figures. Thread-safe: the spinner and the worker both report.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/time.h>

#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava::rosnode {

/// Sends the core's log messages (e.g. a full particle budget) to rosconsole, like the node's own.
void logCoreToRosconsole();

class NodeStatus {
 public:
  /// `horizon` [s]; `members` and `seed`: the ensemble's, members 0 without one.
  NodeStatus(double horizon, int members, std::uint64_t seed) : horizon_(horizon), members_(members), seed_(seed) {}

  void accepted(const std::string& input);
  /// Counts a rejected input ("terrain", "vent", ...) and keeps `why` as the last rejection.
  void rejected(const std::string& input, const std::string& why);
  /// Counts a message dropped by a flood gate of `rate` a second (~`param`). Logs one ROS_WARN a second at most,
  /// with the count since the last one, so that a flood does not flood the log.
  void flooded(const std::string& input, const char* what, double rate, const char* param);
  void failed(const std::string& why);
  /// The live settings' horizon [s] and ensemble members, from the next diagnostics on.
  void settings(double horizon, int members);
  /// A forecast from `stamp` [s]; `nowcast_time` [s]; `latency`, `ensemble_wall` [s] of wall time.
  void forecast(const ForecastSummary& summary, double stamp, double nowcast_time, double latency,
                double ensemble_wall);
  /// The status: ERROR after a failed forecast or for 10 s after a rejection, WARN once the newest forecast no
  /// longer reaches beyond now (ROS time), OK otherwise; and the figures.
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& st);

 private:
  std::size_t count(const std::map<std::string, std::size_t>& m, const char* key) const;

  double horizon_;
  int members_;
  const std::uint64_t seed_;
  std::mutex mutex_;
  std::map<std::string, std::size_t> accepted_, rejected_, flood_dropped_, flood_unlogged_;
  std::map<std::string, ros::WallTime> flood_logged_;
  std::string last_rejection_, last_failure_;
  ros::WallTime last_rejection_wall_;
  bool last_failed_ = false;
  std::size_t forecasts_ = 0, failed_ = 0;
  ForecastSummary last_summary_;
  double last_latency_ = 0.0, last_stamp_ = 0.0, nowcast_time_ = 0.0;
  double last_ensemble_wall_ = 0.0;  ///< [s] of the last forecast's ensemble, 0 without one
};

}  // namespace lava::rosnode
