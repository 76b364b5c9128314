// The rviz markers of a forecast, from an analytic lava blob on a slope; no ROS master needed.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>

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

/// A view of `w`'s forecast over `horizon` [s], with the vent that fed its blob.
rv::ForecastView viewOf(const World& w, double horizon) {
  rv::ForecastView v;
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.horizon = horizon;
  v.vents = {{"north", {700, 500}, 25.0}};
  return v;
}

/// Where an Orbit camera of `view` looking at `focus` shows `p`: (x right, y up) in half screen heights from the
/// centre, and the depth along the view [m]; an independent pinhole model of rviz's Orbit view.
struct Screen {
  double x, y, depth;
};
Screen project(const rv::ViewPose& view, const geometry_msgs::Point& focus, const geometry_msgs::Point& p) {
  const double cy = std::cos(view.yaw), sy = std::sin(view.yaw), cp = std::cos(view.pitch), sp = std::sin(view.pitch);
  const double c[3] = {focus.x + view.distance * cy * cp, focus.y + view.distance * sy * cp,
                       focus.z + view.distance * sp};
  const double d[3] = {p.x - c[0], p.y - c[1], p.z - c[2]};
  const double fwd[3] = {-cy * cp, -sy * cp, -sp}, right[3] = {-sy, cy, 0}, up[3] = {-cy * sp, -sy * sp, cp};
  auto dot = [](const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  const double depth = dot(d, fwd), t = std::tan(0.5 * view.fov);
  return {dot(d, right) / (depth * t), dot(d, up) / (depth * t), depth};
}

std::map<std::string, std::vector<const Marker*>> byNamespace(const visualization_msgs::MarkerArray& a) {
  std::map<std::string, std::vector<const Marker*>> out;
  for (const Marker& m : a.markers) out[m.ns].push_back(&m);
  return out;
}

}  // namespace

TEST(ForecastMarkers, OneForecastDrawsEveryLayerAfterADeleteAll) {
  World w = blobWorld();
  rv::ForecastView v = viewOf(w, 3600);
  v.threshold = 0.1;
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

  ASSERT_EQ(ns["legend"].size(), 7u) << "swatches, five range labels and a heading";
  EXPECT_EQ(ns["legend"][0]->type, Marker::TRIANGLE_LIST);
  EXPECT_EQ(ns["legend"][0]->points.size(), 5u * 6) << "one quad a class";
  EXPECT_EQ(ns["legend"][1]->text, "0-1 m");
  EXPECT_EQ(ns["legend"][5]->text, "4-5 m") << "the scale tops at the round value above the peak (3.86 m)";
  EXPECT_EQ(ns["legend"][6]->text, "lava thickness");

  ASSERT_EQ(ns["vents"].size(), 2u) << "a sphere and the leader line to its label";
  ASSERT_EQ(ns["vent_labels"].size(), 1u);
  EXPECT_EQ(ns["vent_labels"][0]->text, "north: 25 m3/s");
  ASSERT_EQ(ns["title"].size(), 2u);
  EXPECT_EQ(ns["title"][0]->text, "1970-01-01 00:01:40 UTC + 1 h") << "the start (stamp 100 s) and the horizon";

  // A 1 h horizon gets 10-min isochrones (at most kMaxIsochrones); 20 min is never reached inside the blob, so
  // only the 10-min one is drawn, at 600 s / 6 s/m = 100 m.
  ASSERT_EQ(ns["isochrones"].size(), 1u);
  const Marker& iso = *ns["isochrones"][0];
  EXPECT_EQ(iso.type, Marker::LINE_LIST);
  EXPECT_EQ(iso.points.size() % 2, 0u);
  for (const auto& p : iso.points) {
    EXPECT_NEAR(std::hypot(p.x - 700, p.y - 500), 100.0, 1.0);
    EXPECT_NEAR(p.z, w.terrain->height(p.x, p.y) + 4.0 * (1 - 100.0 / 200) + 2.0, 0.3) << "2 m over the lava surface";
  }
  ASSERT_EQ(ns["isochrones_labels"].size(), 1u);
  EXPECT_EQ(ns["isochrones_labels"][0]->text, "10 min");

  ASSERT_EQ(ns["front"].size(), 1u);
  for (const auto& p : ns["front"][0]->points) EXPECT_NEAR(std::hypot(p.x - 700, p.y - 500), 195.0, 1.0);
}

