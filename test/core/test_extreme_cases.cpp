// Extreme cases: hostile terrain, rates and lava through the ForecastDriver, with the
// invariants checked after every solver step (the CPU backend's step observer):
//   every value finite, thickness never negative, no particle off the map or on nodata;
//   a step creates and loses no volume: resident + outflow after it equals resident + outflow before it to 1e-12
//   relative (the driver's whole budget, vents included, is closed to 1e-9 at 30 checkpoints);
//   no speed above the fastest local lubrication speed c h^2 |grad S| of the step times kSpeedSafety;
//   no stable step shorter than kStallFraction of the forecast (a stalling controller would fail it).
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/log.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

constexpr double kSpeedSafety = 1.0 + 1e-9;  // the Green velocity is capped by it, so only rounding may exceed it
constexpr double kStallFraction = 1e-7;

/// The per-step invariants of one run; reports the first violation only (one failure, not thousands).
class StepChecker {
 public:
  StepChecker(const Terrain& terrain, double duration) : terrain_(terrain), duration_(duration) {}

  void operator()(const StepView& v) {
    ++steps_;
    if (failed_) return;
    const ParticleSet& p = *v.particles;
    std::ostringstream why;
    for (std::size_t i = 0; i < p.size() && why.tellp() == 0; ++i) {
      const double u = std::hypot(p.ux[i], p.uy[i]);
      if (!(std::isfinite(p.x[i]) && std::isfinite(p.y[i]) && std::isfinite(p.h[i]) && std::isfinite(u) &&
            std::isfinite(p.volume[i])))
        why << "particle " << i << " not finite";
      else if (p.h[i] < 0)
        why << "particle " << i << " has h = " << p.h[i];
      else if (!terrain_.valid(p.x[i], p.y[i]))
        why << "particle " << i << " at (" << p.x[i] << ", " << p.y[i] << ") is off the map or on nodata";
      else if (u > kSpeedSafety * v.max_lubrication_speed)
        why << "particle " << i << " moves at " << u << " m/s, above the lubrication bound " << v.max_lubrication_speed;
    }
    const double total = v.resident + v.outflow;
    if (why.tellp() == 0 && std::abs(total - v.total_before) > 1e-12 * std::max(1.0, v.total_before))
      why << "the step changed resident + outflow from " << v.total_before << " to " << total << " m3";
    if (why.tellp() == 0 && p.size() > 0 && v.dt_stable < kStallFraction * duration_)
      why << "stable step of " << v.dt_stable << " s: the controller stalls";
    if (why.tellp() != 0) {
      failed_ = true;
      ADD_FAILURE() << "step " << steps_ << ", t = " << v.t << " s: " << why.str();
    }
  }
  std::size_t steps() const { return steps_; }

 private:
  const Terrain& terrain_;
  double duration_;
  std::size_t steps_ = 0;
  bool failed_ = false;
};

/// Runs `scene` on `terrain` to its end with the step checks, and the driver's budget at 30 checkpoints.
/// `midway`, when set, is called at half time (a change of lava, terrain or vents).
std::unique_ptr<ForecastDriver> runChecked(std::shared_ptr<Terrain> terrain, const Scene& scene,
                                           const std::function<void(ForecastDriver&)>& midway = {}) {
  auto d = std::make_unique<ForecastDriver>(terrain, scene);
  StepChecker check(*terrain, scene.duration);
  d->setStepObserver([&check](const StepView& v) { check(v); });
  for (int k = 1; k <= 30; ++k) {
    if (k == 16 && midway) midway(*d);
    d->run(scene.duration * k / 30);
    if (::testing::Test::HasFailure()) break;
    const VolumeBudget b = d->budget();
    if (b.relativeError() > 1e-9) {
      ADD_FAILURE() << "t = " << d->time() << " s: volume not closed, relative error " << b.relativeError();
      break;
    }
  }
  d->setStepObserver({});
  EXPECT_GT(check.steps(), 0u);
  return d;
}

