// The relaxation floor (docs/method.md, "Time step"): it caps the diffusivity of thick lava only, so thin flows
// (and the semi-implicit step) are untouched to the bit, and a deep pond still levels to the same lake at rest, in far fewer steps.
#include <gtest/gtest.h>

#include <cmath>

#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

TEST(RelaxationFloor, ThinFlowIsUntouched) {
  // A 1 m sheet on a 10% incline: R^2 / (c h^3) is about 0.7 s, far above a 1e-2 s floor, and above 40 such
  // floors, so the semi-implicit step (docs/method.md) leaves it explicit as well.
  auto t = makeTerrain(80, 40, 1.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Numerics off = makeNumerics(1.0, 1.0), on = off;
  off.relaxation_floor = 0.0;
  on.relaxation_floor = 1e-2;
  on.implicit_gain = 1.0;
  Numerics semi = on;
  semi.implicit_gain = 40.0;
  KedadryCordonnier2024Cpu a(off, t), b(on, t), c(semi, t);
  for (Solver* s : {static_cast<Solver*>(&a), static_cast<Solver*>(&b), static_cast<Solver*>(&c)})
    fillLattice(*s, 40, 60, 10, 30, 1.0, 1.0);
  const StepStats sa = a.advance(5.0), sb = b.advance(5.0), sc = c.advance(5.0);
  EXPECT_EQ(sa.steps, sb.steps);
  EXPECT_EQ(sa.steps, sc.steps);
  expectSameParticles(a.particles(), b.particles());
  expectSameParticles(a.particles(), c.particles());
}

TEST(RelaxationFloor, DeepPondLevelsToTheSameLakeInFewerSteps) {
  // A 6 m column released off-centre in a steep paraboloid basin (1000 Pa s), where it ponds about 10 m deep.
  // The local model, whose step is the bare diffusive limit 0.2 R^2 / (c h^3), well under a millisecond here
  // (the Green kernel widens it, see docs/method.md).
  auto t = makeTerrain(60, 60, 1.0, -30.0, -30.0, [](double x, double y) { return (x * x + y * y) / 4.0; });
  Numerics off = makeNumerics(1.0, 6.0, VelocityModel::Local), on = off;
  off.relaxation_floor = 0.0;
  on.relaxation_floor = 0.05;  // a 2.5 m wave relaxes in 50 ms instead of about 1 ms
  on.implicit_gain = 1.0;      // the floor alone; SemiImplicit.* steps past it
  KedadryCordonnier2024Cpu a(off, t), b(on, t);
  const auto column = [](double x, double y) { return (x - 3) * (x - 3) + y * y < 36.0; };
  fillLattice(a, -3, 9, -6, 6, 1.0, 6.0, column);
  fillLattice(b, -3, 9, -6, 6, 1.0, 6.0, column);
  const double V = a.residentVolume();
  const StepStats sa = a.advance(8.0), sb = b.advance(8.0);
  EXPECT_GT(sa.steps, 4 * sb.steps) << "the floor must lift the step: " << sa.steps << " vs " << sb.steps;
  EXPECT_EQ(b.residentVolume() + b.outflowVolume(), V);
  const auto [level_a, rough_a] = surfaceStats(a.particles(), *t);
  const auto [level_b, rough_b] = surfaceStats(b.particles(), *t);
  EXPECT_NEAR(level_b, level_a, 0.02 * 6.0) << "lake level [m]";
  EXPECT_LT(rough_a, 0.1 * 6.0) << "the reference must have levelled";
  EXPECT_LT(rough_b, 0.1 * 6.0) << "with the floor, the pond must level as well";
  std::printf("[ pond ] steps %zu -> %zu, level %.3f / %.3f m, roughness %.3f / %.3f m\n", sa.steps, sb.steps,
              level_a, level_b, rough_a, rough_b);
}
