// The rviz markers of a forecast, from an analytic lava blob on a slope; no ROS master needed.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>

#include "../common/blob_world.hpp"
#include "forecast_markers.hpp"

namespace {

using visualization_msgs::Marker;
namespace rv = lava::rosviz;

using World = lava_test::BlobWorld;

/// A 1.2 km x 1 km map falling 1:10 to the west; lava 0-4 m thick within 200 m of (700, 500), which arrived 6 s per
/// metre from the vent (1200 s at the edge).
World blobWorld() {
  return lava_test::blobWorld(120, 100, {700, 500}, 200, 4.0, 6.0, [](double x, double) { return 1000 + 0.1 * x; });
}

std::map<std::string, std::vector<const Marker*>> byNamespace(const visualization_msgs::MarkerArray& a) {
  std::map<std::string, std::vector<const Marker*>> out;
  for (const Marker& m : a.markers) out[m.ns].push_back(&m);
  return out;
}

}  // namespace

TEST(ForecastMarkers, OneForecastDrawsEveryLayerAfterADeleteAll) {
  World w = blobWorld();
  rv::ForecastView v;
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.threshold = 0.1;
  v.horizon = 3600;
  v.vents = {{"north", {700, 500}, 25.0}};
  v.stamp = ros::Time(100);
  const visualization_msgs::MarkerArray a = rv::forecastMarkers(v);
  ASSERT_FALSE(a.markers.empty());
  EXPECT_EQ(a.markers[0].action, Marker::DELETEALL) << "the previous forecast's markers must go first";
  auto ns = byNamespace(a);

  ASSERT_EQ(ns["lava_surface"].size(), 1u);
  const Marker& lava = *ns["lava_surface"][0];
  EXPECT_EQ(lava.type, Marker::TRIANGLE_LIST);
  ASSERT_GT(lava.points.size(), 0u);
  EXPECT_EQ(lava.points.size() % 3, 0u);
  ASSERT_EQ(lava.colors.size(), lava.points.size());
  for (std::size_t k = 0; k < lava.points.size(); ++k) {
    const auto& p = lava.points[k];
    ASSERT_LT(std::hypot(p.x - 700, p.y - 500), 220.0) << "lava drawn where there is none";
    ASSERT_GT(lava.colors[k].r, lava.colors[k].g);
    ASSERT_LE(p.z - w.terrain->height(p.x, p.y), 4.0 + 1e-6);
  }
  EXPECT_EQ(lava.header.frame_id, "map");
  EXPECT_EQ(lava.header.stamp, ros::Time(100));

  EXPECT_EQ(ns["legend"].size(), 5u) << "colour bar, three scale labels and a title";
  EXPECT_EQ(ns["legend"][3]->text, "5 m") << "the scale tops at the round value above the peak (3.86 m)";
  const auto& bar = ns["legend"][0]->points;
  ASSERT_FALSE(bar.empty());
  EXPECT_GT(bar[0].x, 700 + 200) << "the colour bar stands east of the lava, in a view of the flow";
  EXPECT_LT(bar[0].x, 700 + 200 + 400);

  ASSERT_EQ(ns["vents"].size(), 1u);
  ASSERT_EQ(ns["vent_labels"].size(), 1u);
  EXPECT_EQ(ns["vent_labels"][0]->text, "north: 25 m3/s");

  // A 1 h horizon gets 10-min isochrones (at most kMaxIsochrones); 20 min is never reached inside the blob, so
  // only the 10-min one is drawn, at 600 s / 6 s/m = 100 m.
  ASSERT_EQ(ns["isochrones"].size(), 1u);
  const Marker& iso = *ns["isochrones"][0];
  EXPECT_EQ(iso.type, Marker::LINE_LIST);
  EXPECT_EQ(iso.points.size() % 2, 0u);
  for (const auto& p : iso.points) EXPECT_NEAR(std::hypot(p.x - 700, p.y - 500), 100.0, 1.0);
  ASSERT_EQ(ns["isochrones_labels"].size(), 1u);
  EXPECT_EQ(ns["isochrones_labels"][0]->text, "10 min");

  ASSERT_EQ(ns["front"].size(), 1u);
  for (const auto& p : ns["front"][0]->points) EXPECT_NEAR(std::hypot(p.x - 700, p.y - 500), 195.0, 1.0);
}

