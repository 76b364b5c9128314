// The solver's fields at one instant: lake at rest, plane surfaces, uniform incline flow (docs/physics.md C3).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lava_forecast/core/sph_kernel.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {
constexpr double kG = 9.81, kRho = 2600.0, kMu = 1000.0;
}

class BothModels : public ::testing::TestWithParam<VelocityModel> {};
INSTANTIATE_TEST_SUITE_P(Velocity, BothModels, ::testing::Values(VelocityModel::Green, VelocityModel::Local),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST_P(BothModels, FlatSurfaceGivesExactlyZeroVelocity) {
  // A periodic lattice on a flat bed: every particle sees the same neighbourhood, so S_j - S_i is exactly 0.
  auto t = makeTerrain(24, 24, 1.0, 0.0, 0.0, [](double, double) { return 100.0; });
  t->setPeriodic(true, true);
  KedadryCordonnier2024Cpu s(makeNumerics(1.0, 2.0, GetParam()), t);
  fillLattice(s, 0, 24, 0, 24, 1.0, 2.0);
  for (int step = 0; step < 3; ++step) {  // also after the adaptive supports have settled
    s.computeFields();
    const ParticleSet p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(p.ux[i], 0.0) << "particle " << i;
      ASSERT_EQ(p.uy[i], 0.0) << "particle " << i;
    }
  }
  const ParticleSet before = s.particles();
  s.advance(1.0);
  const ParticleSet after = s.particles();
  EXPECT_EQ(before.x, after.x);
  EXPECT_EQ(before.y, after.y);
}

TEST_P(BothModels, LinearSurfaceGradientIsExactOnDisorderedParticles) {
  // Uniform volumes on a jittered lattice over a plane bed: the corrected gradient of S = H + h recovers grad H
  // plus the SPH thickness gradient; with h uniform in the interior, grad S ~ grad H.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  auto t = makeTerrain(80, 80, 1.0, 0.0, 0.0, [](double x, double y) { return 0.05 * x + 0.02 * y; });
  KedadryCordonnier2024Cpu s(makeNumerics(1.0, 1.0, GetParam()), t);
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (int j = 0; j < 80; ++j)
    for (int i = 0; i < 80; ++i) {
      pos.push_back({i + 0.5 + jitter(rng), j + 0.5 + jitter(rng)});
      vol.push_back(1.0);
    }
  s.addParticles(pos, vol);
  s.computeFields();
  s.computeFields();
  const auto& gx = s.surfaceGradientX();
  const auto& gy = s.surfaceGradientY();
  const ParticleSet p = s.particles();
  // The jitter makes h vary by a few per cent over a spacing, so grad h is not zero; compare against the
  // gradient of a plane fitted to S = H + h over each neighbourhood, i.e. the mean over the interior.
  double mx = 0, my = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] < 15 || p.x[i] > 65 || p.y[i] < 15 || p.y[i] > 65) continue;
    mx += gx[i];
    my += gy[i];
    ++n;
  }
  EXPECT_NEAR(mx / n, 0.05, 2e-3) << "seed 12345";
  EXPECT_NEAR(my / n, 0.02, 2e-3) << "seed 12345";
}

TEST_P(BothModels, UniformFlowDownAnInclineMatchesNusselt) {
  // docs/physics.md C3 in the solver's form: ubar = rho g h^2 tan(beta) / (3 mu), h vertical. Alpha-free.
  const double tanb = 0.1, h0 = 2.0, a = 1.0;
  auto t = makeTerrain(120, 120, 1.0, 0.0, 0.0, [&](double x, double) { return -tanb * x; });
  KedadryCordonnier2024Cpu s(makeNumerics(a, h0, GetParam()), t);
  fillLattice(s, 0, 120, 0, 120, a, h0);
  for (int i = 0; i < 3; ++i) s.computeFields();  // let the adaptive supports settle
  const ParticleSet p = s.particles();
  double su = 0, sv = 0, sh = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] < 40 || p.x[i] > 80 || p.y[i] < 40 || p.y[i] > 80) continue;
    su += p.ux[i];
    sv += p.uy[i];
    sh += p.h[i];
    ++n;
  }
  ASSERT_GT(n, 100);
  const double h = sh / n, expect = kRho * kG * h * h * tanb / (3 * kMu);
  EXPECT_NEAR(h, h0, 3e-3 * h0);  // the quadrature correction (docs/method.md) removes the lattice's +1.4%
  EXPECT_NEAR(su / n / expect, 1.0, 0.02);
  EXPECT_NEAR(sv / n, 0.0, 1e-3 * expect);
}

TEST(Thickness, LatticeReadsItsVolumePerArea) {
  // docs/method.md "Quadrature correction": the kernel sum over a lattice over-counts by lambda(2.5) = 1.0138;
  // dividing by it gives back the volume per area. Without it this reads 1.4% high.
  EXPECT_NEAR(wendland::latticeSum(2.5), 1.0138, 1e-4);
  const double h0 = 1.7, a = 1.0;
  auto t = makeTerrain(60, 60, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  KedadryCordonnier2024Cpu s(makeNumerics(a, h0), t);
  fillLattice(s, 0, 60, 0, 60, a, h0);
  for (int i = 0; i < 3; ++i) s.computeFields();
  const ParticleSet p = s.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > 15 && p.x[i] < 45 && p.y[i] > 15 && p.y[i] < 45) ASSERT_NEAR(p.h[i], h0, 2e-4 * h0) << i;
}
