// The nowcast's timeline (core/nowcaster.hpp): inputs checked against the newest accepted state, events applied
// in arrival order at their time or the nowcast's, epochs, catch-up, forecast forks and the volume budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lava_forecast/driver/nowcaster.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {

/// A 20% incline, 200 x 100 m of 5 m cells, with a nodata block in the north-west corner.
std::shared_ptr<const Terrain> incline() {
  return makeTerrain(40, 20, 5.0, 0.0, 0.0, [](double x, double y) { return (x < 20 && y > 80) ? NAN : 0.2 * x; });
}

/// Settings of a fast nowcast: CPU, one thread, 5 m particles, 30 s forecasts.
Scene settings() {
  Scene s;
  s.duration = 30.0;
  s.lava.viscosity = 100.0;
  s.solver.backend = Backend::Cpu;
  s.solver.threads = 1;
  s.solver.particle_spacing = 5.0;
  return s;
}

VentObservation obs(const std::string& id, double t, double rate, Vec2 at = {150.0, 50.0}, bool active = true) {
  VentObservation o;
  o.time = t;
  o.vent.id = id;
  o.vent.position = at;
  o.vent.rate = RateSchedule::constant(rate);
  o.active = active;
  return o;
}

/// The event of one accepted observation.
NowcastEvent observed(NowcastInputs& in, const VentObservation& o) {
  NowcastEvent e;
  EXPECT_NE(in.observe(o, &e), VentChange::Unchanged);
  return e;
}

/// The same elevation in every cell, no data included.
bool sameElevation(const Terrain& a, const Terrain& b) {
  const std::vector<double>& x = a.elevation().data;
  const std::vector<double>& y = b.elevation().data;
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!(x[i] == y[i] || (std::isnan(x[i]) && std::isnan(y[i])))) return false;
  return true;
}

double erupted(Nowcaster& n) { return n.driver().budget().erupted; }

}  // namespace

TEST(Nowcaster, EventsOlderThanTheNowcastTakeEffectAtItsTime) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 100.0, 2.0)));
  EXPECT_DOUBLE_EQ(n.epoch(), 100.0);  // pristine until now: the nowcast starts with the eruption
  n.catchUp(130.0);
  // Stamped 110 but applied at 130: the 4 m3/s count from the nowcast's time, not from the stamp.
  n.apply(observed(in, obs("a", 110.0, 4.0)));
  EXPECT_DOUBLE_EQ(n.time(), 130.0);
  // Out of order: the later stamp arrives first; the earlier one then takes effect at the later one's time.
  n.apply(observed(in, obs("a", 140.0, 1.0)));
  n.apply(observed(in, obs("a", 135.0, 3.0)));
  EXPECT_DOUBLE_EQ(n.time(), 140.0);
  n.catchUp(150.0);
  EXPECT_NEAR(erupted(n), 2.0 * 30 + 4.0 * 10 + 3.0 * 10, 1e-9);
  EXPECT_LT(n.driver().budget().relativeError(), 1e-9);
}

TEST(Nowcaster, PristineNowcastIsRebuiltAndAnEruptingOneChangesItsVents) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.catchUp(50.0);
  EXPECT_TRUE(n.pristine());
  EXPECT_DOUBLE_EQ(n.epoch(), 50.0);
  n.catchUp(80.0);  // nothing erupts: a rebuild at the new time, not a run over the idle time
  EXPECT_DOUBLE_EQ(n.epoch(), 80.0);
  EXPECT_DOUBLE_EQ(n.driver().time(), 0.0);
  n.apply(observed(in, obs("idle", 85.0, 0.0)));  // an active vent of no rate keeps it pristine
  EXPECT_TRUE(n.pristine());
  EXPECT_DOUBLE_EQ(n.epoch(), 85.0);
  n.apply(observed(in, obs("a", 90.0, 2.0)));
  EXPECT_FALSE(n.pristine());
  EXPECT_DOUBLE_EQ(n.epoch(), 90.0);
  n.catchUp(100.0);
  n.apply(observed(in, obs("b", 100.0, 1.0, {120.0, 30.0})));  // setVents: the epoch stays
  EXPECT_DOUBLE_EQ(n.epoch(), 90.0);
  EXPECT_EQ(n.vents().size(), 3u);
  n.catchUp(110.0);
  EXPECT_NEAR(erupted(n), 2.0 * 20 + 1.0 * 10, 1e-9);
}

