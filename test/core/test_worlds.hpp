// Analytic test worlds: terrains given by formulas, sampled on fine rasters, and particle lattices.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"
#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/validation/cases.hpp"

namespace lava {
namespace testing_worlds {

/// The bundled Mount St Helens DEM (USGS, 30 m cells; data/README.md), from its ESRI ASCII copy.
inline std::shared_ptr<const Terrain> bundledDem() {
  return std::make_shared<Terrain>(readAsciiGrid(std::string(LAVA_SOURCE_DIR) +
                                   "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.asc"));
}

/// The default scene's vent on the bundled DEM: 50 m3/s on the crater floor for 6 h, run for `duration` [s] on
/// `backend`.
inline Scene craterScene(Backend backend, double duration) {
  Scene s;
  s.duration = duration;
  s.vents.push_back({"crater_floor", {562650.0, 5116370.0}, RateSchedule::constant(50.0, 0.0, 21600.0)});
  s.solver.backend = backend;
  return s;
}

/// A terrain z = f(x, y) [m] on cols x rows cells of size dx [m], lower-left corner at (x0, y0).
inline std::shared_ptr<Terrain> makeTerrain(int cols, int rows, double dx, double x0, double y0,
                                            const std::function<double(double, double)>& f) {
  return validation::analyticTerrain(cols, rows, dx, x0, y0, f);
}

/// Numerics for a test: explicit spacing and particle volume, everything else at the defaults.
inline Numerics makeNumerics(double spacing, double ref_thickness, VelocityModel v = VelocityModel::Green,
                             double viscosity = 1000.0) {
  Scene s;
  s.lava.viscosity = viscosity;
  s.duration = 1.0;
  s.solver.particle_spacing = spacing;
  s.solver.reference_thickness = ref_thickness;
  s.solver.velocity = v;
  Grid<double> g;
  g.geo.cols = g.geo.rows = 2;
  g.data.assign(4, 0.0);
  return deriveNumerics(s, Terrain(g));
}

/// Square lattice of spacing a [m] over [x0, x1) x [y0, y1), each particle holding h a^2 [m3].
inline void fillLattice(Solver& s, double x0, double x1, double y0, double y1, double a, double h,
                        const std::function<bool(double, double)>& keep = {}) {
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (double y = y0 + 0.5 * a; y < y1; y += a)
    for (double x = x0 + 0.5 * a; x < x1; x += a)
      if (!keep || keep(x, y)) {
        pos.push_back({x, y});
        vol.push_back(h * a * a);
      }
  s.addParticles(pos, vol);
}

/// fillLattice's lattice with every position moved by up to `jitter` [m] in x and y (seeded), so that no two
/// neighbours lie at the same distance.
inline void fillJitteredLattice(Solver& s, double x0, double x1, double y0, double y1, double a, double h,
                                double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-jitter, jitter);
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (double y = y0 + 0.5 * a; y < y1; y += a)
    for (double x = x0 + 0.5 * a; x < x1; x += a) {
      pos.push_back({x + d(rng), y + d(rng)});
      vol.push_back(h * a * a);
    }
  s.addParticles(pos, vol);
}

/// Pairs of over-stacked particles (at their last thickness) closer than the merge spacing m [m] to each other:
/// none are left once merging has run its course (docs/method.md, "Merging over-stacked particles").
inline std::size_t overStackedPairs(const ParticleSet& p, double m) {
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      pairs += overStacked(p.volume[i] / p.h[i], m) && overStacked(p.volume[j] / p.h[j], m) &&
               std::hypot(p.x[i] - p.x[j], p.y[i] - p.y[j]) < m;
  return pairs;
}

/// Front radius [m] from the volume-weighted second moment about (cx, cy): for Huppert's profile
/// <r^2> = (3/7) r_N^2.
inline double frontRadius(const ParticleSet& p, double cx, double cy) {
  return validation::momentFront(p, cx, cy, 3.0 / 7.0, false);
}

/// Thermal physics on, with a constant viscosity law at the isothermal viscosity (the neutral start every
/// thermal test changes one law of).
inline Numerics thermalNumerics(Numerics n) {
  n.thermal.enabled = true;
  n.thermal.viscosity.mu0 = n.lava.viscosity;
  return n;
}

/// Volume-weighted mean of a per-particle field (x, y, T, ...).
inline double volumeMean(const ParticleSet& p, const std::vector<double>& field) {
  double m = 0, v = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    m += p.volume[i] * field[i];
    v += p.volume[i];
  }
  return m / v;
}