Scene sceneWith(double rate, double duration, Vec2 vent, double viscosity = 1000.0) {
  Scene s;
  s.duration = duration;
  s.lava.viscosity = viscosity;
  s.solver.backend = Backend::Cpu;
  s.vents.push_back({"v", vent, RateSchedule::constant(rate)});
  return s;
}

}  // namespace

TEST(ExtremeCases, HundredMetreCliff) {
  // A plateau 100 m above the plain, its edge a vertical step at x = 150 m: lava must pour over it.
  auto t = makeTerrain(60, 40, 5.0, 0.0, 0.0, [](double x, double) { return x > 150 ? 100.0 : 0.0; });
  auto d = runChecked(t, sceneWith(5.0, 1200.0, {175.0, 100.0}));
  double below = 0;
  const ParticleSet p = d->particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] < 150) below += p.volume[i];
  EXPECT_GT(below, 0.05 * d->budget().erupted) << "no lava went over the cliff";
}

TEST(ExtremeCases, VentOnASharpSummit) {
  // A 35-degree cone with its apex on the vent: the flow must leave the summit in every direction.
  auto t = makeTerrain(60, 60, 5.0, -150.0, -150.0, [](double x, double y) { return 300 - 0.7 * std::hypot(x, y); });
  auto d = runChecked(t, sceneWith(2.0, 900.0, {0.0, 0.0}));
  const ParticleSet p = d->particles();
  int quadrant[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < p.size(); ++i)
    if (std::hypot(p.x[i], p.y[i]) > 10) ++quadrant[(p.x[i] > 0) + 2 * (p.y[i] > 0)];
  for (int q = 0; q < 4; ++q) EXPECT_GT(quadrant[q], 0) << "no lava went down quadrant " << q;
}

TEST(ExtremeCases, PitFillsAndLevels) {
  // A closed conical pit: after the vent stops, the lava settles to a level surface.
  auto t = makeTerrain(40, 40, 2.5, -50.0, -50.0, [](double x, double y) { return 0.6 * std::hypot(x, y); });
  Scene s = sceneWith(2.0, 1200.0, {5.0, 0.0}, 1e5);
  s.vents[0].rate.end = 300.0;
  auto d = runChecked(t, s);
  const ParticleSet p = d->particles();
  double sv = 0, ss = 0, ss2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double S = t->height(p.x[i], p.y[i]) + p.h[i];
    sv += p.volume[i];
    ss += p.volume[i] * S;
    ss2 += p.volume[i] * S * S;
  }
  const double mean = ss / sv, sd = std::sqrt(std::max(0.0, ss2 / sv - mean * mean));
  // Exact lake: V = pi S^3 / (3 * 0.6^2) for the cone H = 0.6 r (docs/physics.md C5).
  const double S_exact = std::cbrt(3 * 0.36 * 600.0 / M_PI);
  EXPECT_NEAR(mean, S_exact, 0.05 * S_exact);
  EXPECT_LT(sd, 0.05 * S_exact) << "the surface is not level";
  EXPECT_NEAR(d->budget().outflow, 0.0, 1e-12);
}

TEST(ExtremeCases, NanSpecklesInTheDem) {
  // 3% of the cells are NaN at random: particles never rest on them, and what lands there is counted as outflow.
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  auto t = makeTerrain(60, 40, 5.0, 0.0, 0.0, [&](double x, double y) {
    const bool near_vent = std::hypot(x - 250, y - 100) < 15;  // the vent itself must stand on data
    return u(rng) < 0.03 && !near_vent ? NAN : 0.15 * x;
  });
  auto d = runChecked(t, sceneWith(4.0, 900.0, {250.0, 100.0}));
  EXPECT_GT(d->particles().size(), 10u) << "seed 2024";
}

class EffusionRange : public ::testing::TestWithParam<double> {};
INSTANTIATE_TEST_SUITE_P(Rates, EffusionRange, ::testing::Values(0.01, 5000.0),
                         [](const auto& info) { return info.param < 1 ? "trickle_0_01" : "flood_5000"; });

