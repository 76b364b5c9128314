// The forecast node's live settings (dynamic_reconfigure, cfg/Forecast.cfg): horizon, forecast period, arrival
// threshold, ensemble members, particle spacing or wall budget, backend. The worker takes them at its next cycle
// (driver/nowcast_worker.hpp) and keeps the nowcast: a reconfigure loses no particle. A value the core refuses is
// logged by name and the previous settings stay.

#include <string>

#include "forecast_node.hpp"

namespace lava::rosnode {

namespace {

lava_forecast::ForecastConfig configOf(const lava::ForecastSettings& s, double period) {
  lava_forecast::ForecastConfig c;
  c.horizon = s.horizon;
  c.forecast_period = period;
  c.arrival_threshold = s.arrival_threshold;
  c.ensemble_members = s.members;
  c.particle_spacing = s.particle_spacing;
  c.wall_budget = s.wall_budget;
  c.backend = lava::toString(s.backend);
  return c;
}

lava::Backend backendOf(const std::string& name) {
  if (name == "auto") return lava::Backend::Auto;
  if (name == "cpu") return lava::Backend::Cpu;
  if (name == "cuda") return lava::Backend::Cuda;
  throw lava::InputError("backend must be auto, cpu or cuda (got '" + name + "')");
}

}  // namespace

void ForecastNode::startReconfigure() {
  config_ = configOf(worker_.settings(), p_.forecast_period);
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<lava_forecast::ForecastConfig>>(reconfigure_mutex_, pnh_);
  // The server starts from the parameter server's values under its names; the node's ~ parameters, as read at
  // start (node_params.cpp), are what it runs with.
  reconfigure_->updateConfig(config_);
  reconfigure_->setCallback([this](lava_forecast::ForecastConfig& c, std::uint32_t level) { onReconfigure(c, level); });
}

void ForecastNode::onReconfigure(lava_forecast::ForecastConfig& c, std::uint32_t) {
  lava::ForecastSettings s = worker_.settings();
  try {
    s.horizon = c.horizon;
    s.arrival_threshold = c.arrival_threshold;
    s.members = c.ensemble_members;
    s.backend = backendOf(c.backend);
    // A spacing chosen by hand and a wall budget that would choose one exclude each other: the spacing wins.
    if (c.particle_spacing > 0 && c.particle_spacing != config_.particle_spacing) c.wall_budget = 0.0;
    else if (c.wall_budget > 0 && c.wall_budget != config_.wall_budget) c.particle_spacing = 0.0;
    s.particle_spacing = c.particle_spacing;
    s.wall_budget = c.wall_budget;
    worker_.setSettings(s);
  } catch (const lava::InputError& e) {
    ROS_ERROR("forecast_node: live settings refused: %s; the previous ones stay", e.what());
    c = config_;  // the server publishes what the node runs with
    return;
  }
  if (c.forecast_period != config_.forecast_period) setPeriod(c.forecast_period);
  if (c.horizon != config_.horizon || c.ensemble_members != config_.ensemble_members)
    status_.settings(s.horizon, s.members);
  if (c.horizon != config_.horizon || c.arrival_threshold != config_.arrival_threshold ||
      c.ensemble_members != config_.ensemble_members || c.backend != config_.backend ||
      c.particle_spacing != config_.particle_spacing || c.wall_budget != config_.wall_budget ||
      c.forecast_period != config_.forecast_period)
    ROS_INFO("forecast_node: live settings: horizon %g s, period %g s, arrival threshold %g m, %d members, particle "
             "spacing %g m, wall budget %g s, backend %s: from the next forecast, the nowcast kept",
             c.horizon, c.forecast_period, c.arrival_threshold, c.ensemble_members, c.particle_spacing,
             c.wall_budget, c.backend.c_str());
  config_ = c;
}

void ForecastNode::setPeriod(double period) {
  if (period <= 0) {
    period_timer_.stop();
    return;
  }
  if (period_timer_.isValid()) {
    period_timer_.setPeriod(ros::Duration(period));
    period_timer_.start();
    return;
  }
  period_timer_ = nh_.createTimer(ros::Duration(period), [this](const ros::TimerEvent&) {
    worker_.request("period", true);
  });
}

}  // namespace lava::rosnode
