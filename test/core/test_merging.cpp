// Merging over-stacked particles (docs/method.md, "Merging over-stacked particles"): particles packed closer than
// the thickness kernel's floor support resolves merge in mutually nearest pairs. A merge keeps the pair's volume,
// volume-weighted centroid and heat; lava that is not over-stacked is untouched to the bit; and a vent-fed pond
// forecasts what it does unmerged, within what halving the time step changes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A jittered lattice of kLattice spacing, 4 m deep, over [6, 14]^2 on a flat map: areas V/h of about 0.09 m2,
/// under the (0.35 m)^2 at which 1 m numerics merge.
constexpr double kLattice = 0.3, kVolume = 4.0 * kLattice * kLattice;
void fillOverStacked(Solver& s, unsigned seed) { fillJitteredLattice(s, 6, 14, 6, 14, kLattice, 4.0, 0.04, seed); }

}  // namespace

TEST(Merging, KeepsVolumeCentroidAndHeat) {
  const unsigned seed = 20261216;
  auto t = makeTerrain(20, 20, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Numerics num = thermalNumerics(makeNumerics(1.0, 1.0));
  ASSERT_DOUBLE_EQ(num.merge_spacing, Scene().solver.merge_ratio) << "the default merge ratio, of 1 m spacing";
  KedadryCordonnier2024Cpu s(num, t);
  fillOverStacked(s, seed);
  ParticleSet p0 = s.particles();
  ASSERT_FALSE(p0.T.empty());
  for (std::size_t i = 0; i < p0.size(); ++i) p0.T[i] = 1350.0 + 100.0 * ((i * 7919) % 101) / 100.0;
  s.setParticles(p0);
  s.advance(1e-6);  // one step: it merges, and moves nothing by more than a micrometre
  const ParticleSet p1 = s.particles();
  std::printf("[ merge ] seed %u: %zu -> %zu particles\n", seed, p0.size(), p1.size());
  EXPECT_LT(p1.size(), 0.8 * p0.size()) << "seed " << seed << ": most over-stacked particles have a mutual nearest";
  EXPECT_GT(p1.size(), 0.5 * p0.size()) << "seed " << seed << ": merges are pairs";
  EXPECT_NEAR(p1.totalVolume(), p0.totalVolume(), 1e-13 * p0.totalVolume());
  EXPECT_NEAR(volumeMean(p1, p1.x), volumeMean(p0, p0.x), 1e-5) << "centroid x [m]";
  EXPECT_NEAR(volumeMean(p1, p1.y), volumeMean(p0, p0.y), 1e-5) << "centroid y [m]";
  EXPECT_NEAR(volumeMean(p1, p1.T), volumeMean(p0, p0.T), 1e-3) << "volume-mean temperature [K]";
  for (double v : p1.volume) ASSERT_LE(v, 2.0 * kVolume * (1 + 1e-12)) << "seed " << seed << ": one merge per step";
}

TEST(Merging, StopsOnceTheLakeIsResolved) {
  // Each step merges every mutually nearest pair, and the closest of any over-stacked particles within the merge
  // spacing of one another are always such a pair. So once a step merges nothing, no over-stacked particle has
  // another within it. Merged areas stay under twice the limit, so the lake keeps more than half the particles
  // that would tile it at the merge spacing.
  auto t = makeTerrain(20, 20, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Numerics num = makeNumerics(1.0, 1.0, VelocityModel::Green, 1e6);  // 1e6 Pa s: the lake barely moves
  KedadryCordonnier2024Cpu s(num, t);
  fillOverStacked(s, 7);
  const std::size_t n0 = s.size();
  int steps = 0;
  for (std::size_t last = 0; steps < 50 && s.size() != last; ++steps) {
    last = s.size();
    s.advance(s.time() + 1e-4);
  }
  s.computeFields();
  const ParticleSet p = s.particles();
  const double m = num.merge_spacing;
  const std::size_t pairs_left = overStackedPairs(p, m);
  const double tiles = 8.0 * 8.0 / (m * m);
  std::printf("[ merge ] %zu -> %zu particles in %d steps (%.0f tiles of the merge spacing); over-stacked pairs "
              "within it: %zu\n", n0, p.size(), steps, tiles, pairs_left);
  EXPECT_LT(steps, 50);
  EXPECT_EQ(pairs_left, 0u);
  EXPECT_GT(p.size(), 0.5 * tiles);
  EXPECT_LT(p.size(), n0);
}

TEST(Merging, LeavesLavaThatIsNotOverStackedUntouched) {
  // RelaxationFloor's 1 m sheet on a 10% incline at 1 m spacing: areas about 1 m2, four times the merge limit.
  auto t = makeTerrain(80, 40, 1.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Numerics on = makeNumerics(1.0, 1.0), off = on;
  off.merge_spacing = 0.0;
  KedadryCordonnier2024Cpu a(on, t), b(off, t);
  fillLattice(a, 40, 60, 10, 30, 1.0, 1.0);
  fillLattice(b, 40, 60, 10, 30, 1.0, 1.0);
  EXPECT_EQ(a.advance(5.0).steps, b.advance(5.0).steps);
  expectSameParticles(a.particles(), b.particles());
}

TEST(Merging, FedPondForecastsWhatItDoesUnmerged) {
  // SemiImplicit's pit at 10 m3/s, 4 m spacing and 0.25 m particles: a paraboloid that ponds about 10 m deep, so
  // particles stack about 40 deep where the thickness kernel's floor support resolves 16. A merge doubles a
  // particle's volume, so the tolerance is what doubling every particle's volume (0.5 m particles, unmerged)
  // changes: the merged forecast's max-thickness layer and peak lie from the unmerged one's by no more than the
  // coarse run's do, or 3% where that is smaller. Measured: L1 0.0242 against 0.0235, peak -2.7% against +2.2%.
  auto t = makeTerrain(40, 40, 4.0, -80.0, -80.0, [](double x, double y) { return (x * x + y * y) / 40.0; });
  const auto scene = [](double reference_thickness, double merge_ratio) {
    Scene s;
    s.duration = 600.0;
    s.solver.backend = Backend::Cpu;
    s.solver.particle_spacing = 4.0;
    s.solver.reference_thickness = reference_thickness;
    s.solver.relaxation_floor = 0.5;
    s.solver.merge_ratio = merge_ratio;
    s.output.monitor_interval = 30.0;
    s.vents.push_back({"pit", {6.0, -4.0}, RateSchedule::constant(10.0)});
    return s;
  };
  const double by_default = Scene().solver.merge_ratio;
  ForecastDriver fine(t, scene(0.25, 0.0)), coarse(t, scene(0.5, 0.0)), merged(t, scene(0.25, by_default));
  for (ForecastDriver* d : {&fine, &coarse, &merged}) d->run(600.0);
  const ForecastSummary sf = fine.summary(), sc = coarse.summary(), sm = merged.summary();
  const double l1_coarse = relativeL1(fine.fields().max_thickness, coarse.fields().max_thickness);
  const double l1_merged = relativeL1(fine.fields().max_thickness, merged.fields().max_thickness);
  const double peak_coarse = sc.max_thickness / sf.max_thickness - 1, peak_merged = sm.max_thickness / sf.max_thickness - 1;
  std::printf("[ pit ] particles %zu / %zu (coarse) / %zu (merged); steps %zu / %zu / %zu; max thickness %.2f / %.2f / "
              "%.2f m; L1 from the fine run: coarse %.4f, merged %.4f; area %.0f / %.0f / %.0f m2\n", sf.particles,
              sc.particles, sm.particles, sf.steps, sc.steps, sm.steps, sf.max_thickness, sc.max_thickness,
              sm.max_thickness, l1_coarse, l1_merged, sf.inundated_area, sc.inundated_area, sm.inundated_area);
  EXPECT_LT(sm.particles, sf.particles / 2) << "the pond's particles stack several deep";
  EXPECT_LE(l1_merged, std::max(l1_coarse, 0.03));
  EXPECT_LE(std::abs(peak_merged), std::max(std::abs(peak_coarse), 0.03));
  EXPECT_NEAR(sm.inundated_area / sf.inundated_area, 1.0, 0.10) << "SemiImplicit's margin cells";
  const VolumeBudget b = merged.budget();
  EXPECT_NEAR(b.resident + b.outflow, b.erupted, 1e-12 * b.erupted);
}
