// Forecasts that do not depend on the horizon asked (docs/method.md, "Scale-aware defaults" and "Outputs"): the
// state and the rasters at time t are the same whether the forecast runs to t or beyond, because no numerical
// setting is sized on the duration; and the thickness raster's footprint is as sharp as the particles allow.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "lava_forecast/validation/reference_solutions.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// The bundled St Helens DEM (30 m) and the north-flank vent of docs/benchmarks/terrain_accuracy.md.
Scene flankScene(double duration) {
  Scene s;
  s.duration = duration;
  s.solver.backend = Backend::Cpu;
  s.vents.push_back({"north_flank", {562500.0, 5117400.0}, RateSchedule::constant(50.0)});
  return s;
}

void expectSameRaster(const Grid<float>& a, const Grid<float>& b, const char* what) {
  ASSERT_EQ(a.data.size(), b.data.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i)
    if (!(a.data[i] == b.data[i] || (std::isnan(a.data[i]) && std::isnan(b.data[i])))) ++differ;
  EXPECT_EQ(differ, 0u) << what << ": cells that differ";
}

}  // namespace

TEST(Horizon, StateAtHalfAnHourIsTheSameWhateverTheHorizon) {
  // No setting is sized on the duration (spacing, relaxation floor, output sampling), so a 30 min and a 2 h
  // forecast of the same eruption agree at 30 min to the bit.
  const auto dem = testing_worlds::bundledDem();
  ForecastDriver short_run(dem, flankScene(1800.0)), long_run(dem, flankScene(7200.0));
  EXPECT_EQ(short_run.summary().numerics.spacing, long_run.summary().numerics.spacing);
  EXPECT_EQ(short_run.summary().numerics.relaxation_floor, long_run.summary().numerics.relaxation_floor);
  short_run.run(1800.0);
  long_run.run(1800.0);
  ASSERT_GT(short_run.particles().size(), 50u);
  expectSameParticles(short_run.particles(), long_run.particles());
  const ForecastFields a = short_run.fields(), b = long_run.fields();
  expectSameRaster(a.thickness, b.thickness, "thickness");
  expectSameRaster(a.max_thickness, b.max_thickness, "max thickness");
  expectSameRaster(a.arrival_time, b.arrival_time, "arrival time");
}

TEST(Horizon, AutomaticSettingsFollowTheTerrainAndTheLavaNotTheDuration) {
  Grid<double> g;
  g.geo.cols = g.geo.rows = 4;
  g.geo.dx = g.geo.dy = 30.0;
  g.data.assign(16, 0.0);
  const Terrain flat(g);
  Scene s = flankScene(600.0);
  const Numerics n = deriveNumerics(s, flat);
  EXPECT_EQ(n.spacing, 15.0);  // half a DEM cell: a particle holds under a minute of the 50 m3/s vent
  // The floor is the relaxation time of a support-scale wave in lava ten reference thicknesses deep.
  const double c = s.lava.mobility(), h_deep = kFloorDepthRatio * 0.8 * std::pow(50.0 / c, 0.25);
  EXPECT_NEAR(n.relaxation_floor, n.support * n.support / (c * h_deep * h_deep * h_deep), 1e-12);
  s.duration = 5 * 86400.0;
  EXPECT_EQ(deriveNumerics(s, flat).relaxation_floor, n.relaxation_floor);
  EXPECT_EQ(deriveNumerics(s, flat).particle_volume, n.particle_volume);
}

TEST(Horizon, ArrivalTimesAreInterpolatedBetweenSamples) {
  // Sampled every 600 s, a flow front that crosses cells in between still gets arrival times that vary
  // smoothly with distance instead of taking the 600 s steps of the sampling.
  auto t = makeTerrain(80, 20, 2.0, 0.0, -20.0, [](double x, double) { return -0.1 * x; });
  Scene s;
  s.duration = 3000.0;
  s.solver.backend = Backend::Cpu;
  s.solver.particle_spacing = 2.0;
  s.output.monitor_interval = 600.0;
  s.vents.push_back({"v", {10.0, 0.0}, RateSchedule::constant(0.5)});
  ForecastDriver d(t, s);
  d.run(s.duration);
  const Grid<float> at = d.fields().arrival_time;
  int off_grid = 0, arrived = 0;
  for (int c = 0; c < at.geo.cols; ++c) {
    const float a = at.at(c, at.geo.rows / 2);
    if (std::isnan(a) || a == 0.0f) continue;
    ++arrived;
    if (std::fmod(a, 600.0f) != 0.0f) ++off_grid;
  }
  ASSERT_GT(arrived, 5);
  EXPECT_GE(off_grid, arrived - 1) << "arrival times stuck to the 600 s sampling";
}

TEST(SharpOutputs, FlatPlaneFootprintMatchesHuppertsRadius) {
  // 2e4 m3 released at 200 m3/s for 100 s onto a flat plane of 5 m cells, default numerics, 6 h: the cells whose
  // thickness raster reads over 5 mm cover Huppert's constant-volume disc (docs/physics.md C1) to within 2% in
  // radius. Spread over the whole thickness support (2.5 local spacings) instead of the covered cells, the
  // footprint would lie 8% beyond the front.
  auto t = makeTerrain(160, 160, 5.0, -400.0, -400.0, [](double, double) { return 0.0; });
  Scene s;
  s.duration = 21600.0;
  s.solver.backend = Backend::Cpu;
  s.vents.push_back({"v", {0.0, 0.0}, RateSchedule::constant(200.0, 0.0, 100.0)});
  ForecastDriver d(t, s);
  d.run(s.duration);
  const Grid<float> th = d.fields().thickness;
  std::size_t wet = 0;
  for (float h : th.data) wet += h > 0.005f;
  const double r_raster = std::sqrt(wet * th.geo.cellArea() / M_PI);
  const validation::SimilarityCurrent huppert(validation::Geometry::Axisymmetric, 0.0);
  const double r_n = huppert.front(s.lava.mobility(), 2e4, s.duration - 50.0);
  std::printf("[ footprint ] raster radius %.2f m, Huppert %.2f m (%+.2f%%), %zu particles\n", r_raster, r_n,
              100 * (r_raster / r_n - 1), d.particles().size());
  EXPECT_NEAR(r_raster / r_n, 1.0, 0.02);
}
