// forecast_node: keeps a nowcast of the lava flow at ROS time and publishes forecasts ahead of it.
//
// Inputs are checked in the callbacks (cheap checks only) and queued as events; one worker thread applies the
// events in order to the nowcast ForecastDriver, advances it to ROS time, forks it and runs the fork to
// now + horizon. Callbacks never wait for the worker; inputs that arrive during a forecast are taken by the next
// one (one pending forecast at most, no backlog). See docs/ros_node.md.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <diagnostic_updater/diagnostic_updater.h>
#include <lava_forecast/FlowForecast.h>
#include <lava_forecast/TerrainMap.h>
#include <lava_forecast/VentObservation.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_srvs/Trigger.h>
#include <tf2/LinearMath/Transform.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "lava_forecast/core/log.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/resolution.hpp"
#include "lava_forecast/formats/summary_json.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/map_image.hpp"
#include "lava_forecast/ros/topics.hpp"
#include "forecast_markers.hpp"
#include "ros_conversions.hpp"

namespace {

constexpr const char* kDefaultDem = "data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif";

/// The latest accepted observation of a vent, in ROS time.
struct VentObs {
  std::string id;
  double x = 0, y = 0;
  double rate = 0;   ///< [m3/s]
  double since = 0;  ///< ROS time of the observation [s]
  double temperature = std::numeric_limits<double>::quiet_NaN();  ///< [K]; NaN: ~thermal/eruption_temperature
  double rate_stddev = 0;  ///< [m3/s], the observation's effusion_rate_stddev (ensembles)
};

/// The value of the string parameter `name` among `options` (the first is the default); InputError otherwise.
template <class E>
E chooseParam(const ros::NodeHandle& nh, const std::string& name, std::initializer_list<std::pair<const char*, E>> options) {
  const std::string got = nh.param<std::string>(name, options.begin()->first);
  std::string names;
  for (const auto& [key, value] : options) {
    if (got == key) return value;
    names += (names.empty() ? "" : ", ") + std::string(key);
  }
  throw lava::InputError("~" + name + " must be one of " + names + " (got '" + got + "')");
}

struct Event {
  enum Kind { Terrain, Vents, Reset } kind = Vents;
  double t = 0;  ///< ROS time [s]
  /// The map as it arrived (a patch or a replacement, in the map frame): the worker merges it into its own
  /// terrain. Not the merged terrain, so that a backlog of events holds patches, not copies of the whole DEM.
  std::shared_ptr<const lava::Grid<double>> map;
  std::vector<VentObs> vents;  ///< every active vent after the observation
};

struct Cancelled {};

/// Flood guard of one input topic: a token bucket on wall time (sim time may stand still), at most `rate`
/// messages a second on average with bursts of `rate`. rate <= 0 admits everything.
class FloodGate {
 public:
  explicit FloodGate(double rate = 0.0) : rate_(rate), tokens_(rate), last_(std::chrono::steady_clock::now()) {}
  double rate() const { return rate_; }
  bool admit() {
    if (rate_ <= 0) return true;
    const auto now = std::chrono::steady_clock::now();
    tokens_ = std::min(rate_, tokens_ + rate_ * std::chrono::duration<double>(now - last_).count());
    last_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }

