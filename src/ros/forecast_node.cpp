// forecast_node: keeps a nowcast of the lava flow at ROS time and publishes forecasts ahead of it.
//
// The node translates: each message is checked for what only ROS knows (stamp, frame) and converted once into a
// core type; the nowcast's inputs (core/nowcaster.hpp) check it against the newest accepted state and turn it into
// an event. One worker thread applies the queued events in order to the Nowcaster, advances it to ROS time and
// runs a forecast fork. Callbacks never wait for the worker; inputs that arrive during a forecast are taken by the
// next one (one pending forecast at most, no backlog). See docs/ros_node.md.

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PointStamped.h>
#include <lava_forecast/FlowForecast.h>
#include <lava_forecast/LoadTerrain.h>
#include <lava_forecast/TerrainMap.h>
#include <lava_forecast/VentObservation.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2/LinearMath/Transform.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/driver/checkpoint.hpp"
#include "lava_forecast/driver/nowcaster.hpp"
#include "lava_forecast/driver/stamp_check.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/dem_crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/map_georef.hpp"
#include "lava_forecast/ros/topics.hpp"
#include "flood_gate.hpp"
#include "forecast_markers.hpp"
#include "forecast_outputs.hpp"
#include "map_frame_tf.hpp"
#include "node_params.hpp"
#include "node_status.hpp"
#include "ros_conversions.hpp"
#include "terrain_frames.hpp"
#include "tf_wait_queue.hpp"

#ifdef LAVA_HAVE_GRID_MAP_MSGS  // cmake/ros.cmake: only where grid_map_msgs is found
#include <grid_map_msgs/GridMap.h>

#include "grid_map_conversion.hpp"
#endif

