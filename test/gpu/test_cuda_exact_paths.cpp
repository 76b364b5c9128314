// Paths of the CUDA backend that must give the same forecast to the bit, since they compute the same terms in the
// same order: the Jacobi sweeps' stored couplings (src/cuda/step_state.cuh, Couplings) against sweeps that search
// the neighbours every time, the one-block sort of small counts (smallSortDevice) against CUB's radix sort with
// the bounding box of boxDevice, the register-bounded builds of the passes (interaction_kernels.cuh) against
// the unbounded ones, and the sweeps on one thread-block cluster (clusterSweepsDevice) or in one cooperative launch
// (gridSweepsDevice) against a launch a sweep, and the step limits folded in by the passes against a reduction.
// Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../core/test_worlds.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "require_gpu.hpp"
#include "scoped_env.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

using Overrides = std::vector<std::pair<const char*, std::string>>;

/// The crater's first 20 minutes (0 to about 200 particles; semi-implicit surface and merging at their
/// defaults) with the LAVA_CUDA_* overrides given (an empty value: the default).
std::unique_ptr<ForecastDriver> crater(const Overrides& overrides) {
  const Scene s = craterScene(Backend::Cuda, 1200.0);
  std::vector<std::unique_ptr<ScopedEnv>> env;
  for (const auto& [name, value] : overrides) env.push_back(std::make_unique<ScopedEnv>(name, value));
  auto d = std::make_unique<ForecastDriver>(bundledDem(), s);
  env.clear();
  d->run(s.duration);
  return d;
}
/// With `slots` stored couplings a row ("" : grown), `lanes` threads a particle ("" : chosen), and the persistent
/// loop if asked.
std::unique_ptr<ForecastDriver> crater(const std::string& slots, const std::string& lanes, bool persistent) {
  return crater({{"LAVA_CUDA_COUPLING_SLOTS", slots}, {"LAVA_CUDA_LANES", lanes},
                 {"LAVA_CUDA_PERSISTENT_MAX", persistent ? "1e9" : "0"}});
}

const KedadryCordonnier2024Cuda& gpuOf(const ForecastDriver& d) {
  return dynamic_cast<const KedadryCordonnier2024Cuda&>(d.solver());
}

bool identical(const ForecastDriver& a, const ForecastDriver& b) {
  const ParticleSet pa = a.solver().particles(), pb = b.solver().particles();
  if (pa.size() != pb.size()) return false;
  for (std::size_t i = 0; i < pa.size(); ++i)
    if (pa.x[i] != pb.x[i] || pa.y[i] != pb.y[i] || pa.h[i] != pb.h[i] || pa.volume[i] != pb.volume[i]) return false;
  const ForecastFields fa = a.fields(), fb = b.fields();
  for (std::size_t i = 0; i < fa.thickness.data.size(); ++i) {
    const float u = fa.thickness.data[i], v = fb.thickness.data[i];
    if (std::isnan(u) != std::isnan(v) || (!std::isnan(u) && u != v)) return false;
  }
  return true;
}

/// The crater with `overrides`, run twice: a GPU forecast that does not repeat itself to the bit would make the
/// comparisons with it meaningless.
std::unique_ptr<ForecastDriver> reference(const Overrides& overrides, const char* what) {
  auto first = crater(overrides);
  EXPECT_TRUE(identical(*first, *crater(overrides))) << what << " does not repeat its own forecast";
  return first;
}

/// Searching sweeps (0 slots) against rows that hold one term (most threads search: stored and searching lanes
/// mix within a particle) and grown rows.
void expectStoringChangesNothing(const std::string& lanes, bool persistent) {
  const auto search = reference({{"LAVA_CUDA_COUPLING_SLOTS", "0"}, {"LAVA_CUDA_LANES", lanes},
                                 {"LAVA_CUDA_PERSISTENT_MAX", persistent ? "1e9" : "0"}}, "the searching sweeps");
  ASSERT_STREQ(search->solver().name(), "cuda");
  EXPECT_EQ(gpuOf(*search).lastAdvancePersistent(), persistent);
  for (const char* slots : {"1", ""}) {
    const auto stored = crater(slots, lanes, persistent);
    std::printf("[ couplings ] lanes %s, %s, slots %s (now %u): %zu particles, %s\n", lanes.empty() ? "chosen" : lanes.c_str(),
                persistent ? "persistent" : "graph", *slots ? slots : "grown", gpuOf(*stored).couplingSlots(),
                stored->solver().size(), identical(*search, *stored) ? "bit-identical" : "DIFFERENT");
    EXPECT_TRUE(identical(*search, *stored)) << "slots " << (*slots ? slots : "grown");
  }
}

}  // namespace