TEST(ForecastMarkers, NoLavaStillShowsTheVentsAndAnEmptyForecastNoSurface) {
  World w = blobWorld();
  w.fields.thickness = lava::Grid<float>(w.fields.thickness.geo, 0.0f);
  w.fields.arrival_time = lava::Grid<float>::filledNaN(w.fields.thickness.geo);
  rv::ForecastView v;
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.horizon = 3600;
  v.vents = {{"a", {100, 100}, 1.0}, {"b", {200, 200}, 2.0}};
  auto ns = byNamespace(rv::forecastMarkers(v));
  EXPECT_EQ(ns.count("lava_surface"), 0u);
  EXPECT_EQ(ns.count("isochrones"), 0u);
  EXPECT_EQ(ns.count("front"), 0u);
  EXPECT_EQ(ns.count("legend"), 0u) << "no lava, no scale";
  EXPECT_EQ(ns["vents"].size(), 2u);
}

TEST(ForecastMarkers, TerrainMeshStaysWithinItsBudget) {
  World w = blobWorld();
  const visualization_msgs::MarkerArray a = rv::terrainMarkers(*w.terrain, "map", ros::Time(1), {}, 3000);
  ASSERT_EQ(a.markers.size(), 2u);
  EXPECT_EQ(a.markers[0].action, Marker::DELETEALL);
  const Marker& m = a.markers[1];
  EXPECT_EQ(m.type, Marker::TRIANGLE_LIST);
  EXPECT_GT(m.points.size(), 0u);
  EXPECT_LE(m.points.size(), 6u * 3000) << "two triangles per vertex at most";
  EXPECT_EQ(m.colors.size(), m.points.size());
}

TEST(ForecastMarkers, EveryMarkerIsMovedIntoTheMapFrame) {
  World w = blobWorld();
  rv::ForecastView v;
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.horizon = 3600;
  v.vents = {{"north", {700, 500}, 25.0}};
  const visualization_msgs::MarkerArray crs = rv::forecastMarkers(v);
  v.map.origin = {600.0, 450.0};
  const visualization_msgs::MarkerArray local = rv::forecastMarkers(v);
  ASSERT_EQ(local.markers.size(), crs.markers.size());
  std::size_t moved = 0;
  for (std::size_t i = 1; i < crs.markers.size(); ++i) {  // after the DELETEALL
    const Marker &a = crs.markers[i], &b = local.markers[i];
    ASSERT_EQ(a.points.size(), b.points.size());
    if (a.points.empty()) {  // a sphere or a label: its position
      EXPECT_DOUBLE_EQ(b.pose.position.x, a.pose.position.x - 600.0) << a.ns;
      EXPECT_DOUBLE_EQ(b.pose.position.y, a.pose.position.y - 450.0) << a.ns;
      ++moved;
    } else {  // a list: its points, the pose at the frame's origin
      EXPECT_EQ(b.pose.position.x, 0.0) << a.ns;
      for (std::size_t k = 0; k < a.points.size(); ++k) {
        ASSERT_DOUBLE_EQ(b.points[k].x, a.points[k].x - 600.0) << a.ns;
        ASSERT_DOUBLE_EQ(b.points[k].y, a.points[k].y - 450.0) << a.ns;
        ASSERT_EQ(b.points[k].z, a.points[k].z) << a.ns;
      }
      moved += a.points.size();
    }
  }
  EXPECT_GT(moved, 100u);
  const auto vent = byNamespace(local)["vents"];
  ASSERT_EQ(vent.size(), 1u);
  EXPECT_DOUBLE_EQ(vent[0]->pose.position.x, 100.0);  // (700, 500) less the origin
  EXPECT_DOUBLE_EQ(vent[0]->pose.position.y, 50.0);
  const visualization_msgs::MarkerArray t = rv::terrainMarkers(*w.terrain, "map", ros::Time(1), v.map, 3000);
  const visualization_msgs::MarkerArray t0 = rv::terrainMarkers(*w.terrain, "map", ros::Time(1), {}, 3000);
  ASSERT_EQ(t.markers[1].points.size(), t0.markers[1].points.size());
  EXPECT_DOUBLE_EQ(t.markers[1].points[7].x, t0.markers[1].points[7].x - 600.0);
}