 private:
  double rate_, tokens_;
  std::chrono::steady_clock::time_point last_;
};

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

class ForecastNode {
 public:
  ForecastNode() : pnh_("~"), tf_listener_(tf_buffer_), updater_(nh_, pnh_) {
    // The core's messages (e.g. a full particle budget) go to rosconsole, like the node's own.
    lava::setLogSink([](lava::LogLevel level, const std::string& m) {
      if (level == lava::LogLevel::Info) ROS_INFO("forecast_node: %s", m.c_str());
      else if (level == lava::LogLevel::Warn) ROS_WARN("forecast_node: %s", m.c_str());
      else ROS_ERROR("forecast_node: %s", m.c_str());
    });
    readParams();
    std::string dem = pnh_.param<std::string>("dem_file", "");
    if (dem.empty()) {
      std::string pkg = ros::package::getPath("lava_forecast");
      if (pkg.empty()) pkg = LAVA_SOURCE_DIR;
      dem = pkg + "/" + kDefaultDem;
    }
    terrain_ = std::make_shared<const lava::Terrain>(lava::loadTerrain(dem));
    const lava::RasterGeometry& g = terrain_->geometry();
    ROS_INFO("forecast_node: terrain %s: %d x %d cells of %g m, x %.1f .. %.1f, y %.1f .. %.1f; frame '%s'",
             dem.c_str(), g.cols, g.rows, g.dx, g.x_min, g.xMax(), g.yMin(), g.y_max, map_frame_.c_str());
    worker_terrain_ = terrain_;

    forecast_pub_ = nh_.advertise<lava_forecast::FlowForecast>(lava::topics::kForecast, 2);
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
    vents_sub_ = nh_.subscribe(lava::topics::kVents, 50, &ForecastNode::onVent, this);
    run_srv_ = pnh_.advertiseService(lava::topics::kRunForecast, &ForecastNode::onRunForecast, this);
    reset_srv_ = pnh_.advertiseService(lava::topics::kReset, &ForecastNode::onReset, this);

    terrain_pub_.publish(lava::rosconv::terrainToMsg(*terrain_, map_frame_, ros::Time::now()));

    updater_.setHardwareID(std::string("lava_forecast/") + lava::toString(scene_.solver.backend));
    updater_.add("forecast", this, &ForecastNode::diagnose);
    diag_timer_ = nh_.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_.force_update(); });
    if (forecast_period_ > 0)
      period_timer_ = nh_.createTimer(ros::Duration(forecast_period_), [this](const ros::TimerEvent&) {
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
  }

 private:
  // ------------------------------------------------------------------------------------------- parameters --
  void readParams() {
    map_frame_ = pnh_.param<std::string>("map_frame", "map");
    horizon_ = pnh_.param("horizon", 21600.0);
    forecast_period_ = pnh_.param("forecast_period", 600.0);
    max_future_ = pnh_.param("max_future_stamp", 5.0);
    vent_gate_ = FloodGate(pnh_.param("max_vent_rate", 100.0));
    terrain_gate_ = FloodGate(pnh_.param("max_terrain_rate", 10.0));
    output_dir_ = pnh_.param<std::string>("output_dir", "");
    if (!output_dir_.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(output_dir_, ec);
      if (ec) throw lava::InputError("~output_dir '" + output_dir_ + "' cannot be created: " + ec.message());
    }
    scene_.solver.backend = backendParam("backend");
    scene_.lava.density = pnh_.param("lava/density", scene_.lava.density);
    scene_.lava.viscosity = pnh_.param("lava/viscosity", scene_.lava.viscosity);
    readThermalParams(scene_.thermal);
    readEnsembleParams(scene_.ensemble);
    lava::SolverOptions& o = scene_.solver;
    o.velocity = chooseParam<lava::VelocityModel>(pnh_, "solver/velocity", {{"green", lava::VelocityModel::Green},
                                                                            {"local", lava::VelocityModel::Local}});
    o.kernel = chooseParam<lava::KernelKind>(pnh_, "solver/kernel", {{"exact", lava::KernelKind::Exact},
                                                                     {"series", lava::KernelKind::Series}});
    o.particle_spacing = pnh_.param("solver/particle_spacing", o.particle_spacing);
    o.reference_thickness = pnh_.param("solver/reference_thickness", o.reference_thickness);
    o.cfl = pnh_.param("solver/cfl", o.cfl);
    o.diffusion_number = pnh_.param("solver/diffusion_number", o.diffusion_number);
    o.relaxation_floor = pnh_.param("solver/relaxation_floor", o.relaxation_floor);
    o.implicit_gain = pnh_.param("solver/implicit_gain", o.implicit_gain);
    o.implicit_sweeps = pnh_.param("solver/implicit_sweeps", o.implicit_sweeps);
    o.merge_ratio = pnh_.param("solver/merge_ratio", o.merge_ratio);
    o.max_kernel_ratio = pnh_.param("solver/max_kernel_ratio", o.max_kernel_ratio);
    o.max_particles = static_cast<std::size_t>(pnh_.param("solver/max_particles", static_cast<int>(o.max_particles)));
    o.threads = pnh_.param("solver/threads", o.threads);
    // The forecast period is the natural deadline: each forecast should be ready before the next is due.
    o.wall_budget = pnh_.param("solver/wall_budget", o.particle_spacing > 0 ? 0.0 : forecast_period_);
    scene_.output.arrival_threshold = pnh_.param("arrival_threshold", scene_.output.arrival_threshold);
    scene_.output.monitor_interval = pnh_.param("monitor_interval", scene_.output.monitor_interval);
    if (!(std::isfinite(horizon_) && horizon_ > 0)) throw lava::InputError("~horizon must be positive [s]");
    if (!(std::isfinite(forecast_period_) && forecast_period_ >= 0))
      throw lava::InputError("~forecast_period must be >= 0 [s] (0 = off)");
    if (!(std::isfinite(max_future_) && max_future_ >= 0)) throw lava::InputError("~max_future_stamp must be >= 0 [s]");
    scene_.duration = horizon_;
    lava::validateScene(scene_);
  }

  /// ~thermal/...: the scene's `thermal` block, key for key (docs/ros_node.md); off unless ~thermal/enabled.
  void readThermalParams(lava::ThermalOptions& th) const {
    using namespace lava::rheology;
    th.enabled = pnh_.param("thermal/enabled", false);
    th.eruption_temperature = pnh_.param("thermal/eruption_temperature", th.eruption_temperature);
    th.solidus = pnh_.param("thermal/solidus", th.solidus);
    th.stop_speed = pnh_.param("thermal/stop_speed", th.stop_speed);
    ViscosityModel& v = th.viscosity;
    v.law = chooseParam<ViscosityLaw>(pnh_, "thermal/viscosity/law", {{"constant", ViscosityLaw::Constant},
                                      {"exponential", ViscosityLaw::Exponential}, {"vft", ViscosityLaw::Vft}});
    v.mu0 = pnh_.param("thermal/viscosity/mu0", scene_.lava.viscosity);
    v.t_ref = pnh_.param("thermal/viscosity/reference_temperature", th.eruption_temperature);
    v.b = pnh_.param("thermal/viscosity/b", v.b);
    v.A = pnh_.param("thermal/viscosity/A", v.A);
    v.B = pnh_.param("thermal/viscosity/B", v.B);
    v.C = pnh_.param("thermal/viscosity/C", v.C);
    YieldModel& y = th.yield;
    y.law = chooseParam<YieldLaw>(pnh_, "thermal/yield/law", {{"none", YieldLaw::None}, {"constant", YieldLaw::Constant},
                                  {"dragoni", YieldLaw::Dragoni}, {"magflow", YieldLaw::Magflow}});
    y.tau0 = pnh_.param("thermal/yield/tau0", y.tau0);
    y.t_liquidus = pnh_.param("thermal/yield/liquidus", y.t_liquidus);
    CoolingModel& c = th.cooling;
    for (const auto& [key, member] : {std::pair<const char*, double CoolingModel::*>{"emissivity", &CoolingModel::emissivity},
             {"ambient", &CoolingModel::ambient}, {"crust_fraction", &CoolingModel::crust_fraction},
             {"crust_temperature", &CoolingModel::crust_temperature}, {"convection", &CoolingModel::convection},
             {"ground_conductivity", &CoolingModel::ground_conductivity}, {"basal_layer", &CoolingModel::basal_layer},
             {"heat_capacity", &CoolingModel::heat_capacity}})
      c.*member = pnh_.param(std::string("thermal/cooling/") + key, c.*member);
  }

  lava::Backend backendParam(const std::string& name) const {
    using lava::Backend;
    return chooseParam<Backend>(pnh_, name, {{"auto", Backend::Auto}, {"cpu", Backend::Cpu}, {"cuda", Backend::Cuda}});
  }

  /// ~ensemble/...: the scene's `ensemble` block (docs/ros_node.md); members 0 = deterministic forecasts only.
  void readEnsembleParams(lava::EnsembleOptions& e) const {
    e.backend = backendParam("ensemble/backend");
    e.members = pnh_.param("ensemble/members", e.members);
    const int seed = pnh_.param("ensemble/seed", static_cast<int>(e.seed));  // XmlRpc has 32-bit integers
    if (seed < 0) throw lava::InputError("~ensemble/seed must be >= 0");
    e.seed = static_cast<std::uint64_t>(seed);
    e.threads = pnh_.param("ensemble/threads", e.threads);
    e.batch = pnh_.param("ensemble/batch", e.batch);
    e.gpus = pnh_.param("ensemble/gpus", e.gpus);
    e.vent_position_stddev = pnh_.param("ensemble/vent_position_stddev", e.vent_position_stddev);
    e.viscosity_log10_stddev = pnh_.param("ensemble/viscosity_log10_stddev", e.viscosity_log10_stddev);
    e.dem_noise_amplitude = pnh_.param("ensemble/dem_noise/amplitude", e.dem_noise_amplitude);
    e.dem_noise_correlation = pnh_.param("ensemble/dem_noise/correlation_length", e.dem_noise_correlation);
  }

  // --------------------------------------------------------------------------------------------- rejects --
  /// Logs and counts a rejected input. `spinner`: called from the ROS spinner thread (the updater is not
  /// thread-safe, so the worker leaves the next diagnostics to the 1 Hz timer).
  void reject(const std::string& input, const std::string& why, bool spinner = true, bool error = true) {
    if (error) ROS_ERROR("forecast_node: %s rejected: %s", input.c_str(), why.c_str());
    else ROS_WARN("forecast_node: %s rejected: %s", input.c_str(), why.c_str());
    {
      std::lock_guard<std::mutex> lk(stats_mutex_);
      ++rejected_[input];
      last_rejection_ = input + ": " + why;
      last_rejection_wall_ = ros::WallTime::now();
    }
    if (spinner) updater_.force_update();
  }

  /// Counts a message dropped by a flood gate. Logs one ROS_WARN a second at most (with the count since the last
  /// one) and leaves diagnostics to the 1 Hz timer, so that a flood does not flood the log or /diagnostics.
  void flooded(const std::string& input, const char* what, const FloodGate& gate, const char* param) {
    const ros::WallTime now = ros::WallTime::now();
    std::lock_guard<std::mutex> lk(stats_mutex_);
    ++rejected_[input];
    ++flood_dropped_[input];
    const std::size_t n = ++flood_unlogged_[input];
    last_rejection_ = input + ": message flood: more than ~" + param + " = " + num(gate.rate()) + " " + what +
                      " a second";
    last_rejection_wall_ = now;
    ros::WallTime& last = flood_logged_[input];
    if ((now - last).toSec() >= 1.0) {
      ROS_WARN("forecast_node: %s rejected: message flood: %zu dropped since the last warning (%zu in all), more "
               "than ~%s = %g a second",
               what, n, flood_dropped_[input], param, gate.rate());
      flood_unlogged_[input] = 0;
      last = now;
    }
  }

  /// Transform from `frame` into map_frame_, or false. Empty frame means map_frame_.
  bool frameTransform(const std::string& frame, tf2::Transform& out, std::string& why) {
    out.setIdentity();
    if (frame.empty() || frame == map_frame_) return true;
    try {
      const geometry_msgs::TransformStamped ts = tf_buffer_.lookupTransform(map_frame_, frame, ros::Time(0));
      const auto& t = ts.transform.translation;
      const auto& q = ts.transform.rotation;
      out = tf2::Transform(tf2::Quaternion(q.x, q.y, q.z, q.w), tf2::Vector3(t.x, t.y, t.z));
      return true;
    } catch (const tf2::TransformException& e) {
      why = "unknown frame '" + frame + "' (not '" + map_frame_ + "' and no tf2 transform: " + e.what() + ")";
      return false;
    }
  }

  /// ROS time of a message stamp, or false when it is too far in the future. A zero stamp means now.
  bool stampTime(const ros::Time& stamp, double& t, std::string& why) {
    const double now = ros::Time::now().toSec();
    t = stamp.isZero() ? now : stamp.toSec();
    if (t > now + max_future_) {
      why = "stamp " + num(t) + " is " + num(t - now) + " s in the future (limit ~max_future_stamp = " +
            num(max_future_) + " s)";
      return false;
    }
    return true;
  }

  // ------------------------------------------------------------------------------------------- callbacks --
  void onTerrain(const lava_forecast::TerrainMap::ConstPtr& msg) {
    if (!terrain_gate_.admit()) return flooded("terrain", "terrain maps", terrain_gate_, "max_terrain_rate");
    try {
      double t;
      std::string why;
      if (!stampTime(msg->header.stamp, t, why)) return reject("terrain", why);
      tf2::Transform tf;
      if (!frameTransform(msg->header.frame_id, tf, why)) return reject("terrain", why);
      lava_forecast::TerrainMap m = *msg;
      if (msg->header.frame_id != map_frame_ && !msg->header.frame_id.empty()) {
        const tf2::Quaternion q = tf.getRotation();
        if (std::abs(q.x()) + std::abs(q.y()) + std::abs(q.z()) > 1e-9)
          return reject("terrain", "the transform from '" + msg->header.frame_id + "' to '" + map_frame_ +
                                       "' rotates the grid: only translations are supported");
        m.info.origin.position.x += tf.getOrigin().x();
        m.info.origin.position.y += tf.getOrigin().y();
      }
      auto map = std::make_shared<const lava::Grid<double>>(lava::rosconv::elevationFromMsg(m));
      lava::rosconv::TerrainUpdate u = lava::rosconv::terrainAfter(*terrain_, *map);
      // Active vents must stay on the map.
      lava::Scene s = scene_;
      s.vents.clear();
      for (const auto& kv : vents_) s.vents.push_back({kv.second.id, {kv.second.x, kv.second.y}, lava::RateSchedule::constant(1.0)});
      lava::validateVents(s, *u.terrain);
      terrain_ = u.terrain;
      ROS_INFO("forecast_node: terrain %s", u.what.c_str());
      terrain_pub_.publish(lava::rosconv::terrainToMsg(*terrain_, map_frame_, ros::Time::now()));
      publishTerrainMarkers();
      {
        std::lock_guard<std::mutex> lk(stats_mutex_);
        ++accepted_terrain_;
      }
      Event e;
      e.kind = Event::Terrain;
      e.t = t;
      e.map = std::move(map);
      push(std::move(e), "terrain");
    } catch (const lava::InputError& e) {
      reject("terrain", e.what());
    }
  }

  void onVent(const lava_forecast::VentObservation::ConstPtr& msg) {
    if (!vent_gate_.admit()) return flooded("vent", "vent observations", vent_gate_, "max_vent_rate");
    try {
      double t;
      std::string why;
      const std::string who = "vent observation '" + msg->vent_id + "'";
      if (!stampTime(msg->header.stamp, t, why)) return reject("vent", who + ": " + why);
      tf2::Transform tf;
      if (!frameTransform(msg->header.frame_id, tf, why)) return reject("vent", who + ": " + why);
      lava::rosconv::VentReading v = lava::rosconv::ventFromMsg(*msg, tf);
      if (!scene_.thermal.enabled) v.temperature = std::numeric_limits<double>::quiet_NaN();  // informational
      auto it = vents_.find(v.id);
      if (!v.active) {
        if (it == vents_.end()) {
          ROS_WARN("forecast_node: %s: inactive vent that is not erupting, ignored", who.c_str());
          return;
        }
        vents_.erase(it);
        ROS_INFO("forecast_node: vent '%s' stopped", v.id.c_str());
      } else {
        lava::Scene s = scene_;
        s.vents = {{v.id, {v.x, v.y}, lava::RateSchedule::constant(v.rate), v.temperature, v.rate_stddev}};
        lava::validateScene(s);  // a temperature at or below the ambient: InputError
        lava::validateVents(s, *terrain_);  // off the map or on nodata: InputError
        const auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
        if (it != vents_.end() && it->second.x == v.x && it->second.y == v.y && it->second.rate == v.rate &&
            same(it->second.temperature, v.temperature) && it->second.rate_stddev == v.rate_stddev) {
          ROS_DEBUG("forecast_node: %s: no change", who.c_str());
          return;
        }
        ROS_INFO("forecast_node: vent '%s' at (%.1f, %.1f): %g m3/s from t = %.3f", v.id.c_str(), v.x, v.y, v.rate, t);
        vents_[v.id] = VentObs{v.id, v.x, v.y, v.rate, t, v.temperature, v.rate_stddev};
      }
      {
        std::lock_guard<std::mutex> lk(stats_mutex_);
        ++accepted_vents_;
      }
      Event e;
      e.kind = Event::Vents;
      e.t = t;
      for (const auto& kv : vents_) e.vents.push_back(kv.second);
      setVizVents();
      push(std::move(e), "vent observation");
    } catch (const lava::InputError& e) {
      reject("vent", "vent observation '" + msg->vent_id + "': " + e.what());
    }
  }

  bool onRunForecast(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    const bool busy = request("service");
    res.success = true;
    res.message = busy ? "forecast queued: it starts when the running one ends" : "forecast started";
    return true;
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    vents_.clear();
    Event e;
    e.kind = Event::Reset;
    e.t = ros::Time::now().toSec();
    push(std::move(e), "reset");
    setVizVents();
    res.success = true;
    res.message = "vents and lava dropped; the terrain is kept";
    return true;
  }

  /// Queues an event and asks for a forecast.
  void push(Event e, const std::string& reason) {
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
      std::deque<Event> events;
      std::string reason;
      {
        std::unique_lock<std::mutex> lk(mutex_);
        cv_.wait(lk, [this] { return stop_ || requested_; });
        if (stop_) return;
        events.swap(events_);
        reason = reason_;
        requested_ = false;
        busy_ = true;
      }
      try {
        cycle(events, reason);
      } catch (const Cancelled&) {
        return;
      } catch (const std::exception& e) {
        ROS_ERROR("forecast_node: forecast failed: %s", e.what());
        std::lock_guard<std::mutex> lk(stats_mutex_);
        ++failed_;
        last_failed_ = true;
        last_failure_ = e.what();
      }
      std::lock_guard<std::mutex> lk(mutex_);
      busy_ = false;
    }
  }

