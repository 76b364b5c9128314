// The thermal terms in the CPU solver: neutral settings change nothing to the bit, a static pond cools
// as docs/physics.md E3's closed form says, and a Bingham sheet stands below its critical thickness (E4).
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

namespace {
constexpr double kC = 273.15;

double meanX(const ParticleSet& p) { return volumeMean(p, p.x); }
}  // namespace

TEST(Thermal, NeutralSettingsAreBitIdenticalToTheIsothermalRun) {
  // A constant viscosity equal to the isothermal one, no yield strength, no heat loss: the thermal code path
  // must reproduce the isothermal run exactly, so compiling the terms in costs no accuracy.
  auto t = makeTerrain(60, 60, 1.0, -30.0, -30.0, [](double x, double y) { return -0.05 * x + 0.01 * y; });
  const Numerics iso = makeNumerics(1.0, 1.0);
  Numerics th = thermalNumerics(iso);
  th.thermal.cooling.emissivity = 0;
  th.thermal.cooling.convection = 0;
  KedadryCordonnier2024Cpu a(iso, t), b(th, t);
  const auto disc = [](double x, double y) { return x * x + y * y < 100.0; };
  fillLattice(a, -10, 10, -10, 10, 1.0, 1.0, disc);
  fillLattice(b, -10, 10, -10, 10, 1.0, 1.0, disc);
  a.advance(5.0);
  b.advance(5.0);
  const ParticleSet pa = a.particles(), pb = b.particles();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_TRUE(pa.T.empty());
  ASSERT_EQ(pb.T.size(), pb.size());
  EXPECT_EQ(pa.x, pb.x);
  EXPECT_EQ(pa.y, pb.y);
  EXPECT_EQ(pa.h, pb.h);
  for (double T : pb.T) EXPECT_EQ(T, th.thermal.eruption_temperature);
  EXPECT_GT(meanX(pa), 0.5);  // it did flow
}

TEST(Thermal, StaticPondCoolsAsTheClosedFormSays) {
  // docs/physics.md E3: 1 m of lava at 1150 C radiating to 300 K (eps 0.95, no convection) reaches 1100 C after
  // 729 s and 1000 C after 2553 s. A flat periodic lattice does not move, so every particle is that column.
  const RadiatingPond pond;
  KedadryCordonnier2024Cpu s(pond.num, pond.terrain);
  fillLattice(s, 0, 20, 0, 20, 1.0, 1.0);
  for (const auto& want : {std::pair<double, double>{729, 1100}, {2553, 1000}}) {
    s.advance(want.first);
    const ParticleSet p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_NEAR(p.h[i], 1.0, 2e-3) << i;
      ASSERT_NEAR(p.T[i] - kC, want.second, 0.6) << "particle " << i << " at t = " << want.first;
    }
  }
}

TEST(Thermal, BinghamSheetStandsBelowItsCriticalThickness) {
  // docs/physics.md E4 on a 10% incline: a 1 m sheet with h_c = 2 m stays where it is; with h_c = 0.5 m it flows at
  // about the plug factor (2 - 3/2 + 1/8)/2 = 0.31 of the Newtonian sheet.
  const double S = 0.1;
  auto t = makeTerrain(160, 16, 1.0, 0.0, 0.0, [&](double x, double) { return -S * x; });
  t->setPeriodic(false, true);
  const auto run = [&](double h_c) {
    Numerics n = thermalNumerics(makeNumerics(1.0, 1.0));
    n.thermal.cooling.emissivity = n.thermal.cooling.convection = 0;
    if (h_c > 0) {
      n.thermal.yield.law = rheology::YieldLaw::Constant;
      n.thermal.yield.tau0 = h_c * n.lava.density * n.lava.gravity * S;
    }
    KedadryCordonnier2024Cpu s(n, t);
    fillLattice(s, 20, 60, 0, 16, 1.0, 1.0);
    const double x0 = meanX(s.particles());
    s.advance(20.0);
    return meanX(s.particles()) - x0;
  };
  const double newton = run(0), stuck = run(2.0), plug = run(0.5);
  EXPECT_GT(newton, 5.0);
  EXPECT_LT(std::abs(stuck), 0.02 * newton) << "newtonian " << newton;
  EXPECT_NEAR(plug / newton, 0.31, 0.08) << "newtonian " << newton << ", plug " << plug;
}

