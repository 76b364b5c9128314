// forecast_node: the node's set-up and map frame, its vent and what-if inputs and its forecast and reset services;
// the class and where its other members live: forecast_node.hpp. See docs/ros_node.md.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <lava_forecast/FlowForecast.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/package.h>
#include <visualization_msgs/MarkerArray.h>

#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/io/dem_crs.hpp"
#include "lava_forecast/ros/topics.hpp"
#include "forecast_node.hpp"
#include "map_frame_tf.hpp"
#include "ros_conversions.hpp"

namespace {

constexpr const char* kWhatIfVent = "what_if";  ///< the id of a clicked what-if vent
constexpr std::uint32_t kTerrainWaiting = 8;    ///< TerrainMaps that wait for their frame's transform at once
constexpr const char* kDefaultDem = "data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif";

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

}  // namespace

namespace lava::rosnode {

ForecastNode::ForecastNode()
    : pnh_("~"), tf_listener_(tf_buffer_), updater_(nh_, pnh_), p_(readParams(pnh_)),
      status_(p_.horizon, p_.scene.ensemble.members, p_.scene.ensemble.seed), vent_gate_(p_.max_vent_rate),
      terrain_gate_(p_.max_terrain_rate),
      inputs_(loadDem(p_.dem_file), p_.scene), from_wgs84_(wgs84To(inputs_.terrain()->geometry())),
      viz_threshold_(p_.scene.output.arrival_threshold), viz_horizon_(p_.horizon),
      worker_(inputs_.terrain(), p_.scene, [] { return ros::Time::now().toSec(); },
              {[this](const lava::NowcastForecast& f, const lava::ForecastCycle& c) { publishForecast(f, c); },
               [this](const lava::NowcastForecast& f, const lava::VentObservation& o) { publishWhatIf(f, o); },
               [this](std::uint64_t id, const lava::NowcastForecast* f, const std::string& why) {
                 goalDone(id, f, why);
               },
               [this](std::uint64_t id, const lava::Progress& p) { goalProgress(id, p); },
               [this](const lava::NowcastEvent& e, const std::string& why) { reject(e.input(), why, false); },
               [this](const std::string& why) { status_.failed(why); },
               [this](const lava::VentObservation& o, const std::string& why) {
                 ROS_WARN("forecast_node: what-if vent at %s refused: %s", where(o.vent.position).c_str(), why.c_str());
               }},
              {p_.checkpoint_file, p_.checkpoint_interval}) {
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
  terrain_wait_ = std::make_unique<TfWaitQueue<lava_forecast::TerrainMap>>(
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
  load_state_srv_ = pnh_.advertiseService(lava::topics::kLoadState, &ForecastNode::onLoadState, this);
  restoreCheckpoint();

  publishTerrain();
  publishMarkers();  // the flow frame from the start: rviz's view targets it

  updater_.setHardwareID(std::string("lava_forecast/") + lava::toString(p_.scene.solver.backend));
  updater_.add("forecast", &status_, &lava::rosnode::NodeStatus::diagnose);
  diag_timer_ =
      nh_.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_.force_update(); });
  setPeriod(p_.forecast_period);
  startReconfigure();
  action_ = std::make_unique<ForecastAction>(
      pnh_, lava::topics::kForecastAction, [this](ForecastAction::GoalHandle gh) { onGoal(gh); },
      [this](ForecastAction::GoalHandle gh) { onCancel(gh); }, false);
  action_->start();
  worker_.start();
}

ForecastNode::~ForecastNode() {
  worker_.stop();
  std::lock_guard<std::mutex> lk(goals_mutex_);
  for (auto& [id, gh] : goals_) gh.setAborted(lava_forecast::RunForecastResult(), "the node is shutting down");
  goals_.clear();
}

void ForecastNode::reject(const std::string& input, const std::string& why, bool spinner) {
  ROS_ERROR("forecast_node: %s rejected: %s", input.c_str(), why.c_str());
  status_.rejected(input, why);
  if (spinner) updater_.force_update();
}