  bool stopping() {
    std::lock_guard<std::mutex> lk(mutex_);
    return stop_ || !ros::ok();
  }
  std::function<void(const lava::Progress&)> cancelHook() {
    return [this](const lava::Progress&) {
      if (stopping()) throw Cancelled{};
    };
  }

  /// True while nothing has erupted and nothing will without a new observation: the nowcast may be rebuilt
  /// (new epoch, numerics derived from the vents) without losing anything.
  bool pristine() const {
    if (!nowcast_) return true;
    const lava::VolumeBudget b = nowcast_->budget();
    if (b.erupted > 0 || b.resident > 0) return false;
    for (const VentObs& v : worker_vents_)
      if (v.rate > 0) return false;
    return true;
  }

  std::vector<lava::Vent> driverVents(const std::vector<VentObs>& obs) const {
    std::vector<lava::Vent> out;
    for (const VentObs& v : obs)
      out.push_back({v.id, {v.x, v.y}, lava::RateSchedule::constant(v.rate, std::max(0.0, v.since - epoch_)),
                     v.temperature, v.rate_stddev});
    return out;
  }

  void rebuild(double t) {
    epoch_ = t;
    lava::Scene s = scene_;
    s.vents = driverVents(worker_vents_);
    s.solver.wall_budget = 0.0;
    bool erupting = false;
    for (const lava::Vent& v : s.vents) erupting = erupting || v.rate.maxRate() > 0;
    if (scene_.solver.wall_budget > 0 && erupting) {
      // The spacing is chosen once, when the first lava is about to erupt: later forecasts fork this nowcast.
      const lava::ResolutionChoice c = lava::chooseResolution(s, worker_terrain_, scene_.solver.wall_budget);
      s.solver.particle_spacing = c.spacing;
      ROS_INFO("forecast_node: %s", c.describe().c_str());
    }
    std::string log;
    nowcast_ = std::make_unique<lava::ForecastDriver>(worker_terrain_, s, &log);
    if (!log.empty() && log != last_build_log_) ROS_INFO("forecast_node: %s", log.c_str());
    last_build_log_ = log;
  }

