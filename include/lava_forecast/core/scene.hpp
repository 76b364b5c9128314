// What to simulate: lava, vents, duration and numerical options. Filled from YAML (io/scene_yaml) or ROS.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/rheology.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// Isothermal Newtonian lava.
struct LavaProperties {
  double density = 2600.0;    ///< rho [kg/m3]
  double viscosity = 1000.0;  ///< mu [Pa s]
  double gravity = 9.81;      ///< g [m/s2]
  /// c = rho g / (3 mu) [1/(m s)], the lubrication mobility of docs/physics.md A.
  double mobility() const { return density * gravity / (3.0 * viscosity); }
};

/// An effusion-rate schedule [s] -> [m3/s]. Points are linearly interpolated; before the first point the rate
/// is zero, after the last point the last rate holds. The vent only erupts inside [start, end).
struct RateSchedule {
  std::vector<std::pair<double, double>> points;  ///< (time [s], rate [m3/s]), times strictly increasing
  double start = 0.0;                             ///< [s]
  double end = 1e300;                             ///< [s]

  static RateSchedule constant(double rate, double start = 0.0, double end = 1e300);
  double rate(double t) const;                    ///< [m3/s]
  double volume(double t0, double t1) const;      ///< exact integral of rate over [t0, t1] [m3]
  double maxRate() const;                         ///< [m3/s]
  /// Times in (t0, t1) where the rate changes slope (schedule points, start, end), for step alignment.
  std::vector<double> breakpoints(double t0, double t1) const;
};

