// The forecast node's terrain inputs: TerrainMap messages, point clouds, grid maps and raster files, each placed
// on the DEM's grid in the map frame and handed to the nowcast as one terrain event (applyTerrain).

#include <string>

#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/ros/topics.hpp"
#include "forecast_node.hpp"
#include "map_frame_tf.hpp"
#include "ros_conversions.hpp"
#include "terrain_frames.hpp"

#ifdef LAVA_HAVE_GRID_MAP_MSGS
#include "grid_map_conversion.hpp"
#endif

namespace lava::rosnode {

void ForecastNode::onTerrain(const lava_forecast::TerrainMap::ConstPtr& msg) {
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

void ForecastNode::onTerrainTransformed(const lava_forecast::TerrainMap::ConstPtr& msg) {
  try {
    const tf2::Transform to_map = frameTransform(msg->header.frame_id, msg->header.stamp);
    applyTerrain(stampTime(msg->header.stamp),
                 lava::rosconv::placeTerrainMsg(*msg, to_map, frames_, inputs_.terrain()->geometry(), p_.terrain),
                 "terrain in '" + msg->header.frame_id + "'");
  } catch (const lava::InputError& e) {
    reject("terrain", e.what());
  }
}

lava::PlacedMap ForecastNode::placeTerrain(const lava_forecast::TerrainMap& msg) {
  return lava::rosconv::placeTerrainMsg(msg, frameTransform(msg.header.frame_id), frames_,
                                        inputs_.terrain()->geometry(), p_.terrain);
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
void ForecastNode::onGridMap(const grid_map_msgs::GridMap::ConstPtr& msg) {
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
  lava_forecast::TerrainMap m =
      lava::rosconv::terrainToMsg(*inputs_.terrain(), p_.map_frame, ros::Time::now(), frames_.map);
  m.vertical_datum = p_.terrain.vertical_datum;
  terrain_pub_.publish(m);
}

void ForecastNode::publishTerrainMarkers() {
  if (terrain_markers_pub_.getNumSubscribers() == 0) return;
  terrain_markers_pub_.publish(
      lava::rosviz::terrainMarkers(*inputs_.terrain(), p_.map_frame, ros::Time::now(), frames_.map));
}

}  // namespace lava::rosnode
