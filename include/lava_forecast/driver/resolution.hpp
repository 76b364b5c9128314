// Resolution by deadline: the finest particle spacing a backend finishes a forecast in within a wall-clock budget,
// from a cost model calibrated by short probe runs of the same forecast at coarser spacings (docs/method.md,
// "Resolution by deadline").
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

class ForecastDriver;

/// One probe: the whole forecast run at a coarse spacing.
struct ResolutionProbe {
  double spacing = 0.0;    ///< [m]
  double wall_time = 0.0;  ///< [s]
  std::size_t particles = 0;
  std::size_t steps = 0;
};

/// What chooseResolution picked and why.
struct ResolutionChoice {
  double budget = 0.0;          ///< wall-clock budget asked for [s]
  double spacing = 0.0;         ///< chosen particle spacing [m]
  double dem_cell = 0.0;        ///< the DEM's cell [m]
  double predicted_wall = 0.0;  ///< the cost model's wall time of the forecast at `spacing` [s]
  double probe_wall = 0.0;      ///< wall time the probes took [s]
  double cost_exponent = 0.0;   ///< p of wall ~ spacing^-p between the two finest probes [-]
  /// L1 thickness error expected at `spacing` against the converged forecast [-] (expectedThicknessError).
  double expected_error = 0.0;
  bool over_budget = false;     ///< even the coarsest probe exceeded what the budget leaves
  std::vector<ResolutionProbe> probes;
  /// The finest probe's finished forecast when `spacing` is that probe's (a choice within kReuseRatio of it snaps
  /// to it), so that the forecast need not run again; null otherwise.
  std::shared_ptr<ForecastDriver> forecast;
  /// One line for logs: spacing, prediction, probes, expected error.
  std::string describe() const;
};

/// Share of the budget the prediction aims at, leaving room for the model's error [-].
constexpr double kBudgetMargin = 0.8;
/// A choice at most this factor finer than the finest probe takes the probe's spacing and its forecast [-].
constexpr double kReuseRatio = 1.2;

/// The finest spacing whose forecast of `scene` (its duration, vents and backend; no ensemble) is predicted to
/// take at most kBudgetMargin times what the probes leave of `budget` [s]. Probes run the whole forecast from
/// twice the automatic spacing down in steps of sqrt(2) while they stay within 40% of the budget; the cost
/// exponent comes from the two finest, and the choice lies at most one probe step (sqrt 2) beyond the finest
/// probe. The spacing stays within [1/32, 2] automatic spacings and within max_particles. Throws InputError for a
/// non-positive budget or a scene that sets its spacing.
ResolutionChoice chooseResolution(const Scene& scene, std::shared_ptr<const Terrain> terrain, double budget);

/// L1 thickness error [-] of a forecast at `spacing` [m] on a DEM of `dem_cell` [m] against its converged answer,
/// from the refinement ladders of docs/benchmarks/terrain_accuracy.md (a power law fitted over the real-terrain
/// cases; the DEM's own resolution is a separate error that no spacing removes).
double expectedThicknessError(double spacing, double dem_cell);

}  // namespace lava