namespace {

using lava::rosnode::FloodGate;

constexpr const char* kWhatIfVent = "what_if";  ///< the id of a clicked what-if vent
constexpr std::uint32_t kTerrainWaiting = 8;    ///< TerrainMaps that wait for their frame's transform at once
constexpr const char* kDefaultDem = "data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif";

struct Cancelled {};

lava::rosnode::NodeParams readParams(const ros::NodeHandle& pnh) {
  XmlRpc::XmlRpcValue tree;
  ros::param::get(pnh.getNamespace(), tree);
  lava::rosnode::NodeParams p = lava::rosnode::nodeParams(tree, "the parameters of " + pnh.getNamespace());
  for (const std::string& u : p.unknown)
    ROS_WARN("forecast_node: unknown parameter %s ignored (docs/ros_node.md lists the parameters)", u.c_str());
  if (!p.output_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(p.output_dir, ec);
    if (ec) throw lava::InputError("~output_dir '" + p.output_dir + "' cannot be created: " + ec.message());
  }
  if (p.dem_file.empty()) {  // the bundled DEM, from the package's share folder (devel or install space)
    const std::string pkg = ros::package::getPath("lava_forecast");
    if (pkg.empty())
      throw lava::InputError("~dem_file is not set and the package lava_forecast is not on ROS_PACKAGE_PATH (source "
                             "the setup.bash of its devel or install space) to find the bundled DEM");
    p.dem_file = pkg + "/" + kDefaultDem;
  }
  return p;
}

/// The DEM of ~dem_file in metres (io/dem_crs.hpp: degrees warped to UTM, feet converted), saying what it took.
std::shared_ptr<const lava::Terrain> loadDem(const std::string& path) {
  lava::MetricDem dem = lava::readMetricDem(path);
  if (!dem.note.empty()) ROS_INFO("forecast_node: %s", dem.note.c_str());
  return std::make_shared<const lava::Terrain>(std::move(dem.grid));
}

/// WGS 84 longitude/latitude into the DEM's CRS; none when the DEM names no CRS. Every accepted map is brought into
/// the DEM's CRS (io/map_georef.hpp), so the terrain's CRS never changes and one transform serves the node's life.
std::optional<lava::CrsTransform> wgs84To(const lava::RasterGeometry& dem) {
  if (dem.crs.empty()) return std::nullopt;
  return lava::CrsTransform(lava::Crs::wgs84(), lava::Crs::parse(dem.crs));
}

class ForecastNode {
 public:
  ForecastNode()
      : pnh_("~"), tf_listener_(tf_buffer_), updater_(nh_, pnh_), p_(readParams(pnh_)),
        status_(p_.horizon, p_.scene.ensemble.members, p_.scene.ensemble.seed), vent_gate_(p_.max_vent_rate),
        terrain_gate_(p_.max_terrain_rate),
        inputs_(loadDem(p_.dem_file), p_.scene), from_wgs84_(wgs84To(inputs_.terrain()->geometry())),
        nowcaster_(inputs_.terrain(), p_.scene,
                   [](const std::string& line) { ROS_INFO("forecast_node: %s", line.c_str()); }) {
    lava::rosnode::logCoreToRosconsole();
    const lava::RasterGeometry& g = inputs_.terrain()->geometry();
    ROS_INFO("forecast_node: terrain %s: %d x %d cells of %g m, x %.1f .. %.1f, y %.1f .. %.1f", p_.dem_file.c_str(),
             g.cols, g.rows, g.dx, g.x_min, g.xMax(), g.yMin(), g.y_max);
    frames_.map_frame = p_.map_frame;
    frames_.crs_frame = p_.crs_frame;
    frames_.map = p_.map_origin ? lava::MapFrame{*p_.map_origin} : lava::MapFrame::atSouthWest(g);
    publishMapFrame();
    forecast_pub_ = nh_.advertise<lava_forecast::FlowForecast>(lava::topics::kForecast, 1, true);
    inundation_pub_ = nh_.advertise<nav_msgs::OccupancyGrid>(lava::topics::kInundation, 1, true);
    terrain_pub_ = nh_.advertise<lava_forecast::TerrainMap>(lava::topics::kTerrainMap, 1, true);
    markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>(
        lava::topics::kMarkers, 1, [this](const ros::SingleSubscriberPublisher&) { publishMarkers(); },
        ros::SubscriberStatusCallback(), ros::VoidConstPtr(), true);
    terrain_markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>(
        lava::topics::kTerrainMarkers, 1, [this](const ros::SingleSubscriberPublisher&) { publishTerrainMarkers(); },
        ros::SubscriberStatusCallback(), ros::VoidConstPtr(), true);
    particles_pub_ = nh_.advertise<sensor_msgs::PointCloud2>(lava::topics::kParticles, 1);
    // Subscriber queues hold a burst of the flood gate's size (~max_terrain_rate 10, ~max_vent_rate 100 a second
    // by default): what overflows a roscpp queue is dropped before any callback can count it. With 2 maps, a
    // burst of 10 malformed maps lost 2 unseen in the short soak (test_soak.py).
    terrain_sub_ = nh_.subscribe(lava::topics::kTerrain, 16, &ForecastNode::onTerrain, this);
    terrain_wait_ = std::make_unique<lava::rosnode::TfWaitQueue<lava_forecast::TerrainMap>>(
        nh_, tf_buffer_, p_.map_frame, kTerrainWaiting, p_.tf_wait,
        [this](const lava_forecast::TerrainMap::ConstPtr& m) { onTerrainTransformed(m); },
        [this](const lava_forecast::TerrainMap::ConstPtr&, const std::string& why) { reject("terrain", why); });
    vents_sub_ = nh_.subscribe(lava::topics::kVents, 50, &ForecastNode::onVent, this);
    // Clouds are large and a survey sends few: a short queue keeps the newest.
    cloud_sub_ = nh_.subscribe(lava::topics::kTerrainCloud, 2, &ForecastNode::onCloud, this);
#ifdef LAVA_HAVE_GRID_MAP_MSGS
    grid_map_sub_ = nh_.subscribe(lava::topics::kTerrainGridMap, 2, &ForecastNode::onGridMap, this);
#endif
    if (p_.what_if_rate > 0) {
      what_if_pub_ = nh_.advertise<lava_forecast::FlowForecast>(lava::topics::kWhatIfForecast, 2);
      what_if_markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>(lava::topics::kWhatIfMarkers, 1, true);
      clicked_sub_ = nh_.subscribe(lava::topics::kClickedPoint, 4, &ForecastNode::onClickedPoint, this);
      ROS_INFO("forecast_node: a click on %s (rviz's Publish Point) forecasts a what-if vent of %g m3/s on %s",
               lava::topics::kClickedPoint, p_.what_if_rate, what_if_pub_.getTopic().c_str());
    }
    run_srv_ = pnh_.advertiseService(lava::topics::kRunForecast, &ForecastNode::onRunForecast, this);
    reset_srv_ = pnh_.advertiseService(lava::topics::kReset, &ForecastNode::onReset, this);
    load_srv_ = pnh_.advertiseService(lava::topics::kLoadTerrain, &ForecastNode::onLoadTerrain, this);
    save_srv_ = pnh_.advertiseService(lava::topics::kSaveState, &ForecastNode::onSaveState, this);
    restoreCheckpoint();

    publishTerrain();

    updater_.setHardwareID(std::string("lava_forecast/") + lava::toString(p_.scene.solver.backend));
    updater_.add("forecast", &status_, &lava::rosnode::NodeStatus::diagnose);
    diag_timer_ =
        nh_.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_.force_update(); });
    if (p_.forecast_period > 0)
      period_timer_ = nh_.createTimer(ros::Duration(p_.forecast_period), [this](const ros::TimerEvent&) {
        request("period");
      });
    worker_ = std::thread([this] { workerLoop(); });
  }

  ~ForecastNode() {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (worker_.joinable()) worker_.join();
    saveCheckpoint("shutdown");  // the worker has stopped: the nowcast is this thread's now
  }

 private:
  // --------------------------------------------------------------------------------------------- rejects --
  /// Logs and counts a rejected input. `spinner`: called from the ROS spinner thread (the updater is not
  /// thread-safe, so the worker leaves the next diagnostics to the 1 Hz timer).
  void reject(const std::string& input, const std::string& why, bool spinner = true) {
    ROS_ERROR("forecast_node: %s rejected: %s", input.c_str(), why.c_str());
    status_.rejected(input, why);
    if (spinner) updater_.force_update();
  }

  /// The transform from `frame` into the map frame (identity for it or an empty frame) at `stamp` (zero: the
  /// latest), waiting up to `wait` of wall time for it to arrive; InputError otherwise. The wait is on wall time:
  /// tf2's own timeout runs on ROS time, which never passes under a frozen sim clock.
  tf2::Transform frameTransform(const std::string& frame, const ros::Time& stamp = ros::Time(0),
                                const ros::WallDuration& wait = ros::WallDuration(0)) {
    if (frame.empty() || frame == p_.map_frame) return tf2::Transform::getIdentity();
    const ros::WallTime until = ros::WallTime::now() + wait;
    while (!tf_buffer_.canTransform(p_.map_frame, frame, stamp) && ros::WallTime::now() < until)
      ros::WallDuration(0.01).sleep();
    try {
      const geometry_msgs::TransformStamped ts = tf_buffer_.lookupTransform(p_.map_frame, frame, stamp);
      const auto& t = ts.transform.translation;
      const auto& q = ts.transform.rotation;
      return tf2::Transform(tf2::Quaternion(q.x, q.y, q.z, q.w), tf2::Vector3(t.x, t.y, t.z));
    } catch (const tf2::TransformException& e) {
      throw lava::InputError("unknown frame '" + frame + "' (not '" + p_.map_frame + "' and no tf2 transform: " +
                             e.what() + ")");
    }
  }

  /// ROS time at which a message stamped `stamp` takes effect [s] (driver/stamp_check.hpp): a zero stamp and one
  /// older than ~max_past_stamp mean now; InputError when it is too far in the future.
  double stampTime(const ros::Time& stamp) {
    const double now = ros::Time::now().toSec();
    const std::string back = clock_watch_.observe(now);
    if (!back.empty()) ROS_WARN("forecast_node: %s", back.c_str());
    const lava::StampedTime t =
        lava::stampedTime(stamp.toSec(), now, lava::StampLimits{p_.max_future_stamp, p_.max_past_stamp});
    if (t.clamped) ROS_WARN_THROTTLE(10.0, "forecast_node: %s", t.warning.c_str());
    return t.time;
  }

  /// The map frame (crs_frame -> map_frame = the origin) on /tf_static, and in the node's own buffer at once: an
  /// input in crs_frame, or in a frame below it, is then never refused for a transform still on its way.
  void publishMapFrame() {
    const geometry_msgs::TransformStamped t =
        lava::rosconv::mapFrameTransform(frames_.map, p_.crs_frame, p_.map_frame, ros::Time::now());
    static_tf_.sendTransform(t);
    tf_buffer_.setTransform(t, "forecast_node", true);
    ROS_INFO("forecast_node: frame '%s' is local, its origin at (%.3f, %.3f) of the DEM's CRS, frame '%s' (tf2: "
             "'%s' -> '%s')", p_.map_frame.c_str(), frames_.map.origin.x, frames_.map.origin.y, p_.crs_frame.c_str(),
             p_.crs_frame.c_str(), p_.map_frame.c_str());
  }

  /// For a refused position given in the map frame that would lie on the DEM as CRS coordinates: the hint to send
  /// it in crs_frame; empty otherwise.
  std::string crsHint(const std::string& frame, double x, double y) const {
    if ((!frame.empty() && frame != p_.map_frame) || !frames_.map.looksLikeCrs({x, y}, inputs_.terrain()->geometry()))
      return "";
    return " (its coordinates look like the DEM's CRS: send them in '" + p_.crs_frame + "'; '" + p_.map_frame +
           "' is local)";
  }

  /// A position of the DEM's CRS for the log: in the map frame, and in the CRS.
  std::string where(const lava::Vec2& crs) const {
    const lava::Vec2 l = frames_.map.toLocal(crs);
    char buf[160];
    std::snprintf(buf, sizeof buf, "(%.1f, %.1f) in '%s' = (%.1f, %.1f) in '%s'", l.x, l.y, p_.map_frame.c_str(), crs.x,
                  crs.y, p_.crs_frame.c_str());
    return buf;
  }

  // ------------------------------------------------------------------------------------------- callbacks --
  void onTerrain(const lava_forecast::TerrainMap::ConstPtr& msg) {
    if (!terrain_gate_.admit())
      return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
    try {
      // A map in a frame of tf2's waits for that frame's transform at its stamp: a survey may come before it.
      if (lava::rosconv::needsTf(*msg, frames_, inputs_.terrain()->geometry())) {
        stampTime(msg->header.stamp);  // a stamp too far ahead is refused now, not after the wait
        return terrain_wait_->add(msg);
      }
      applyTerrain(stampTime(msg->header.stamp),
                   lava::rosconv::placeTerrainMsg(*msg, tf2::Transform::getIdentity(), frames_,
                                                  inputs_.terrain()->geometry(), p_.terrain),
                   "terrain");
    } catch (const lava::InputError& e) {
      reject("terrain", e.what());
    }
  }

  /// A TerrainMap whose frame's transform at its stamp has arrived (terrain_wait_).
  void onTerrainTransformed(const lava_forecast::TerrainMap::ConstPtr& msg) {
    try {
      const tf2::Transform to_map = frameTransform(msg->header.frame_id, msg->header.stamp);
      applyTerrain(stampTime(msg->header.stamp),
                   lava::rosconv::placeTerrainMsg(*msg, to_map, frames_, inputs_.terrain()->geometry(), p_.terrain),
                   "terrain in '" + msg->header.frame_id + "'");
    } catch (const lava::InputError& e) {
      reject("terrain", e.what());
    }
  }

  /// A map in the DEM's CRS and the map frame (a TerrainMap, a gridded cloud, a loaded file) as the newest terrain:
  /// checked by the nowcast's inputs, queued for the worker. Throws InputError and changes nothing when refused.
  std::string applyTerrain(double t, lava::PlacedMap placed, const std::string& input) {
    lava::NowcastEvent e;
    const lava::TerrainUpdate u = inputs_.updateTerrain(t, std::move(placed.grid), &e, placed.role);
    const std::string what = u.what + (placed.note.empty() ? "" : " (" + placed.note + ")");
    ROS_INFO("forecast_node: %s: %s", input.c_str(), what.c_str());
    publishTerrain();
    publishTerrainMarkers();
    status_.accepted("terrain");
    push(std::move(e), input);
    return what;
  }

  void onCloud(const sensor_msgs::PointCloud2::ConstPtr& msg) {
    if (!terrain_gate_.admit())
      return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
    try {
      const double t = stampTime(msg->header.stamp);
      // Points keep any rotation: each is moved on its own, at the cloud's stamp (a moving sensor's frame).
      const tf2::Transform tf = frameTransform(msg->header.frame_id, msg->header.stamp, ros::WallDuration(0.2));
      const lava::CloudGrid g =
          lava::gridCloud(lava::rosconv::cloudPointsFromMsg(*msg, lava::rosconv::crsFrom(frames_.map, tf)),
                          inputs_.terrain()->geometry(), p_.cloud);
      lava::PlacedMap placed;
      placed.grid = g.grid;
      placed.role = lava::MapRole::Patch;  // a cloud never replaces the DEM: cells it does not cover keep it
      placed.note = g.describe(p_.cloud);
      applyTerrain(t, std::move(placed), "terrain cloud");
    } catch (const lava::InputError& e) {
      reject("terrain", "terrain cloud: " + std::string(e.what()));
    }
  }