  /// Advances the nowcast to ROS time t (never backwards).
  void advanceTo(double t) {
    if (pristine()) {
      if (!nowcast_ || t > epoch_) rebuild(t);
      return;
    }
    const double rel = t - epoch_;
    if (rel > nowcast_->time()) nowcast_->run(rel, cancelHook(), 0.5);
  }

  double nowcastRosTime() const { return epoch_ + (nowcast_ ? nowcast_->time() : 0.0); }

  void apply(const Event& e) {
    // Events older than the nowcast take effect at the nowcast's time.
    advanceTo(e.t);
    switch (e.kind) {
      case Event::Reset:
        worker_vents_.clear();
        nowcast_.reset();
        rebuild(std::max(e.t, nowcastRosTime()));
        ROS_INFO("forecast_node: reset: vents and lava dropped");
        break;
      case Event::Terrain:
        try {
          lava::Scene s = scene_;
          s.vents = driverVents(worker_vents_);
          lava::rosconv::TerrainUpdate u = lava::rosconv::terrainAfter(*worker_terrain_, *e.map);
          lava::validateVents(s, *u.terrain);
          worker_terrain_ = u.terrain;
          if (pristine()) rebuild(std::max(e.t, nowcastRosTime()));
          else nowcast_->setTerrain(worker_terrain_);
        } catch (const lava::InputError& err) {
          reject("terrain", err.what(), false);
        }
        break;
      case Event::Vents: {
        const std::vector<VentObs> before = worker_vents_;
        const bool was_pristine = pristine();
        worker_vents_ = e.vents;
        try {
          if (was_pristine) {
            rebuild(std::max(e.t, nowcastRosTime()));  // numerics from the new vents
          } else {
            nowcast_->setVents(driverVents(worker_vents_));
          }
        } catch (const lava::InputError& err) {
          worker_vents_ = before;
          if (was_pristine) rebuild(nowcastRosTime());
          reject("vent", err.what(), false);
        }
        break;
      }
    }
  }