TEST(ForecastMarkers, NoLavaStillShowsTheVentsAndAnEmptyForecastNoSurface) {
  World w = blobWorld();
  w.fields.thickness = w.fields.max_thickness = lava::Grid<float>(w.fields.thickness.geo, 0.0f);
  w.fields.arrival_time = lava::Grid<float>::filledNaN(w.fields.thickness.geo);
  rv::ForecastView v = viewOf(w, 3600);
  v.vents = {{"a", {100, 100}, 1.0}, {"b", {200, 200}, 2.0}};
  const visualization_msgs::MarkerArray a = rv::forecastMarkers(v);  // byNamespace points into it
  auto ns = byNamespace(a);
  EXPECT_EQ(ns.count("lava_surface"), 0u);
  EXPECT_EQ(ns.count("isochrones"), 0u);
  EXPECT_EQ(ns.count("front"), 0u);
  EXPECT_EQ(ns.count("legend"), 0u) << "no lava, no scale";
  EXPECT_EQ(ns["vents"].size(), 3u) << "two spheres and their leaders";
  ASSERT_EQ(ns["title"].size(), 2u);
  EXPECT_EQ(ns["title"][1]->text, "no lava");

  v.has_forecast = false;  // the node's markers before its first forecast
  v.stamp = ros::Time(1797516300);
  const visualization_msgs::MarkerArray before = rv::forecastMarkers(v);
  ns = byNamespace(before);
  ASSERT_EQ(ns["title"].size(), 1u);
  EXPECT_EQ(ns["title"][0]->text, "no forecast yet (2026-12-17 14:05 UTC)");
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
  rv::ForecastView v = viewOf(w, 3600);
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
  const Marker* sphere = nullptr;  // the vent's sphere (its leader line is the namespace's other marker)
  auto local_ns = byNamespace(local);
  for (const Marker* m : local_ns["vents"])
    if (m->type == Marker::SPHERE) sphere = m;
  ASSERT_NE(sphere, nullptr);
  EXPECT_DOUBLE_EQ(sphere->pose.position.x, 100.0);  // (700, 500) less the origin
  EXPECT_DOUBLE_EQ(sphere->pose.position.y, 50.0);
  const geometry_msgs::TransformStamped flow = rv::flowFrame(v), flow0 = [&] {
    rv::ForecastView u = v;
    u.map = {};
    return rv::flowFrame(u);
  }();
  EXPECT_DOUBLE_EQ(flow.transform.translation.x, flow0.transform.translation.x - 600.0);
  EXPECT_DOUBLE_EQ(flow.transform.translation.y, flow0.transform.translation.y - 450.0);
  EXPECT_EQ(flow.transform.translation.z, flow0.transform.translation.z);
  const visualization_msgs::MarkerArray t = rv::terrainMarkers(*w.terrain, "map", ros::Time(1), v.map, 3000);
  const visualization_msgs::MarkerArray t0 = rv::terrainMarkers(*w.terrain, "map", ros::Time(1), {}, 3000);
  ASSERT_EQ(t.markers[1].points.size(), t0.markers[1].points.size());
  EXPECT_DOUBLE_EQ(t.markers[1].points[7].x, t0.markers[1].points[7].x - 600.0);
}