struct Vent {
  std::string id;
  /// Map coordinates [m]. NaN for a vent given by `lonlat` until it is placed on the DEM (io/dem_crs.hpp,
  /// placeVents): only the DEM's CRS says where a longitude and latitude fall on the map.
  Vec2 position;
  RateSchedule rate;
  /// Eruption temperature of this vent's lava [K] when the scene is thermal; NaN: ThermalOptions' own.
  double temperature = std::numeric_limits<double>::quiet_NaN();
  /// One-sigma uncertainty of the effusion rate [m3/s] (of the schedule's peak rate); ensembles only.
  double rate_stddev = 0.0;
  /// WGS 84 longitude (x) and latitude (y) [deg] when the vent was given so; NaN when given in map coordinates.
  Vec2 lonlat{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  bool givenByLonLat() const { return std::isfinite(lonlat.x) && std::isfinite(lonlat.y); }
};

/// Numerical settings. Zero means "derive from the scene" (see core/auto_params.hpp and docs/method.md).
struct SolverOptions {
  Backend backend = Backend::Auto;
  VelocityModel velocity = VelocityModel::Green;
  KernelKind kernel = KernelKind::Exact;
  double alpha = 2.5;               ///< velocity-profile shape factor (5/2 for the Galerkin parabola) [-]
  double particle_spacing = 0.0;    ///< nominal particle spacing dx_p [m]; 0 = auto
  double reference_thickness = 0.0; ///< thickness a particle of the nominal spacing represents [m]; 0 = auto
  double smoothing_ratio = 2.5;     ///< eta: thickness-kernel support radius / local spacing sqrt(V/h) [-]
  double kernel_tail = 1e-3;        ///< Green-kernel mass left out by truncation, kR K1(kR) [-]
  double max_kernel_ratio = 10.0;   ///< largest Green support radius / thickness support radius [-] (docs/method.md)
  double cfl = 0.25;                ///< advection: fraction of the local spacing a particle moves per step [-]
  double diffusion_number = 0.2;    ///< fraction of the explicit diffusive limit used per step [-]
  double min_thickness = 1e-3;      ///< floor of h in k = sqrt(alpha)/h and in ubar = q/h [m]
  double shifting = 0.1;            ///< particle-shifting coefficient against clumping (0 = off) [-]
  /// Shortest relaxation time given to a particle-scale surface wave [s]: deep ponds, whose explicit step
  /// shrinks as 1/h^3, relax in this time instead of milliseconds (docs/method.md). -1 = auto
  /// (duration x 1e-5), 0 = off.
  double relaxation_floor = -1.0;
  /// Semi-implicit surface step (docs/method.md, "Semi-implicit surface step"): lava that relaxes faster than
  /// this many relaxation floors is stepped past its explicit limit, its surface relaxed by backward Euler
  /// (1 = explicit everywhere) [-].
  double implicit_gain = 40.0;
  int implicit_sweeps = 16;         ///< Jacobi sweeps of the backward-Euler surface per step [-]
  /// Over-stacked particles merge in pairs where their local spacing sqrt(V/h) falls below this fraction of dx_p
  /// (docs/method.md, "Merging over-stacked particles"): 0.35, under 1/(2 sqrt 2), keeps a merged particle's
  /// area under the (dx_p / 2)^2 at which its thickness support leaves the floor; 0 = off [-].
  double merge_ratio = 0.35;
  std::size_t max_particles = 2000000;
  int threads = 0;                  ///< CPU threads; 0 = all cores
  /// One forecast split by space over this many solvers, each a strip of x (docs/method.md, "One forecast over
  /// several GPUs"): with the CUDA backend, one strip per GPU [-].
  int strips = 1;
  /// Wall-clock budget of the forecast [s]: with particle_spacing auto, the spacing is the finest the backend is
  /// predicted to finish within it (driver/resolution.hpp); 0 = off, the automatic spacing.
  double wall_budget = 0.0;
};

/// Sampling interval of max thickness and arrival time when OutputOptions::monitor_interval is auto [s]: fixed, so
/// that a forecast samples at the same times whatever its horizon (docs/method.md, "Outputs").
constexpr double kAutoMonitorInterval = 10.0;

/// Outputs and their sampling.
struct OutputOptions {
  double arrival_threshold = 0.1;  ///< thickness that counts as inundated [m]
  double monitor_interval = 0.0;   ///< sampling of max thickness and arrival time [s]; 0 = kAutoMonitorInterval
};

/// Which thermal physics runs. Off (the default): isothermal and Newtonian at LavaProperties::viscosity,
/// and no particle carries a temperature. On: every particle carries one from the vent's eruption temperature,
/// cools by `cooling`, and moves with viscosity(T) and the Bingham plug factor of yield(T) (docs/method.md,
/// "Rheology and cooling laws"). LavaProperties::viscosity still sets the numerics' estimates.
struct ThermalOptions {
  bool enabled = false;
  double eruption_temperature = 1423.15;  ///< [K] (1150 C) of the lava every vent releases
  rheology::ViscosityModel viscosity;
  rheology::YieldModel yield;
  rheology::CoolingModel cooling;
  /// Lava at rest below this temperature is rock [K]: the driver deposits it onto the terrain (the bed later
  /// lava flows over) and counts its volume as solidified. 0 = never solidifies. Default 1000 C, the upper end of
  /// the basaltic solidus range in docs/physics.md E.
  double solidus = 1273.15;
  /// "At rest" [m/s]: a particle slower than this may solidify (0.36 m/h; a Bingham plug is exactly 0).
  double stop_speed = 1e-4;
};

/// A probabilistic forecast: `members` runs that perturb what is uncertain, summarised as inundation
/// probability, arrival-time percentiles and thickness statistics (driver/ensemble.hpp, docs/method.md
/// "Ensembles"). members = 0: the deterministic forecast alone.
struct EnsembleOptions {
  int members = 0;
  std::uint64_t seed = 1;              ///< member k draws from splitmix64(seed, k): the same seed, the same result
  double vent_position_stddev = 0.0;   ///< isotropic one-sigma offset of every vent [m]
  double viscosity_log10_stddev = 0.0; ///< one-sigma of log10 of the viscosity [-] (log-normal)
  double dem_noise_amplitude = 0.0;    ///< one-sigma of the DEM noise [m]
  double dem_noise_correlation = 0.0;  ///< its correlation length [m] (Gaussian covariance); 0 = one DEM cell
  int threads = 0;                     ///< members run at once on threads; 0 = one per core (batched: all)
  /// CUDA members step together, as one batch of tiles in one solver (core/solver_batch.hpp); false: each member
  /// its own solver and stream, `threads` at once. Periodic terrains are never batched.
  bool batch = true;
  /// GPUs a batch spreads its members over, in contiguous blocks, one batch per GPU; 0 = every usable one.
  int gpus = 0;
  /// Batches on each GPU, each stepping on its own stream, the members dealt out by mobility (docs/method.md,
  /// "Ensembles"); 0 = automatic (backends/solver_factory.hpp, batchesPerGpu).
  int batches_per_gpu = 0;
  /// Where members run: Auto = the forecast's own backend; Cpu = CPU threads even beside a GPU forecast, which
  /// leaves the GPU to the forecast itself. Batched, the GPU is much the faster: a thousand members of the default
  /// scene's hour in 30 s on an H100 (docs/benchmarks/gpu.md, "Ensembles").
  Backend backend = Backend::Auto;
};

struct Scene {
  std::string terrain_file;  ///< absolute path once loaded from YAML
  LavaProperties lava;
  ThermalOptions thermal;
  std::vector<Vent> vents;
  double duration = 0.0;     ///< simulated time [s]
  SolverOptions solver;
  OutputOptions output;
  EnsembleOptions ensemble;
};

/// Throws InputError naming the first problem: no vents, a negative or non-finite rate or duration, etc.
/// A vent given by longitude/latitude may still lack its map position. Map-dependent checks (vent off the map or
/// on nodata, or given by longitude/latitude and not placed) are in validateVents.
void validateScene(const Scene& s);
class Terrain;
void validateVents(const Scene& s, const Terrain& t);

}  // namespace lava