TEST(Thermal, BinghamPileOnAFlatBedStopsAtItsStaticShape) {
  // docs/physics.md C5: on a flat bed a Bingham pile stops where rho g h |grad h| = tau_y, h = lambda (R - r)^(1/2),
  // lambda = (2 tau_y / (rho g))^(1/2), R = (15 V / (8 pi lambda))^(2/5). Its volume-weighted <r^2> is
  // R^2 B(4, 3/2) / B(2, 3/2) = (8/21) R^2. A 1.5 m cylinder of 500 m3 with tau_y = 200 Pa spreads to R = 22.4 m.
  auto t = makeTerrain(80, 80, 1.0, -40.0, -40.0, [](double, double) { return 0.0; });
  Numerics n = thermalNumerics(makeNumerics(1.0, 1.5));
  n.thermal.cooling.emissivity = n.thermal.cooling.convection = 0;
  n.thermal.yield.law = rheology::YieldLaw::Constant;
  n.thermal.yield.tau0 = 200.0;
  const double V = 500.0, r0 = std::sqrt(V / (M_PI * 1.5));
  KedadryCordonnier2024Cpu s(n, t);
  fillLattice(s, -r0, r0, -r0, r0, 1.0, 1.5, [&](double x, double y) { return x * x + y * y < r0 * r0; });
  const double lambda = std::sqrt(2 * 200.0 / (n.lava.density * n.lava.gravity));
  const double R = std::pow(15 * s.residentVolume() / (8 * M_PI * lambda), 0.4);
  const auto radius = [&] { return validation::momentFront(s.particles(), 0, 0, 8.0 / 21.0, false); };
  s.advance(1200.0);
  const double r1 = radius();
  s.advance(2400.0);
  const double r2 = radius();
  EXPECT_NEAR(r2, R, 0.08 * R) << "static radius, theory " << R << " m";
  EXPECT_LT(r2 - r1, 0.01 * R) << "it has stopped: " << r1 << " m at 1200 s, " << r2 << " m at 2400 s";
  const ParticleSet p = s.particles();
  double h_max = 0;
  for (double h : p.h) h_max = std::max(h_max, h);
  EXPECT_NEAR(h_max, lambda * std::sqrt(R), 0.15 * lambda * std::sqrt(R)) << "centre thickness";
}

TEST(Thermal, BinghamDamOnAFlatBedStopsAtItsPlanarShape) {
  // C5's planar shape: each half of a dam of cross-section 2A stops at x_N = (3 A / (2 lambda))^(2/3), with
  // <x^2> = x_N^2 B(3, 3/2) / B(1, 3/2) = (8/35) x_N^2. A 2 m dam 10 m wide (A = 10 m2), tau_y = 200 Pa: 24.3 m.
  auto t = makeTerrain(80, 8, 1.0, -40.0, 0.0, [](double, double) { return 0.0; });
  t->setPeriodic(false, true);
  Numerics n = thermalNumerics(makeNumerics(1.0, 2.0));
  n.thermal.cooling.emissivity = n.thermal.cooling.convection = 0;
  n.thermal.yield.law = rheology::YieldLaw::Constant;
  n.thermal.yield.tau0 = 200.0;
  KedadryCordonnier2024Cpu s(n, t);
  fillLattice(s, -5, 5, 0, 8, 1.0, 2.0);
  const double lambda = std::sqrt(2 * 200.0 / (n.lava.density * n.lava.gravity));
  const double A = 0.5 * s.residentVolume() / 8.0;
  const double xN = std::pow(3 * A / (2 * lambda), 2.0 / 3.0);
  s.advance(600.0);
  EXPECT_NEAR(validation::momentFront(s.particles(), 0, 0, 8.0 / 35.0, true), xN, 0.08 * xN) << "theory " << xN;
}

