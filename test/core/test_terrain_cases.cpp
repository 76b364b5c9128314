// Real-terrain accuracy (docs/benchmarks/terrain_accuracy.md): the scores behave as scores, and on the bundled
// St Helens DEM the local velocity model converges to the grid reference solver of the same 0-th order
// lubrication equation as the particle spacing halves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "lava_forecast/validation/grid_lubrication.hpp"
#include "lava_forecast/validation/terrain_cases.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::validation;

namespace {

FlowMaps particleMaps(const std::shared_ptr<const Terrain>& dem, TerrainCase c, double spacing) {
  c.scene.solver.velocity = VelocityModel::Local;
  c.scene.solver.particle_spacing = spacing;
  ForecastDriver d(dem, c.scene);
  d.run(c.scene.duration);
  const ForecastFields f = d.fields();
  return {f.max_thickness, f.arrival_time};
}

}  // namespace

TEST(TerrainScores, IdenticalMapsScorePerfectAndAShiftedOneDoesNot) {
  auto t = testing_worlds::makeTerrain(40, 40, 10.0, 0.0, 0.0, [](double, double) { return 0.0; });
  FlowMaps a{Grid<float>(t->geometry(), 0.0f), Grid<float>::filledNaN(t->geometry())};
  for (int r = 10; r < 30; ++r)
    for (int c = 10; c < 20; ++c) {
      a.max_thickness.at(c, r) = 2.0f;
      a.arrival_time.at(c, r) = 100.0f * c;
    }
  FlowMaps b = a;
  for (int r = 10; r < 30; ++r) {
    b.max_thickness.at(10, r) = 0.0f;  // one column of 10 lost, one gained
    b.max_thickness.at(20, r) = 2.0f;
  }
  const std::vector<Vent> vents = {{"v", {105.0, 205.0}, RateSchedule::constant(1.0)}};
  const FlowScore same = scoreFlow(a, a, vents), shifted = scoreFlow(b, a, vents);
  EXPECT_EQ(same.jaccard_01, 1.0);
  EXPECT_EQ(same.l1, 0.0);
  EXPECT_NEAR(shifted.jaccard_01, 180.0 / 220.0, 1e-12);
  EXPECT_NEAR(shifted.l1, 0.2, 1e-12);
  EXPECT_GT(shifted.runout, same.runout);
}

TEST(TerrainCases, LocalModelConvergesToTheGridReferenceOnStHelens) {
  // The north-flank case for 20 min: the local model at 60 m and 30 m particles against the grid solver on the
  // DEM refined twice (15 m cells). Both solve the 0-th order lubrication equation on the same bilinear bed, so
  // what remains is numerical error, and halving the spacing must cut it. Measured: L1 1.74 -> 1.10 (the
  // vent's coarse particles, 90 s of lava each at 60 m, pile up its max thickness), Jaccard 0.17 -> 0.54, run-out
  // 365 -> 636 m against 824 m; the bounds leave most of that margin.
  const auto dem = testing_worlds::bundledDem();
  TerrainCase c = terrainCase("flank", 1200.0);
  GridLubrication ref(dem, 2, c.scene.lava, gridVents(c), c.scene.output.arrival_threshold);
  ref.advance(c.scene.duration);
  const FlowMaps grid = flowMapsOnDem(ref);
  const FlowScore coarse = scoreFlow(particleMaps(dem, c, 60.0), grid, c.scene.vents);
  const FlowScore fine = scoreFlow(particleMaps(dem, c, 30.0), grid, c.scene.vents);
  std::printf("[ flank 20 min, local vs grid ] 60 m: L1 %.3f, Jaccard %.3f, run-out %.0f m; 30 m: L1 %.3f, Jaccard "
              "%.3f, run-out %.0f m; reference run-out %.0f m\n", coarse.l1, coarse.jaccard_01, coarse.runout,
              fine.l1, fine.jaccard_01, fine.runout, fine.runout_ref);
  EXPECT_LT(fine.l1, 0.9 * coarse.l1);
  EXPECT_GT(fine.jaccard_01, coarse.jaccard_01);
  EXPECT_LT(std::abs(fine.runout - fine.runout_ref), std::abs(coarse.runout - coarse.runout_ref) + 30.0);
  EXPECT_LT(ref.budget().relativeError(), 1e-12);
}
