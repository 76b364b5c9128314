// Resolution by deadline (driver/resolution.hpp): a larger wall budget buys a finer spacing, and the forecast at the
// chosen spacing, probes included, finishes within the budget up to the stated margin.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "lava_forecast/driver/resolution.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A 1:10 slope of 4 m cells with a 1 m3/s vent for 20 min.
struct Slope {
  std::shared_ptr<Terrain> terrain = makeTerrain(100, 50, 4.0, 0.0, -100.0, [](double x, double) { return 0.1 * x; });
  Scene scene;
  Slope() {
    scene.duration = 1200.0;
    scene.solver.backend = Backend::Cpu;
    scene.solver.threads = 1;
    scene.vents.push_back({"v", {340.0, 0.0}, RateSchedule::constant(1.0)});
  }
  /// Wall time [s] of the forecast at `spacing` [m].
  double wall(double spacing) const {
    Scene s = scene;
    s.solver.particle_spacing = spacing;
    const auto t0 = std::chrono::steady_clock::now();
    ForecastDriver d(terrain, s);
    d.run(s.duration);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};

}  // namespace

TEST(Resolution, LargerBudgetBuysAFinerSpacingWithinTheBudget) {
  // Margin: the cost model extrapolates a power law one probe step, and ctest runs another test beside this one on
  // the two cores, so the whole (probes and forecast) may run to 1.6 times the budget; it aims at kBudgetMargin
  // (0.8) of it.
  const Slope w;
  const auto t0 = std::chrono::steady_clock::now();
  const ResolutionChoice small = chooseResolution(w.scene, w.terrain, 1.0);
  const double small_wall = w.wall(small.spacing);
  const double small_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto t1 = std::chrono::steady_clock::now();
  const ResolutionChoice large = chooseResolution(w.scene, w.terrain, 6.0);
  const double large_wall = w.wall(large.spacing);
  const double large_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  std::printf("[ resolution ] %s; ran %.2f s, %.2f s in all\n", small.describe().c_str(), small_wall, small_total);
  std::printf("[ resolution ] %s; ran %.2f s, %.2f s in all\n", large.describe().c_str(), large_wall, large_total);
  EXPECT_LT(large.spacing, 0.8 * small.spacing);
  EXPECT_LT(small_total, 1.6 * 1.0);
  EXPECT_LT(large_total, 1.6 * 6.0);
  EXPECT_GT(large_total, 0.3 * 6.0) << "the budget was left mostly unused";
  EXPECT_GT(large.expected_error, 0.0);
  EXPECT_LT(large.expected_error, small.expected_error);
}

TEST(Resolution, RefusesWhatItCannotChoose) {
  Slope w;
  EXPECT_THROW(chooseResolution(w.scene, w.terrain, 0.0), InputError);
  w.scene.solver.particle_spacing = 2.0;
  EXPECT_THROW(chooseResolution(w.scene, w.terrain, 5.0), InputError);
  w.scene.solver.wall_budget = 5.0;
  EXPECT_THROW(validateScene(w.scene), InputError);
}
