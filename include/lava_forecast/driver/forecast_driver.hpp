// The forecast driver shared by the CLI and the ROS node: vents, schedule, outputs and volume bookkeeping
// around one Solver.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/deposit.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// erupted = resident + outflow + solidified. Resident includes lava a vent has erupted but not yet cut into a
/// particle.
struct VolumeBudget {
  double erupted = 0.0;     ///< integral of every vent's rate so far [m3]
  double resident = 0.0;    ///< on the map and fluid: particles plus vents' pending volume [m3]
  double outflow = 0.0;     ///< left the map or entered nodata [m3]
  double solidified = 0.0;  ///< thermal scenes: came to rest below the solidus, now part of the bed [m3]
  /// |erupted - resident - outflow - solidified| / max(erupted, tiny)
  double relativeError() const;
};

struct Progress {
  double sim_time = 0.0;   ///< [s]
  double end_time = 0.0;   ///< [s]
  double wall_time = 0.0;  ///< since run() started [s]
  std::size_t particles = 0;
  std::size_t steps = 0;
  VolumeBudget budget;
  double speedup() const { return wall_time > 0 ? (sim_time - start_time) / wall_time : 0.0; }
  double start_time = 0.0;
};

/// Output rasters by their file names without extension (ForecastFields::layers, EnsembleFields::layers).
using NamedLayers = std::vector<std::pair<const char*, const Grid<float>*>>;

/// Rasters on the DEM grid. Thickness [m] at the end; max thickness [m] over the run; arrival time [s since the
/// driver's start time] when the thickness first exceeded the threshold, NaN where never.
struct ForecastFields {
  Grid<float> thickness;
  Grid<float> max_thickness;
  Grid<float> arrival_time;
  /// Thermal scenes: the lava's radiating surface temperature at the end [K], NaN where there is no lava; empty
  /// (no cells) when the scene is isothermal. From the cell's volume-mean temperature T and the crust:
  /// (f T_crust^4 + (1 - f) T^4)^(1/4), with T_crust no hotter than T (what a thermal camera reads).
  Grid<float> surface_temperature;
  /// Thermal scenes: thickness of the lava that solidified onto the bed since the driver started [m] (its volume
  /// is VolumeBudget::solidified); empty when the scene is isothermal.
  Grid<float> solidified_thickness;

  /// The layers that exist (thermal ones only in thermal scenes), by their file names without extension:
  /// thickness, max_thickness, arrival_time, surface_temperature, solidified_thickness.
  NamedLayers layers() const;
};

struct ForecastSummary {
  VolumeBudget budget;
  std::size_t particles = 0;
  std::size_t steps = 0;
  double start_time = 0.0;      ///< [s]
  double sim_time = 0.0;        ///< simulated span [s]
  double wall_time = 0.0;       ///< [s]
  double inundated_area = 0.0;  ///< area whose thickness ever exceeded the threshold [m2]
  double max_thickness = 0.0;   ///< [m]
  double dt_min = 0.0, dt_max = 0.0;  ///< [s]
  std::string backend;
  Numerics numerics;
};

/// What a driver holds beyond its scene and DEM: the lava, what the vents have yet to release, what solidified,
/// the outputs so far and the counters. state() and restore() carry a nowcast across a restart
/// (driver/checkpoint.hpp).
struct DriverState {
  ParticleSet particles;
  double time = 0.0, outflow = 0.0;  ///< solver time [s], volume that left the map [m3]
  std::vector<double> pending;       ///< per vent, in the scene's order: erupted, not yet released [m3]
  Grid<double> deposit;              ///< solidified lava [m] on the DEM's grid; no cells when none
  double solidified = 0.0, erupted = 0.0;  ///< [m3]
  double start_time = 0.0, next_sample = 0.0;  ///< [s]
  std::uint64_t samples = 0;
  Grid<float> max_thickness, arrival_time, last_sample;
  float last_sample_since = 0.0f;  ///< [s]
  std::uint64_t steps = 0;
  double dt_min = 0.0, dt_max = 0.0;  ///< [s]
};

class ForecastDriver {
 public:
  /// Validates the scene against the terrain (throws InputError) and builds the solver.
  ForecastDriver(std::shared_ptr<const Terrain> terrain, const Scene& scene, std::string* log = nullptr);
  ~ForecastDriver();

  /// An independent copy of the current state (its own solver), for running a forecast ahead of a nowcast.
  std::unique_ptr<ForecastDriver> fork() const;
  /// The same on the given backend (Auto: this one's), e.g. CPU ensemble members of a GPU forecast.
  std::unique_ptr<ForecastDriver> fork(Backend backend) const;
  /// The same, on a solver that `make` builds (an ensemble batch's member).
  std::unique_ptr<ForecastDriver> fork(const SolverMaker& make) const;

  /// Advances to t_end [s], calling `progress` about every `progress_period` wall seconds.
  void run(double t_end, const std::function<void(const Progress&)>& progress = {}, double progress_period = 1.0);

