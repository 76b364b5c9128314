// The CUDA backend's thermal kernels against the CPU's and docs/physics.md E. Skips where no GPU is usable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../core/test_worlds.hpp"
#include "lava_forecast/core/rheology.hpp"
#include "lava_forecast/cuda/cuda_solver.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "require_gpu.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {
constexpr double kC = 273.15;

/// Volume-weighted means of x and T.
std::pair<double, double> meanXT(const ParticleSet& p) { return {volumeMean(p, p.x), volumeMean(p, p.T)}; }
}  // namespace

TEST(CudaThermal, IsothermalStateHasNoTemperatureAndThermalStateKeepsIt) {
  REQUIRE_GPU();
  auto t = makeTerrain(30, 30, 1.0, 0.0, 0.0, [](double x, double) { return -0.05 * x; });
  KedadryCordonnier2024Cuda iso(makeNumerics(1.0, 1.0), t), th(thermalNumerics(makeNumerics(1.0, 1.0)), t);
  fillLattice(iso, 10, 20, 10, 20, 1.0, 1.0);
  fillLattice(th, 10, 20, 10, 20, 1.0, 1.0);
  th.addParticles({{5.0, 5.0}}, {1.0}, 1500.0);
  iso.advance(1.0);
  th.advance(1.0);
  EXPECT_TRUE(iso.particles().T.empty());
  const ParticleSet p = th.particles();
  ASSERT_EQ(p.T.size(), p.size());
  std::size_t hot = 0;
  for (double T : p.T) hot += T > 1490.0 ? 1 : 0;
  EXPECT_EQ(hot, 1u) << "the particle added at 1500 K keeps its own temperature through sorts and compaction";
  // setParticles round trip, as the driver's solidification does it.
  th.setParticles(p);
  ParticleSet q = th.particles();
  std::sort(q.T.begin(), q.T.end());
  ParticleSet r = p;
  std::sort(r.T.begin(), r.T.end());
  EXPECT_EQ(q.T, r.T);
}

TEST(CudaThermal, StaticPondCoolsAsTheClosedFormSays) {
  // docs/physics.md E3, as Thermal.StaticPondCoolsAsTheClosedFormSays on the CPU: 1 m at 1150 C radiating to 300 K
  // reaches 1100 C after 729 s.
  REQUIRE_GPU();
  const RadiatingPond pond;
  KedadryCordonnier2024Cuda s(pond.num, pond.terrain);
  fillLattice(s, 0, 20, 0, 20, 1.0, 1.0);
  s.advance(729.0);
  const ParticleSet p = s.particles();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_NEAR(p.T[i] - kC, 1100.0, 0.6) << "particle " << i;
}

TEST(CudaThermal, CoolingBinghamSheetAgreesWithTheCpu) {
  // Thermal.CoolingSheetStopsSoonerTheFasterItCools's sheet (Dragoni viscosity and yield) on both backends: the
  // same travel and the same mean temperature while it flows and once it has stopped.
  REQUIRE_GPU();
  const double S = 0.1;
  auto t = makeTerrain(200, 16, 1.0, 0.0, 0.0, [&](double x, double) { return -S * x; });
  t->setPeriodic(false, true);
  Numerics n = thermalNumerics(makeNumerics(1.0, 0.2));
  n.thermal.viscosity.law = rheology::ViscosityLaw::Exponential;
  n.thermal.viscosity.t_ref = n.thermal.eruption_temperature;
  n.thermal.yield.law = rheology::YieldLaw::Dragoni;
  n.thermal.yield.t_liquidus = 1200 + kC;
  KedadryCordonnier2024Cpu cpu(n, t);
  KedadryCordonnier2024Cuda gpu(n, t);
  fillLattice(cpu, 20, 40, 0, 16, 1.0, 0.2);
  fillLattice(gpu, 20, 40, 0, 16, 1.0, 0.2);
  const double x0 = meanXT(cpu.particles()).first;
  for (double t_end : {300.0, 2400.0}) {
    cpu.advance(t_end);
    gpu.advance(t_end);
    const auto [xc, Tc] = meanXT(cpu.particles());
    const auto [xg, Tg] = meanXT(gpu.particles());
    EXPECT_GT(xc - x0, 0.5) << "it flowed";
    EXPECT_NEAR(xg - x0, xc - x0, 0.03 * (xc - x0)) << "travel by t = " << t_end << " s";
    EXPECT_NEAR(Tg, Tc, 0.5) << "mean temperature [K] at t = " << t_end << " s";
  }
}

TEST(CudaThermal, SolidificationKeepsTheVolumeBudgetAsOnTheCpu) {
  REQUIRE_GPU();
  auto t = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  ForecastDriver cpu(t, solidifyingScene(Backend::Cpu)), gpu(t, solidifyingScene(Backend::Cuda));
  ASSERT_STREQ(gpu.solver().name(), "cuda");
  cpu.run(800);  // the first pulse is rock, the second erupting onto it
  gpu.run(800);
  EXPECT_NEAR(gpu.budget().solidified, cpu.budget().solidified, 0.1 * cpu.budget().erupted);
  EXPECT_LT(gpu.budget().relativeError(), 1e-12);
  cpu.run(1500);
  gpu.run(1500);
  const VolumeBudget bc = cpu.budget(), bg = gpu.budget();
  EXPECT_LT(bg.relativeError(), 1e-12);
  EXPECT_GT(bg.solidified, 0.9 * bg.erupted);
  EXPECT_NEAR(bg.solidified, bc.solidified, 0.1 * bc.erupted) << "cpu solidified " << bc.solidified << " m3";
}