  void cycle(std::deque<Event>& events, const std::string& reason) {
    const auto wall0 = std::chrono::steady_clock::now();
    for (const Event& e : events) apply(e);
    const double now = ros::Time::now().toSec();
    advanceTo(now);
    if (nowcastRosTime() > now + 60.0)
      ROS_WARN("forecast_node: ROS time (%.3f) is %.0f s behind the nowcast (did the clock jump back? ~reset "
               "restarts the nowcast): forecasting from the nowcast's time", now, nowcastRosTime() - now);
    const double catchup = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

    std::unique_ptr<lava::ForecastDriver> fc = nowcast_->fork();
    fc->resetOutputs();
    const double t0 = fc->time();
    // The ensemble's members fork the forecast's start: from the same nowcast, each with its perturbations.
    std::optional<lava::EnsembleResult> ensemble;
    if (scene_.ensemble.members > 0) ensemble = lava::runEnsemble(*fc, t0 + horizon_, {}, cancelHook());
    fc->run(t0 + horizon_, cancelHook(), 0.5);
    const lava::ForecastFields fields = fc->fields();
    const lava::ForecastSummary summary = fc->summary();
    const ros::Time stamp(epoch_ + t0);

    const lava::EnsembleResult* members = ensemble ? &*ensemble : nullptr;
    lava_forecast::FlowForecast msg = lava::rosconv::forecastToMsg(fields, summary, scene_.output.arrival_threshold,
                                                                   members);
    msg.header.stamp = stamp;
    msg.header.frame_id = map_frame_;
    msg.info.map_load_time = stamp;
    msg.horizon = horizon_;
    // Written before publishing: a listener may stop us.
    if (!output_dir_.empty()) writeOutputs(fields, summary, stamp, members);
    forecast_pub_.publish(msg);
    inundation_pub_.publish(
        members ? lava::rosconv::occupancyFromProbability(members->fields.inundation_probability, map_frame_, stamp)
                : lava::rosconv::occupancyFromThickness(fields.max_thickness, scene_.output.arrival_threshold,
                                                        map_frame_, stamp));
    if (particles_pub_.getNumSubscribers() > 0) publishParticles(*fc, stamp + ros::Duration(horizon_));
    {
      std::lock_guard<std::mutex> lk(viz_mutex_);
      viz_fields_ = std::make_shared<const lava::ForecastFields>(fields);
      viz_terrain_ = worker_terrain_;
      viz_stamp_ = stamp;
    }
    publishMarkers();
    const double latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    ROS_INFO("forecast_node: forecast (%s) from t = %.3f over %g s: %zu particles, erupted %.6g m3 = resident "
             "%.6g + outflow %.6g + solidified %.6g, %.3g s wall (x%.0f real time), catch-up %.3g s, latency %.3g s",
             reason.c_str(), stamp.toSec(), horizon_, summary.particles, summary.budget.erupted,
             summary.budget.resident, summary.budget.outflow, summary.budget.solidified, summary.wall_time, msg.speedup,
             catchup, latency);
    if (members)
      ROS_INFO("forecast_node: ensemble of %zu members (seed %llu, %d at a time): %.3g s wall", members->draws.size(),
               static_cast<unsigned long long>(members->seed), members->threads, members->wall_time);
    std::lock_guard<std::mutex> lk(stats_mutex_);
    last_ensemble_wall_ = members ? members->wall_time : 0.0;
    ++forecasts_;
    last_failed_ = false;
    last_summary_ = summary;
    last_latency_ = latency;
    last_stamp_ = stamp.toSec();
    nowcast_time_ = nowcastRosTime();
  }

