// The forecast node's action (~run_forecast_action, lava_forecast/RunForecastAction): one forecast from the
// nowcast with the goal's horizon, members, what-if vents and terrain edit, run by the worker one goal at a time.
// Its feedback is the run's progress; its result the FlowForecast. A goal ends once: the worker's report, a
// cancel of a goal still waiting, or a newer goal takes it out of goals_ and sets its state.

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "forecast_node.hpp"
#include "map_frame_tf.hpp"
#include "ros_conversions.hpp"

namespace lava::rosnode {

namespace {

using Result = lava_forecast::RunForecastResult;

/// Wall time left for the run in progress [s], from its pace so far; -1 before it has simulated anything.
double wallEta(const lava::Progress& p) {
  const double done = p.sim_time - p.start_time;
  if (!(done > 0) || !(p.wall_time > 0)) return -1.0;
  return std::max(0.0, p.wall_time * (p.end_time - p.sim_time) / done);
}

}  // namespace

void ForecastNode::onGoal(ForecastAction::GoalHandle gh) {
  const lava_forecast::RunForecastGoal& g = *gh.getGoal();
  lava::ForecastScenario s;
  try {
    if (!(std::isfinite(g.horizon) && g.horizon >= 0))
      throw lava::InputError("horizon must be >= 0 [s] (0 = the node's)");
    s.horizon = g.horizon;
    s.members = g.members > 0 ? static_cast<int>(g.members) : -1;
    const double now = ros::Time::now().toSec();
    for (const lava_forecast::VentObservation& m : g.what_if_vents) {
      const std::string who = "what-if vent '" + m.vent_id + "'";
      try {
        // As onVent: a latitude/longitude is absolute; a position comes from its frame into the DEM's CRS.
        const tf2::Transform to_crs = m.geographic
                                          ? tf2::Transform::getIdentity()
                                          : lava::rosconv::crsFrom(frames_.map, frameTransform(m.header.frame_id));
        lava::VentObservation o = lava::rosconv::ventFromMsg(m, to_crs, now, from_wgs84_ ? &*from_wgs84_ : nullptr);
        inputs_.checkWhatIf(o);
        s.extra.push_back(std::move(o));
      } catch (const lava::InputError& e) {
        throw lava::InputError(who + ": " + e.what());
      }
    }
    if (!g.terrain_edit.elevation.empty()) {
      try {
        lava::PlacedMap placed = placeTerrain(g.terrain_edit);
        s.map = std::make_shared<const lava::Grid<double>>(std::move(placed.grid));
        s.role = placed.role;
      } catch (const lava::InputError& e) {
        throw lava::InputError("terrain edit: " + std::string(e.what()));
      }
    }
  } catch (const lava::InputError& e) {
    ROS_WARN("forecast_node: forecast goal refused: %s", e.what());
    gh.setRejected(Result(), e.what());
    return;
  }
  gh.setAccepted();
  std::vector<ForecastAction::GoalHandle> replaced;
  {
    std::lock_guard<std::mutex> lk(goals_mutex_);
    for (auto it = goals_.begin(); it != goals_.end();) {  // one goal at a time: a newer one replaces it
      if (worker_.cancelGoal(it->first)) {  // still waiting: dropped, no report follows
        replaced.push_back(it->second);
        it = goals_.erase(it);
      } else {
        ++it;  // running: the worker reports it cancelled within a progress period
      }
    }
  }
  for (ForecastAction::GoalHandle& old : replaced) old.setCanceled(Result(), "cancelled: a newer goal replaced it");
  const bool preemptible = g.preemptible;
  std::lock_guard<std::mutex> lk(goals_mutex_);
  const std::uint64_t id = worker_.runGoal(std::move(s), preemptible);
  goals_[id] = gh;
  ROS_INFO("forecast_node: forecast goal %llu accepted: horizon %g s, %zu what-if vents%s%s",
           static_cast<unsigned long long>(id), g.horizon > 0 ? g.horizon : worker_.settings().horizon,
           g.what_if_vents.size(), g.terrain_edit.elevation.empty() ? "" : ", a terrain edit",
           preemptible ? ", preemptible" : "");
}

void ForecastNode::onCancel(ForecastAction::GoalHandle gh) {
  std::optional<ForecastAction::GoalHandle> dropped;
  {
    std::lock_guard<std::mutex> lk(goals_mutex_);
    for (auto it = goals_.begin(); it != goals_.end(); ++it) {
      if (it->second != gh) continue;
      if (worker_.cancelGoal(it->first)) {  // still waiting: it ends here
        dropped = it->second;
        goals_.erase(it);
      }
      break;  // running: the worker stops it at its next progress report and reports it
    }
  }
  if (dropped) dropped->setCanceled(Result(), "cancelled before it started");
}

void ForecastNode::goalDone(std::uint64_t id, const lava::NowcastForecast* f, const std::string& why) {
  ForecastAction::GoalHandle gh;
  {
    std::lock_guard<std::mutex> lk(goals_mutex_);
    const auto it = goals_.find(id);
    if (it == goals_.end()) return;  // already ended (replaced or cancelled while waiting)
    gh = it->second;
    goals_.erase(it);
  }
  if (!f) {
    ROS_INFO("forecast_node: forecast goal %llu %s", static_cast<unsigned long long>(id), why.c_str());
    if (why.rfind("cancelled", 0) == 0) gh.setCanceled(Result(), why);
    else gh.setAborted(Result(), why);
    return;
  }
  Result r;
  r.forecast = forecastMsg(*f, true);
  ROS_INFO("forecast_node: forecast goal %llu from t = %.3f over %g s: erupted %.6g m3, %.3g s wall",
           static_cast<unsigned long long>(id), f->start, f->horizon, f->summary.budget.erupted,
           f->summary.wall_time);
  gh.setSucceeded(r);
}

void ForecastNode::goalProgress(std::uint64_t id, const lava::Progress& p) {
  ForecastAction::GoalHandle gh;
  {
    std::lock_guard<std::mutex> lk(goals_mutex_);
    const auto it = goals_.find(id);
    if (it == goals_.end()) return;
    gh = it->second;
  }
  lava_forecast::RunForecastFeedback fb;
  fb.simulated = p.sim_time - p.start_time;
  fb.span = p.end_time - p.start_time;
  fb.particles = static_cast<std::uint32_t>(p.particles);
  fb.wall_eta = wallEta(p);
  gh.publishFeedback(fb);
}

}  // namespace lava::rosnode
