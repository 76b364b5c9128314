// Merging over-stacked particles on the GPU against the CPU (docs/method.md, "Merging over-stacked particles"):
// the same pairs merge in one step, and a lake merges until it is resolved. Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <cstdio>

#include "../core/test_worlds.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "require_gpu.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// Merging's over-stacked lake: a jittered 0.3 m lattice 4 m deep (areas about 0.09 m2, under the (0.35 m)^2 of
/// 1 m numerics) on a flat 20 m map.
std::shared_ptr<Terrain> flat() { return makeTerrain(20, 20, 1.0, 0.0, 0.0, [](double, double) { return 0.0; }); }
void fillOverStacked(Solver& s, unsigned seed) { fillJitteredLattice(s, 6, 14, 6, 14, 0.3, 4.0, 0.04, seed); }

}  // namespace

TEST(CudaMerging, OneStepMergesThePairsTheCpuMerges) {
  // Thickness is bit-identical on both backends (fixed point), so both find the same mutual nearest pairs: the
  // same count, and merged positions that agree to rounding. Thermal, so that the heat is checked too.
  REQUIRE_GPU();
  const unsigned seed = 20261216;
  auto t = flat();
  const Numerics num = thermalNumerics(makeNumerics(1.0, 1.0));
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  fillOverStacked(cpu, seed);
  ParticleSet p0 = cpu.particles();
  for (std::size_t i = 0; i < p0.size(); ++i) p0.T[i] = 1350.0 + 100.0 * ((i * 7919) % 101) / 100.0;
  cpu.setParticles(p0);
  gpu.setParticles(p0);
  cpu.advance(1e-6);
  gpu.advance(1e-6);
  const ParticleSet pc = cpu.particles(), pg = gpu.particles();
  std::printf("[ merge ] seed %u: %zu -> %zu (CPU) / %zu (GPU) particles\n", seed, p0.size(), pc.size(), pg.size());
  ASSERT_LT(pg.size(), p0.size());
  ASSERT_EQ(pg.size(), pc.size()) << "seed " << seed;
  const std::vector<std::size_t> ic = byPosition(pc), ig = byPosition(pg);
  for (std::size_t k = 0; k < ic.size(); ++k) {
    ASSERT_NEAR(pg.x[ig[k]], pc.x[ic[k]], 1e-9) << "seed " << seed << ", particle " << k;
    ASSERT_NEAR(pg.y[ig[k]], pc.y[ic[k]], 1e-9) << "seed " << seed << ", particle " << k;
    ASSERT_EQ(pg.volume[ig[k]], pc.volume[ic[k]]) << "seed " << seed << ", particle " << k;
  }
  EXPECT_NEAR(gpu.residentVolume(), p0.totalVolume(), 1e-13 * p0.totalVolume());
  EXPECT_NEAR(volumeMean(pg, pg.T), volumeMean(p0, p0.T), 1e-3) << "volume-mean temperature [K]";
}

TEST(CudaMerging, LakeMergesUntilResolvedAsOnTheCpu) {
  // Merging's StopsOnceTheLakeIsResolved on both backends: counts within 5% (after the first step the two sets
  // part by rounding), no over-stacked pair left within the merge spacing, no volume lost.
  REQUIRE_GPU();
  auto t = flat();
  const Numerics num = makeNumerics(1.0, 1.0, VelocityModel::Green, 1e6);
  KedadryCordonnier2024Cpu cpu(num, t);
  KedadryCordonnier2024Cuda gpu(num, t);
  fillOverStacked(cpu, 7);
  fillOverStacked(gpu, 7);
  const double V = cpu.residentVolume();
  for (int k = 1; k <= 20; ++k) {
    cpu.advance(k * 1e-4);
    gpu.advance(k * 1e-4);
  }
  cpu.computeFields();
  gpu.computeFields();
  const ParticleSet pc = cpu.particles(), pg = gpu.particles();
  std::printf("[ merge ] %zu (CPU) / %zu (GPU) particles\n", pc.size(), pg.size());
  EXPECT_NEAR(static_cast<double>(pg.size()) / pc.size(), 1.0, 0.05);
  EXPECT_EQ(overStackedPairs(pg, num.merge_spacing), 0u);
  EXPECT_NEAR(gpu.residentVolume() + gpu.outflowVolume(), V, 1e-12 * V);
}