TEST(ForecastMarkers, TitleAndLegendLieOnTheShippedViewsScreenInFrontOfTheTerrain) {
  World w = blobWorld();
  rv::ForecastView v = viewOf(w, 1800);
  v.stamp = ros::Time(1797516300);  // 2026-12-17T14:05:00Z
  const visualization_msgs::MarkerArray a = rv::forecastMarkers(v);
  auto ns = byNamespace(a);
  const geometry_msgs::Point focus = rv::flowFocus(v);

  ASSERT_EQ(ns["title"].size(), 2u);
  EXPECT_EQ(ns["title"][0]->type, Marker::TEXT_VIEW_FACING);
  EXPECT_EQ(ns["title"][0]->text, "2026-12-17 14:05 UTC + 30 min");
  // Inundated: the cells whose max thickness reaches 0.1 m, 10 m x 10 m each.
  std::size_t wet = 0;
  for (float h : w.fields.max_thickness.data) wet += h >= 0.1f;
  char expected[64];
  std::snprintf(expected, sizeof expected, "inundated %.3g km2 (lava >= 0.1 m)", wet * 100.0 * 1e-6);
  EXPECT_EQ(ns["title"][1]->text, expected);

  const Screen title = project(v.view, focus, ns["title"][0]->pose.position);
  EXPECT_NEAR(title.x, 0.0, 1e-6) << "centred";
  EXPECT_NEAR(title.y, 0.86, 1e-6) << "at the top of the screen";
  // Every text of the overlay on the screen of the shipped window (the 3-D panel is about 1.4 times as wide as
  // high) and in front of the terrain: no terrain between the camera and it.
  std::vector<geometry_msgs::Point> overlay;
  for (const Marker* m : ns["title"]) overlay.push_back(m->pose.position);
  for (const Marker* m : ns["legend"])
    if (m->type == Marker::TEXT_VIEW_FACING) overlay.push_back(m->pose.position);
  for (const auto& p : ns["legend"][0]->points) overlay.push_back(p);
  const double cy = std::cos(v.view.yaw), sy = std::sin(v.view.yaw), cp = std::cos(v.view.pitch);
  const double cam[3] = {focus.x + v.view.distance * cy * cp, focus.y + v.view.distance * sy * cp,
                         focus.z + v.view.distance * std::sin(v.view.pitch)};
  for (const auto& p : overlay) {
    const Screen s = project(v.view, focus, p);
    EXPECT_GT(s.depth, 0.0);
    EXPECT_LT(std::abs(s.x), 1.4) << "off the screen's sides: " << s.x;
    EXPECT_LT(std::abs(s.y), 1.0) << "off the screen's top or bottom: " << s.y;
    for (double f = 0.0; f <= 1.0; f += 0.01) {
      const double x = cam[0] + f * (p.x - cam[0]), y = cam[1] + f * (p.y - cam[1]), z = cam[2] + f * (p.z - cam[2]);
      if (w.terrain->valid(x, y)) ASSERT_GT(z, w.terrain->height(x, y)) << "the terrain hides the overlay";
    }
  }
  // The legend at the right, its swatches from the bottom up in the lava palette, each label right of its swatch.
  const auto& quads = ns["legend"][0]->points;
  double last_y = -1e9, last_g = -1;
  for (int k = 0; k < 5; ++k) {
    const Screen s = project(v.view, focus, quads[6 * k]);
    EXPECT_GT(s.x, 0.8) << "the legend stands at the screen's right";
    EXPECT_GT(s.y, last_y);
    last_y = s.y;
    const auto& c = ns["legend"][0]->colors[6 * k];
    EXPECT_GT(c.r, c.g) << "a lava colour";
    EXPECT_GT(c.g, last_g) << "paler upwards, as the lava surface gets thicker";
    last_g = c.g;
    const Screen label = project(v.view, focus, ns["legend"][1 + k]->pose.position);
    EXPECT_GT(label.x, s.x);
    EXPECT_NEAR(label.y, s.y + 0.045, 0.05);
  }
  // Labels come towards the camera, where the slopes and the lava's edges do not hide them, and stay at the
  // screen position of the point above their feature: the vent's label above the vent.
  const Screen vent_label = project(v.view, focus, ns["vent_labels"][0]->pose.position);
  const geometry_msgs::Point& sphere = ns["vents"][0]->pose.position;
  const Screen vent = project(v.view, focus, sphere);
  EXPECT_NEAR(vent_label.x, vent.x, 1e-6);
  EXPECT_GT(vent_label.y, vent.y);
  EXPECT_LT(vent_label.depth, vent.depth - 100.0);
}