#ifdef LAVA_HAVE_GRID_MAP_MSGS
  /// An elevation map (elevation_mapping's grid_map_msgs/GridMap): its ~terrain/grid_map_layer as a patch.
  void onGridMap(const grid_map_msgs::GridMap::ConstPtr& msg) {
    if (!terrain_gate_.admit())
      return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
    try {
      const std::string& frame = msg->info.header.frame_id;
      const double t = stampTime(msg->info.header.stamp);
      const tf2::Transform tf = frameTransform(frame, msg->info.header.stamp, ros::WallDuration(0.2));
      // Its frame into the DEM's CRS: a translation moves its cells, a turn or tilt resamples them onto the DEM's.
      const lava::RasterGeometry& dem = inputs_.terrain()->geometry();
      lava::PlacedMap placed;
      placed.grid = lava::moveGrid(lava::gridFromGridMap(lava::rosconv::gridMapFieldsFromMsg(*msg), p_.grid_map_layer),
                                   lava::rosconv::rigidFromTf(lava::rosconv::crsFrom(frames_.map, tf)), dem.dx,
                                   dem.x_min, dem.y_max);
      placed.grid.geo.crs = dem.crs;  // tf2's frames share the DEM's CRS
      placed.role = lava::MapRole::Patch;  // an elevation map is local: it never replaces the DEM
      placed.note = "grid map layer '" + p_.grid_map_layer + "' in '" + frame + "'";
      applyTerrain(t, std::move(placed), "terrain grid map");
    } catch (const lava::InputError& e) {
      reject("terrain", "terrain grid map: " + std::string(e.what()));
    }
  }