TEST_P(EffusionRange, InvariantsHoldFromATrickleToAFlood) {
  // 0.01 and 5000 m3/s on the same 1:10 slope: the automatic numerics must cope with 5.7 decades of rate.
  auto t = makeTerrain(80, 60, 10.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  const double duration = GetParam() < 1 ? 600.0 : 120.0;  // the flood's thick, fast lava takes short steps
  auto d = runChecked(t, sceneWith(GetParam(), duration, {700.0, 300.0}));
  EXPECT_NEAR(d->budget().erupted, GetParam() * duration, 1e-9 * GetParam() * duration);
  EXPECT_GT(d->particles().size(), 0u);
}

TEST(ExtremeCases, NarrowCanyon) {
  // A V-shaped canyon 10 m wide at the top, 20 m deep, falling 1:20 along x: the lava stays in it and runs down.
  auto t = makeTerrain(80, 20, 2.5, 0.0, -25.0, [](double x, double y) {
    return 0.05 * x + std::min(20.0, 4.0 * std::abs(y));
  });
  auto d = runChecked(t, sceneWith(1.0, 900.0, {180.0, 0.0}));
  const ParticleSet p = d->particles();
  double x_min = 1e9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LT(std::abs(p.y[i]), 5.0) << "particle " << i << " climbed out of the canyon";
    x_min = std::min(x_min, p.x[i]);
  }
  EXPECT_LT(x_min, 120.0) << "the lava did not run down the canyon";
}

TEST(ExtremeCases, ParticleBudgetReachedHoldsLavaAtTheVentAndSaysSo) {
  auto t = makeTerrain(40, 40, 5.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Scene s = sceneWith(2.0, 600.0, {150.0, 100.0});
  s.solver.max_particles = 40;
  ::testing::internal::CaptureStderr();
  auto d = runChecked(t, s);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("particle budget of 40 reached"), std::string::npos) << err;
  EXPECT_LE(d->particles().size(), 40u);
  const VolumeBudget b = d->budget();
  EXPECT_NEAR(b.erupted, 1200.0, 1e-9);
  EXPECT_GT(b.resident - d->solver().residentVolume(), 0.0) << "the held lava must be counted at the vent";
}

TEST(ExtremeCases, ParticleBudgetWarningGoesToTheLogSinkOnce) {
  // A front end's sink (the node's rosconsole, the CLI's prefix) receives the core's messages instead of stderr.
  auto t = makeTerrain(40, 40, 5.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Scene s = sceneWith(2.0, 600.0, {150.0, 100.0});
  s.solver.max_particles = 40;
  std::vector<std::pair<LogLevel, std::string>> got;
  setLogSink([&got](LogLevel level, const std::string& m) { got.emplace_back(level, m); });
  ::testing::internal::CaptureStderr();
  runChecked(t, s);
  const std::string err = ::testing::internal::GetCapturedStderr();
  setLogSink({});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].first, LogLevel::Warn);
  EXPECT_NE(got[0].second.find("particle budget of 40 reached: vent 'v'"), std::string::npos) << got[0].second;
  EXPECT_EQ(err.find("particle budget"), std::string::npos) << "the sink replaces stderr";
}

TEST(ExtremeCases, TinyAndHugeMaps) {
  // 3 x 3 cells: within 20 min Huppert's front (33 m) is past every edge, and what leaves is counted.
  auto tiny = makeTerrain(3, 3, 10.0, 0.0, 0.0, [](double, double) { return 0.0; });
  auto d = runChecked(tiny, sceneWith(1.0, 1200.0, {15.0, 15.0}));
  EXPECT_NEAR(d->budget().erupted, 1200.0, 1e-9);
  EXPECT_GT(d->budget().outflow, 0.0) << "a 30 m map must lose lava over its edges";
  // 2000 x 2000 cells (4e6, 32 MB of elevations; the St Helens crop has 1.5e5): the run and its output
  // rasters must cope.
  auto huge = makeTerrain(2000, 2000, 1.0, 0.0, 0.0, [](double x, double) { return 0.05 * x; });
  auto h = runChecked(huge, sceneWith(1.0, 60.0, {1000.0, 1000.0}));
  const Grid<float> th = h->thicknessNow();
  EXPECT_EQ(th.data.size(), 4000000u);
}