TEST(Thermal, CoolingSheetStopsSoonerTheFasterItCools) {
  // A 0.2 m sheet at 1150 C on a 10% incline, with Dragoni's laws (viscosity x55 per 100 K; yield strength from a
  // 1200 C liquidus): it flows at first and stops once cooling has raised tau_y past rho g h S. A higher
  // emissivity cools it sooner, so its run-out is shorter.
  const double S = 0.1;
  auto t = makeTerrain(200, 16, 1.0, 0.0, 0.0, [&](double x, double) { return -S * x; });
  t->setPeriodic(false, true);
  const auto run = [&](double emissivity, double& late_speed) {
    Numerics n = thermalNumerics(makeNumerics(1.0, 0.2));
    n.thermal.viscosity.law = rheology::ViscosityLaw::Exponential;
    n.thermal.viscosity.t_ref = n.thermal.eruption_temperature;
    n.thermal.yield.law = rheology::YieldLaw::Dragoni;
    n.thermal.yield.t_liquidus = 1200 + kC;
    n.thermal.cooling.emissivity = emissivity;
    KedadryCordonnier2024Cpu s(n, t);
    fillLattice(s, 20, 40, 0, 16, 1.0, 0.2);
    const double x0 = meanX(s.particles());
    s.advance(2400.0);
    const double x1 = meanX(s.particles());
    s.advance(2700.0);
    late_speed = (meanX(s.particles()) - x1) / 300.0;
    return x1 - x0;
  };
  const double u0 = 2600 * 9.81 * 0.2 * 0.2 * S / (3 * 1000.0);  // the Newtonian sheet at the vent temperature
  double late_fast = 0, late_slow = 0;
  const double fast = run(0.95, late_fast), slow = run(0.4, late_slow);
  EXPECT_GT(fast, 1.0) << "it flowed before it stopped";
  EXPECT_LT(fast, 0.8 * slow) << "fast cooling " << fast << " m, slow " << slow << " m";
  EXPECT_LT(late_fast, 1e-3 * u0) << "still moving at " << late_fast << " m/s";
  EXPECT_LT(late_slow, 1e-3 * u0) << "still moving at " << late_slow << " m/s";
}

TEST(Thermal, EachVentReleasesLavaAtItsOwnTemperature) {
  auto t = makeTerrain(80, 40, 2.0, 0.0, 0.0, [](double x, double) { return -0.05 * x; });
  Scene s;
  s.duration = 60;
  s.solver.particle_spacing = 2.0;
  s.solver.reference_thickness = 1.0;
  s.solver.backend = Backend::Auto;  // a thermal scene takes the CPU
  s.thermal.enabled = true;
  s.thermal.cooling.emissivity = s.thermal.cooling.convection = 0;  // hold the temperatures for the check
  s.vents.push_back({"hot", {40.0, 20.0}, RateSchedule::constant(2.0)});
  s.vents.back().temperature = 1450.0;
  s.vents.push_back({"default", {40.0, 60.0}, RateSchedule::constant(2.0)});
  ForecastDriver d(t, s);
  d.run(60.0);
  const ParticleSet p = d.particles();
  ASSERT_EQ(p.T.size(), p.size());
  std::size_t hot = 0, other = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool from_hot = p.y[i] < 40.0;
    EXPECT_EQ(p.T[i], from_hot ? 1450.0 : s.thermal.eruption_temperature) << i;
    ++(from_hot ? hot : other);
  }
  EXPECT_GT(hot, 10u);
  EXPECT_GT(other, 10u);
  s.vents.back().temperature = 250.0;  // below the ambient 300 K
  EXPECT_THROW(validateScene(s), InputError);
}

TEST(Thermal, SurfaceTemperatureRasterFollowsTheLava) {
  // Lava from one vent onto a flat map. With no heat loss every particle keeps its eruption temperature, so the
  // raster reads exactly that where lava lies, the crusted mix (f T_crust^4 + (1 - f) T^4)^(1/4) with a crust,
  // and NaN on bare ground. Cooling then lowers it, never below the ambient. An isothermal scene has no raster.
  auto t = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Scene s;
  s.duration = 300;
  s.lava.viscosity = 1e5;
  s.solver.particle_spacing = 2.0;
  s.solver.reference_thickness = 1.0;
  s.vents.push_back({"v", {40.0, 40.0}, RateSchedule::constant(2.0, 0.0, 200.0)});
  EXPECT_EQ(ForecastDriver(t, s).fields().surface_temperature.geo.size(), 0u);
  s.thermal.enabled = true;
  const auto raster = [&](double emissivity, double convection, double crust) {
    Scene c = s;
    c.thermal.cooling.emissivity = emissivity;
    c.thermal.cooling.convection = convection;
    c.thermal.cooling.crust_fraction = crust;
    ForecastDriver d(t, c);
    d.run(300);
    const ForecastFields f = d.fields();
    EXPECT_TRUE(f.surface_temperature.geo.sameGrid(f.thickness.geo));
    EXPECT_TRUE(std::isnan(f.surface_temperature.at(2, 2))) << "bare ground far from the vent";
    return f.surface_temperature;
  };
  const double Te = s.thermal.eruption_temperature, Tc = s.thermal.cooling.crust_temperature;
  const float at_vent = raster(0, 0, 0).at(20, 20);
  EXPECT_FLOAT_EQ(at_vent, static_cast<float>(Te));
  EXPECT_FLOAT_EQ(raster(0, 0, 0.6).at(20, 20),
                  static_cast<float>(std::pow(0.6 * std::pow(Tc, 4) + 0.4 * std::pow(Te, 4), 0.25)));
  const float cooled = raster(0.95, 10, 0).at(20, 20);
  EXPECT_LT(cooled, Te - 1.0);
  EXPECT_GT(cooled, s.thermal.cooling.ambient);
}