TEST(Nowcaster, WallBudgetChoosesTheSpacingWhenTheFirstLavaIsAboutToErupt) {
  Scene s = settings();
  s.solver.particle_spacing = 0.0;
  s.solver.wall_budget = 1.0;
  std::vector<std::string> log;
  NowcastInputs in(incline(), s);
  Nowcaster n(in.terrain(), s, [&](const std::string& line) { log.push_back(line); });
  n.catchUp(5.0);
  n.apply(observed(in, obs("idle", 5.0, 0.0)));  // nothing about to erupt: no probes
  const auto resolutions = [&] {
    return std::count_if(log.begin(), log.end(),
                         [](const std::string& l) { return l.find("resolution for a") != std::string::npos; });
  };
  EXPECT_EQ(resolutions(), 0);
  n.apply(observed(in, obs("a", 10.0, 2.0)));
  EXPECT_EQ(resolutions(), 1) << (log.empty() ? "" : log.back());
  const double spacing = n.driver().summary().numerics.spacing;
  EXPECT_GT(spacing, 0.0);
  n.catchUp(15.0);
  n.apply(observed(in, obs("a", 15.0, 4.0)));  // later changes fork the same numerics
  EXPECT_EQ(resolutions(), 1);
  EXPECT_DOUBLE_EQ(n.driver().summary().numerics.spacing, spacing);
}

TEST(Nowcaster, ResetDropsVentsAndLavaAtTheNowcastsTime) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 10.0, 2.0)));
  n.catchUp(30.0);
  ASSERT_GT(erupted(n), 0.0);
  n.apply(in.reset(20.0));  // an old reset: at the nowcast's time, never before it
  EXPECT_TRUE(in.vents().empty());
  EXPECT_TRUE(n.vents().empty());
  EXPECT_TRUE(n.pristine());
  EXPECT_DOUBLE_EQ(n.time(), 30.0);
  EXPECT_DOUBLE_EQ(erupted(n), 0.0);
  n.apply(observed(in, obs("b", 40.0, 1.0)));  // served after the reset
  n.catchUp(50.0);
  EXPECT_NEAR(erupted(n), 10.0, 1e-9);
}

TEST(Nowcaster, CatchUpNeverGoesBackwards) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(20.0);
  const double v = erupted(n);
  n.catchUp(10.0);
  EXPECT_DOUBLE_EQ(n.time(), 20.0);
  EXPECT_DOUBLE_EQ(erupted(n), v);
  bool called = false;
  n.catchUp(40.0, [&](const Progress&) { called = true; });
  EXPECT_DOUBLE_EQ(n.time(), 40.0);
  struct Cancelled {};
  EXPECT_THROW(n.catchUp(1e5, [](const Progress&) { throw Cancelled{}; }), Cancelled);  // the cancel hook
  (void)called;
}

TEST(Nowcaster, ForecastForkDoesNotDisturbTheNowcast) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(20.0);
  const ParticleSet before = n.driver().particles();
  const VolumeBudget b = n.driver().budget();
  const NowcastForecast f = n.forecast();
  EXPECT_DOUBLE_EQ(f.start, 20.0);
  EXPECT_DOUBLE_EQ(f.driver->time(), 20.0 + 30.0);
  EXPECT_NEAR(f.summary.budget.erupted, 2.0 * 50, 1e-9);
  EXPECT_FALSE(f.ensemble);
  ASSERT_EQ(f.vents.size(), 1u);
  EXPECT_DOUBLE_EQ(n.time(), 20.0);
  EXPECT_DOUBLE_EQ(n.driver().budget().erupted, b.erupted);
  expectSameParticles(n.driver().particles(), before);
  // Arrival times count from the forecast's start: lava at the vent from the fork on.
  float first = std::numeric_limits<float>::infinity();
  for (float a : f.fields.arrival_time.data)
    if (!std::isnan(a)) first = std::min(first, a);
  EXPECT_LT(first, 11.0f);
  // The nowcast then runs on as if no forecast had been made.
  Nowcaster alone(in.terrain(), settings());
  NowcastInputs in2(incline(), settings());
  alone.apply(observed(in2, obs("a", 0.0, 2.0)));
  alone.catchUp(20.0);
  alone.catchUp(30.0);
  n.catchUp(30.0);
  expectSameParticles(n.driver().particles(), alone.driver().particles());
}

