// The forecast node's terrain inputs: TerrainMap messages, point clouds, grid maps and raster files, each placed
// on the DEM's grid in the map frame and handed to the nowcast as one terrain event (applyTerrain).

#include <cmath>
#include <string>

#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/ros/topics.hpp"
#include "forecast_node.hpp"
#include "ros_conversions.hpp"

#ifdef LAVA_HAVE_GRID_MAP_MSGS
#include "grid_map_conversion.hpp"
#endif

namespace lava::rosnode {

void ForecastNode::onTerrain(const lava_forecast::TerrainMap::ConstPtr& msg) {
  if (!terrain_gate_.admit())
    return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
  try {
    const double t = stampTime(msg->header.stamp);
    applyTerrain(t, placeTerrain(*msg), "terrain");
  } catch (const lava::InputError& e) {
    reject("terrain", e.what());
  }
}

lava::PlacedMap ForecastNode::placeTerrain(const lava_forecast::TerrainMap& msg) {
  const tf2::Transform tf = frameTransform(msg.header.frame_id);
  lava_forecast::TerrainMap m = msg;
  const lava::RasterGeometry& dem = inputs_.terrain()->geometry();
  if (msg.header.frame_id != p_.map_frame && !msg.header.frame_id.empty()) {
    const tf2::Quaternion q = tf.getRotation();
    if (std::abs(q.x()) + std::abs(q.y()) + std::abs(q.z()) > 1e-9)
      throw lava::InputError("the transform from '" + msg.header.frame_id + "' to '" + p_.map_frame +
                             "' rotates the grid: only translations are supported");
    // tf's translation is in the map frame, the DEM's CRS: it cannot move a map whose coordinates are another's.
    if (!m.crs.empty() && !dem.crs.empty() && !lava::sameCrs(m.crs, dem.crs))
      throw lava::InputError("a map in another CRS ('" + lava::Crs::parse(m.crs).name() + "') must come in '" +
                             p_.map_frame + "' (or an empty frame_id), not '" + msg.header.frame_id + "'");
    m.info.origin.position.x += tf.getOrigin().x();
    m.info.origin.position.y += tf.getOrigin().y();
  }
  return lava::placeMap(lava::rosconv::incomingMapFromMsg(m), dem, p_.terrain);
}

std::string ForecastNode::applyTerrain(double t, lava::PlacedMap placed, const std::string& input) {
  lava::NowcastEvent e;
  const lava::TerrainUpdate u = inputs_.updateTerrain(t, std::move(placed.grid), &e, placed.role);
  const std::string what = u.what + (placed.note.empty() ? "" : " (" + placed.note + ")");
  ROS_INFO("forecast_node: %s: %s", input.c_str(), what.c_str());
  publishTerrain();
  publishTerrainMarkers();
  status_.accepted("terrain");
  worker_.push(std::move(e), input);
  return what;
}

void ForecastNode::onCloud(const sensor_msgs::PointCloud2::ConstPtr& msg) {
  if (!terrain_gate_.admit())
    return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
  try {
    const double t = stampTime(msg->header.stamp);
    // Points keep any rotation: each is moved on its own, at the cloud's stamp (a moving sensor's frame).
    const tf2::Transform tf = frameTransform(msg->header.frame_id, msg->header.stamp, ros::WallDuration(0.2));
    const lava::CloudGrid g =
        lava::gridCloud(lava::rosconv::cloudPointsFromMsg(*msg, tf), inputs_.terrain()->geometry(), p_.cloud);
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
void ForecastNode::onGridMap(const grid_map_msgs::GridMap::ConstPtr& msg) {
  if (!terrain_gate_.admit())
    return status_.flooded("terrain", "terrain maps", terrain_gate_.rate(), "max_terrain_rate");
  try {
    const std::string& frame = msg->info.header.frame_id;
    const double t = stampTime(msg->info.header.stamp);
    const tf2::Transform tf = frameTransform(frame, msg->info.header.stamp, ros::WallDuration(0.2));
    const tf2::Quaternion q = tf.getRotation();
    if (std::abs(q.x()) + std::abs(q.y()) + std::abs(q.z()) > 1e-9)
      return reject("terrain", "terrain grid map: the transform from '" + frame + "' to '" + p_.map_frame +
                                   "' rotates the grid: only translations are supported");
    lava::PlacedMap placed;
    placed.grid = lava::gridFromGridMap(lava::rosconv::gridMapFieldsFromMsg(*msg), p_.grid_map_layer,
                                        tf.getOrigin().x(), tf.getOrigin().y(), tf.getOrigin().z());
    placed.grid.geo.crs = inputs_.terrain()->geometry().crs;  // the map frame is the DEM's CRS
    placed.role = lava::MapRole::Patch;  // an elevation map is local: it never replaces the DEM
    placed.note = "grid map layer '" + p_.grid_map_layer + "' in '" + frame + "'";
    applyTerrain(t, std::move(placed), "terrain grid map");
  } catch (const lava::InputError& e) {
    reject("terrain", "terrain grid map: " + std::string(e.what()));
  }
}
#endif

bool ForecastNode::onLoadTerrain(lava_forecast::LoadTerrain::Request& req, lava_forecast::LoadTerrain::Response& res) {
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

void ForecastNode::publishTerrain() {
  lava_forecast::TerrainMap m = lava::rosconv::terrainToMsg(*inputs_.terrain(), p_.map_frame, ros::Time::now());
  m.vertical_datum = p_.terrain.vertical_datum;
  terrain_pub_.publish(m);
}

void ForecastNode::publishTerrainMarkers() {
  if (terrain_markers_pub_.getNumSubscribers() == 0) return;
  terrain_markers_pub_.publish(lava::rosviz::terrainMarkers(*inputs_.terrain(), p_.map_frame, ros::Time::now()));
}

}  // namespace lava::rosnode
