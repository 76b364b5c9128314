// One forecast split by space (split_solver.hpp), with CPU solvers standing in for GPUs: ghosts refreshed after
// every pass and step limits taken over all strips make a split forecast the one-solver forecast but for the
// order of floating-point sums; one strip is the solver to the bit; volume is kept to the last bit of the sum;
// a strip that fails stops the others and names itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/split_solver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A halo that throws at its third exchange once `armed`, once: a device failing in the middle of a step.
class FailingHalo final : public Halo {
 public:
  FailingHalo(Halo* inner, const std::atomic<bool>* armed) : inner_(inner), armed_(armed) {}
  void beginStep(ParticleSet& p, std::size_t& first, std::size_t& last) override {
    inner_->beginStep(p, first, last);
    send_ = inner_->sendSlots();
    ghosts_ = inner_->ghostSlots();
  }
  void exchangePacked(int fields, const double* send, double* recv) override {
    if (armed_ && *armed_ && ++count_ == 3) throw std::runtime_error("device lost");
    inner_->exchangePacked(fields, send, recv);
  }
  double min(double v) override { return inner_->min(v); }
  Bounds bounds() const override { return inner_->bounds(); }

 private:
  Halo* inner_;
  const std::atomic<bool>* armed_;
  int count_ = 0;
};

}  // namespace

TEST(SplitSolver, OneStripIsTheSolverToTheBit) {
  auto t = splitIncline();
  const Numerics num = makeNumerics(1.0, 1.0);
  KedadryCordonnier2024Cpu one(num, t);
  SplitSolver split(1, num, t, makeStripMaker(Backend::Cpu));
  fillSplitSheet(one);
  fillSplitSheet(split);
  one.advance(20.0);
  split.advance(20.0);
  const ParticleSet a = one.particles(), b = split.particles();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.h, b.h);
  EXPECT_EQ(a.volume, b.volume);
  EXPECT_EQ(one.outflowVolume(), split.outflowVolume());
}

class SplitStrips : public ::testing::TestWithParam<bool> {};

TEST_P(SplitStrips, AgreeWithOneSolver) {
  const bool thermal = GetParam();
  auto t = splitIncline();
  const Numerics num = splitNumerics(thermal);
  KedadryCordonnier2024Cpu one(num, t);
  SplitSolver split(3, num, t, makeStripMaker(Backend::Cpu));
  fillSplitSheet(one);
  fillSplitSheet(split);
  const double v0 = one.residentVolume();
  const std::size_t n0 = one.size();
  StepStats st_one, st_split;
  for (double t_out : {5.0, 15.0, 30.0}) {  // several advances: the strips rebalance between them
    st_one = one.advance(t_out);
    st_split = split.advance(t_out);
  }
  const std::vector<std::size_t> sizes = split.stripSizes();
  const std::vector<double> edges = split.edges();
  const ParticleSet a = one.particles(), b = split.particles();
  const std::vector<std::size_t> ia = byPosition(a), ib = byPosition(b);
  std::printf("[ split ] %s: %zu -> %zu particles, strips of %zu/%zu/%zu split at x = %.1f, %.1f m (halo %.1f m); "
              "%zu steps; largest position difference %.2e m\n", thermal ? "thermal" : "isothermal", n0, a.size(),
              sizes[0], sizes[1], sizes[2], edges[0], edges[1], SplitSolver::haloWidth(num), st_split.steps,
              a.size() == b.size() ? largestPositionDifference(a, b) : -1.0);
  for (std::size_t c : sizes) EXPECT_GT(c, a.size() / 6) << "every strip holds a share of the flow";
  ASSERT_LT(a.size(), n0) << "the pile merges";
  EXPECT_EQ(st_one.steps, st_split.steps) << "the same steps: every limit is the minimum over all strips";
  EXPECT_NEAR(st_one.dt_min, st_split.dt_min, 1e-9 * st_one.dt_min) << "the step fitted to an output time";
  ASSERT_EQ(a.size(), b.size()) << "the same merges";
  // Sums in another order differ in their last bits; over some 100 steps those differences stay within 1e-9 m.
  EXPECT_LT(largestPositionDifference(a, b), 1e-9);
  for (std::size_t k = 0; k < ia.size(); ++k) {
    const std::size_t i = ia[k], j = ib[k];
    ASSERT_EQ(a.volume[i], b.volume[j]) << "particle " << k << ": volumes are moved, never summed differently";
    ASSERT_NEAR(a.h[i], b.h[j], 1e-9 * a.h[i]) << "particle " << k;
    if (thermal) ASSERT_NEAR(a.T[i], b.T[j], 1e-9) << "particle " << k << " [K]";
  }
  const double total = split.residentVolume() + split.outflowVolume();
  EXPECT_NEAR(total, v0, 1e-12 * v0) << "a split step creates and loses nothing";
  EXPECT_NEAR(split.outflowVolume(), one.outflowVolume(), 1e-12 * v0);
}