TEST(Nowcaster, EnsembleForecastsComeWithTheirMembers) {
  Scene s = settings();
  s.ensemble.members = 2;
  s.ensemble.threads = 1;
  s.ensemble.viscosity_log10_stddev = 0.3;
  NowcastInputs in(incline(), s);
  Nowcaster n(in.terrain(), s);
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(10.0);
  const NowcastForecast f = n.forecast();
  ASSERT_TRUE(f.ensemble);
  EXPECT_EQ(f.ensemble->draws.size(), 2u);
}

TEST(Nowcaster, VolumeBudgetIsKeptAcrossVentChangesAndTerrainUpdates) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(10.0);
  n.apply(observed(in, obs("a", 10.0, 3.0)));
  n.apply(observed(in, obs("b", 15.0, 1.0, {120.0, 30.0})));
  n.catchUp(20.0);
  // A patch raising the vent's surroundings by 2 m, then a stop of vent a.
  Grid<double> patch(RasterGeometry{}, 0.0);
  patch.geo.cols = patch.geo.rows = 4;
  patch.geo.dx = patch.geo.dy = 5.0;
  patch.geo.x_min = 140.0;
  patch.geo.y_max = 60.0;
  patch.data.assign(16, 0.0);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) patch.at(c, r) = 0.2 * patch.geo.cellCentreX(c) + 2.0;
  NowcastEvent e;
  const TerrainUpdate u = in.updateTerrain(22.0, patch, &e);
  EXPECT_NE(u.what.find("patch"), std::string::npos) << u.what;
  n.apply(e);
  EXPECT_TRUE(sameElevation(*n.terrain(), *in.terrain()));
  EXPECT_DOUBLE_EQ(n.terrain()->height(150.0, 50.0), 0.2 * 150.0 + 2.0);
  EXPECT_EQ(n.driver().dem(), n.terrain());
  n.apply(observed(in, obs("a", 25.0, 0.0, {150.0, 50.0}, false)));
  EXPECT_EQ(n.vents().size(), 1u);
  n.catchUp(40.0);
  const VolumeBudget b = n.driver().budget();
  EXPECT_NEAR(b.erupted, 2.0 * 10 + 3.0 * 15 + 1.0 * 25, 1e-9);
  EXPECT_LT(b.relativeError(), 1e-9);
  const NowcastForecast f = n.forecast();
  EXPECT_NEAR(f.summary.budget.erupted, b.erupted + 1.0 * 30, 1e-9);
  EXPECT_LT(f.summary.budget.relativeError(), 1e-9);
}

TEST(Nowcaster, TheMapsRoleTravelsWithItsEvent) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(5.0);
  // The terrain's own grid, 1 m higher, with a hole: as a Patch the hole keeps the terrain in both halves.
  Grid<double> map = in.terrain()->elevation();
  for (double& z : map.data) z += 1.0;
  map.at(30, 10) = NAN;
  NowcastEvent e;
  in.updateTerrain(6.0, map, &e, MapRole::Patch);
  EXPECT_EQ(e.role, MapRole::Patch);
  n.apply(e);
  EXPECT_TRUE(sameElevation(*n.terrain(), *in.terrain()));
  EXPECT_FALSE(std::isnan(n.terrain()->elevation().at(30, 10)));
  // A map that misses the terrain: refused, the terrain stays.
  const std::shared_ptr<const Terrain> before = in.terrain();
  Grid<double> away = map;
  away.geo.x_min += 10000.0;
  EXPECT_THROW(in.updateTerrain(7.0, away, &e), InputError);
  EXPECT_EQ(in.terrain(), before);
}

