// The persistent step loop (src/cuda/persistent_step.cuh) against the launch-per-pass path: the same forecast
// on both sides of the particle count where the solver switches between them. Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "../core/test_worlds.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "require_gpu.hpp"
#include "scoped_env.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

// Tolerances, with why: both paths run the same pass bodies on the same sorted order and reduce the step
// limits exactly, so they take the same steps; the compiler may still contract a multiply-add differently in
// the two kernels, a last-bit difference that a few hundred steps leave far below these.
constexpr double kPositionTol = 1e-6;   // [m], every particle
constexpr double kThicknessTol = 1e-4;  // [m], every raster cell
constexpr double kVolumeTol = 1e-9;     // relative, resident and outflow

/// Runs `scene` on `terrain` with the persistent loop up to `max_particles` (LAVA_CUDA_PERSISTENT_MAX is read
/// when the solver is made).
std::unique_ptr<ForecastDriver> runWith(std::size_t max_particles, std::shared_ptr<const Terrain> terrain,
                                        const Scene& scene) {
  setenv("LAVA_CUDA_PERSISTENT_MAX", std::to_string(max_particles).c_str(), 1);
  auto d = std::make_unique<ForecastDriver>(terrain, scene);
  unsetenv("LAVA_CUDA_PERSISTENT_MAX");
  d->run(scene.duration);
  return d;
}

struct Difference {
  double position = 0, thickness = 0;
  bool identical = true;
};
Difference compare(const ForecastDriver& a, const ForecastDriver& b) {
  Difference d;
  const ParticleSet pa = a.solver().particles(), pb = b.solver().particles();
  EXPECT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < std::min(pa.size(), pb.size()); ++i) {
    d.position = std::max({d.position, std::abs(pa.x[i] - pb.x[i]), std::abs(pa.y[i] - pb.y[i])});
    d.identical = d.identical && pa.x[i] == pb.x[i] && pa.y[i] == pb.y[i] && pa.h[i] == pb.h[i];
  }
  const ForecastFields fa = a.fields(), fb = b.fields();
  for (std::size_t i = 0; i < fa.thickness.data.size(); ++i)
    if (!std::isnan(fa.thickness.data[i]))
      d.thickness = std::max(d.thickness, std::abs(double(fa.thickness.data[i]) - double(fb.thickness.data[i])));
  const VolumeBudget ba = a.budget(), bb = b.budget();
  EXPECT_NEAR(ba.resident, bb.resident, kVolumeTol * ba.erupted);
  EXPECT_NEAR(ba.outflow, bb.outflow, kVolumeTol * ba.erupted);
  EXPECT_LT(bb.relativeError(), 1e-9);
  return d;
}

void expectSameForecast(const char* what, std::shared_ptr<const Terrain> terrain, const Scene& scene,
                        std::size_t threshold) {
  const auto per_pass = runWith(0, terrain, scene);
  const auto both = runWith(threshold, terrain, scene);
  const auto persistent = runWith(std::size_t(1) << 30, terrain, scene);
  ASSERT_STREQ(per_pass->solver().name(), "cuda");
  const auto& gpu = dynamic_cast<const KedadryCordonnier2024Cuda&>(persistent->solver());
  EXPECT_TRUE(gpu.lastAdvancePersistent()) << "the persistent run must take the persistent loop";
  EXPECT_FALSE(dynamic_cast<const KedadryCordonnier2024Cuda&>(per_pass->solver()).lastAdvancePersistent());
  const std::size_t n = per_pass->solver().size();
  ASSERT_GT(n, threshold) << "the scene must grow past the threshold, so that the switch happens mid-run";
  for (const auto* run : {both.get(), persistent.get()}) {
    const Difference d = compare(*per_pass, *run);
    std::printf("[ persistent ] %s, %zu particles, switch at %zu: max |dx| %.3g m, max |dh| %.3g m, %s; "
                "wall %.2f s (launch per pass %.2f s)\n", what, n, run == both.get() ? threshold : 0, d.position,
                d.thickness, d.identical ? "bit-identical" : "not bit-identical", run->summary().wall_time,
                per_pass->summary().wall_time);
    EXPECT_LT(d.position, kPositionTol);
    EXPECT_LT(d.thickness, kThicknessTol);
  }
}

/// The crater's first ten minutes with the loop on one cluster up to `cluster_max` particles (0: the graph), with
/// `lanes` threads a particle ("": chosen).
std::unique_ptr<ForecastDriver> craterOnCluster(const std::string& cluster_max, const std::string& lanes) {
  const Scene s = craterScene(Backend::Cuda, 600.0);
  std::unique_ptr<ForecastDriver> d;
  {
    ScopedEnv a("LAVA_CUDA_CLUSTER_MAX", cluster_max), b("LAVA_CUDA_LANES", lanes);
    d = std::make_unique<ForecastDriver>(bundledDem(), s);
  }
  d->run(s.duration);
  return d;
}
bool ranOnCluster(const ForecastDriver& d) {
  return dynamic_cast<const KedadryCordonnier2024Cuda&>(d.solver()).lastAdvanceCluster();
}

}  // namespace