tf2::Transform ForecastNode::frameTransform(const std::string& frame, const ros::Time& stamp,
                                            const ros::WallDuration& wait) {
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

double ForecastNode::stampTime(const ros::Time& stamp) {
  // On sim time an input can come before the first /clock (`rosbag play --clock` publishes a bag's first message
  // before its clock): wait for the clock rather than take the stamp as one in the future.
  if (!ros::Time::isValid()) ros::Time::waitForValid(ros::WallDuration(2.0));
  const double now = ros::Time::now().toSec();
  const std::string back = clock_watch_.observe(now);
  if (!back.empty()) ROS_WARN("forecast_node: %s", back.c_str());
  const lava::StampedTime t =
      lava::stampedTime(stamp.toSec(), now, lava::StampLimits{p_.max_future_stamp, p_.max_past_stamp});
  if (t.clamped) ROS_WARN_THROTTLE(10.0, "forecast_node: %s", t.warning.c_str());
  return t.time;
}

void ForecastNode::publishMapFrame() {
  const geometry_msgs::TransformStamped t =
      lava::rosconv::mapFrameTransform(frames_.map, p_.crs_frame, p_.map_frame, ros::Time::now());
  static_tf_.sendTransform(t);
  tf_buffer_.setTransform(t, "forecast_node", true);
  ROS_INFO("forecast_node: frame '%s' is local, its origin at (%.3f, %.3f) of the DEM's CRS, frame '%s' (tf2: "
           "'%s' -> '%s')", p_.map_frame.c_str(), frames_.map.origin.x, frames_.map.origin.y, p_.crs_frame.c_str(),
           p_.crs_frame.c_str(), p_.map_frame.c_str());
}

std::string ForecastNode::crsHint(const std::string& frame, double x, double y) const {
  if ((!frame.empty() && frame != p_.map_frame) || !frames_.map.looksLikeCrs({x, y}, inputs_.terrain()->geometry()))
    return "";
  return " (its coordinates look like the DEM's CRS: send them in '" + p_.crs_frame + "'; '" + p_.map_frame +
         "' is local)";
}

std::string ForecastNode::where(const lava::Vec2& crs) const {
  const lava::Vec2 l = frames_.map.toLocal(crs);
  char buf[160];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f) in '%s' = (%.1f, %.1f) in '%s'", l.x, l.y, p_.map_frame.c_str(), crs.x,
                crs.y, p_.crs_frame.c_str());
  return buf;
}

void ForecastNode::onClickedPoint(const geometry_msgs::PointStamped::ConstPtr& msg) {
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
    worker_.whatIf(o);  // the newest click only: an older one still waiting is dropped
  } catch (const lava::InputError& e) {
    ROS_WARN("forecast_node: clicked point (%.1f, %.1f) in '%s' refused as a what-if vent: %s%s", msg->point.x,
             msg->point.y, msg->header.frame_id.c_str(), e.what(),
             crsHint(msg->header.frame_id, msg->point.x, msg->point.y).c_str());
  }
}

void ForecastNode::onVent(const lava_forecast::VentObservation::ConstPtr& msg) {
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
    worker_.push(std::move(e), "vent observation", true);  // a running periodic forecast starts over with it
  } catch (const lava::InputError& e) {
    reject("vent", who + ": " + e.what() +
                       (msg->geographic ? "" : crsHint(msg->header.frame_id, msg->position.x, msg->position.y)));
  }
}

bool ForecastNode::onRunForecast(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  const bool busy = worker_.request("service");
  res.success = true;
  res.message = busy ? "forecast queued: it starts when the running one ends" : "forecast started";
  return true;
}

bool ForecastNode::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  worker_.push(inputs_.reset(ros::Time::now().toSec()), "reset");
  setVizVents();
  res.success = true;
  res.message = "vents and lava dropped; the terrain is kept";
  return true;
}

}  // namespace lava::rosnode

int main(int argc, char** argv) {
  ros::init(argc, argv, "forecast_node");
  try {
    lava::rosnode::ForecastNode node;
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