TEST(Thermal, LavaAtRestBelowItsSolidusBecomesTheBedAndKeepsItsVolume) {
  auto t = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  ForecastDriver d(t, solidifyingScene(Backend::Cpu));
  d.run(700);
  EXPECT_EQ(d.particles().size(), 0u) << "the first pulse is rock by the time the second starts";
  const float first = d.fields().solidified_thickness.at(20, 20);
  d.run(800);
  // The second pulse erupts onto the rock of the first: its bed is above the DEM.
  const ParticleSet p = d.particles();
  std::size_t on_rock = 0;
  for (std::size_t i = 0; i < p.size(); ++i) on_rock += d.terrain().height(p.x[i], p.y[i]) > 1e-3 ? 1 : 0;
  EXPECT_GT(p.size(), 10u);
  EXPECT_GT(on_rock, p.size() / 2) << "of " << p.size() << " fluid particles";
  d.run(1500);
  // Measured 1.31 times: the first pulse's rock lies where its particles stood, a dome the second pulse partly
  // runs off before it stops.
  EXPECT_GT(d.fields().solidified_thickness.at(20, 20), 1.2f * first) << "the second pulse's rock lies on the first's";
  const VolumeBudget b = d.budget();
  EXPECT_GT(b.solidified, 0.5 * b.erupted) << "resident " << b.resident << " m3 of " << b.erupted;
  EXPECT_LT(b.relativeError(), 1e-12) << "erupted = resident + outflow + solidified";
  const ForecastFields f = d.fields();
  ASSERT_TRUE(f.solidified_thickness.geo.sameGrid(t->geometry()));
  double deposit = 0.0;
  for (std::size_t i = 0; i < f.solidified_thickness.data.size(); ++i) {
    const double z = d.terrain().elevation().data[i], dz = f.solidified_thickness.data[i];
    ASSERT_GE(dz, 0.0f) << i;
    ASSERT_NEAR(z, t->elevation().data[i] + dz, 1e-6) << "the bed is the DEM plus the rock, cell " << i;
    deposit += dz * t->geometry().cellArea();
  }
  EXPECT_NEAR(deposit, b.solidified, 1e-6 * b.solidified) << "the rock's volume is the solidified volume";
}

TEST(Thermal, SolidusZeroKeepsEveryParticleAndAForkKeepsTheRock) {
  auto t = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Scene s = solidifyingScene(Backend::Cpu);
  ForecastDriver d(t, s);
  d.run(800);
  const auto fork = d.fork();
  EXPECT_EQ(fork->budget().solidified, d.budget().solidified);
  EXPECT_EQ(fork->terrain().elevation().data, d.terrain().elevation().data);
  // A new DEM of the same grid keeps the rock on top of it; the budget is unchanged.
  auto raised = makeTerrain(40, 40, 2.0, 0.0, 0.0, [](double, double) { return 1.0; });
  const double before = d.budget().solidified;
  fork->setTerrain(raised);
  EXPECT_EQ(fork->budget().solidified, before);
  EXPECT_NEAR(fork->terrain().elevation().at(20, 20), 1.0 + fork->fields().solidified_thickness.at(20, 20), 1e-6);
  s.thermal.solidus = 0.0;
  ForecastDriver never(t, s);
  never.run(600);
  EXPECT_EQ(never.budget().solidified, 0.0);
  EXPECT_LT(never.budget().relativeError(), 1e-12);
  s.thermal.solidus = s.thermal.eruption_temperature + 1.0;
  EXPECT_THROW(validateScene(s), InputError);
}