/// docs/physics.md E3's pond: a flat, doubly periodic 20 m map and numerics for 1 m of lava at 1e5 Pa s (it does not
/// move), radiating with eps 0.95 to 300 K and no convection. Fill it with fillLattice(s, 0, 20, 0, 20, 1, 1).
struct RadiatingPond {
  std::shared_ptr<Terrain> terrain = makeTerrain(20, 20, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  Numerics num = thermalNumerics(makeNumerics(1.0, 1.0, VelocityModel::Green, 1e5));
  RadiatingPond() {
    terrain->setPeriodic(true, true);
    num.thermal.cooling.convection = 0;
  }
};

/// Thermal: two pulses from one place on a flat 80 m map, 0-200 s and 700-900 s. The lava stops (a constant yield
/// strength) and cools past a solidus set 40 K below the eruption temperature, so the first pulse turns to rock
/// within minutes and the second erupts onto it.
inline Scene solidifyingScene(Backend backend) {
  Scene s;
  s.duration = 1500;
  s.solver.backend = backend;
  s.solver.particle_spacing = 2.0;
  s.solver.reference_thickness = 0.5;
  s.output.monitor_interval = 10;
  s.thermal.enabled = true;
  s.thermal.yield.law = rheology::YieldLaw::Constant;
  s.thermal.yield.tau0 = 300.0;
  s.thermal.solidus = s.thermal.eruption_temperature - 40.0;
  s.vents.push_back({"first", {40.0, 40.0}, RateSchedule::constant(0.5, 0.0, 200.0)});
  s.vents.push_back({"second", {40.0, 40.0}, RateSchedule::constant(0.5, 700.0, 900.0)});
  return s;
}

/// The outflow world: a 20% incline (300 x 150 m, 5 m cells) running off its low (west) edge, with a nodata
/// hole in the flow path, and one vent whose rate ramps 2 -> 8 m3/s and stops at 2500 s; 3000 s long.
struct OutflowWorld {
  std::shared_ptr<Terrain> terrain;
  Scene scene;
  RateSchedule schedule;
};
inline OutflowWorld outflowWorld(Backend backend) {
  OutflowWorld w;
  w.terrain = makeTerrain(60, 30, 5.0, 0.0, 0.0, [](double x, double y) {
    return (x > 140 && x < 160 && y > 60 && y < 90) ? NAN : 0.2 * x;
  });
  w.scene.duration = 3000.0;
  w.scene.lava.viscosity = 100.0;
  w.scene.solver.backend = backend;
  w.schedule.points = {{0.0, 2.0}, {1000.0, 8.0}, {2000.0, 8.0}};
  w.schedule.end = 2500.0;
  w.scene.vents.push_back({"a", {250.0, 75.0}, w.schedule});
  return w;
}

/// Two runs that must agree to the bit: positions, thickness and velocity of every particle.
inline void expectSameParticles(const ParticleSet& a, const ParticleSet& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.x[i], b.x[i]) << "particle " << i;
    ASSERT_EQ(a.y[i], b.y[i]) << "particle " << i;
    ASSERT_EQ(a.h[i], b.h[i]) << "particle " << i;
    ASSERT_EQ(a.ux[i], b.ux[i]) << "particle " << i;
    ASSERT_EQ(a.uy[i], b.uy[i]) << "particle " << i;
  }
}

/// The end state of an outflow-world run: the exact erupted volume, real outflow, and a splat that holds
/// exactly the resident volume.
inline void expectOutflowWorldEnd(const ForecastDriver& d, const OutflowWorld& w) {
  const VolumeBudget b = d.budget();
  EXPECT_NEAR(b.erupted, w.schedule.volume(0, 2500), 1e-9 * b.erupted);
  EXPECT_GT(b.outflow, 0.1 * b.erupted) << "the test must actually lose lava over the edge";
  const Grid<float> th = d.thicknessNow();
  double sum = 0;
  for (float h : th.data)
    if (!std::isnan(h)) sum += h;
  EXPECT_NEAR(sum * w.terrain->geometry().cellArea(), b.resident, 1e-6 * b.resident);
}