TEST(CudaCouplings, StoredRowsGiveTheSearchedForecastToTheBit) {
  REQUIRE_GPU();
  expectStoringChangesNothing("", false);
}

TEST(CudaCouplings, OneLaneRowsGrowToTheirLongestAndChangeNoBit) {
  // One thread a particle: a particle of the crater's pond has tens of couplings, more than the first rows hold,
  // so the rows grow after the first batch.
  REQUIRE_GPU();
  expectStoringChangesNothing("1", false);
  const auto grown = crater("", "1", false);
  EXPECT_GT(gpuOf(*grown).couplingSlots(), 8u) << "the rows must have grown past their first 8 slots";
}

TEST(CudaCouplings, PersistentLoopReadsTheRowsAlike) {
  REQUIRE_GPU();
  expectStoringChangesNothing("", true);
}

TEST(CudaSmallSort, OneBlockSortGivesTheRadixSortsForecastToTheBit) {
  // CUB's sort throughout, the one-block sort up to 50 particles (the count passes it mid-run) and throughout.
  REQUIRE_GPU();
  const auto radix = reference({{"LAVA_CUDA_SMALL_SORT_MAX", "0"}}, "the radix-sorted run");
  for (const char* max : {"50", "1e9"}) {
    const auto small = crater({{"LAVA_CUDA_SMALL_SORT_MAX", max}});
    ASSERT_GT(small->solver().size(), 50u);
    std::printf("[ small sort ] up to %s particles: %zu particles, %s\n", max, small->solver().size(),
                identical(*radix, *small) ? "bit-identical" : "DIFFERENT");
    EXPECT_TRUE(identical(*radix, *small)) << "one-block sort up to " << max;
  }
}

TEST(CudaSmallSort, BothBlockSizesGiveTheRadixSortsParticlesToTheBit) {
  // A sheet of 300 particles takes the quarter block, one of 1500 the whole block: 20 s on the incline each, with
  // CUB's sort and with the one-block sort.
  REQUIRE_GPU();
  const auto incline = splitIncline();
  for (const double x1 : {30.0, 110.0}) {
    auto run = [&](const char* max) {
      ScopedEnv e("LAVA_CUDA_SMALL_SORT_MAX", max);
      KedadryCordonnier2024Cuda s(splitNumerics(false), incline);
      fillJitteredLattice(s, 10, x1, 8, 23, 1.0, 1.0, 0.1, 20261225);
      s.advance(20.0);
      return s.particles();
    };
    const ParticleSet radix = run("0"), small = run("");
    ASSERT_EQ(radix.size(), small.size());
    std::printf("[ small sort ] %zu particles after 20 s\n", small.size());
    for (std::size_t i = 0; i < radix.size(); ++i) {
      ASSERT_EQ(radix.x[i], small.x[i]) << "particle " << i << " of " << radix.size();
      ASSERT_EQ(radix.y[i], small.y[i]) << "particle " << i << " of " << radix.size();
      ASSERT_EQ(radix.h[i], small.h[i]) << "particle " << i << " of " << radix.size();
    }
  }
}

TEST(CudaBoundedPasses, BoundedBuildsGiveTheUnboundedForecastToTheBit) {
  // The crater's few hundred particles take the unbounded builds by default; the bounded ones must compute the
  // same terms in the same order, only in fewer registers. With one lane a particle and with the chosen lanes.
  REQUIRE_GPU();
  for (const char* lanes : {"", "1"}) {
    const auto unbounded = reference({{"LAVA_CUDA_LANES", lanes}, {"LAVA_CUDA_BOUNDED_PASSES", "0"}}, "the unbounded run");
    const auto bounded = crater({{"LAVA_CUDA_LANES", lanes}, {"LAVA_CUDA_BOUNDED_PASSES", "1"}});
    std::printf("[ bounded ] lanes %s: %zu particles, %s\n", *lanes ? lanes : "chosen", bounded->solver().size(),
                identical(*unbounded, *bounded) ? "bit-identical" : "DIFFERENT");
    EXPECT_TRUE(identical(*unbounded, *bounded)) << "lanes " << (*lanes ? lanes : "chosen");
  }
}

