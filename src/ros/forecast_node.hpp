// forecast_node: keeps a nowcast of the lava flow at ROS time and publishes forecasts ahead of it.
//
// The node translates: each message is checked for what only ROS knows (stamp, frame) and converted once into a
// core type; the nowcast's inputs (driver/nowcaster.hpp) check it against the newest accepted state and turn it
// into an event for the nowcast's worker (driver/nowcast_worker.hpp), whose thread applies the events, advances
// the nowcast to ROS time and forks the forecasts that the node publishes. Callbacks never wait for the worker.
// See docs/ros_node.md.
//
// The class's members are defined in files by what they handle: forecast_node.cpp (set-up, the map frame, vents,
// what-if clicks, the forecast and reset services), node_terrain.cpp (terrain maps, clouds, grid maps,
// ~load_terrain), node_publish.cpp (forecasts and markers out), node_state.cpp (checkpoints), node_action.cpp
// (the forecast action) and node_reconfigure.cpp (live settings).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <actionlib/server/action_server.h>
#include <boost/thread/recursive_mutex.hpp>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PointStamped.h>
#include <lava_forecast/FlowForecast.h>
#include <lava_forecast/ForecastConfig.h>
#include <lava_forecast/LoadState.h>
#include <lava_forecast/LoadTerrain.h>
#include <lava_forecast/RunForecastAction.h>
#include <lava_forecast/TerrainMap.h>
#include <lava_forecast/VentObservation.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>
#include <tf2/LinearMath/Transform.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "lava_forecast/driver/nowcast_worker.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "lava_forecast/driver/stamp_check.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/map_georef.hpp"
#include "flood_gate.hpp"
#include "forecast_markers.hpp"
#include "node_params.hpp"
#include "node_status.hpp"
#include "terrain_frames.hpp"
#include "tf_wait_queue.hpp"

#ifdef LAVA_HAVE_GRID_MAP_MSGS  // cmake/ros.cmake: only where grid_map_msgs is found
#include <grid_map_msgs/GridMap.h>
#endif

namespace lava::rosnode {

class ForecastNode {
 public:
  ForecastNode();
  /// Stops the worker (which writes the checkpoint) before anything it publishes on goes.
  ~ForecastNode();

 private:
  // ----------------------------------------------------------------------- forecast_node.cpp: inputs --
  /// Logs and counts a rejected input. `spinner`: called from the ROS spinner thread (the updater is not
  /// thread-safe, so the worker leaves the next diagnostics to the 1 Hz timer).
  void reject(const std::string& input, const std::string& why, bool spinner = true);
  /// The transform from `frame` into the map frame (identity for it or an empty frame) at `stamp` (zero: the
  /// latest), waiting up to `wait` of wall time for it to arrive; InputError otherwise. The wait is on wall time:
  /// tf2's own timeout runs on ROS time, which never passes under a frozen sim clock.
  tf2::Transform frameTransform(const std::string& frame, const ros::Time& stamp = ros::Time(0),
                                const ros::WallDuration& wait = ros::WallDuration(0));
  /// ROS time at which a message stamped `stamp` takes effect [s] (driver/stamp_check.hpp): a zero stamp and one
  /// older than ~max_past_stamp mean now; InputError when it is too far in the future.
  double stampTime(const ros::Time& stamp);
  /// The map frame (crs_frame -> map_frame = the origin) on /tf_static, and in the node's own buffer at once: an
  /// input in crs_frame, or in a frame below it, is then never refused for a transform still on its way.
  void publishMapFrame();
  /// For a refused position given in the map frame that would lie on the DEM as CRS coordinates: the hint to send
  /// it in crs_frame; empty otherwise.
  std::string crsHint(const std::string& frame, double x, double y) const;
  /// A position of the DEM's CRS for the log: in the map frame, and in the CRS.
  std::string where(const lava::Vec2& crs) const;
  void onVent(const lava_forecast::VentObservation::ConstPtr& msg);
  /// An rviz click: a what-if vent of ~what_if/clicked_point_rate there, forecast once beside the current vents.
  void onClickedPoint(const geometry_msgs::PointStamped::ConstPtr& msg);
  bool onRunForecast(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);

  // ---------------------------------------------------------------------- node_terrain.cpp: terrain --
  void onTerrain(const lava_forecast::TerrainMap::ConstPtr& msg);
  /// A TerrainMap whose frame's transform at its stamp has arrived (terrain_wait_).
  void onTerrainTransformed(const lava_forecast::TerrainMap::ConstPtr& msg);
  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& msg);
#ifdef LAVA_HAVE_GRID_MAP_MSGS
  /// An elevation map (elevation_mapping's grid_map_msgs/GridMap): its ~terrain/grid_map_layer as a patch.
  void onGridMap(const grid_map_msgs::GridMap::ConstPtr& msg);
#endif
  bool onLoadTerrain(lava_forecast::LoadTerrain::Request& req, lava_forecast::LoadTerrain::Response& res);
  /// A TerrainMap placed on the DEM's grid in the map frame (moved by tf2 when it comes in another frame).
  /// Throws InputError naming the problem.
  lava::PlacedMap placeTerrain(const lava_forecast::TerrainMap& msg);
  /// A map in the DEM's CRS and the map frame (a TerrainMap, a gridded cloud, a loaded file) as the newest terrain:
  /// checked by the nowcast's inputs, queued for the worker. Throws InputError and changes nothing when refused.
  std::string applyTerrain(double t, lava::PlacedMap placed, const std::string& input);
  /// The terrain in use on `terrain_map`, with the DEM's vertical datum.
  void publishTerrain();
  void publishTerrainMarkers();