TEST(ForecastMarkers, FlowFrameFollowsTheFlowInTheMarkersFrame) {
  World w = blobWorld();
  rv::ForecastView v;
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.frame = "local";
  v.stamp = ros::Time(42);
  v.vents = {{"a", {100, 100}, 1.0}};
  const geometry_msgs::TransformStamped tf = rv::flowFrame(v);
  EXPECT_EQ(tf.header.frame_id, "local");
  EXPECT_EQ(tf.child_frame_id, rv::kFlowFrame);
  EXPECT_EQ(tf.header.stamp, ros::Time(42));
  EXPECT_NEAR(tf.transform.translation.x, 700.0, 1.0) << "the centroid of the lava, not the vent";
  EXPECT_NEAR(tf.transform.translation.y, 500.0, 1.0);
  EXPECT_GT(tf.transform.translation.z, w.terrain->height(700, 500)) << "on the lava surface";
  EXPECT_LT(tf.transform.translation.z, w.terrain->height(700, 500) + 4.0);
  EXPECT_EQ(tf.transform.rotation.w, 1.0);

  // The same flow on a map whose origin is elsewhere (UTM against a local frame): the frame moves with it.
  lava_test::BlobWorld far = lava_test::blobWorld(120, 100, {700, 500}, 200, 4.0, 6.0, [](double x, double) {
    return 1000 + 0.1 * x;
  });
  lava::Grid<double> z = far.terrain->elevation();
  z.geo.x_min += 562000, z.geo.y_max += 5116000;
  far.fields.thickness.geo = far.fields.max_thickness.geo = far.fields.arrival_time.geo = z.geo;
  const lava::Terrain shifted(z);
  v.terrain = &shifted;
  v.fields = &far.fields;
  EXPECT_NEAR(rv::flowFocus(v).x, 562700.0, 1.0);
  EXPECT_NEAR(rv::flowFocus(v).y, 5116500.0, 1.0);

  // Before lava: the vents' mean; with none either, the terrain's centre.
  w.fields.max_thickness = lava::Grid<float>(w.fields.thickness.geo, 0.0f);
  v.terrain = w.terrain.get();
  v.fields = &w.fields;
  v.vents = {{"a", {100, 100}, 1.0}, {"b", {300, 200}, 1.0}};
  EXPECT_NEAR(rv::flowFocus(v).x, 200.0, 1e-9);
  EXPECT_NEAR(rv::flowFocus(v).y, 150.0, 1e-9);
  EXPECT_NEAR(rv::flowFocus(v).z, w.terrain->height(200, 150), 1e-9);
  v.vents.clear();
  EXPECT_NEAR(rv::flowFocus(v).x, 600.0, 1e-9);
  EXPECT_NEAR(rv::flowFocus(v).y, 500.0, 1e-9);
}

TEST(ForecastMarkers, ShippedRvizViewIsTheOneTheOverlayIsLaidOutFor) {
  std::ifstream in(std::string(LAVA_SOURCE_DIR) + "/config/rviz/forecast.rviz");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string cfg = ss.str();
  auto value = [&](const std::string& key) {
    std::smatch m;
    const std::regex re("\\n *" + key + ": *([^\\n]+)");
    EXPECT_TRUE(std::regex_search(cfg, m, re)) << key;
    return m.size() > 1 ? m[1].str() : std::string();
  };
  EXPECT_NE(cfg.find("Class: rviz/Orbit"), std::string::npos);
  EXPECT_EQ(value("Target Frame"), rv::kFlowFrame);
  EXPECT_EQ(value("Fixed Frame"), "map");
  EXPECT_NEAR(std::stod(value("Yaw")), rv::kShippedView.yaw, 1e-4);
  EXPECT_NEAR(std::stod(value("Pitch")), rv::kShippedView.pitch, 1e-4);
  EXPECT_NEAR(std::stod(value("Distance")), rv::kShippedView.distance, 1e-6);
  EXPECT_NEAR(std::stod(value("Field of View")), rv::kShippedView.fov, 1e-5);
  for (const char* k : {"X", "Y", "Z"}) EXPECT_EQ(value(std::string("        ") + k), "0") << "focal point " << k;
}
