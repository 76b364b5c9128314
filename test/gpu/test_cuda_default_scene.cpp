// The default scene (Mount St Helens crater, 50 m3/s) on both backends: the first hour of the forecast agrees.
// Reads the bundled ESRI ASCII copy of the DEM (no GDAL on the GPU machine). Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "../core/test_worlds.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "require_gpu.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

// Tolerances, with why: the backends take the same steps in the same order, but CUDA's FMA contraction and
// summation order differ in the last bits, which grows in a chaotic particle flow; fronts and volumes are
// what the product reports, so those are pinned tight, the rasters loosely.
constexpr double kVolumeTol = 1e-6;      // relative, resident and outflow
constexpr double kAreaTol = 0.03;        // relative, inundated area (front position)
constexpr double kThicknessTol = 0.15;   // of the peak thickness, cell by cell
// Relative, particles at the end: merging pairs over-stacked particles by thresholds, so the count follows the
// chaotic state. On the CPU alone, moving the vent by 1e-9 m or 1e-6 m takes the hour's 402 particles to 406 or
// 409; the GPU gave 399 (H200).
constexpr double kParticleTol = 0.03;

}  // namespace

TEST(CudaDefaultScene, FirstHourAgreesWithTheCpu) {
  REQUIRE_GPU();
  const auto terrain = bundledDem();
  const double T = 3600.0;
  ForecastDriver cpu(terrain, craterScene(Backend::Cpu, T)), gpu(terrain, craterScene(Backend::Cuda, T));
  ASSERT_STREQ(gpu.solver().name(), "cuda");
  cpu.run(T);
  gpu.run(T);
  const ForecastSummary sc = cpu.summary(), sg = gpu.summary();
  EXPECT_LT(sg.budget.relativeError(), 1e-9);
  EXPECT_NEAR(sg.budget.erupted, 50.0 * T, 1e-9 * 50.0 * T);
  EXPECT_NEAR(sg.budget.resident, sc.budget.resident, kVolumeTol * sc.budget.erupted);
  EXPECT_NEAR(sg.budget.outflow, sc.budget.outflow, kVolumeTol * sc.budget.erupted);
  EXPECT_NEAR(double(sg.particles), double(sc.particles), kParticleTol * sc.particles);
  EXPECT_NEAR(sg.inundated_area / sc.inundated_area, 1.0, kAreaTol);
  const ForecastFields fc = cpu.fields(), fg = gpu.fields();
  double worst = 0;
  for (std::size_t i = 0; i < fc.thickness.data.size(); ++i)
    worst = std::max(worst, std::abs(double(fc.thickness.data[i]) - double(fg.thickness.data[i])));
  EXPECT_LT(worst, kThicknessTol * sc.max_thickness) << "peak thickness " << sc.max_thickness << " m";
  std::printf("[ default scene 1 h ] cpu %zu steps %.2f s, gpu %zu steps %.2f s, max |dh| %.3f m of %.2f m, "
              "area ratio %.4f\n", sc.steps, sc.wall_time, sg.steps, sg.wall_time, worst, sc.max_thickness,
              sg.inundated_area / sc.inundated_area);
}