TEST(Nowcaster, RejectedInputsLeaveTheLastGoodState) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(10.0);
  NowcastEvent e;
  EXPECT_THROW(in.observe(obs("a", 10.0, -1.0), &e), InputError);
  EXPECT_THROW(in.observe(obs("off", 10.0, 1.0, {-50.0, 50.0}), &e), InputError);
  EXPECT_THROW(in.observe(obs("hole", 10.0, 1.0, {10.0, 90.0}), &e), InputError);  // on nodata
  ASSERT_EQ(in.vents().size(), 1u);
  EXPECT_DOUBLE_EQ(in.vents().at("a").rate(), 2.0);
  // A replacement that leaves vent a on nodata: refused, the terrain stays.
  const std::shared_ptr<const Terrain> before = in.terrain();
  Grid<double> holes = Grid<double>::filledNaN(before->geometry());
  holes.at(0, 0) = 1.0;
  EXPECT_THROW(in.updateTerrain(10.0, holes, &e), InputError);
  EXPECT_EQ(in.terrain(), before);
  // An event that the nowcast cannot take (built without the inputs' checks): refused, nothing changes.
  NowcastEvent bad{NowcastEvent::Vents, 12.0, {obs("a", 0.0, 2.0), obs("off", 12.0, 1.0, {-50.0, 50.0})}, nullptr};
  EXPECT_THROW(n.apply(bad), InputError);
  EXPECT_EQ(n.vents().size(), 1u);
  NowcastEvent bad_map{NowcastEvent::Terrain, 12.0, {}, std::make_shared<const Grid<double>>(holes)};
  EXPECT_THROW(n.apply(bad_map), InputError);
  EXPECT_EQ(n.terrain(), before);
  // No lava lost: the nowcast goes on at 2 m3/s.
  n.catchUp(20.0);
  EXPECT_NEAR(erupted(n), 2.0 * 20, 1e-9);
  EXPECT_LT(n.driver().budget().relativeError(), 1e-9);
}

TEST(Nowcaster, PristineRebuildThatFailsKeepsTheLastGoodState) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.catchUp(5.0);
  NowcastEvent bad{NowcastEvent::Vents, 8.0, {obs("off", 8.0, 1.0, {-50.0, 50.0})}, nullptr};
  EXPECT_THROW(n.apply(bad), InputError);
  EXPECT_TRUE(n.vents().empty());
  EXPECT_TRUE(n.pristine());
  n.apply(observed(in, obs("a", 9.0, 1.0)));
  n.catchUp(19.0);
  EXPECT_NEAR(erupted(n), 10.0, 1e-9);
}

TEST(Nowcaster, WhatIfAddsAVentToOneForecastAndLeavesTheNowcast) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(20.0);
  const ParticleSet before = n.driver().particles();
  // Asked for at any time, the what-if vent erupts from the forecast's start.
  const VentObservation w = obs("what_if", 999.0, 1.0, {150.0, 10.0});
  EXPECT_NO_THROW(in.checkWhatIf(w));
  const NowcastForecast f = n.whatIf(w);
  EXPECT_DOUBLE_EQ(f.start, 20.0);
  EXPECT_DOUBLE_EQ(f.driver->time(), 20.0 + 30.0);
  EXPECT_NEAR(f.summary.budget.erupted, 2.0 * 50 + 1.0 * 30, 1e-9);  // cumulative: the nowcast's 40 m3 in it
  EXPECT_LT(f.summary.budget.relativeError(), 1e-9);
  EXPECT_FALSE(f.ensemble);
  ASSERT_EQ(f.vents.size(), 2u);
  EXPECT_EQ(f.vents[1].id, "what_if");

  const NowcastForecast plain = n.forecast();
  EXPECT_NEAR(plain.summary.budget.erupted, 2.0 * 50, 1e-9);
  const RasterGeometry& g = in.terrain()->geometry();
  const int c = g.colOf(150.0), r = g.rowOf(10.0);
  EXPECT_GT(f.fields.max_thickness.at(c, r), plain.fields.max_thickness.at(c, r) + 0.01f);

  // The nowcast is as it was, and its next forecast knows nothing of the what-if.
  EXPECT_DOUBLE_EQ(n.time(), 20.0);
  ASSERT_EQ(n.vents().size(), 1u);
  EXPECT_NEAR(n.driver().budget().erupted, 2.0 * 20, 1e-9);
  expectSameParticles(n.driver().particles(), before);
  EXPECT_NEAR(n.forecast().summary.budget.erupted, 2.0 * 50, 1e-9);
}

TEST(Nowcaster, WhatIfBeforeAnyEruptionLeavesTheNowcastPristine) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.catchUp(40.0);
  const NowcastForecast f = n.whatIf(obs("what_if", 0.0, 3.0));
  EXPECT_DOUBLE_EQ(f.start, 40.0);
  EXPECT_NEAR(f.summary.budget.erupted, 3.0 * 30, 1e-9);
  EXPECT_GT(f.summary.particles, 0u);
  EXPECT_TRUE(n.pristine());
  EXPECT_TRUE(n.vents().empty());
  EXPECT_DOUBLE_EQ(n.time(), 40.0);
  EXPECT_DOUBLE_EQ(n.forecast().summary.budget.erupted, 0.0);
}