  // ---------------------------------------------------------------------------------------------- output --
  /// The forecast's rasters (GeoTIFF) and summary.json in ~output_dir, replacing the previous forecast's: each
  /// file is written under a temporary name and renamed, so a reader never sees a half-written file.
  void writeOutputs(const lava::ForecastFields& f, const lava::ForecastSummary& summary, const ros::Time& stamp,
                    const lava::EnsembleResult* ensemble) {
    namespace fs = std::filesystem;
    const fs::path dir(output_dir_);
    try {
      auto tif = [&](const char* name, const lava::Grid<float>& g) {
        const fs::path tmp = dir / (std::string(".") + name + ".tmp.tif");
        lava::writeGeoTiff(tmp.string(), g);
        fs::rename(tmp, dir / (std::string(name) + ".tif"));
      };
      for (const auto& [name, grid] : f.layers()) tif(name, *grid);
      if (ensemble)
        for (const auto& [name, grid] : ensemble->fields.layers()) tif(name, *grid);
      {
        lava::MapImageOptions map;
        map.threshold = scene_.output.arrival_threshold;
        map.horizon = horizon_;
        char title[128];
        std::snprintf(title, sizeof title, "lava forecast from t = %.0f s (ROS time), %g min ahead", stamp.toSec(),
                      horizon_ / 60);
        map.title = title;
        const fs::path tmp = dir / ".forecast.tmp.png";  // the vents this forecast ran with, not the newest ones
        lava::writeMapPng(tmp.string(), *worker_terrain_, f, driverVents(worker_vents_), map);
        fs::rename(tmp, dir / "forecast.png");
        if (ensemble) {
          const fs::path ptmp = dir / ".inundation_probability.tmp.png";
          lava::writeProbabilityPng(ptmp.string(), *worker_terrain_, ensemble->fields, driverVents(worker_vents_), map);
          fs::rename(ptmp, dir / "inundation_probability.png");
        }
      }
      std::string json = lava::summaryJson(summary, ensemble);
      // The ROS side of the forecast: its start (ROS time) and horizon, ahead of the solver's summary.
      std::ostringstream head;
      head.precision(17);
      head << "\n  \"stamp_s\": " << stamp.toSec() << ",\n  \"horizon_s\": " << horizon_ << ",";
      json.insert(json.find('{') + 1, head.str());
      const fs::path tmp = dir / ".summary.tmp.json";
      {
        std::ofstream out(tmp);
        out << json;
        if (!out) throw lava::InputError("cannot write " + tmp.string());
      }
      fs::rename(tmp, dir / "summary.json");
    } catch (const std::exception& e) {
      ROS_ERROR("forecast_node: ~output_dir: %s", e.what());
    }
  }

