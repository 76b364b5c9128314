#include "lava_forecast/driver/resolution.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {

namespace {

/// Cost exponent p of wall ~ spacing^-p, bounds [-]: the particle count alone gives 2 (fixed costs make coarse
/// probes read less, which would over-promise finer runs), the diffusive step 2 more, the Green support's
/// neighbours up to 2 more. The first prediction assumes 3, particles and an advective step.
constexpr double kMinExponent = 2.0, kMaxExponent = 6.0, kStartExponent = 3.0;
/// Probes refine the spacing by this factor [-] and take at most this share of the budget [-].
constexpr double kProbeStep = 1.4142135623730951, kProbeShare = 0.4;
/// The chosen spacing is at most this factor finer than the finest probe [-]: one probe step, so that an
/// exponent off by 1 misses the time by 41% at most.
constexpr double kMaxExtrapolation = kProbeStep;

/// expectedThicknessError's power law: the L1 error at one DEM cell and its order in the spacing
/// (docs/benchmarks/terrain_accuracy.md, "Error model").
constexpr double kErrorAtOneCell = 0.915, kErrorOrder = 1.14;

/// Runs the whole forecast at `spacing` [m]; `finished` receives it.
ResolutionProbe probe(const Scene& scene, const std::shared_ptr<const Terrain>& terrain, double spacing,
                      std::shared_ptr<ForecastDriver>& finished) {
  Scene s = scene;
  s.solver.particle_spacing = spacing;
  s.solver.wall_budget = 0.0;
  s.ensemble.members = 0;
  const auto t0 = std::chrono::steady_clock::now();
  finished = std::make_shared<ForecastDriver>(terrain, s);
  finished->run(finished->time() + s.duration);
  ResolutionProbe p;
  p.spacing = spacing;
  p.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  p.particles = finished->summary().particles;
  p.steps = finished->summary().steps;
  return p;
}

double exponentBetween(const ResolutionProbe& coarse, const ResolutionProbe& fine) {
  const double p = std::log(std::max(fine.wall_time, 1e-6) / std::max(coarse.wall_time, 1e-6)) /
                   std::log(coarse.spacing / fine.spacing);
  return std::clamp(std::isfinite(p) ? p : kMaxExponent, kMinExponent, kMaxExponent);
}

/// Spacing [m] whose predicted wall time is `wall` [s], from probe `at` and exponent p.
double spacingFor(const ResolutionProbe& at, double p, double wall) {
  return at.spacing * std::pow(std::max(at.wall_time, 1e-6) / wall, 1.0 / p);
}

}  // namespace

std::string ResolutionChoice::describe() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "resolution for a %.0f s budget: spacing %.3g m (DEM cell %.3g m), predicted %.1f s, %zu probes in "
                "%.1f s, cost ~ spacing^-%.2f, expected L1 thickness error %.0f%%%s",
                budget, spacing, dem_cell, predicted_wall, probes.size(), probe_wall, cost_exponent,
                100 * expected_error, over_budget ? " (over budget: the coarsest probe took too long)" : "");
  return buf;
}

ResolutionChoice chooseResolution(const Scene& scene, std::shared_ptr<const Terrain> terrain, double budget) {
  if (!(std::isfinite(budget) && budget > 0)) throw InputError("solver.wall_budget must be a positive number of seconds");
  if (scene.solver.particle_spacing > 0)
    throw InputError("solver.wall_budget chooses the particle spacing: leave solver.particle_spacing at auto");
  ResolutionChoice c;
  c.budget = budget;
  c.dem_cell = std::min(terrain->geometry().dx, terrain->geometry().dy);
  Scene base = scene;
  base.solver.wall_budget = 0.0;
  const double automatic = deriveNumerics(base, *terrain).spacing;
  const double coarsest = 2.0 * automatic, finest = automatic / 32.0;

  // Probes refine by sqrt(2) from the coarsest spacing while the next one, predicted from the last two, keeps the
  // probes within kProbeShare of the budget: each prediction extrapolates one step only.
  std::shared_ptr<ForecastDriver> finest_run;
  c.probes.push_back(probe(scene, terrain, coarsest, finest_run));
  c.probe_wall = c.probes.back().wall_time;
  double p = kStartExponent;
  while (c.probes.back().spacing > finest * kProbeStep) {
    const ResolutionProbe& last = c.probes.back();
    const double next_wall = last.wall_time * std::pow(kProbeStep, p);
    if (c.probe_wall + next_wall > kProbeShare * budget) break;
    c.probes.push_back(probe(scene, terrain, last.spacing / kProbeStep, finest_run));
    c.probe_wall += c.probes.back().wall_time;
    p = exponentBetween(c.probes[c.probes.size() - 2], c.probes.back());
  }
  c.cost_exponent = p;
  const ResolutionProbe& fine = c.probes.back();
  const double left = kBudgetMargin * (budget - c.probe_wall);
  if (left <= fine.wall_time) {
    // What is left affords no more than the finest probe: its spacing (or the coarsest's, over budget).
    c.over_budget = left <= c.probes.front().wall_time;
    c.spacing = c.over_budget ? c.probes.front().spacing : fine.spacing;
    for (const ResolutionProbe& q : c.probes)
      if (q.wall_time <= left) c.spacing = std::min(c.spacing, q.spacing);
  } else {
    // Beyond the finest probe, no further than kMaxExtrapolation in spacing.
    c.spacing = std::max(spacingFor(fine, p, left), fine.spacing / kMaxExtrapolation);
  }
  // No more particles than max_particles: the coarsest probe's count scales as spacing^-2.
  const double n0 = static_cast<double>(std::max<std::size_t>(c.probes.front().particles, 1));
  const double by_count = c.probes.front().spacing * std::sqrt(n0 / static_cast<double>(scene.solver.max_particles));
  c.spacing = std::clamp(c.spacing, std::max(finest, by_count), coarsest);
  if (c.spacing * kReuseRatio >= fine.spacing && c.spacing <= fine.spacing) {
    c.spacing = fine.spacing;
    c.forecast = finest_run;
  }
  c.predicted_wall = fine.wall_time * std::pow(fine.spacing / c.spacing, p);
  c.expected_error = expectedThicknessError(c.spacing, c.dem_cell);
  return c;
}

double expectedThicknessError(double spacing, double dem_cell) {
  return kErrorAtOneCell * std::pow(spacing / dem_cell, kErrorOrder);
}

}  // namespace lava