/// The ensemble tests' world: a cone of slope 0.2 (80 x 80 m, 2 m cells).
inline std::shared_ptr<Terrain> summitCone() {
  return makeTerrain(40, 40, 2.0, -40.0, -40.0, [](double x, double y) { return 50.0 - 0.2 * std::hypot(x, y); });
}
/// Its scene: 1 m3/s at the summit, 2 m particles of 0.5 m, samples every 20 s, and `members` members spread in
/// rate (0.3 m3/s), vent position (1 m) and DEM (0.2 m over 8 m). Samples are sparse so that the members' vent
/// releases (every 4 particles' volume at each member's own rate) fall at different times.
inline Scene spreadConeScene(Backend backend, int members, double duration) {
  Scene s;
  s.duration = duration;
  s.solver.backend = backend;
  s.solver.particle_spacing = 2.0;
  s.solver.reference_thickness = 0.5;
  s.output.monitor_interval = 20;
  s.vents.push_back({"summit", {0.0, 0.0}, RateSchedule::constant(1.0)});
  s.vents[0].rate_stddev = 0.3;
  s.ensemble.members = members;
  s.ensemble.backend = backend;
  s.ensemble.vent_position_stddev = 1.0;
  s.ensemble.dem_noise_amplitude = 0.2;
  s.ensemble.dem_noise_correlation = 8.0;
  return s;
}

/// Mean and standard deviation of the lava surface bed + h over the particles [m] (a pond's level and roughness).
inline std::pair<double, double> surfaceStats(const ParticleSet& p, const Terrain& t) {
  double m = 0, m2 = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double z = t.height(p.x[i], p.y[i]) + p.h[i];
    m += z;
    m2 += z * z;
  }
  m /= p.size();
  return {m, std::sqrt(std::max(0.0, m2 / p.size() - m * m))};
}

/// Particles ordered by position, so two backends' sets (CPU: insertion order, GPU: cell order) line up.
inline std::vector<std::size_t> byPosition(const ParticleSet& p) {
  std::vector<std::size_t> idx(p.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    return p.x[a] < p.x[b] || (p.x[a] == p.x[b] && p.y[a] < p.y[b]);
  });
  return idx;
}

/// Split forecasts' world: a 230 x 32 m map on a 10% incline falling in +x, and a 180 x 16 m sheet, 1 m deep,
/// with an over-stacked patch that merges, so that the flow thickens, thins, merges and crosses strip edges
/// (each strip at least 50 m wide at 1 m spacing).
inline std::shared_ptr<Terrain> splitIncline() {
  return makeTerrain(230, 32, 1.0, 0.0, 0.0, [](double x, double) { return 23.0 - 0.1 * x; });
}
/// 1 m numerics; thermal ones with a viscosity that rises as the lava cools, so that temperatures steer the flow.
inline Numerics splitNumerics(bool thermal) {
  Numerics num = makeNumerics(1.0, 1.0);
  if (thermal) {
    num = thermalNumerics(num);
    num.thermal.viscosity.law = rheology::ViscosityLaw::Exponential;
  }
  return num;
}
inline void fillSplitSheet(Solver& s) {
  fillJitteredLattice(s, 10, 190, 8, 24, 1.0, 1.0, 0.1, 20261218);
  fillLattice(s, 60, 120, 12, 20, 0.5, 1.0);
}

/// Largest position difference [m] between two particle sets of one size, each particle of `a` matched to the
/// nearest particle of `b` not matched yet. Sorting by position (byPosition) cannot match sets that differ at all:
/// particles of one lattice column share x to the last bits, and noise of 1e-6 m reorders them, which reads as a
/// move of metres. Nearest matching is exact while the sets differ by much less than the particle spacing; a
/// particle moved further shows as a distance of about its move.
inline double largestPositionDifference(const ParticleSet& a, const ParticleSet& b) {
  std::vector<bool> taken(b.size(), false);
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::size_t best = b.size();
    double best_d2 = INFINITY;
    for (std::size_t j = 0; j < b.size(); ++j) {
      const double dx = a.x[i] - b.x[j], dy = a.y[i] - b.y[j], d2 = dx * dx + dy * dy;
      if (!taken[j] && d2 < best_d2) best_d2 = d2, best = j;
    }
    if (best == b.size()) return INFINITY;
    taken[best] = true;
    d = std::max(d, std::sqrt(best_d2));
  }
  return d;
}

/// sum |a - b| / sum |a| over cells with data in both: how far one forecast layer lies from another.
template <class T>
double relativeL1(const std::vector<T>& a, const std::vector<T>& b) {
  double d = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) || std::isnan(b[i])) continue;
    d += std::abs(double(a[i]) - double(b[i]));
    n += std::abs(double(a[i]));
  }
  return d / n;
}
inline double relativeL1(const Grid<float>& a, const Grid<float>& b) { return relativeL1(a.data, b.data); }

}  // namespace testing_worlds
}  // namespace lava