  /// The vents' labels for the markers, from the spinner thread's vents_.
  void setVizVents() {
    {
      std::lock_guard<std::mutex> lk(viz_mutex_);
      viz_vents_.clear();
      for (const auto& kv : vents_) viz_vents_.push_back({kv.second.id, {kv.second.x, kv.second.y}, kv.second.rate});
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
    const std::shared_ptr<const lava::Terrain> terrain = viz_terrain_ ? viz_terrain_ : terrain_;
    lava::ForecastFields empty;  // before the first forecast: no lava, the vents alone
    if (!viz_fields_) {
      empty.thickness = empty.max_thickness = lava::Grid<float>(terrain->geometry(), 0.0f);
      empty.arrival_time = lava::Grid<float>::filledNaN(terrain->geometry());
    }
    v.terrain = terrain.get();
    v.fields = viz_fields_ ? viz_fields_.get() : &empty;
    v.threshold = scene_.output.arrival_threshold;
    v.horizon = horizon_;
    v.vents = viz_vents_;
    v.frame = map_frame_;
    v.stamp = viz_fields_ ? viz_stamp_ : ros::Time::now();
    markers_pub_.publish(lava::rosviz::forecastMarkers(v));
  }

  void publishTerrainMarkers() {
    if (terrain_markers_pub_.getNumSubscribers() == 0) return;
    terrain_markers_pub_.publish(lava::rosviz::terrainMarkers(*terrain_, map_frame_, ros::Time::now()));
  }

  void publishParticles(const lava::ForecastDriver& d, const ros::Time& stamp) {
    const lava::ParticleSet p = d.particles();
    sensor_msgs::PointCloud2 cloud;
    cloud.header.frame_id = map_frame_;
    cloud.header.stamp = stamp;
    sensor_msgs::PointCloud2Modifier mod(cloud);
    // Thermal lava carries a sixth field, its core temperature [K]; isothermal lava has none to show.
    const bool thermal = !p.T.empty();
    using sensor_msgs::PointField;
    if (thermal)
      mod.setPointCloud2Fields(6, "x", 1, PointField::FLOAT32, "y", 1, PointField::FLOAT32, "z", 1, PointField::FLOAT32,
                               "thickness", 1, PointField::FLOAT32, "speed", 1, PointField::FLOAT32,
                               "temperature", 1, PointField::FLOAT32);
    else
      mod.setPointCloud2Fields(5, "x", 1, PointField::FLOAT32, "y", 1, PointField::FLOAT32, "z", 1, PointField::FLOAT32,
                               "thickness", 1, PointField::FLOAT32, "speed", 1, PointField::FLOAT32);
    mod.resize(p.size());
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z"), h(cloud, "thickness"),
        s(cloud, "speed");
    if (thermal) {
      sensor_msgs::PointCloud2Iterator<float> T(cloud, "temperature");
      for (std::size_t i = 0; i < p.size(); ++i, ++T) *T = static_cast<float>(p.T[i]);
    }
    const lava::Terrain& t = d.terrain();
    for (std::size_t i = 0; i < p.size(); ++i, ++x, ++y, ++z, ++h, ++s) {
      const double bed = t.valid(p.x[i], p.y[i]) ? t.height(p.x[i], p.y[i]) : 0.0;
      *x = static_cast<float>(p.x[i]);
      *y = static_cast<float>(p.y[i]);
      *z = static_cast<float>(bed + p.h[i]);
      *h = static_cast<float>(p.h[i]);
      *s = static_cast<float>(std::hypot(p.ux[i], p.uy[i]));
    }
    particles_pub_.publish(cloud);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& st) {
    std::lock_guard<std::mutex> lk(stats_mutex_);
    std::size_t rejected = 0;
    for (const auto& kv : rejected_) rejected += kv.second;
    const bool recent_reject = rejected > 0 && (ros::WallTime::now() - last_rejection_wall_).toSec() < 10.0;
    // How far the newest forecast still reaches beyond now [s]; negative once reality has overtaken it.
    const double lead = last_stamp_ + horizon_ - ros::Time::now().toSec();
    if (last_failed_) st.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "forecast failed: " + last_failure_);
    else if (recent_reject) st.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "input rejected: " + last_rejection_);
    else if (forecasts_ == 0) st.summary(diagnostic_msgs::DiagnosticStatus::OK, "waiting for the first forecast");
    else if (lead < 0)  // the newest forecast no longer looks ahead of the flow: the node cannot keep up
      st.summary(diagnostic_msgs::DiagnosticStatus::WARN, "falling behind: the last forecast ended " + num(-lead) +
                                                              " s ago (ROS time)");
    else st.summary(diagnostic_msgs::DiagnosticStatus::OK, "forecasting");
    st.add("forecasts", forecasts_);
    st.add("failed forecasts", failed_);
    st.add("accepted terrain maps", accepted_terrain_);
    st.add("accepted vent observations", accepted_vents_);
    st.add("rejected inputs", rejected);
    st.add("rejected terrain maps", rejected_.count("terrain") ? rejected_.at("terrain") : 0);
    st.add("rejected vent observations", rejected_.count("vent") ? rejected_.at("vent") : 0);
    st.add("vent observations dropped (flood)", flood_dropped_.count("vent") ? flood_dropped_.at("vent") : 0);
    st.add("terrain maps dropped (flood)", flood_dropped_.count("terrain") ? flood_dropped_.at("terrain") : 0);
    st.add("last rejection", last_rejection_);
    st.add("horizon [s]", horizon_);
    if (forecasts_ > 0) {
      st.add("last forecast stamp [s]", last_stamp_);
      st.add("nowcast time [s]", nowcast_time_);
      st.add("backend", last_summary_.backend);
      st.add("particles", last_summary_.particles);
      st.add("forecast wall time [s]", last_summary_.wall_time);
      if (scene_.ensemble.members > 0) {
        st.add("ensemble members", scene_.ensemble.members);
        st.add("ensemble seed", std::to_string(scene_.ensemble.seed));
        st.add("ensemble wall time [s]", last_ensemble_wall_);
      }
      st.add("speedup [x real time]", last_summary_.wall_time > 0 ? last_summary_.sim_time / last_summary_.wall_time : 0.0);
      st.add("latency [s]", last_latency_);
      st.add("forecast lead [s]", lead);
      st.add("erupted volume [m3]", last_summary_.budget.erupted);
      st.add("volume budget relative error", last_summary_.budget.relativeError());
    }
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  diagnostic_updater::Updater updater_;
  ros::Publisher forecast_pub_, inundation_pub_, terrain_pub_, markers_pub_, terrain_markers_pub_, particles_pub_;
  ros::Subscriber terrain_sub_, vents_sub_;
  ros::ServiceServer run_srv_, reset_srv_;
  ros::WallTimer diag_timer_;
  ros::Timer period_timer_;

