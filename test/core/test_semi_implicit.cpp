// The semi-implicit surface step (docs/method.md, "Semi-implicit surface step"): only lava that relaxes faster
// than implicit_gain relaxation floors steps past its explicit limit (thin flows are untouched to the bit:
// RelaxationFloor.ThinFlowIsUntouched); a deep pond levels to the same lake in far fewer steps; and a vent-fed
// pond forecasts what the explicit step does, within what halving that explicit step changes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A paraboloid pit (z = r^2 / 40, 160 m across, 4 m cells) fed 2 m3/s at its centre for `duration` [s].
Scene pitScene(double duration, double implicit_gain, double diffusion_number) {
  Scene s;
  s.duration = duration;
  s.solver.backend = Backend::Cpu;
  s.solver.particle_spacing = 4.0;
  s.solver.reference_thickness = 1.0;
  s.solver.relaxation_floor = 0.5;  // the 8-20 m pond relaxes in 1-10 ms at its own diffusivity
  s.solver.implicit_gain = implicit_gain;
  s.solver.diffusion_number = diffusion_number;
  s.output.monitor_interval = 30.0;
  s.vents.push_back({"pit", {6.0, -4.0}, RateSchedule::constant(2.0)});
  return s;
}

}  // namespace

TEST(SemiImplicit, DeepPondLevelsToTheSameLakeInFarFewerSteps) {
  // RelaxationFloor's basin: a 6 m column released off-centre ponds about 10 m deep (local model, 1000 Pa s).
  // The reference has no floor; the explicit and semi-implicit runs share a 50 ms floor.
  auto t = makeTerrain(60, 60, 1.0, -30.0, -30.0, [](double x, double y) { return (x * x + y * y) / 4.0; });
  Numerics ref = makeNumerics(1.0, 6.0, VelocityModel::Local), exp = ref, imp = ref;
  ref.relaxation_floor = 0.0;
  exp.relaxation_floor = imp.relaxation_floor = 0.05;
  exp.implicit_gain = 1.0;
  imp.implicit_gain = 40.0;
  KedadryCordonnier2024Cpu a(ref, t), b(exp, t), c(imp, t);
  const auto column = [](double x, double y) { return (x - 3) * (x - 3) + y * y < 36.0; };
  for (Solver* s : {static_cast<Solver*>(&a), static_cast<Solver*>(&b), static_cast<Solver*>(&c)})
    fillLattice(*s, -3, 9, -6, 6, 1.0, 6.0, column);
  const double V = a.residentVolume();
  const StepStats sa = a.advance(8.0), sb = b.advance(8.0), sc = c.advance(8.0);
  EXPECT_GT(sb.steps, 5 * sc.steps) << "the semi-implicit step must lift the floor's: " << sb.steps << " vs " << sc.steps;
  EXPECT_EQ(c.residentVolume() + c.outflowVolume(), V);
  const auto [level_a, rough_a] = surfaceStats(a.particles(), *t);
  const auto [level_c, rough_c] = surfaceStats(c.particles(), *t);
  EXPECT_NEAR(level_c, level_a, 0.02 * 6.0) << "lake level [m]";
  EXPECT_LT(rough_c, 0.1 * 6.0) << "the semi-implicit pond must level";
  const ParticleSet p = c.particles();
  for (std::size_t i = 0; i < p.size(); ++i) ASSERT_TRUE(std::isfinite(p.h[i]) && p.h[i] > 0) << "particle " << i;
  std::printf("[ pond ] steps %zu (no floor) / %zu (floor, explicit) / %zu (semi-implicit), level %.3f / %.3f m, "
              "roughness %.3f / %.3f m\n", sa.steps, sb.steps, sc.steps, level_a, level_c, rough_a, rough_c);
}

TEST(SemiImplicit, FedPondForecastsWhatTheExplicitStepDoes) {
  // Tolerance: the semi-implicit forecast's max-thickness layer lies from the explicit one's by no more than
  // 2.5 times what halving the explicit step moves it (measured 0.086 against 0.041: the rasters' rim follows the
  // particles, so a pond of some 35 cells reads its margin particles' arrangement), or 3% where that is smaller;
  // peak thickness within 3% (measured +2%). The area of some 35 cells moves by 2-3 margin cells (4-6%) under
  // any perturbation (measured at gains 1.3-40), so it is held to 10%.
  auto t = makeTerrain(40, 40, 4.0, -80.0, -80.0, [](double x, double y) { return (x * x + y * y) / 40.0; });
  const double duration = 600.0;
  ForecastDriver exp(t, pitScene(duration, 1.0, 0.2)), half(t, pitScene(duration, 1.0, 0.1)),
      imp(t, pitScene(duration, 40.0, 0.2));
  for (ForecastDriver* d : {&exp, &half, &imp}) d->run(duration);
  const ForecastSummary se = exp.summary(), sh = half.summary(), si = imp.summary();
  const double l1_half = relativeL1(exp.fields().max_thickness, half.fields().max_thickness);
  const double l1_imp = relativeL1(exp.fields().max_thickness, imp.fields().max_thickness);
  std::printf("[ pit ] steps %zu / %zu (half) / %zu (semi-implicit); max thickness %.2f / %.2f / %.2f m; L1 from "
              "explicit: half step %.4f, semi-implicit %.4f; area %.0f / %.0f / %.0f m2\n", se.steps, sh.steps,
              si.steps, se.max_thickness, sh.max_thickness, si.max_thickness, l1_half, l1_imp, se.inundated_area,
              sh.inundated_area, si.inundated_area);
  EXPECT_GT(se.steps, 5 * si.steps);
  EXPECT_LE(l1_imp, std::max(2.5 * l1_half, 0.03));
  EXPECT_NEAR(si.inundated_area / se.inundated_area, 1.0, 0.10);
  EXPECT_NEAR(si.max_thickness / se.max_thickness, 1.0, 0.03);
  const VolumeBudget b = imp.budget();
  EXPECT_NEAR(b.resident + b.outflow, b.erupted, 1e-12 * b.erupted);
}