INSTANTIATE_TEST_SUITE_P(BothModels, SplitStrips, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Thermal" : "Isothermal"; });

TEST(SplitSolver, ParticlesMoveToTheirStripsAndVentsLandInTheirs) {
  auto t = splitIncline();
  const Numerics num = makeNumerics(1.0, 1.0);
  SplitSolver split(4, num, t, makeStripMaker(Backend::Cpu));
  fillSplitSheet(split);
  split.advance(1.0);
  const std::vector<double> edges = split.edges();
  ASSERT_EQ(edges.size(), 3u);
  for (std::size_t k = 1; k < edges.size(); ++k)
    EXPECT_GE(edges[k] - edges[k - 1], 2.0 * SplitSolver::haloWidth(num)) << "ghosts come from neighbours only";
  const double v = split.residentVolume();
  const std::size_t last = split.stripSizes()[3];
  split.addParticles({{edges[2] + 1.0, 20.0}}, {0.5});
  EXPECT_EQ(split.stripSizes()[3], last + 1) << "a vent's lava joins the strip it falls in";
  EXPECT_NEAR(split.residentVolume(), v + 0.5, 1e-12 * v);
  split.advance(2.0);
  const ParticleSet p = split.particles();
  EXPECT_EQ(p.size(), split.size());
  EXPECT_NEAR(split.residentVolume() + split.outflowVolume(), v + 0.5, 1e-12 * v);
}

TEST(SplitSolver, AStripThatFailsStopsTheOthersNamesItselfAndLosesNothing) {
  auto t = splitIncline();
  const Numerics num = makeNumerics(1.0, 1.0);
  std::vector<std::unique_ptr<FailingHalo>> halos;
  std::atomic<bool> armed{false};
  SplitSolver split(3, num, t, [&](int k, const Numerics& n, std::shared_ptr<const Terrain> terrain, Halo* halo) {
    auto s = std::make_unique<KedadryCordonnier2024Cpu>(n, std::move(terrain));
    halos.push_back(std::make_unique<FailingHalo>(halo, k == 1 ? &armed : nullptr));
    s->setHalo(halos.back().get());
    return s;
  });
  fillSplitSheet(split);
  split.advance(0.5);  // the strips take their shares
  const ParticleSet good = split.particles();
  const double outflow = split.outflowVolume();
  armed = true;
  try {
    split.advance(60.0);
    FAIL() << "strip 2 lost its device";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("strip 2 of 3 (cpu)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("device lost"), std::string::npos) << e.what();
  }
  EXPECT_EQ(split.time(), 0.5) << "back at the last good state";
  const ParticleSet back = split.particles();
  ASSERT_EQ(back.size(), good.size()) << "no ghost of the step cut short is left";
  EXPECT_EQ(largestPositionDifference(back, good), 0.0);
  EXPECT_EQ(split.outflowVolume(), outflow);
  // The device comes back (the halo disarms after its one failure): the forecast goes on.
  split.advance(2.0);
  EXPECT_EQ(split.time(), 2.0);
  EXPECT_NEAR(split.residentVolume() + split.outflowVolume(), good.totalVolume() + outflow, 1e-12 * good.totalVolume());
}

TEST(SplitSolver, StHelensFlankForecastIsTheSameOnTwoStrips) {
  // Where users live: half an hour of the north-flank vent on the bundled 30 m DEM through the forecast driver,
  // the flow cut in two at its median x. Ghosts reach 375 m (the Green radius cap at 15 m spacing), more than
  // this young flow is wide, so every ghost's own neighbourhood is whole: this pins the driver's path, the
  // edges, the order and the deposit over both strips (to the bit); the exchange is pinned above.
  const auto dem = bundledDem();
  Scene s;
  s.duration = 1800.0;
  s.solver.backend = Backend::Cpu;
  s.vents.push_back({"north_flank", {562500.0, 5117400.0}, RateSchedule::constant(50.0)});
  ForecastDriver one(dem, s);
  s.solver.strips = 2;
  ForecastDriver split(dem, s);
  one.run(1800.0);
  split.run(1800.0);
  const auto* strips = dynamic_cast<const SplitSolver*>(&split.solver());
  ASSERT_NE(strips, nullptr);
  const std::vector<std::size_t> sizes = strips->stripSizes();
  const ParticleSet a = one.particles(), b = split.particles();
  ASSERT_GT(a.size(), 50u);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(sizes[0], a.size() / 4);
  EXPECT_GT(sizes[1], a.size() / 4);
  const double d = largestPositionDifference(a, b);
  const ForecastFields fa = one.fields(), fb = split.fields();
  const double l1 = relativeL1(fa.max_thickness, fb.max_thickness);
  std::printf("[ split ] St Helens flank, 30 min: %zu + %zu particles, largest position difference %.2e m, max "
              "thickness L1 %.2e\n", sizes[0], sizes[1], d, l1);
  EXPECT_LT(d, 1e-6);
  EXPECT_LT(l1, 1e-9);
  EXPECT_NEAR(b.totalVolume(), a.totalVolume(), 1e-12 * a.totalVolume());
}