  // Parameters.
  lava::Scene scene_;
  std::string map_frame_;
  double horizon_ = 21600.0, forecast_period_ = 600.0, max_future_ = 5.0;
  std::string output_dir_;
  FloodGate vent_gate_, terrain_gate_;  // spinner thread only

  // Callback side (ROS spinner thread only).
  std::shared_ptr<const lava::Terrain> terrain_;
  std::map<std::string, VentObs> vents_;

  // Shared with the worker.
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Event> events_;
  bool requested_ = false, busy_ = false, stop_ = false;
  std::string reason_;

  // Worker side.
  std::thread worker_;
  std::unique_ptr<lava::ForecastDriver> nowcast_;
  std::shared_ptr<const lava::Terrain> worker_terrain_;
  std::chrono::steady_clock::time_point last_vent_markers_;  ///< spinner thread only
  std::vector<VentObs> worker_vents_;
  double epoch_ = 0.0;  ///< ROS time of the nowcast's time 0 [s]
  std::string last_build_log_;

  // What the markers show (viz_mutex_): set by the spinner (vents) and the worker (each forecast).
  std::mutex viz_mutex_;
  std::vector<lava::rosviz::VentLabel> viz_vents_;
  std::shared_ptr<const lava::ForecastFields> viz_fields_;
  std::shared_ptr<const lava::Terrain> viz_terrain_;
  ros::Time viz_stamp_;

  // Statistics (stats_mutex_).
  std::mutex stats_mutex_;
  std::map<std::string, std::size_t> rejected_, flood_dropped_, flood_unlogged_;
  std::map<std::string, ros::WallTime> flood_logged_;
  std::string last_rejection_, last_failure_;
  ros::WallTime last_rejection_wall_;
  bool last_failed_ = false;
  std::size_t forecasts_ = 0, failed_ = 0, accepted_terrain_ = 0, accepted_vents_ = 0;
  lava::ForecastSummary last_summary_;
  double last_latency_ = 0.0, last_stamp_ = 0.0, nowcast_time_ = 0.0;
  double last_ensemble_wall_ = 0.0;  ///< [s] of the last forecast's ensemble, 0 without one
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
