// Probabilistic forecasts: members that perturb what is uncertain, and the statistics over them.
// Each member is a fork of a driver at the forecast's start, with its vents, viscosity and DEM perturbed from
// then on (EnsembleOptions; docs/method.md, "Ensembles"). ROS-free, backend-agnostic.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/solver_batch.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {

/// What one member changes, drawn from its own seed.
struct MemberPerturbation {
  std::uint64_t seed = 0;
  std::vector<double> rate_factor;  ///< per vent: its whole schedule is multiplied by this [-], >= 0
  std::vector<Vec2> vent_offset;    ///< per vent [m]
  double viscosity_factor = 1.0;    ///< [-]; log-normal
  std::uint64_t dem_seed = 0;       ///< seed of the member's DEM noise
};

/// Member k's perturbation. Its seed is splitmix64 of (seed, k), so members are independent of N and of the order
/// they run in. The rate factor is 1 + z sigma_q / q_peak, clipped at 0 (a Gaussian rate of the vent's stated
/// stddev); offsets are isotropic Gaussian; the viscosity factor is 10^(z sigma_log10).
MemberPerturbation drawMember(const EnsembleOptions& o, const std::vector<Vent>& vents, int k);

/// Zero-mean Gaussian random field on `geo` [m]: white noise smoothed by a Gaussian of standard deviation
/// `correlation` [m] (0: one cell, i.e. uncorrelated per cell) and scaled to one-sigma `amplitude` [m].
Grid<double> correlatedNoise(const RasterGeometry& geo, double amplitude, double correlation, std::uint64_t seed);

/// The member's DEM: the base DEM plus its noise; null when the ensemble adds none. Reads only the base's DEM, so
/// members' DEMs can be built on threads of their own.
std::shared_ptr<const Terrain> perturbedDem(const ForecastDriver& base, const EnsembleOptions& o,
                                            const MemberPerturbation& m);

/// A member: a fork of `base` at its current time with `m` applied (vents moved, and kept on valid terrain, and
/// scaled; viscosity scaled, thermal laws included; DEM noise added to the base DEM: `dem` where perturbedDem
/// already built it). Outputs restart at the fork. `make` builds the member's solver (default: o.backend's).
std::unique_ptr<ForecastDriver> perturbedFork(const ForecastDriver& base, const EnsembleOptions& o,
                                              const MemberPerturbation& m, const SolverMaker& make = {},
                                              std::shared_ptr<const Terrain> dem = nullptr);

/// Ensemble layers on the DEM grid, NaN on no-data cells. Percentiles are nearest-rank over the members: P_p is
/// the ceil(p N)-th smallest value. An arrival percentile is NaN where fewer than that share of members arrived,
/// so P10 <= P50 <= P90 wherever they are finite, and P_p is finite exactly where the probability is >= p.
struct EnsembleFields {
  Grid<float> inundation_probability;  ///< share of members whose max thickness reached the threshold [0..1]
  Grid<float> arrival_p10, arrival_p50, arrival_p90;  ///< [s since the forecast's start]
  Grid<float> thickness_mean, thickness_p90;          ///< at the end [m]
  /// Layers by their file names without extension.
  NamedLayers layers() const;
};

/// Statistics over the members' fields (thickness, max_thickness, arrival_time of each; all on one grid).
EnsembleFields summariseMembers(const std::vector<ForecastFields>& members, double threshold);

struct EnsembleResult {
  EnsembleFields fields;
  std::vector<ForecastFields> members;  ///< each member's thickness, max_thickness and arrival_time
  std::vector<MemberPerturbation> draws;
  std::vector<ForecastSummary> summaries;
  std::uint64_t seed = 0;
  double wall_time = 0.0;  ///< [s]
  int threads = 0;         ///< members run at once
  bool batched = false;    ///< CUDA members stepped together (EnsembleOptions::batch)
};

/// What each member of `draws` costs from `base`'s time to t_end (core/solver_batch.hpp): its mobility is the
/// inverse of its viscosity factor, its volume the base's lava and what its scaled vents erupt [m3]; for dealing members to GPUs.
std::vector<MemberCost> memberCosts(const ForecastDriver& base, const std::vector<MemberPerturbation>& draws,
                                    double t_end);

/// Runs base.scene().ensemble.members members of `base` (not changed) from its time to t_end. `progress` is
/// called after each member; `member_progress` is each member's ForecastDriver::run callback (about every
/// 0.5 s, from the member's thread), e.g. to cancel by throwing. Throws what a member throws, once every
/// running member has stopped. `batch` steps the members together (default: the CUDA batch where members run
/// on the GPU and EnsembleOptions::batch is on; core/solver_batch.hpp).
EnsembleResult runEnsemble(const ForecastDriver& base, double t_end,
                           const std::function<void(int done, int total)>& progress = {},
                           const std::function<void(const Progress&)>& member_progress = {},
                           std::shared_ptr<SolverBatch> batch = nullptr);

}  // namespace lava