#endif

  bool onLoadTerrain(lava_forecast::LoadTerrain::Request& req, lava_forecast::LoadTerrain::Response& res) {
    try {
      const lava::RasterGeometry& dem = inputs_.terrain()->geometry();
      lava::PlacedMap placed =
          lava::placeMap(lava::readIncomingRaster(req.path, req.replace, req.vertical_datum), dem, p_.terrain);
      res.message = applyTerrain(ros::Time::now().toSec(), std::move(placed), "load_terrain '" + req.path + "'");
      res.success = true;
    } catch (const lava::InputError& e) {
      reject("terrain", "load_terrain: " + std::string(e.what()));
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  /// An rviz click: a what-if vent of ~what_if/clicked_point_rate there, forecast once beside the current vents.
  void onClickedPoint(const geometry_msgs::PointStamped::ConstPtr& msg) {
    try {
      const tf2::Vector3 p = lava::rosconv::crsFrom(frames_.map, frameTransform(msg->header.frame_id)) *
                             tf2::Vector3(msg->point.x, msg->point.y, msg->point.z);
      lava::VentObservation o;
      o.time = ros::Time::now().toSec();
      o.vent.id = kWhatIfVent;
      o.vent.position = {p.x(), p.y()};
      o.vent.rate = lava::RateSchedule::constant(p_.what_if_rate);
      inputs_.checkWhatIf(o);
      ROS_INFO("forecast_node: what-if vent at %s, %g m3/s: forecast queued", where(o.vent.position).c_str(),
               p_.what_if_rate);
      {
        std::lock_guard<std::mutex> lk(mutex_);
        what_if_ = o;  // the newest click only: an older one still waiting is dropped
      }
      cv_.notify_one();
    } catch (const lava::InputError& e) {
      ROS_WARN("forecast_node: clicked point (%.1f, %.1f) in '%s' refused as a what-if vent: %s%s", msg->point.x,
               msg->point.y, msg->header.frame_id.c_str(), e.what(),
               crsHint(msg->header.frame_id, msg->point.x, msg->point.y).c_str());
    }
  }

  void onVent(const lava_forecast::VentObservation::ConstPtr& msg) {
    if (!vent_gate_.admit()) return status_.flooded("vent", "vent observations", vent_gate_.rate(), "max_vent_rate");
    const std::string who = "vent observation '" + msg->vent_id + "'";
    try {
      const double t = stampTime(msg->header.stamp);
      // A latitude/longitude is absolute: no frame's transform applies to it.
      const tf2::Transform to_crs = msg->geographic ? tf2::Transform::getIdentity()
                                                    : lava::rosconv::crsFrom(frames_.map,
                                                                             frameTransform(msg->header.frame_id));
      const lava::VentObservation o =
          lava::rosconv::ventFromMsg(*msg, to_crs, t, from_wgs84_ ? &*from_wgs84_ : nullptr);
      lava::NowcastEvent e;
      switch (inputs_.observe(o, &e)) {
        case lava::VentChange::NotErupting:
          ROS_WARN("forecast_node: %s: inactive vent that is not erupting, ignored", who.c_str());
          return;
        case lava::VentChange::Unchanged:
          ROS_DEBUG("forecast_node: %s: no change", who.c_str());
          return;
        case lava::VentChange::Stopped:
          ROS_INFO("forecast_node: vent '%s' stopped", o.vent.id.c_str());
          break;
        case lava::VentChange::Started:
          if (o.vent.givenByLonLat())
            ROS_INFO("forecast_node: vent '%s' at latitude %.6f, longitude %.6f = %s: %g m3/s from t = %.3f",
                     o.vent.id.c_str(), o.vent.lonlat.y, o.vent.lonlat.x, where(o.vent.position).c_str(), o.rate(), t);
          else
            ROS_INFO("forecast_node: vent '%s' at %s: %g m3/s from t = %.3f", o.vent.id.c_str(),
                     where(o.vent.position).c_str(), o.rate(), t);
          break;
      }
      status_.accepted("vent");
      setVizVents();
      push(std::move(e), "vent observation");
    } catch (const lava::InputError& e) {
      reject("vent", who + ": " + e.what() +
                         (msg->geographic ? "" : crsHint(msg->header.frame_id, msg->position.x, msg->position.y)));
    }
  }

  bool onRunForecast(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    const bool busy = request("service");
    res.success = true;
    res.message = busy ? "forecast queued: it starts when the running one ends" : "forecast started";
    return true;
  }

  bool onSaveState(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    if (p_.checkpoint_file.empty()) {
      res.success = false;
      res.message = "no ~checkpoint_file is set";
      return true;
    }
    {
      std::lock_guard<std::mutex> lk(mutex_);
      save_now_ = true;
    }
    cv_.notify_one();
    res.success = true;
    res.message = "checkpoint requested: the worker writes " + p_.checkpoint_file + " when its forecast ends";
    return true;
  }

  // ------------------------------------------------------------------------------------------ checkpoints --
  /// At start: the nowcast of the last run, when its checkpoint exists; a bad one is refused by name and the
  /// node starts clean.
  void restoreCheckpoint() {
    if (p_.checkpoint_file.empty() || !std::filesystem::exists(p_.checkpoint_file)) return;
    try {
      nowcaster_.restore(lava::readCheckpoint(p_.checkpoint_file));
      inputs_.restore(nowcaster_.terrain(), nowcaster_.vents());
      ROS_INFO("forecast_node: nowcast restored from %s: time %.1f s, %zu vents", p_.checkpoint_file.c_str(),
               nowcaster_.time(), nowcaster_.vents().size());
    } catch (const lava::InputError& e) {
      reject("checkpoint", std::string(e.what()) + "; starting clean", false);
    }
    last_checkpoint_ = std::chrono::steady_clock::now();
  }
  /// Writes the checkpoint (on the thread that owns the nowcast).
  void saveCheckpoint(const char* why) {
    if (p_.checkpoint_file.empty()) return;
    try {
      lava::writeCheckpoint(p_.checkpoint_file, nowcaster_.snapshot());
      ROS_INFO("forecast_node: checkpoint (%s) written to %s at nowcast time %.1f s", why, p_.checkpoint_file.c_str(),
               nowcaster_.time());
    } catch (const lava::InputError& e) {
      ROS_ERROR("forecast_node: checkpoint (%s) not written: %s", why, e.what());
    }
    last_checkpoint_ = std::chrono::steady_clock::now();
  }
  void checkpointIfDue() {
    const double since = std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint_).count();
    if (p_.checkpoint_interval > 0 && since >= p_.checkpoint_interval) saveCheckpoint("interval");
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    push(inputs_.reset(ros::Time::now().toSec()), "reset");
    setVizVents();
    res.success = true;
    res.message = "vents and lava dropped; the terrain is kept";
    return true;
  }

  /// Queues an event and asks for a forecast.
  void push(lava::NowcastEvent e, const std::string& reason) {
    {
      std::lock_guard<std::mutex> lk(mutex_);
      events_.push_back(std::move(e));
      requested_ = true;
      reason_ = reason;
    }
    cv_.notify_one();
  }
  /// Asks for a forecast; true when one is running (the request waits for it).
  bool request(const std::string& reason) {
    bool busy;
    {
      std::lock_guard<std::mutex> lk(mutex_);
      requested_ = true;
      reason_ = reason;
      busy = busy_;
    }
    cv_.notify_one();
    return busy;
  }

  // ---------------------------------------------------------------------------------------------- worker --
  void workerLoop() {
    while (true) {
      std::deque<lava::NowcastEvent> events;
      std::string reason;
      bool save = false;
      bool forecast = false;
      std::optional<lava::VentObservation> what_if;
      {
        std::unique_lock<std::mutex> lk(mutex_);
        cv_.wait(lk, [this] { return stop_ || requested_ || what_if_ || save_now_; });
        if (stop_) return;
        save = save_now_;
        save_now_ = false;
        if (save && !requested_ && !what_if_) {
          lk.unlock();
          saveCheckpoint("service");
          continue;
        }
        events.swap(events_);
        reason = reason_;
        forecast = requested_;
        what_if.swap(what_if_);
        requested_ = false;
        busy_ = true;
      }
      try {
        cycle(events, reason, forecast);
        if (what_if) runWhatIf(*what_if);
      } catch (const Cancelled&) {
        return;
      } catch (const std::exception& e) {
        ROS_ERROR("forecast_node: forecast failed: %s", e.what());
        status_.failed(e.what());
      }
      if (save) saveCheckpoint("service");
      else checkpointIfDue();
      std::lock_guard<std::mutex> lk(mutex_);
      busy_ = false;
    }
  }

  lava::NowcastProgress cancelHook() {
    return [this](const lava::Progress&) {
      std::lock_guard<std::mutex> lk(mutex_);
      if (stop_ || !ros::ok()) throw Cancelled{};
    };
  }

  /// Applies the events, advances the nowcast to now and, when `forecast`, runs and publishes a forecast.
  void cycle(const std::deque<lava::NowcastEvent>& events, const std::string& reason, bool forecast) {
    const auto wall0 = std::chrono::steady_clock::now();
    for (const lava::NowcastEvent& e : events) {
      try {
        nowcaster_.apply(e, cancelHook());
        if (e.kind == lava::NowcastEvent::Reset) ROS_INFO("forecast_node: reset: vents and lava dropped");
      } catch (const lava::InputError& err) {
        reject(e.input(), err.what(), false);  // the nowcast keeps its last good state
      }
    }
    const double now = ros::Time::now().toSec();
    nowcaster_.catchUp(now, cancelHook());
    if (nowcaster_.time() > now + 60.0)
      ROS_WARN("forecast_node: ROS time (%.3f) is %.0f s behind the nowcast (did the clock jump back? ~reset "
               "restarts the nowcast): forecasting from the nowcast's time", now, nowcaster_.time() - now);
    const double catchup = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!forecast) return;

    const lava::NowcastForecast f = nowcaster_.forecast(cancelHook());
    const ros::Time stamp(f.start);
    const lava::EnsembleResult* members = f.ensemble ? &*f.ensemble : nullptr;
    const double threshold = p_.scene.output.arrival_threshold;
    lava_forecast::FlowForecast msg =
        lava::rosconv::forecastToMsg(f.fields, f.summary, threshold, frames_.map, members);
    lava::rosnode::setForecastVents(msg, f, frames_.map);
    msg.header.stamp = stamp;
    msg.header.frame_id = p_.map_frame;
    msg.info.map_load_time = stamp;
    msg.horizon = p_.horizon;
    // Written before publishing: a listener may stop us.
    if (!p_.output_dir.empty()) {
      try {
        const std::string dir = lava::rosnode::writeForecastFiles(
            {p_.output_dir, static_cast<int>(p_.output_keep), p_.dem_file}, f, threshold, p_.horizon);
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
    }
    publishMarkers();
    const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const lava::ForecastSummary& summary = f.summary;
    ROS_INFO("forecast_node: forecast (%s) from t = %.3f over %g s: %zu particles, erupted %.6g m3 = resident "
             "%.6g + outflow %.6g + solidified %.6g, %.3g s wall (x%.0f real time), catch-up %.3g s, latency %.3g s",
             reason.c_str(), stamp.toSec(), p_.horizon, summary.particles, summary.budget.erupted,
             summary.budget.resident, summary.budget.outflow, summary.budget.solidified, summary.wall_time, msg.speedup,
             catchup, latency);
    if (members)
      ROS_INFO("forecast_node: ensemble of %zu members (seed %llu, %d at a time): %.3g s wall", members->draws.size(),
               static_cast<unsigned long long>(members->seed), members->threads, members->wall_time);
    status_.forecast(summary, stamp.toSec(), nowcaster_.time(), latency, members ? members->wall_time : 0.0);
  }

  /// One what-if forecast from the nowcast (already caught up to now), published on its own topics; the nowcast
  /// and the regular forecasts are untouched.
  void runWhatIf(const lava::VentObservation& o) {
    lava::NowcastForecast f;
    try {
      f = nowcaster_.whatIf(o, cancelHook());
    } catch (const lava::InputError& e) {  // the terrain changed under the click since it was checked
      ROS_WARN("forecast_node: what-if vent at %s refused: %s", where(o.vent.position).c_str(), e.what());
      return;
    }
    const ros::Time stamp(f.start);
    const double threshold = p_.scene.output.arrival_threshold;
    lava_forecast::FlowForecast msg = lava::rosconv::forecastToMsg(f.fields, f.summary, threshold, frames_.map);
    msg.header.stamp = stamp;
    msg.header.frame_id = p_.map_frame;
    msg.info.map_load_time = stamp;
    msg.horizon = p_.horizon;
    what_if_pub_.publish(msg);
    if (what_if_markers_pub_.getNumSubscribers() > 0) {
      lava::rosviz::ForecastView v;
      v.terrain = f.terrain.get();
      v.fields = &f.fields;
      v.threshold = threshold;
      v.horizon = p_.horizon;
      for (const lava::Vent& vent : f.vents) v.vents.push_back({vent.id, vent.position, vent.rate.maxRate()});
      v.frame = p_.map_frame;
      v.map = frames_.map;
      v.stamp = stamp;
      what_if_markers_pub_.publish(lava::rosviz::forecastMarkers(v));
    }
    ROS_INFO("forecast_node: what-if forecast (vent at %s, %g m3/s) from t = %.3f over %g s: erupted "
             "%.6g m3, inundated %.4g km2, %.3g s wall", where(o.vent.position).c_str(), o.rate(),
             stamp.toSec(), p_.horizon, f.summary.budget.erupted, f.summary.inundated_area * 1e-6,
             f.summary.wall_time);
  }

  // ------------------------------------------------------------------------------------------ visualisation --
  /// The vents' labels for the markers, from the accepted inputs (spinner thread).
  void setVizVents() {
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

  /// The last forecast's markers (or the vents alone before the first), built only while someone listens.
  /// Called from the spinner (vents, new subscribers) and from the worker (each forecast).
  void publishMarkers() {
    if (markers_pub_.getNumSubscribers() == 0) return;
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
    v.threshold = p_.scene.output.arrival_threshold;
    v.horizon = p_.horizon;
    v.vents = viz_vents_;
    v.frame = p_.map_frame;
    v.map = frames_.map;
    v.stamp = viz_fields_ ? viz_stamp_ : ros::Time::now();
    markers_pub_.publish(lava::rosviz::forecastMarkers(v));
  }

  /// The terrain in use on `terrain_map`, with the DEM's vertical datum.
  void publishTerrain() {
    lava_forecast::TerrainMap m =
        lava::rosconv::terrainToMsg(*inputs_.terrain(), p_.map_frame, ros::Time::now(), frames_.map);
    m.vertical_datum = p_.terrain.vertical_datum;
    terrain_pub_.publish(m);
  }

  void publishTerrainMarkers() {
    if (terrain_markers_pub_.getNumSubscribers() == 0) return;
    terrain_markers_pub_.publish(
        lava::rosviz::terrainMarkers(*inputs_.terrain(), p_.map_frame, ros::Time::now(), frames_.map));
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  diagnostic_updater::Updater updater_;
  const lava::rosnode::NodeParams p_;
  lava::rosnode::NodeStatus status_;
  ros::Publisher forecast_pub_, inundation_pub_, terrain_pub_, markers_pub_, terrain_markers_pub_, particles_pub_;
  ros::Publisher what_if_pub_, what_if_markers_pub_;
  ros::Subscriber terrain_sub_, vents_sub_, cloud_sub_, clicked_sub_, grid_map_sub_;
  ros::ServiceServer run_srv_, reset_srv_, load_srv_, save_srv_;
  bool save_now_ = false;  ///< ~save_state asked for a checkpoint (under mutex_)
  std::chrono::steady_clock::time_point last_checkpoint_ = std::chrono::steady_clock::now();
  ros::WallTimer diag_timer_;
  ros::Timer period_timer_;

  // Spinner thread only.
  FloodGate vent_gate_, terrain_gate_;
  lava::ClockWatch clock_watch_;
  lava::NowcastInputs inputs_;
  std::optional<lava::CrsTransform> from_wgs84_;  ///< vents given by latitude/longitude into the DEM's CRS
  lava::rosconv::NodeFrames frames_;              ///< the map frame's name and origin, the CRS's frame
  std::unique_ptr<lava::rosnode::TfWaitQueue<lava_forecast::TerrainMap>> terrain_wait_;
  std::chrono::steady_clock::time_point last_vent_markers_;

  // Shared with the worker (mutex_).
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<lava::NowcastEvent> events_;
  bool requested_ = false, busy_ = false, stop_ = false;
  std::string reason_;
  std::optional<lava::VentObservation> what_if_;  ///< the newest click waiting for the worker

  // Worker thread only.
  std::thread worker_;
  lava::Nowcaster nowcaster_;

  // What the markers show (viz_mutex_): set by the spinner (vents) and the worker (each forecast).
  std::mutex viz_mutex_;
  std::vector<lava::rosviz::VentLabel> viz_vents_;
  std::shared_ptr<const lava::ForecastFields> viz_fields_;
  std::shared_ptr<const lava::Terrain> viz_terrain_;
  ros::Time viz_stamp_;

};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "forecast_node");
  try {
    ForecastNode node;
    ros::spin();
  } catch (const lava::InputError& e) {
    ROS_FATAL("forecast_node: %s", e.what());
    return 2;
  } catch (const std::exception& e) {
    ROS_FATAL("forecast_node: internal error: %s", e.what());
    return 1;
  }
  return 0;
}