TEST(CudaPersistent, ClusterLoopWithTheGraphsLanesGivesTheGraphsForecast) {
  // The same lanes on both paths, so the same sums: only a multiply-add contracted differently could differ.
  REQUIRE_GPU();
  const auto graph = craterOnCluster("0", "8"), cluster = craterOnCluster("1e9", "8");
  if (!ranOnCluster(*cluster)) GTEST_SKIP() << "this device has no thread-block clusters (sm_90 and later)";
  EXPECT_FALSE(ranOnCluster(*graph));
  const Difference d = compare(*graph, *cluster);
  std::printf("[ cluster ] crater, 10 min, 8 lanes, %zu particles: max |dx| %.3g m, max |dh| %.3g m, %s; wall %.2f s "
              "(graph %.2f s)\n", cluster->solver().size(), d.position, d.thickness,
              d.identical ? "bit-identical" : "not bit-identical", cluster->summary().wall_time,
              graph->summary().wall_time);
  EXPECT_LT(d.position, kPositionTol);
  EXPECT_LT(d.thickness, kThicknessTol);
}

TEST(CudaPersistent, ClusterLoopWithItsOwnLanesAgreesWithTheGraph) {
  // The cluster's lanes fill its few thousand threads, not the device's, so its sums split differently; merging
  // then makes the particle count chaotic (CudaDefaultScene states why), so the forecast agrees to the default
  // scene's tolerances, not to rounding.
  REQUIRE_GPU();
  const auto graph = craterOnCluster("0", ""), cluster = craterOnCluster("1e9", "");
  if (!ranOnCluster(*cluster)) GTEST_SKIP() << "this device has no thread-block clusters (sm_90 and later)";
  const double n_graph = static_cast<double>(graph->solver().size()), n_cluster = static_cast<double>(cluster->solver().size());
  EXPECT_NEAR(n_cluster, n_graph, 0.03 * n_graph);
  const VolumeBudget bg = graph->budget(), bc = cluster->budget();
  EXPECT_NEAR(bc.resident, bg.resident, kVolumeTol * bg.erupted);
  EXPECT_LT(bc.relativeError(), 1e-9);
  const ForecastFields fg = graph->fields(), fc = cluster->fields();
  double peak = 0, worst = 0;
  for (std::size_t i = 0; i < fg.max_thickness.data.size(); ++i) {
    const double a = fg.max_thickness.data[i], b = fc.max_thickness.data[i];
    if (std::isnan(a) || std::isnan(b)) continue;
    peak = std::max(peak, a);
    worst = std::max(worst, std::abs(a - b));
  }
  std::printf("[ cluster ] crater, 10 min, own lanes: %zu against %zu particles, max |dh_max| %.3g m of %.3g m; wall "
              "%.2f s (graph %.2f s)\n", cluster->solver().size(), graph->solver().size(), worst, peak,
              cluster->summary().wall_time, graph->summary().wall_time);
  EXPECT_LT(worst, 0.15 * peak);
}

TEST(CudaPersistent, CraterForecastIsTheSameOnBothSidesOfTheThreshold) {
  // The default scene's first ten minutes: 0 to about 100 particles of 15 m, merging and the semi-implicit
  // surface at their defaults; the persistent loop up to 50 particles, then launches per pass.
  REQUIRE_GPU();
  const Scene s = craterScene(Backend::Cuda, 600.0);
  expectSameForecast("crater, 10 min", bundledDem(), s, 50);
}

TEST(CudaPersistent, ThermalForecastIsTheSameOnBothSidesOfTheThreshold) {
  // Cooling, a yield strength and solidification (the bed rebuilt under the flow) on both paths. At 850 s the
  // first pulse (50 particles) is rock and the second holds 37 particles on it (CPU), so the count crosses the
  // threshold three times; by the scene's 1500 s every particle has solidified and there would be none to compare.
  REQUIRE_GPU();
  Scene s = solidifyingScene(Backend::Cuda);
  s.duration = 850.0;
  auto terrain = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  expectSameForecast("solidifying pulses", terrain, s, 20);
}

TEST(CudaPersistent, BatchedEnsembleMembersAreTheSameOnBothPaths) {
  // Eight tiled members (one grid keyed by member and cell, per-member mobility) through the persistent loop's
  // bounding box in tile coordinates and its member keys.
  REQUIRE_GPU();
  Scene s = spreadConeScene(Backend::Cuda, 8, 120.0);
  s.ensemble.batch = true;
  s.ensemble.viscosity_log10_stddev = 0.2;
  const auto terrain = summitCone();
  auto run = [&](std::size_t max_particles) {
    setenv("LAVA_CUDA_PERSISTENT_MAX", std::to_string(max_particles).c_str(), 1);
    EnsembleResult r = runEnsemble(ForecastDriver(terrain, s), s.duration);
    unsetenv("LAVA_CUDA_PERSISTENT_MAX");
    return r;
  };
  const EnsembleResult per_pass = run(0), persistent = run(std::size_t(1) << 30);
  ASSERT_TRUE(per_pass.batched);
  ASSERT_EQ(per_pass.members.size(), persistent.members.size());
  double worst = 0;
  for (std::size_t k = 0; k < per_pass.members.size(); ++k) {
    const Grid<float>& a = per_pass.members[k].thickness;
    const Grid<float>& b = persistent.members[k].thickness;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
      ASSERT_EQ(std::isnan(a.data[i]), std::isnan(b.data[i])) << "member " << k << ", cell " << i;
      if (!std::isnan(a.data[i])) worst = std::max(worst, std::abs(double(a.data[i]) - double(b.data[i])));
    }
    EXPECT_EQ(per_pass.summaries[k].steps, persistent.summaries[k].steps) << "member " << k;
  }
  std::printf("[ persistent ] 8 batched members: max |dh| %.3g m\n", worst);
  EXPECT_LT(worst, kThicknessTol);
}