class ViscosityJump : public ::testing::TestWithParam<std::pair<double, double>> {};
INSTANTIATE_TEST_SUITE_P(Jumps, ViscosityJump,
                         ::testing::Values(std::make_pair(1e2, 1e8), std::make_pair(1e8, 1e2)),
                         [](const auto& info) { return info.param.first < info.param.second ? "stiffens" : "thins"; });

TEST_P(ViscosityJump, MidRunSixDecadesAndTheFrontAnswers) {
  // 1e2 <-> 1e8 Pa s at half time on a 1:10 slope. Stiffening must all but stop the front (its speed falls
  // by 1e6); thinning must set the pile near the vent running. Either way every step keeps the invariants.
  const auto [before, after] = GetParam();
  auto t = makeTerrain(100, 40, 5.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  Scene s = sceneWith(1.0, 600.0, {450.0, 100.0}, before);
  double front_at_jump = 0;
  const auto frontOf = [](const ForecastDriver& d) {
    double r = 0;
    const ParticleSet p = d.particles();
    for (std::size_t i = 0; i < p.size(); ++i) r = std::max(r, 450.0 - p.x[i]);
    return r;
  };
  auto d = runChecked(t, s, [&](ForecastDriver& drv) {
    front_at_jump = frontOf(drv);
    LavaProperties lava = drv.scene().lava;
    lava.viscosity = after;
    drv.setLava(lava);
  });
  const double front_end = frontOf(*d);
  std::printf("[ jump ] %g -> %g Pa s: front %.1f m at the jump, %.1f m at the end, %zu particles\n", before, after, front_at_jump, front_end, d->particles().size());
  EXPECT_DOUBLE_EQ(d->scene().lava.viscosity, after);
  if (after > before) {
    // The front's own run-out in the second half is below a particle spacing; only new lava piles at the vent.
    EXPECT_LT(front_end - front_at_jump, 2 * d->solver().numerics().spacing)
        << "front at the jump " << front_at_jump << " m, at the end " << front_end << " m";
  } else {
    EXPECT_GT(front_end, front_at_jump + 20.0) << "front at the jump " << front_at_jump << " m, at the end " << front_end << " m";
  }
}

TEST(ExtremeCases, SetLavaRejectsBadValuesAndKeepsTheOld) {
  auto t = makeTerrain(20, 20, 5.0, 0.0, 0.0, [](double x, double) { return 0.1 * x; });
  ForecastDriver d(t, sceneWith(1.0, 60.0, {50.0, 50.0}));
  LavaProperties bad = d.scene().lava;
  bad.viscosity = -1.0;
  try {
    d.setLava(bad);
    FAIL() << "a negative viscosity was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("viscosity"), std::string::npos) << e.what();
  }
  EXPECT_DOUBLE_EQ(d.scene().lava.viscosity, 1000.0);
  EXPECT_DOUBLE_EQ(d.solver().numerics().lava.viscosity, 1000.0);
}

TEST(ExtremeCases, TheStepCheckerCatchesALosingStep) {
  // The checker itself must be able to fail: a step view that lost volume and one faster than the bound.
  auto t = makeTerrain(10, 10, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  ParticleSet p;
  p.resize(1);
  p.x[0] = p.y[0] = 5.0;
  p.h[0] = 1.0;
  p.volume[0] = 1.0;
  p.ux[0] = 2.0;
  const StepView fast{1.0, 0.1, 0.1, &p, 1.0, 1.0, 0.0, 1.0};
  const StepView lossy{1.0, 0.1, 0.1, &p, 3.0, 1.0, 0.0, 1.5};
  for (const StepView& v : {fast, lossy}) {
    StepChecker check(*t, 60.0);
    ::testing::TestPartResultArray failures;
    {
      ::testing::ScopedFakeTestPartResultReporter reporter(&failures);
      check(v);
    }
    EXPECT_EQ(failures.size(), 1);
  }
}