TEST(CudaClusterSweeps, SweepsOnOneClusterGiveTheGraphsForecastToTheBit) {
  // With the lanes fixed the cluster's sweeps sum the terms a launch a sweep sums, in the same order: on the
  // cluster throughout, and from 50 particles on (the count passes it mid-run, so the paths switch).
  REQUIRE_GPU();
  for (const char* lanes : {"8", "32"}) {
    const auto graph = reference({{"LAVA_CUDA_LANES", lanes}, {"LAVA_CUDA_CLUSTER_SWEEPS_MAX", "0"}},
                                 "the sweeps launched one by one");
    EXPECT_FALSE(gpuOf(*graph).lastAdvanceSweptOnCluster());
    for (const char* max : {"1e9", "50"}) {
      const auto cluster = crater({{"LAVA_CUDA_LANES", lanes}, {"LAVA_CUDA_CLUSTER_SWEEPS_MAX", max}});
      if (std::string(max) == "1e9" && !gpuOf(*cluster).lastAdvanceSweptOnCluster())
        GTEST_SKIP() << "this device has no thread-block clusters (sm_90 and later)";
      ASSERT_GT(cluster->solver().size(), 50u);
      std::printf("[ cluster sweeps ] lanes %s, up to %s particles: %zu particles, %s\n", lanes, max,
                  cluster->solver().size(), identical(*graph, *cluster) ? "bit-identical" : "DIFFERENT");
      EXPECT_TRUE(identical(*graph, *cluster)) << "lanes " << lanes << ", up to " << max;
    }
  }
}

TEST(CudaGridSweeps, SweepsInOneCooperativeLaunchGiveTheLaunchesForecastToTheBit) {
  // The cooperative launch's threads are the launches' threads: the same rows, read from shared memory. Rows of
  // grown slots, of one slot (most terms searched), and none; in one launch throughout, and from 50 particles on
  // (the count passes it mid-run, so the paths switch).
  REQUIRE_GPU();
  for (const char* slots : {"", "1", "0"}) {
    const auto launches = reference({{"LAVA_CUDA_COUPLING_SLOTS", slots}, {"LAVA_CUDA_GRID_SWEEPS_MAX", "0"}},
                                    "the sweeps launched one by one");
    EXPECT_FALSE(gpuOf(*launches).lastAdvanceSweptOnGrid());
    for (const char* max : {"", "50"}) {
      const auto grid = crater({{"LAVA_CUDA_COUPLING_SLOTS", slots}, {"LAVA_CUDA_GRID_SWEEPS_MAX", max}});
      if (!*max && !gpuOf(*grid).lastAdvanceSweptOnGrid()) GTEST_SKIP() << "this device has no cooperative launches";
      ASSERT_GT(grid->solver().size(), 50u);
      std::printf("[ grid sweeps ] slots %s, up to %s particles: %zu particles, %s\n", *slots ? slots : "grown",
                  *max ? max : "any count", grid->solver().size(), identical(*launches, *grid) ? "bit-identical" : "DIFFERENT");
      EXPECT_TRUE(identical(*launches, *grid)) << "slots " << slots << ", up to " << max;
    }
  }
}

TEST(CudaFoldedLimits, FoldedStepLimitsGiveTheReducedLimitsForecastToTheBit) {
  // The passes fold the step limits in as they find them (Pass::fold); a reduction launched after each pass finds
  // the same least limits, so the same steps to the bit. With the sweeps launched one by one and in one launch.
  REQUIRE_GPU();
  for (const char* grid : {"0", ""}) {
    const auto reduced = reference({{"LAVA_CUDA_FOLDED_LIMITS", "0"}, {"LAVA_CUDA_GRID_SWEEPS_MAX", grid}},
                                   "the reduced limits");
    const auto folded = crater({{"LAVA_CUDA_GRID_SWEEPS_MAX", grid}});
    std::printf("[ folded limits ] sweeps %s: %zu particles, %zu and %zu steps, %s\n",
                *grid ? "launched one by one" : "in one launch", folded->solver().size(), reduced->summary().steps,
                folded->summary().steps, identical(*reduced, *folded) ? "bit-identical" : "DIFFERENT");
    EXPECT_EQ(reduced->summary().steps, folded->summary().steps);
    EXPECT_TRUE(identical(*reduced, *folded)) << "sweeps " << (*grid ? "launched" : "in one launch");
  }
}

TEST(CudaCouplings, MalformedSlotCountIsRefusedByName) {
  REQUIRE_GPU();
  auto t = makeTerrain(10, 10, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  for (const char* bad : {"-1", "many", "5000"}) {
    ScopedEnv e("LAVA_CUDA_COUPLING_SLOTS", bad);
    try {
      KedadryCordonnier2024Cuda s(makeNumerics(1.0, 1.0), t);
      ADD_FAILURE() << "LAVA_CUDA_COUPLING_SLOTS=" << bad << " was accepted";
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find("LAVA_CUDA_COUPLING_SLOTS"), std::string::npos) << ex.what();
    }
  }
}