  /// Replaces the vents from now on. Lava that a removed vent erupted but had not yet released is released now.
  /// Throws InputError (and changes nothing) when a vent is off the map or on nodata.
  void setVents(const std::vector<Vent>& vents);
  /// Replaces the terrain (same or other grid). Particles left on nodata or off the map become outflow. Lava that
  /// solidified stays on a new DEM of the same grid; on another grid it is dropped from the bed (a survey of the
  /// new ground shows it) and stays counted as solidified.
  void setTerrain(std::shared_ptr<const Terrain> terrain);
  /// Changes the lava from now on (e.g. a viscosity jump as the flow degasses or cools). Throws InputError (and
  /// changes nothing) for a non-positive or non-finite density or viscosity.
  void setLava(const LavaProperties& lava);
  /// Multiplies the viscosity by `factor` from now on: the isothermal one and, in thermal scenes, the law's (mu0,
  /// and A of VFT by log10 factor). For ensemble members (driver/ensemble.hpp).
  void scaleViscosity(double factor);
  /// Changes what a forecast run from here reports: the thickness that counts as arrived [m] (from the next
  /// output sample on; resetOutputs() restarts the layers) and the ensemble options runEnsemble reads. Throws
  /// InputError (and changes nothing) for a threshold that is not positive and finite or negative members.
  void setForecastOptions(double arrival_threshold, const EnsembleOptions& ensemble);
  /// Calls `observer` after every solver step (CPU backend only: see Solver::setStepObserver).
  void setStepObserver(StepObserver observer) { solver_->setStepObserver(std::move(observer)); }
  /// Restarts the output layers (max thickness, arrival time) from the current time.
  void resetOutputs();
  /// The state to restore later on a driver of the same scene and DEM.
  DriverState state() const;
  /// Takes `s` over (particles, time, vents' pending volume, deposit, outputs, counters). Throws InputError
  /// naming the mismatch, and changes nothing, when `s` is not a state of this scene on this DEM's grid.
  void restore(const DriverState& s);

  double time() const;
  VolumeBudget budget() const;
  const Scene& scene() const { return scene_; }
  /// The bed the lava flows over: the DEM given plus the lava that solidified on it.
  const Terrain& terrain() const { return *terrain_; }
  /// The DEM given (setTerrain), without solidified lava.
  const std::shared_ptr<const Terrain>& dem() const { return base_terrain_; }
  const Solver& solver() const { return *solver_; }
  Solver& solver() { return *solver_; }  ///< for benchmarks that profile the backend
  ParticleSet particles() const { return solver_->particles(); }

  /// Thickness [m] on the DEM grid now (volume-conserving splat, vents' pending volume included).
  Grid<float> thicknessNow() const;
  Grid<float> surfaceTemperatureNow() const;
  ForecastFields fields() const;
  ForecastSummary summary() const;

 private:
  struct VentState;
  ForecastDriver(const ForecastDriver& other, const SolverMaker& make);  // used by fork()
  void releaseVentVolume(double t0, double t1);
  void sampleOutputs();
  /// Thickness [m] over the cells the lava can reach now (NaN where the DEM has no data), vents' pending volume
  /// included: a sample costs the flow's cells, not the DEM's.
  struct ThicknessWindow {
    CellWindow cells;
    std::vector<float> h;  ///< one value per cell of `cells`, row by row [m]
    void pasteInto(Grid<float>& g) const;  ///< writes `h` over its cells of `g` (the DEM's grid)
  };
  ThicknessWindow thicknessWindow() const;
  void scheduleNextSample();
  /// Thermal scenes: particles at rest below the solidus become part of the bed.
  void solidify();
  void rebuildBed();
  double nextEvent(double t, double t_end) const;

  std::shared_ptr<const Terrain> terrain_;  ///< base_terrain_ plus deposit_
  std::shared_ptr<const Terrain> base_terrain_;
  Grid<double> deposit_;  ///< solidified lava [m] on the base terrain's grid; no cells when nothing solidified
  double solidified_ = 0.0;  ///< [m3]
  Scene scene_;
  Numerics num_;
  std::unique_ptr<Solver> solver_;
  std::vector<VentState> vents_;
  double erupted_ = 0.0;
  double start_time_ = 0.0;
  double monitor_interval_ = kAutoMonitorInterval;
  std::uint64_t samples_ = 0;  ///< samples taken since start_time_, which sets next_sample_
  double next_sample_ = 0.0;
  Grid<float> max_thickness_, arrival_time_;
  Grid<float> last_sample_;         ///< thickness [m] at the last sample, for the arrival-time interpolation
  CellWindow last_window_;          ///< where last_sample_ may be other than 0
  float last_sample_since_ = 0.0f;  ///< its time since start_time_ [s]
  std::size_t steps_ = 0;
  double dt_min_ = 0.0, dt_max_ = 0.0;
  double wall_time_ = 0.0;
};

}  // namespace lava
