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

// Tolerances, with why: the backends take the same steps in the same order, but CUDA's FMA contraction,
// summation order and float Green weights differ in the last bits, which grows in a chaotic particle flow; fronts
// and volumes are what the product reports, so those are pinned tight, the rasters loosely. The chaos, measured on
// the CPU alone (2-core VM): moving the vent by 1e-9, 1e-6, 1e-3 and 1e-2 m takes the hour's 402 particles to
// 406, 409, 402 and 406, its 31 inundated 30 m cells to 32, 31, 30 and 31, and the largest difference in
// thickness from the unmoved run to 1.34, 1.37, 1.19 and 1.15 m of the 19.79 m peak.
constexpr double kVolumeTol = 1e-6;      // relative, resident and outflow
constexpr double kAreaCells = 1.0;       // inundated area (front position), in cells of the DEM
constexpr double kThicknessTol = 0.15;   // of the peak thickness, cell by cell
constexpr double kParticleTol = 0.03;    // relative, particles at the end (merging follows the chaotic state)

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
  EXPECT_NEAR(sg.inundated_area, sc.inundated_area, kAreaCells * terrain->geometry().cellArea());
  const ForecastFields fc = cpu.fields(), fg = gpu.fields();
  double worst = 0;
  for (std::size_t i = 0; i < fc.thickness.data.size(); ++i)
    worst = std::max(worst, std::abs(double(fc.thickness.data[i]) - double(fg.thickness.data[i])));
  EXPECT_LT(worst, kThicknessTol * sc.max_thickness) << "peak thickness " << sc.max_thickness << " m";
  std::printf("[ default scene 1 h ] cpu %zu steps %.2f s, gpu %zu steps %.2f s, max |dh| %.3f m of %.2f m, "
              "area ratio %.4f\n", sc.steps, sc.wall_time, sg.steps, sg.wall_time, worst, sc.max_thickness,
              sg.inundated_area / sc.inundated_area);
}