TEST(NowcastInputs, WhatIfVentsOffTheTerrainAreRefusedAndChangeNothing) {
  NowcastInputs in(incline(), settings());
  Nowcaster n(in.terrain(), settings());
  n.apply(observed(in, obs("a", 0.0, 2.0)));
  n.catchUp(10.0);
  const auto error = [&](const VentObservation& o) {
    try {
      in.checkWhatIf(o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const VentObservation off = obs("what_if", 10.0, 1.0, {-50.0, 50.0});
  EXPECT_NE(error(off).find("vent 'what_if' at (-50, 50) is outside the map"), std::string::npos) << error(off);
  EXPECT_NE(error(obs("what_if", 10.0, 1.0, {10.0, 90.0})).find("nodata"), std::string::npos);
  EXPECT_NE(error(obs("a", 10.0, 1.0, {100.0, 50.0})).find("id 'a' is an observed vent's"), std::string::npos);
  EXPECT_NE(error(obs("what_if", 10.0, -1.0)).find("effusion rate"), std::string::npos);
  EXPECT_NE(error(obs("what_if", 10.0, 1.0, {150.0, 50.0}, false)).find("must be active"), std::string::npos);
  // The nowcaster refuses it too, should the terrain change under a checked click; nothing changes.
  EXPECT_THROW(n.whatIf(off), InputError);
  EXPECT_EQ(n.vents().size(), 1u);
  ASSERT_EQ(in.vents().size(), 1u);
  n.catchUp(20.0);
  EXPECT_NEAR(erupted(n), 2.0 * 20, 1e-9);
}

TEST(NowcastInputs, RepeatsStopsAndIsothermalTemperatures) {
  NowcastInputs in(incline(), settings());
  NowcastEvent e;
  VentObservation o = obs("a", 0.0, 2.0);
  o.vent.temperature = 1400.0;
  EXPECT_EQ(in.observe(o, &e), VentChange::Started);
  EXPECT_TRUE(std::isnan(e.vents.at(0).vent.temperature));  // isothermal: informational only
  o.time = 5.0;
  EXPECT_EQ(in.observe(o, &e), VentChange::Unchanged);
  EXPECT_EQ(in.observe(obs("b", 6.0, 0.0, {150.0, 50.0}, false), &e), VentChange::NotErupting);
  EXPECT_EQ(in.observe(obs("a", 7.0, 0.0, {150.0, 50.0}, false), &e), VentChange::Stopped);
  EXPECT_TRUE(e.vents.empty());
  EXPECT_DOUBLE_EQ(e.time, 7.0);

  Scene hot = settings();
  hot.thermal.enabled = true;
  NowcastInputs thermal(incline(), hot);
  o.vent.temperature = 1400.0;
  EXPECT_EQ(thermal.observe(o, &e), VentChange::Started);
  EXPECT_DOUBLE_EQ(e.vents.at(0).vent.temperature, 1400.0);
  o.vent.temperature = 250.0;  // colder than the air
  EXPECT_THROW(thermal.observe(o, &e), InputError);
}

TEST(NowcastInputs, ObservationsAreCheckedOnce) {
  const VentObservation v = obs("crater", 0.0, 20.0);
  EXPECT_NO_THROW(checkObservation(v));
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    VentObservation b = v;
    b.vent.rate = RateSchedule::constant(bad);
    EXPECT_THROW(checkObservation(b), InputError) << bad;
    b.active = false;  // a stopped vent's rate is not read
    EXPECT_NO_THROW(checkObservation(b));
  }
  VentObservation b = v;
  b.vent.id.clear();
  EXPECT_THROW(checkObservation(b), InputError);
  b = v;
  b.vent.position.y = std::nan("");
  EXPECT_THROW(checkObservation(b), InputError);
  b = v;
  b.vent.temperature = 1400.0;
  EXPECT_NO_THROW(checkObservation(b));
  for (double bad : {-5.0, std::numeric_limits<double>::infinity()}) {
    b.vent.temperature = bad;
    EXPECT_THROW(checkObservation(b), InputError) << bad;
  }
  b = v;
  b.vent.rate_stddev = 4.0;
  EXPECT_NO_THROW(checkObservation(b));
  for (double bad : {-1.0, std::nan("")}) {
    b.vent.rate_stddev = bad;
    EXPECT_THROW(checkObservation(b), InputError) << bad;
  }
}