  // ------------------------------------------------------------- node_publish.cpp: forecasts and markers --
  /// The FlowForecast of `f` in the map frame, stamped with its start; `vents`: with the vents it ran with.
  lava_forecast::FlowForecast forecastMsg(const lava::NowcastForecast& f, bool vents) const;
  /// The worker's forecast (worker thread): the FlowForecast, inundation, particles, files and markers.
  void publishForecast(const lava::NowcastForecast& f, const lava::ForecastCycle& cycle);
  /// A what-if forecast of `o` (worker thread) on what_if/forecast and what_if/markers.
  void publishWhatIf(const lava::NowcastForecast& f, const lava::VentObservation& o);
  /// The vents' labels for the markers, from the accepted inputs (spinner thread).
  void setVizVents();
  /// The last forecast's markers (or the vents alone before the first), built only while someone listens.
  /// Called from the spinner (vents, new subscribers) and from the worker (each forecast). The `flow` frame goes
  /// out every time, on /tf_static (latched: a late rviz gets it).
  void publishMarkers();

  // ------------------------------------------------------------------------ node_state.cpp: checkpoints --
  bool onSaveState(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  /// At start: the nowcast of the last run, when its checkpoint exists; a bad one is refused by name and the
  /// node starts clean.
  void restoreCheckpoint();
  /// ~load_state: the nowcast from a checkpoint (its path, or ~checkpoint_file); refused by name, the state kept.
  bool onLoadState(lava_forecast::LoadState::Request& req, lava_forecast::LoadState::Response& res);
  /// The checkpoint at `path` as the nowcast; the callbacks' inputs follow it. Throws InputError.
  lava::RestoredNowcast loadState(const std::string& path);

  // ------------------------------------------------------------------ node_action.cpp: the forecast action --
  using ForecastAction = actionlib::ActionServer<lava_forecast::RunForecastAction>;
  /// A goal: checked and converted (what-if vents, terrain edit), then run by the worker; a newer one cancels it.
  void onGoal(ForecastAction::GoalHandle gh);
  void onCancel(ForecastAction::GoalHandle gh);
  /// The worker's report of goal `id` (worker thread): the result, or why it was cancelled or refused.
  void goalDone(std::uint64_t id, const lava::NowcastForecast* f, const std::string& why);
  /// Goal `id`'s progress as its feedback (worker thread).
  void goalProgress(std::uint64_t id, const lava::Progress& p);

  // ------------------------------------------------------------------ node_reconfigure.cpp: live settings --
  /// Starts the dynamic_reconfigure server with the settings the node started with.
  void startReconfigure();
  /// New settings: checked, then handed to the worker for the next forecast; the period timer follows at once.
  void onReconfigure(lava_forecast::ForecastConfig& c, std::uint32_t level);
  /// (Re)starts or stops the timer of periodic forecasts [s of ROS time]; 0 = none.
  void setPeriod(double period);

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  diagnostic_updater::Updater updater_;
  const NodeParams p_;
  NodeStatus status_;
  ros::Publisher forecast_pub_, inundation_pub_, terrain_pub_, markers_pub_, terrain_markers_pub_, particles_pub_;
  ros::Publisher what_if_pub_, what_if_markers_pub_;
  /// The node's one /tf_static publisher (under viz_mutex_): each broadcaster latches its own list of transforms,
  /// so a second one in this node would hide the first's from late subscribers. Send every static frame here.
  tf2_ros::StaticTransformBroadcaster static_tf_;
  ros::Subscriber terrain_sub_, vents_sub_, cloud_sub_, clicked_sub_, grid_map_sub_;
  ros::ServiceServer run_srv_, reset_srv_, load_srv_, save_srv_, load_state_srv_;
  ros::WallTimer diag_timer_;
  ros::Timer period_timer_;

  // Spinner thread only.
  FloodGate vent_gate_, terrain_gate_;
  lava::ClockWatch clock_watch_;
  lava::NowcastInputs inputs_;
  std::optional<lava::CrsTransform> from_wgs84_;  ///< vents given by latitude/longitude into the DEM's CRS
  lava::rosconv::NodeFrames frames_;              ///< the map frame's name and origin, the CRS's frame
  std::unique_ptr<TfWaitQueue<lava_forecast::TerrainMap>> terrain_wait_;
  std::chrono::steady_clock::time_point last_vent_markers_;

  // What the markers show (viz_mutex_): set by the spinner (vents) and the worker (each forecast).
  std::mutex viz_mutex_;
  std::vector<lava::rosviz::VentLabel> viz_vents_;
  std::shared_ptr<const lava::ForecastFields> viz_fields_;
  std::shared_ptr<const lava::Terrain> viz_terrain_;
  ros::Time viz_stamp_;
  double viz_threshold_, viz_horizon_;  ///< [m], [s]: the last forecast's (the settings' before the first)

  // The goals the worker runs (goals_mutex_), by the worker's id: each ends once, by whoever takes it out.
  std::mutex goals_mutex_;
  std::map<std::uint64_t, ForecastAction::GoalHandle> goals_;
  std::unique_ptr<ForecastAction> action_;

  // Live settings (spinner thread).
  boost::recursive_mutex reconfigure_mutex_;  // the server's, so that updateConfig() cannot deadlock with a callback
  std::unique_ptr<dynamic_reconfigure::Server<lava_forecast::ForecastConfig>> reconfigure_;
  lava_forecast::ForecastConfig config_;  ///< the settings in use

  /// The nowcast and its thread; its handlers publish through the members above.
  lava::NowcastWorker worker_;
};

}  // namespace lava::rosnode
