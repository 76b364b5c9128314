// The forecast node's checkpoints (driver/checkpoint.hpp): the nowcast restored from ~checkpoint_file at start or
// from any checkpoint on ~load_state, and written on ~save_state; the worker writes it every
// ~checkpoint_interval and on shutdown.

#include <filesystem>
#include <string>

#include "forecast_node.hpp"

namespace lava::rosnode {

lava::RestoredNowcast ForecastNode::loadState(const std::string& path) {
  const lava::RestoredNowcast r = worker_.load(path);
  inputs_.restore(r.terrain, r.vents);
  ROS_INFO("forecast_node: nowcast restored from %s: time %.1f s, %zu vents", path.c_str(), r.time, r.vents.size());
  return r;
}

void ForecastNode::restoreCheckpoint() {
  if (p_.checkpoint_file.empty() || !std::filesystem::exists(p_.checkpoint_file)) return;
  try {
    loadState(p_.checkpoint_file);
  } catch (const lava::InputError& e) {
    reject("checkpoint", std::string(e.what()) + "; starting clean", false);
  }
}

bool ForecastNode::onLoadState(lava_forecast::LoadState::Request& req, lava_forecast::LoadState::Response& res) {
  const std::string path = req.path.empty() ? p_.checkpoint_file : req.path;
  if (path.empty()) {
    res.success = false;
    res.message = "no path given and no ~checkpoint_file is set";
    return true;
  }
  try {
    const lava::RestoredNowcast r = loadState(path);
    publishTerrain();
    publishTerrainMarkers();
    setVizVents();
    res.success = true;
    res.message = "nowcast restored from " + path + ": time " + std::to_string(r.time) + " s, " +
                  std::to_string(r.vents.size()) + " vents; a forecast follows";
  } catch (const lava::InputError& e) {
    reject("checkpoint", "load_state: " + std::string(e.what()) + "; the nowcast is kept");
    res.success = false;
    res.message = e.what();
  }
  return true;
}

bool ForecastNode::onSaveState(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  if (!worker_.saveCheckpoint()) {
    res.success = false;
    res.message = "no ~checkpoint_file is set";
    return true;
  }
  res.success = true;
  res.message = "checkpoint requested: the worker writes " + p_.checkpoint_file + " when its forecast ends";
  return true;
}

}  // namespace lava::rosnode
