// The forecast node's checkpoints (driver/checkpoint.hpp): the nowcast restored from ~checkpoint_file at start and
// written on ~save_state; the worker writes it every ~checkpoint_interval and on shutdown.

#include <filesystem>
#include <string>

#include "forecast_node.hpp"

namespace lava::rosnode {

void ForecastNode::restoreCheckpoint() {
  if (p_.checkpoint_file.empty() || !std::filesystem::exists(p_.checkpoint_file)) return;
  try {
    const lava::RestoredNowcast r = worker_.restore(p_.checkpoint_file);
    inputs_.restore(r.terrain, r.vents);
    ROS_INFO("forecast_node: nowcast restored from %s: time %.1f s, %zu vents", p_.checkpoint_file.c_str(), r.time,
             r.vents.size());
  } catch (const lava::InputError& e) {
    reject("checkpoint", std::string(e.what()) + "; starting clean", false);
  }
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
