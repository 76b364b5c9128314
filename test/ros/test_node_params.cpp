// The node's parameters (src/ros/node_params): the node's own list, the scene's sections through the scene
// parser, the node's defaults, unknown names and the messages that name a parameter as the node does.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <yaml-cpp/yaml.h>

#include "lava_forecast/core/types.hpp"
#include "node_params.hpp"

namespace {

using XmlRpc::XmlRpcValue;
using lava::rosnode::nodeParams;
using lava::rosnode::NodeParams;

/// YAML as rosparam loads it: integers, reals, booleans and strings by the text's look.
XmlRpcValue fromYaml(const YAML::Node& n) {
  if (n.IsMap()) {
    XmlRpcValue v;
    for (const auto& kv : n) v[kv.first.Scalar()] = fromYaml(kv.second);
    return v;
  }
  if (n.IsSequence()) {
    XmlRpcValue v;
    v.setSize(static_cast<int>(n.size()));
    for (std::size_t i = 0; i < n.size(); ++i) v[static_cast<int>(i)] = fromYaml(n[i]);
    return v;
  }
  const std::string s = n.Scalar();
  if (s == "true" || s == "false") return XmlRpcValue(s == "true");
  try {
    std::size_t end = 0;
    const int i = std::stoi(s, &end);
    if (end == s.size()) return XmlRpcValue(i);
  } catch (const std::exception&) {
  }
  try {
    std::size_t end = 0;
    const double d = std::stod(s, &end);
    if (end == s.size()) return XmlRpcValue(d);
  } catch (const std::exception&) {
  }
  return XmlRpcValue(s);
}

NodeParams read(const std::string& yaml) { return nodeParams(fromYaml(YAML::Load(yaml)), "test"); }

std::string error(const std::string& yaml) {
  try {
    read(yaml);
  } catch (const lava::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(NodeParams, DefaultsAreTheNodesOwn) {
  const NodeParams p = nodeParams(XmlRpcValue(), "test");
  EXPECT_DOUBLE_EQ(p.horizon, 21600.0);
  EXPECT_DOUBLE_EQ(p.forecast_period, 600.0);
  EXPECT_DOUBLE_EQ(p.max_future_stamp, 5.0);
  EXPECT_DOUBLE_EQ(p.max_vent_rate, 100.0);
  EXPECT_DOUBLE_EQ(p.max_terrain_rate, 10.0);
  EXPECT_EQ(p.map_frame, "map");
  EXPECT_EQ(p.crs_frame, "utm");
  EXPECT_FALSE(p.map_origin.has_value());  // the DEM's south-west corner
  EXPECT_DOUBLE_EQ(p.tf_wait, 5.0);
  EXPECT_TRUE(p.dem_file.empty());
  EXPECT_TRUE(p.output_dir.empty());
  EXPECT_DOUBLE_EQ(p.output_keep, 48.0);
  EXPECT_DOUBLE_EQ(p.max_past_stamp, 3600.0);
  EXPECT_TRUE(p.unknown.empty());
  EXPECT_DOUBLE_EQ(p.scene.duration, 21600.0);
  EXPECT_FALSE(p.scene.thermal.enabled);
  EXPECT_DOUBLE_EQ(p.scene.solver.wall_budget, 600.0);  // the forecast period
  EXPECT_EQ(p.scene.solver.backend, lava::Backend::Auto);
}

TEST(NodeParams, TheShippedConfigIsKnownKeyForKey) {
  const NodeParams p = nodeParams(fromYaml(YAML::LoadFile(LAVA_SOURCE_DIR "/config/forecast_node.yaml")), "config");
  EXPECT_TRUE(p.unknown.empty()) << p.unknown.front();
  EXPECT_FALSE(p.scene.thermal.enabled);
  EXPECT_DOUBLE_EQ(p.scene.thermal.viscosity.mu0, 1000.0);  // lava/viscosity
  EXPECT_DOUBLE_EQ(p.scene.thermal.viscosity.t_ref, 1423.15);
  EXPECT_EQ(p.scene.solver.implicit_sweeps, 16);
  EXPECT_EQ(p.scene.ensemble.members, 0);
}

TEST(NodeParams, LaunchValuesReachTheScene) {
  const NodeParams p = read(
      "{horizon: 600, forecast_period: 0, backend: cpu, arrival_threshold: 0.2, monitor_interval: 5,"
      " lava: {viscosity: 500}, solver: {threads: 1, particle_spacing: 20, relaxation_floor: -1},"
      " thermal: {enabled: true, solidus: 1390, yield: {law: constant, tau0: 20000}},"
      " ensemble: {members: 3, seed: 11, dem_noise: {amplitude: 0.5}}, max_future_stamp: 30}");
  EXPECT_DOUBLE_EQ(p.horizon, 600.0);
  EXPECT_DOUBLE_EQ(p.scene.duration, 600.0);
  EXPECT_DOUBLE_EQ(p.max_future_stamp, 30.0);
  EXPECT_EQ(p.scene.solver.backend, lava::Backend::Cpu);
  EXPECT_DOUBLE_EQ(p.scene.output.arrival_threshold, 0.2);
  EXPECT_DOUBLE_EQ(p.scene.output.monitor_interval, 5.0);
  EXPECT_EQ(p.scene.solver.threads, 1);
  EXPECT_DOUBLE_EQ(p.scene.solver.wall_budget, 0.0);  // the spacing is set
  EXPECT_TRUE(p.scene.thermal.enabled);
  EXPECT_DOUBLE_EQ(p.scene.thermal.solidus, 1390.0);
  EXPECT_DOUBLE_EQ(p.scene.thermal.viscosity.mu0, 500.0);
  EXPECT_EQ(p.scene.thermal.yield.law, lava::rheology::YieldLaw::Constant);
  EXPECT_EQ(p.scene.ensemble.members, 3);
  EXPECT_EQ(p.scene.ensemble.seed, 11u);
  EXPECT_DOUBLE_EQ(p.scene.ensemble.dem_noise_amplitude, 0.5);
  EXPECT_DOUBLE_EQ(read("{forecast_period: 60, solver: {wall_budget: 0}}").scene.solver.wall_budget, 0.0);
  EXPECT_DOUBLE_EQ(read("{forecast_period: 60}").scene.solver.wall_budget, 60.0);
  EXPECT_FALSE(read("{thermal: {solidus: 1390}}").scene.thermal.enabled);  // off unless enabled
}

TEST(NodeParams, UnknownNamesAreListedAsTheNodeNamesThem) {
  const NodeParams p = read("{bogus: 1, solver: {cfll: 0.3, cfl: 0.3}, thermal: {cooling: {ambiant: 290}},"
                            " diagnostic_period: 1.0}");
  ASSERT_EQ(p.unknown.size(), 3u);
  EXPECT_EQ(p.unknown[0], "~bogus");
  EXPECT_EQ(p.unknown[1], "~thermal/cooling/ambiant");
  EXPECT_EQ(p.unknown[2], "~solver/cfll");
  EXPECT_DOUBLE_EQ(p.scene.solver.cfl, 0.3);
}

TEST(NodeParams, TerrainCrsParameters) {
  const NodeParams d = nodeParams(XmlRpcValue(), "test");
  EXPECT_FALSE(d.terrain.assume_dem_crs);  // a map without a CRS is refused unless told otherwise
  EXPECT_TRUE(d.terrain.vertical_datum.empty());
  EXPECT_TRUE(std::isnan(d.terrain.vertical_offset));  // no offset: another datum is refused
  const NodeParams p = read("{terrain: {assume_dem_crs: true, vertical_datum: NGVD29, vertical_offset: -1.05}}");
  EXPECT_TRUE(p.terrain.assume_dem_crs);
  EXPECT_EQ(p.terrain.vertical_datum, "NGVD29");
  EXPECT_DOUBLE_EQ(p.terrain.vertical_offset, -1.05);
  EXPECT_TRUE(p.unknown.empty());
  EXPECT_DOUBLE_EQ(read("{terrain: {vertical_offset: 2}}").terrain.vertical_offset, 2.0);
  const NodeParams u = read("{terrain: {asume_dem_crs: true}}");
  ASSERT_EQ(u.unknown.size(), 1u);
  EXPECT_EQ(u.unknown[0], "~terrain/asume_dem_crs");
  EXPECT_NE(error("{terrain: {assume_dem_crs: 1}}").find("~terrain/assume_dem_crs must be true or false"),
            std::string::npos);
  EXPECT_NE(error("{terrain: {vertical_datum: 5}}").find("~terrain/vertical_datum must be a string"), std::string::npos);
  EXPECT_NE(error("{terrain: {vertical_offset: high}}").find("~terrain/vertical_offset must be a number"),
            std::string::npos);
  EXPECT_NE(error("{terrain: on}").find("~terrain must be a group"), std::string::npos);
}

TEST(NodeParams, TerrainSourcesAndWhatIfParameters) {
  const NodeParams d = nodeParams(XmlRpcValue(), "test");
  EXPECT_EQ(d.cloud.min_points, 3);
  EXPECT_EQ(d.grid_map_layer, "elevation");
  EXPECT_DOUBLE_EQ(d.what_if_rate, 0.0);  // clicks are ignored unless asked for
  const NodeParams p =
      read("{terrain: {cloud_min_points: 5, grid_map_layer: elevation_inpainted}, what_if: {clicked_point_rate: 25}}");
  EXPECT_EQ(p.cloud.min_points, 5);
  EXPECT_EQ(p.grid_map_layer, "elevation_inpainted");
  EXPECT_DOUBLE_EQ(p.what_if_rate, 25.0);
  EXPECT_TRUE(p.unknown.empty());
  EXPECT_DOUBLE_EQ(read("{what_if: {clicked_point_rate: 12.5}}").what_if_rate, 12.5);
  const NodeParams u = read("{what_if: {clicked_rate: 1}}");
  ASSERT_EQ(u.unknown.size(), 1u);
  EXPECT_EQ(u.unknown[0], "~what_if/clicked_rate");
  EXPECT_NE(error("{terrain: {cloud_min_points: 0}}").find("~terrain/cloud_min_points must be a whole number >= 1"),
            std::string::npos);
  EXPECT_NE(error("{terrain: {cloud_min_points: 2.5}}").find("~terrain/cloud_min_points"), std::string::npos);
  EXPECT_NE(error("{terrain: {grid_map_layer: 3}}").find("~terrain/grid_map_layer must be a layer name"),
            std::string::npos);
  EXPECT_NE(error("{what_if: {clicked_point_rate: -1}}").find("~what_if/clicked_point_rate must be >= 0"),
            std::string::npos);
  EXPECT_NE(error("{what_if: {clicked_point_rate: lots}}").find("~what_if/clicked_point_rate must be a number"),
            std::string::npos);
  EXPECT_NE(error("{what_if: 5}").find("~what_if must be a group"), std::string::npos);
}

TEST(NodeParams, MapFrameParameters) {
  const NodeParams p = read("{map_frame: site, crs_frame: nad27_utm10, map_origin: [560000, 5110000.5], "
                            "terrain: {tf_wait: 0.5}}");
  EXPECT_EQ(p.map_frame, "site");
  EXPECT_EQ(p.crs_frame, "nad27_utm10");
  ASSERT_TRUE(p.map_origin.has_value());
  EXPECT_DOUBLE_EQ(p.map_origin->x, 560000.0);
  EXPECT_DOUBLE_EQ(p.map_origin->y, 5110000.5);
  EXPECT_DOUBLE_EQ(p.tf_wait, 0.5);
  EXPECT_TRUE(p.unknown.empty());
  for (const char* bad : {"{map_origin: [1]}", "{map_origin: [1, 2, 3]}", "{map_origin: [1, x]}", "{map_origin: 5}",
                          "{map_origin: [.nan, 0]}"})
    EXPECT_NE(error(bad).find("~map_origin must be [x, y]"), std::string::npos) << bad << ": " << error(bad);
  EXPECT_NE(error("{crs_frame: map}").find("~crs_frame must name a frame other than ~map_frame ('map')"),
            std::string::npos);
  EXPECT_NE(error("{map_frame: utm}").find("~crs_frame must name a frame other than"), std::string::npos);
  EXPECT_NE(error("{crs_frame: ''}").find("~crs_frame must name a frame"), std::string::npos);
  EXPECT_NE(error("{terrain: {tf_wait: -1}}").find("~terrain/tf_wait must be in [0, 3600]"), std::string::npos);
}

TEST(NodeParams, BadValuesAreRefusedByTheirNodeNames) {
  EXPECT_NE(error("{solver: {velocity: fast}}").find("'~solver/velocity' has unknown value 'fast'"), std::string::npos)
      << error("{solver: {velocity: fast}}");
  EXPECT_NE(error("{backend: gpu}").find("'~backend'"), std::string::npos) << error("{backend: gpu}");
  EXPECT_NE(error("{output_keep: 2.5}").find("~output_keep must be a whole number"), std::string::npos);
  EXPECT_NE(error("{output_keep: -1}").find("~output_keep"), std::string::npos);
  EXPECT_NE(error("{max_past_stamp: -5}").find("~max_past_stamp must be >= 0"), std::string::npos);
  EXPECT_DOUBLE_EQ(read("{output_keep: 3, max_past_stamp: 0}").output_keep, 3.0);
  EXPECT_NE(error("{arrival_threshold: thick}").find("'~arrival_threshold' must be a number"), std::string::npos);
  EXPECT_NE(error("{ensemble: {seed: -1}}").find("'~ensemble/seed'"), std::string::npos);
  EXPECT_NE(error("{horizon: -1}").find("~horizon must be positive"), std::string::npos);
  EXPECT_NE(error("{horizon: soon}").find("~horizon must be a number"), std::string::npos);
  EXPECT_NE(error("{map_frame: 3}").find("~map_frame must be a string"), std::string::npos);
  EXPECT_NE(error("{solver: {cfl: 2}}").find("solver.cfl must lie in (0, 1]"), std::string::npos);
}

}  // namespace
