// Scene YAML parsing: the CLI's file format.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/scene_yaml.hpp"
#include "test_support.hpp"

using lava::InputError;
using lava::Scene;
using lava_test::ScratchDir;

namespace {

/// A folder holding a (dummy) terrain file, since the parser only checks that the file exists.
class SceneYaml : public ::testing::Test {
 protected:
  void SetUp() override { dir_.write("dem.tif", "placeholder"); }

  Scene parse(const std::string& yaml) { return lava::parseScene(yaml, dir_.path().string(), "test.yaml"); }
  /// The InputError message for `yaml`; fails the test when it parses.
  std::string error(const std::string& yaml) {
    try {
      parse(yaml);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError for:\n" << yaml;
    return {};
  }
  void expectError(const std::string& yaml, std::initializer_list<std::string> parts) {
    const std::string msg = error(yaml);
    for (const std::string& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
  }

  ScratchDir dir_;
};

const std::string kVents = "vents:\n  - {x: 562650.0, y: 5116370.0, rate: 50.0}\n";
const std::string kValid = "terrain: {file: dem.tif}\n" + kVents + "duration: 21600.0\n";

TEST_F(SceneYaml, FullSceneWithConstantRateAndSchedule) {
  const Scene s = parse(R"(
terrain: {file: dem.tif}
vents:
  - {x: 562650.0, y: 5116370.0, rate: 50.0, start: 10.0, end: 21600.0}
  - id: north
    x: 562000
    y: 5117000
    rate: [[0, 10.0], [3600, 50.0], [7200, 0]]
    start: 60
lava: {density: 2500.0, viscosity: 1.0e4, gravity: 9.8}
duration: 21600.0
solver:
  backend: cpu
  velocity: local
  kernel: series
  alpha: 3
  particle_spacing: 7.5
  reference_thickness: auto
  smoothing_ratio: 2.5
  kernel_tail: 1e-4
  max_kernel_ratio: 4
  cfl: 0.35
  diffusion_number: 0.1
  min_thickness: 0.01
  relaxation_floor: 0.5
  max_particles: 1e6
  threads: 2
output: {arrival_threshold: 0.5, monitor_interval: 30}
)");
  EXPECT_EQ(s.terrain_file, (dir_.path() / "dem.tif").lexically_normal().string());
  ASSERT_EQ(s.vents.size(), 2u);
  EXPECT_EQ(s.vents[0].id, "vent0");
  EXPECT_EQ(s.vents[0].position.x, 562650.0);
  EXPECT_EQ(s.vents[0].position.y, 5116370.0);
  EXPECT_EQ(s.vents[0].rate.start, 10.0);
  EXPECT_EQ(s.vents[0].rate.end, 21600.0);
  EXPECT_DOUBLE_EQ(s.vents[0].rate.rate(100.0), 50.0);
  EXPECT_EQ(s.vents[1].id, "north");
  ASSERT_EQ(s.vents[1].rate.points.size(), 3u);
  EXPECT_EQ(s.vents[1].rate.points[1].first, 3600.0);
  EXPECT_EQ(s.vents[1].rate.points[1].second, 50.0);
  EXPECT_EQ(s.vents[1].rate.start, 60.0);
  EXPECT_EQ(s.vents[1].rate.end, 1e300);
  EXPECT_DOUBLE_EQ(s.vents[1].rate.rate(1800.0), 30.0);
  EXPECT_EQ(s.lava.density, 2500.0);
  EXPECT_EQ(s.lava.viscosity, 1e4);
  EXPECT_EQ(s.lava.gravity, 9.8);
  EXPECT_EQ(s.duration, 21600.0);
  EXPECT_EQ(s.solver.backend, lava::Backend::Cpu);
  EXPECT_EQ(s.solver.velocity, lava::VelocityModel::Local);
  EXPECT_EQ(s.solver.kernel, lava::KernelKind::Series);
  EXPECT_EQ(s.solver.alpha, 3.0);
  EXPECT_EQ(s.solver.particle_spacing, 7.5);
  EXPECT_EQ(s.solver.reference_thickness, 0.0);
  EXPECT_EQ(s.solver.smoothing_ratio, 2.5);
  EXPECT_EQ(s.solver.kernel_tail, 1e-4);
  EXPECT_EQ(s.solver.max_kernel_ratio, 4.0);
  EXPECT_EQ(s.solver.cfl, 0.35);
  EXPECT_EQ(s.solver.diffusion_number, 0.1);
  EXPECT_EQ(s.solver.min_thickness, 0.01);
  EXPECT_EQ(s.solver.relaxation_floor, 0.5);
  EXPECT_EQ(s.solver.max_particles, 1000000u);
  EXPECT_EQ(s.solver.threads, 2);
  EXPECT_EQ(s.output.arrival_threshold, 0.5);
  EXPECT_EQ(s.output.monitor_interval, 30.0);
}

TEST_F(SceneYaml, MinimalSceneTakesDefaults) {
  const Scene s = parse(kValid);
  const lava::SolverOptions def_solver;
  const lava::LavaProperties def_lava;
  EXPECT_EQ(s.solver.backend, def_solver.backend);
  EXPECT_EQ(s.solver.cfl, def_solver.cfl);
  EXPECT_EQ(s.solver.max_particles, def_solver.max_particles);
  EXPECT_EQ(s.lava.viscosity, def_lava.viscosity);
  EXPECT_EQ(s.vents[0].rate.start, 0.0);
  EXPECT_EQ(s.vents[0].rate.end, 1e300);
  EXPECT_EQ(s.output.arrival_threshold, lava::OutputOptions().arrival_threshold);
}

TEST_F(SceneYaml, AbsoluteTerrainPathIsKept) {
  const std::string abs = (dir_.path() / "dem.tif").string();
  const Scene s = lava::parseScene("terrain: {file: '" + abs + "'}\n" + kVents + "duration: 1\n", "/nonexistent",
                                   "x.yaml");
  EXPECT_EQ(s.terrain_file, abs);
}

TEST_F(SceneYaml, LoadSceneResolvesTerrainAgainstTheSceneFolder) {
  lava_test::fs::create_directories(dir_.path() / "scenes");
  const std::string p = dir_.write("scenes/s.yaml", "terrain: {file: ../dem.tif}\n" + kVents + "duration: 5\n");
  const Scene s = lava::loadScene(p);
  EXPECT_EQ(s.terrain_file, (dir_.path() / "dem.tif").lexically_normal().string());
  EXPECT_EQ(s.duration, 5.0);

  const std::string missing = dir_ / "nope.yaml";
  try {
    lava::loadScene(missing);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string bad = dir_.write("bad.yaml", kValid + "colour: red\n");
  try {
    lava::loadScene(bad);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'colour' in " + bad), std::string::npos) << e.what();
  }
}

TEST_F(SceneYaml, UnknownKeysNameTheirPath) {
  expectError(kValid + "colour: red\n", {"unknown key 'colour'", "test.yaml"});
  expectError(kValid + "solver: {backend: cpu, foo: 1}\n", {"unknown key 'solver.foo'", "test.yaml"});
  expectError(kValid + "lava: {density: 2600, temperature: 1100}\n", {"unknown key 'lava.temperature'"});
  expectError(kValid + "output: {arrival: 1}\n", {"unknown key 'output.arrival'"});
  expectError("terrain: {file: dem.tif, band: 2}\n" + kVents + "duration: 1\n", {"unknown key 'terrain.band'"});
  expectError("terrain: {file: dem.tif}\nvents:\n  - {x: 1, y: 2, rate: 3, colour: red}\nduration: 1\n",
              {"unknown key 'vents[0].colour'"});
}

TEST_F(SceneYaml, MissingRequiredKeys) {
  expectError("terrain: {file: dem.tif}\n" + kVents, {"missing required key 'duration'"});
  expectError(kVents + "duration: 1\n", {"missing required key 'terrain'"});
  expectError("terrain: {}\n" + kVents + "duration: 1\n", {"missing required key 'terrain.file'"});
  expectError("terrain: {file: dem.tif}\nduration: 1\n", {"missing required key 'vents'"});
  expectError("terrain: {file: dem.tif}\nvents:\n  - {x: 1, rate: 3}\nduration: 1\n",
              {"missing required key 'vents[0].y'"});
  expectError("", {"empty scene"});
}

TEST_F(SceneYaml, VentsByLatitudeAndLongitude) {
  const Scene s = parse("terrain: {file: dem.tif}\nvents:\n  - {id: c, lat: 46.19978, lon: -122.18918, rate: 5}\n"
                        "  - {x: 562650.0, y: 5116370.0, rate: 1}\nduration: 60\n");
  ASSERT_EQ(s.vents.size(), 2u);
  EXPECT_TRUE(s.vents[0].givenByLonLat());
  EXPECT_DOUBLE_EQ(s.vents[0].lonlat.x, -122.18918);
  EXPECT_DOUBLE_EQ(s.vents[0].lonlat.y, 46.19978);
  EXPECT_TRUE(std::isnan(s.vents[0].position.x));  // placed once the DEM is loaded (io/dem_crs.hpp)
  EXPECT_FALSE(s.vents[1].givenByLonLat());
  const std::string head = "terrain: {file: dem.tif}\nvents:\n  - ";
  expectError(head + "{x: 1, y: 2, lat: 46, lon: -122, rate: 1}\nduration: 1\n",
              {"'vents[0]' gives both x/y and lat/lon"});
  expectError(head + "{lat: 46, rate: 1}\nduration: 1\n", {"missing required key 'vents[0].lon'"});
  expectError(head + "{lat: 96, lon: -122, rate: 1}\nduration: 1\n", {"'vents[0].lat' must lie in [-90, 90]"});
  expectError(head + "{lat: 46, lon: 238, rate: 1}\nduration: 1\n", {"'vents[0].lon' must lie in [-180, 180]"});
  expectError(head + "{lat: north, lon: -122, rate: 1}\nduration: 1\n", {"'vents[0].lat' must be a number"});
  expectError(head + "{rate: 1}\nduration: 1\n", {"'vents[0]' has no position", "lat and lon"});
}

TEST_F(SceneYaml, MissingTerrainFile) {
  expectError("terrain: {file: nowhere/dem.tif}\n" + kVents + "duration: 1\n",
              {"terrain file not found: ", "nowhere/dem.tif"});
}

TEST_F(SceneYaml, WrongTypesNameTheKey) {
  expectError("terrain: {file: dem.tif}\n" + kVents + "duration: long\n", {"'duration' must be a number", "long"});
  expectError(kValid + "solver: {cfl: [1, 2]}\n", {"'solver.cfl' must be a number"});
  expectError(kValid + "solver: {threads: 1.5}\n", {"'solver.threads' must be an integer"});
  expectError(kValid + "solver: {max_particles: 0}\n", {"'solver.max_particles' must be between"});
  expectError(kValid + "solver: 3\n", {"'solver' must be a mapping"});
  expectError("terrain: dem.tif\n" + kVents + "duration: 1\n", {"'terrain' must be a mapping"});
  expectError("terrain: {file: dem.tif}\nvents: {x: 1}\nduration: 1\n", {"'vents' must be a list"});
  expectError("terrain: {file: dem.tif}\nvents:\n  - {x: east, y: 2, rate: 3}\nduration: 1\n",
              {"'vents[0].x' must be a number"});
  expectError(kValid + "lava: {viscosity: }\n", {"'lava.viscosity' must be a number"});
}

TEST_F(SceneYaml, RelaxationFloorTakesAutoSecondsOrZero) {
  EXPECT_EQ(parse(kValid + "solver: {relaxation_floor: auto}\n").solver.relaxation_floor, -1.0);
  EXPECT_EQ(parse(kValid + "solver: {relaxation_floor: 0}\n").solver.relaxation_floor, 0.0);
  EXPECT_THROW(lava::validateScene(parse(kValid + "solver: {relaxation_floor: -2}\n")), lava::InputError);
}

TEST_F(SceneYaml, SemiImplicitStepKeys) {
  const lava::Scene s = parse(kValid + "solver: {implicit_gain: 10, implicit_sweeps: 8}\n");
  EXPECT_EQ(s.solver.implicit_gain, 10.0);
  EXPECT_EQ(s.solver.implicit_sweeps, 8);
  EXPECT_EQ(parse(kValid).solver.implicit_gain, 40.0);
  EXPECT_THROW(lava::validateScene(parse(kValid + "solver: {implicit_gain: 0.5}\n")), lava::InputError);
  EXPECT_THROW(parse(kValid + "solver: {implicit_sweeps: 0}\n"), lava::InputError);
  EXPECT_EQ(parse(kValid + "solver: {strips: 4}\n").solver.strips, 4);
  EXPECT_EQ(parse(kValid).solver.strips, 1) << "one forecast on one solver unless asked";
  EXPECT_THROW(parse(kValid + "solver: {strips: 0}\n"), lava::InputError);
}

TEST_F(SceneYaml, MergeRatioKey) {
  EXPECT_EQ(parse(kValid + "solver: {merge_ratio: 0}\n").solver.merge_ratio, 0.0);
  EXPECT_EQ(parse(kValid).solver.merge_ratio, 0.35);
  EXPECT_THROW(lava::validateScene(parse(kValid + "solver: {merge_ratio: 1.5}\n")), lava::InputError);
  EXPECT_THROW(lava::validateScene(parse(kValid + "solver: {merge_ratio: -0.1}\n")), lava::InputError);
}

TEST_F(SceneYaml, EnumValues) {
  expectError(kValid + "solver: {backend: gpu}\n", {"'solver.backend' has unknown value 'gpu'", "auto, cpu, cuda"});
  expectError(kValid + "solver: {velocity: fast}\n", {"'solver.velocity' has unknown value 'fast'"});
  expectError(kValid + "solver: {kernel: approx}\n", {"'solver.kernel' has unknown value 'approx'"});
  EXPECT_EQ(parse(kValid + "solver: {backend: cuda}\n").solver.backend, lava::Backend::Cuda);
  EXPECT_EQ(parse(kValid + "solver: {backend: auto}\n").solver.backend, lava::Backend::Auto);
}

TEST_F(SceneYaml, ScheduleMustBeStrictlyIncreasingPairs) {
  const std::string head = "terrain: {file: dem.tif}\nduration: 100\nvents:\n";
  expectError(head + "  - {x: 1, y: 2, rate: [[0, 1], [10, 2], [10, 3]]}\n",
              {"'vents[0].rate'", "strictly increasing"});
  expectError(head + "  - {x: 1, y: 2, rate: [[0, 1], [20, 2], [10, 3]]}\n", {"strictly increasing"});
  expectError(head + "  - {x: 1, y: 2, rate: [[0, 1, 2]]}\n", {"'vents[0].rate[0]' must be a [time s, rate m3/s] pair"});
  expectError(head + "  - {x: 1, y: 2, rate: []}\n", {"'vents[0].rate' needs at least one"});
}

// The messages come from validateScene (core); only their gist is checked here.
TEST_F(SceneYaml, ValidateSceneRejectsNegativeRateAndDuration) {
  expectError("terrain: {file: dem.tif}\nvents:\n  - {x: 1, y: 2, rate: -5}\nduration: 100\n",
              {"negative", "test.yaml"});
  expectError("terrain: {file: dem.tif}\nvents:\n  - {x: 1, y: 2, rate: [[0, 1], [10, -2]]}\nduration: 100\n",
              {"negative", "test.yaml"});
  expectError("terrain: {file: dem.tif}\n" + kVents + "duration: -1\n", {"duration", "test.yaml"});
  expectError("terrain: {file: dem.tif}\n" + kVents + "duration: 0\n", {"duration", "test.yaml"});
  expectError(kValid + "lava: {viscosity: -3}\n", {"viscosity", "test.yaml"});
}

TEST_F(SceneYaml, EmptyVentListIsRefused) {
  expectError("terrain: {file: dem.tif}\nvents: []\nduration: 100\n", {"'vents' is empty", "test.yaml"});
}

TEST_F(SceneYaml, DuplicateKeysAndVentIds) {
  expectError(kValid + "duration: 5\n", {"duplicate key 'duration'"});
  expectError("terrain: {file: dem.tif}\nvents:\n  - {id: a, x: 1, y: 2, rate: 3}\n  - {id: a, x: 1, y: 2, rate: 3}\n"
              "duration: 1\n",
              {"duplicate vent id 'a'"});
}

TEST_F(SceneYaml, InvalidYamlSaysWhere) { expectError(kValid + "solver: {backend: [cpu\n", {"invalid YAML", "line"}); }

}  // namespace

TEST_F(SceneYaml, ThermalBlockTurnsTheThermalPhysicsOn) {
  EXPECT_FALSE(parse(kValid).thermal.enabled);
  const Scene s = parse(kValid + R"(thermal:
  eruption_temperature: 1438
  viscosity: {law: vft, A: -4.55, B: 5406, C: 615.7}
  yield: {law: dragoni, liquidus: 1473}
  cooling: {emissivity: 0.9, crust_fraction: 0.5, convection: 24}
)");
  EXPECT_TRUE(s.thermal.enabled);
  EXPECT_EQ(s.thermal.eruption_temperature, 1438.0);
  EXPECT_EQ(s.thermal.viscosity.law, lava::rheology::ViscosityLaw::Vft);
  EXPECT_EQ(s.thermal.viscosity.C, 615.7);
  EXPECT_EQ(s.thermal.yield.law, lava::rheology::YieldLaw::Dragoni);
  EXPECT_EQ(s.thermal.cooling.crust_fraction, 0.5);
  EXPECT_EQ(s.thermal.cooling.convection, 24.0);
  EXPECT_FALSE(parse(kValid + "thermal: {enabled: false}\n").thermal.enabled);
  const Scene v = parse("terrain: {file: dem.tif}\nvents:\n  - {x: 1.0, y: 2.0, rate: 5.0, temperature: 1410}\n"
                        "duration: 60.0\nthermal: {}\n");
  EXPECT_EQ(v.vents[0].temperature, 1410.0);
  EXPECT_TRUE(std::isnan(parse(kValid).vents[0].temperature));
  expectError(kValid + "thermal: {viscosity: {law: arrhenius}}\n", {"thermal.viscosity.law", "vft"});
  expectError(kValid + "thermal: {cooling: {albedo: 0.3}}\n", {"thermal.cooling.albedo"});
  expectError(kValid + "thermal: {eruption_temperature: 200}\n", {"eruption_temperature", "ambient"});
  const Scene r = parse(kValid + "thermal: {solidus: 1200, stop_speed: 0.001}\n");
  EXPECT_EQ(r.thermal.solidus, 1200.0);
  EXPECT_EQ(r.thermal.stop_speed, 0.001);
  expectError(kValid + "thermal: {solidus: 1500}\n", {"thermal.solidus"});
}

TEST_F(SceneYaml, EnsembleBlockAndRateSpread) {
  EXPECT_EQ(parse(kValid).ensemble.members, 0);
  const Scene s = parse("terrain: {file: dem.tif}\nvents:\n  - {x: 1.0, y: 2.0, rate: 5.0, rate_stddev: 1.5}\n"
                        "duration: 60.0\nensemble: {members: 12, seed: 99, vent_position_stddev: 25, "
                        "viscosity_log10_stddev: 0.3, dem_noise: {amplitude: 2, correlation_length: 60}, threads: 3}\n");
  EXPECT_EQ(s.vents[0].rate_stddev, 1.5);
  EXPECT_EQ(s.ensemble.members, 12);
  EXPECT_EQ(s.ensemble.seed, 99u);
  EXPECT_EQ(s.ensemble.vent_position_stddev, 25.0);
  EXPECT_EQ(s.ensemble.viscosity_log10_stddev, 0.3);
  EXPECT_EQ(s.ensemble.dem_noise_amplitude, 2.0);
  EXPECT_EQ(s.ensemble.dem_noise_correlation, 60.0);
  EXPECT_EQ(s.ensemble.threads, 3);
  EXPECT_EQ(s.ensemble.backend, lava::Backend::Auto);
  EXPECT_EQ(parse(kValid + "ensemble: {members: 2, backend: cpu}\n").ensemble.backend, lava::Backend::Cpu);
  EXPECT_TRUE(s.ensemble.batch);
  EXPECT_FALSE(parse(kValid + "ensemble: {members: 2, batch: false}\n").ensemble.batch);
  EXPECT_EQ(s.ensemble.gpus, 0);
  EXPECT_EQ(parse(kValid + "ensemble: {members: 2, gpus: 4}\n").ensemble.gpus, 4);
  expectError(kValid + "ensemble: {gpus: -1}\n", {"ensemble.gpus"});
  EXPECT_EQ(parse(kValid + "ensemble: {members: 200, batches_per_gpu: 3}\n").ensemble.batches_per_gpu, 3);
  EXPECT_EQ(parse(kValid).ensemble.batches_per_gpu, 0) << "automatic";
  expectError(kValid + "ensemble: {batches_per_gpu: -2}\n", {"ensemble.batches_per_gpu"});
  expectError(kValid + "ensemble: {batch: maybe}\n", {"ensemble.batch"});
  expectError(kValid + "ensemble: {backend: gpu}\n", {"ensemble.backend", "cuda"});
  expectError(kValid + "ensemble: {members: -1}\n", {"ensemble.members"});
  expectError(kValid + "ensemble: {members: 2.5}\n", {"ensemble.members", "integer"});
  expectError(kValid + "ensemble: {spread: 1}\n", {"ensemble.spread"});
  expectError(kValid + "ensemble: {dem_noise: {amplitude: -1}}\n", {"ensemble", "amplitude"});
}

TEST(SceneFiles, TheBundledScenesLoad) {
  // config/scenes/: the default scene and its thermal and ensemble variants, against the bundled DEM.
  const std::string dir = std::string(LAVA_SOURCE_DIR) + "/config/scenes/";
  EXPECT_FALSE(lava::loadScene(dir + "st_helens.yaml").thermal.enabled);
  const Scene t = lava::loadScene(dir + "st_helens_thermal.yaml");
  EXPECT_TRUE(t.thermal.enabled);
  EXPECT_EQ(t.thermal.viscosity.law, lava::rheology::ViscosityLaw::Vft);
  const Scene e = lava::loadScene(dir + "st_helens_ensemble.yaml");
  EXPECT_GT(e.ensemble.members, 1);
  EXPECT_GT(e.vents[0].rate_stddev, 0.0);
}

TEST(SceneOptions, TheOptionSectionsAloneWithUnknownKeysListedOrRefused) {
  const YAML::Node sections = YAML::Load("{solver: {cfl: 0.3, cfll: 1}, thermal: {cooling: {ambiant: 290}}}");
  Scene s;
  std::vector<std::string> unknown;
  lava::parseSceneOptions(sections, s, "params", &unknown);
  EXPECT_DOUBLE_EQ(s.solver.cfl, 0.3);
  EXPECT_TRUE(s.thermal.enabled);  // the block's presence, as in a scene file
  ASSERT_EQ(unknown.size(), 2u);
  EXPECT_EQ(unknown[0], "thermal.cooling.ambiant");
  EXPECT_EQ(unknown[1], "solver.cfll");
  Scene t;
  try {
    lava::parseSceneOptions(sections, t, "params");
    ADD_FAILURE() << "an unknown key was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'thermal.cooling.ambiant'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("in params"), std::string::npos) << e.what();
  }
  EXPECT_THROW(lava::parseSceneOptions(YAML::Load("{vents: []}"), t, "params"), InputError);  // options only
}
