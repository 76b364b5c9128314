// The nowcast: the lava flow as it is now, kept by applying observations (vents, terrain maps, a reset) in the
// order they arrive, and the forecasts forked from it. ROS-free: the node converts each message once into the
// types here and hands them over; times are on one clock (ROS time in the node) [s].
//
// Two halves, for two threads: NowcastInputs checks each input against the newest accepted state and turns it
// into a NowcastEvent (the callbacks' side, cheap); Nowcaster applies the events to the nowcast, advances it
// and forks forecasts (the worker's side, slow). Each half is used by one thread at a time.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/core/terrain_update.hpp"

namespace lava {

/// One observation of a vent in the map frame: the vent's one type on its way into the nowcast.
struct VentObservation {
  double time = 0.0;  ///< when it was observed [s]
  /// id, position [m], temperature [K] (NaN: not observed), rate_stddev [m3/s]; `rate` holds the effusion rate
  /// [m3/s] as RateSchedule::constant(q): the nowcast starts it at `time`.
  Vent vent;
  bool active = true;  ///< false: the vent stops (its rate and temperature are not read)
  double rate() const { return vent.rate.points.empty() ? 0.0 : vent.rate.points.back().second; }  ///< [m3/s]
};

/// Throws InputError naming the first problem of an active observation, on its own: an empty id, a position that is
/// not finite, an effusion rate or its stddev that is not finite and >= 0, a temperature that is neither NaN
/// (not observed) nor finite and positive. An inactive one needs an id and a finite position.
void checkObservation(const VentObservation& o);

/// An input of the nowcast's timeline. Applied at its time or the nowcast's, whichever is later.
struct NowcastEvent {
  enum Kind { Vents, Terrain, Reset } kind = Vents;
  double time = 0.0;  ///< [s]
  std::vector<VentObservation> vents;  ///< Vents: every active vent after the observation
  /// Terrain: the map as it arrived (a patch or a replacement), not the merged terrain, so that a backlog of
  /// events holds patches, not copies of the whole DEM.
  std::shared_ptr<const Grid<double>> map;
  MapRole role = MapRole::Auto;  ///< Terrain: what the map is meant to be (terrainAfter)
  const char* input() const { return kind == Terrain ? "terrain" : kind == Vents ? "vent" : "reset"; }
};

/// What an accepted vent observation changed.
enum class VentChange {
  Started,      ///< a new vent, or a new rate, position, temperature or rate stddev: an event to apply
  Stopped,      ///< an erupting vent stopped: an event to apply
  Unchanged,    ///< the same as the vent's last observation: nothing to apply
  NotErupting,  ///< an inactive vent that is not erupting: nothing to apply
};

/// The callbacks' half: the newest accepted terrain and vents, against which each input is checked.
class NowcastInputs {
 public:
  /// `settings`: the scene without vents (lava, thermal, solver, output, ensemble); vents are checked with it.
  NowcastInputs(std::shared_ptr<const Terrain> terrain, Scene settings);

  /// Checks `o` (checkObservation, then the vent with the settings and on the newest terrain: validateScene,
  /// validateVents) and, when it changes the eruption, fills `event`. An isothermal scene drops the temperature
  /// (it is informational). Throws InputError and changes nothing when the observation is bad.
  VentChange observe(VentObservation o, NowcastEvent* event);
  /// The terrain after `map` (in the terrain's CRS) arrives at `time` as `role` (terrainAfter), checked to keep
  /// every active vent on valid terrain; fills `event`. Throws InputError and changes nothing otherwise.
  TerrainUpdate updateTerrain(double time, Grid<double> map, NowcastEvent* event, MapRole role = MapRole::Auto);
  /// Drops every vent (the terrain stays).
  NowcastEvent reset(double time);
  /// Takes a restored nowcast's terrain and active vents as the newest accepted state (driver/checkpoint.hpp).
  void restore(std::shared_ptr<const Terrain> terrain, const std::vector<VentObservation>& vents);
  /// Checks a what-if vent (Nowcaster::whatIf) against the settings and the newest terrain as observe() checks a
  /// vent (checkObservation, validateScene, validateVents), and that its id is no active vent's. Throws InputError
  /// naming the problem (off the map, on no data); changes nothing either way.
  void checkWhatIf(const VentObservation& o) const;

  const std::shared_ptr<const Terrain>& terrain() const { return terrain_; }
  /// The active vents by id.
  const std::map<std::string, VentObservation>& vents() const { return vents_; }

 private:
  std::vector<VentObservation> activeVents() const;
  std::shared_ptr<const Terrain> terrain_;
  Scene settings_;
  std::map<std::string, VentObservation> vents_;
};

/// What the forecasts run with that may change between two forecasts, the nowcast kept as it is (a live
/// reconfiguration): every particle of the nowcast stays, only what is forked from it changes.
struct ForecastSettings {
  double horizon = 0.0;            ///< [s], > 0: each forecast's span (the settings' duration)
  double arrival_threshold = 0.1;  ///< [m], > 0: the thickness that counts as arrived
  int members = 0;                 ///< ensemble members, 0 = none
  /// Of the forecasts' forks (Auto: the nowcast's own) and of the next nowcast built.
  Backend backend = Backend::Auto;
  /// Particle spacing [m] (0 = auto) and wall budget [s] (0 = off; not both set) of the next nowcast built: before
  /// anything erupts or after a reset. An erupting nowcast keeps its particles and so its spacing.
  double particle_spacing = 0.0, wall_budget = 0.0;
};

/// `settings` (a nowcast's: the scene without vents) with `f` in it. Throws InputError naming a value out of its
/// range.
Scene withForecastSettings(Scene settings, const ForecastSettings& f);

/// One forecast as asked for (e.g. an action's goal), beside the settings' regular one: the nowcast untouched.
struct ForecastScenario {
  double horizon = 0.0;  ///< [s]; 0 = the settings'
  int members = -1;      ///< ensemble members; < 0 = the settings'
  /// What-if vents, each erupting its rate() [m3/s] from the forecast's start beside the observed ones (ids no
  /// observed vent has).
  std::vector<VentObservation> extra;
  /// A terrain edit of this forecast alone, in the terrain's CRS, as `role` (terrainAfter); null = none.
  std::shared_ptr<const Grid<double>> map;
  MapRole role = MapRole::Patch;
};

/// One forecast: a fork of the nowcast run to its start + the horizon.
struct NowcastForecast {
  std::unique_ptr<ForecastDriver> driver;  ///< at the end of the span
  ForecastFields fields;
  ForecastSummary summary;
  std::optional<EnsembleResult> ensemble;  ///< with EnsembleOptions::members > 0
  double start = 0.0;                      ///< the nowcast's time it was forked at [s]
  std::shared_ptr<const Terrain> terrain;  ///< the DEM it ran on
  std::vector<Vent> vents;                 ///< the vents it ran with, on the driver's clock
  double horizon = 0.0;                    ///< its span [s]
  double threshold = 0.0;                  ///< the thickness that counted as arrived [m]
};

/// The nowcast as a restart needs it (driver/checkpoint.hpp writes it to a file).
struct NowcastSnapshot {
  double epoch = 0.0;                  ///< the time of the nowcast's time 0 [s]
  std::vector<VentObservation> vents;  ///< the vents applied so far
  Grid<double> terrain;                ///< the terrain with every map applied [m]
  bool periodic_x = false, periodic_y = false;
  bool built = false;                  ///< a nowcast driver exists; `spacing` and `driver` hold its state
  double spacing = 0.0;                ///< its particle spacing [m] (chosen once, so kept)
  DriverState driver;
};

/// Called while the nowcast or a forecast runs (about every 0.5 s of wall time); it cancels by throwing.
using NowcastProgress = std::function<void(const Progress&)>;
/// Receives a line for the log (numerics chosen, resolution by deadline).
using NowcastLog = std::function<void(const std::string&)>;

/// The worker's half: the nowcast driver, its epoch (the time of its time 0) and the events applied so far.
///
/// While nothing has erupted and nothing will without a new observation the nowcast is pristine: it is rebuilt,
/// instead of run, at each new time (new epoch, numerics derived from the vents then), so a node started long
/// before an eruption does not simulate the idle time. With SolverOptions::wall_budget > 0 the rebuild that
/// first has lava about to erupt chooses the particle spacing (chooseResolution); later forecasts fork that.
class Nowcaster {
 public:
  /// `settings`: the scene without vents; its duration is every forecast's horizon [s].
  Nowcaster(std::shared_ptr<const Terrain> terrain, Scene settings, NowcastLog log = {});
  ~Nowcaster();

  /// Advances the nowcast to `t` [s] (never backwards) and applies `e` there; `e.time` older than the nowcast
  /// takes effect at the nowcast's time. Throws InputError when the event cannot be applied: the nowcast stays
  /// as it was (advanced to `e.time`).
  void apply(const NowcastEvent& e, const NowcastProgress& progress = {});
  /// Advances the nowcast to `t` [s]; never backwards.
  void catchUp(double t, const NowcastProgress& progress = {});
  /// A fork of the nowcast with fresh outputs, run (with its ensemble) to the nowcast's time + the horizon. The
  /// nowcast does not change.
  NowcastForecast forecast(const NowcastProgress& progress = {});
  /// A what-if forecast: the same span as forecast(), with `extra` (its rate() [m3/s] from the forecast's start,
  /// whatever its `time`) erupting beside the current vents; deterministic, no ensemble. The nowcast does not
  /// change. On a pristine nowcast the fork is a new driver whose numerics come from the vents with `extra` (with
  /// SolverOptions::wall_budget, chooseResolution), as the first forecast of such an eruption would be. Throws
  /// InputError when `extra` is off the terrain or on no data.
  NowcastForecast whatIf(const VentObservation& extra, const NowcastProgress& progress = {});
  /// A forecast of `scenario`: the fork of forecast() with its horizon and members; with what-if vents or a terrain
  /// edit, the fork of whatIf() with those vents (an ensemble only when `scenario.members` asks for one) on the
  /// edited terrain. The nowcast does not change. Throws InputError naming a what-if vent or an edit that cannot
  /// run (off the terrain, on no data, an observed vent's id, an edit that leaves a vent on no data).
  NowcastForecast forecast(const ForecastScenario& scenario, const NowcastProgress& progress = {});

  ForecastSettings forecastSettings() const;
  /// Takes `s` from the next forecast on; the nowcast is kept. Throws InputError naming a value out of its range
  /// and changes nothing.
  void setForecastSettings(const ForecastSettings& s);

  /// The nowcast's time [s] (its epoch before anything was applied).
  double time() const;
  double epoch() const { return epoch_; }
  /// True while the nowcast may be rebuilt without losing anything (see the class comment).
  bool pristine() const;
  /// The nowcast itself; built on first use.
  const ForecastDriver& driver();
  const std::shared_ptr<const Terrain>& terrain() const { return terrain_; }
  const std::vector<VentObservation>& vents() const { return vents_; }
  /// The vents as the driver runs them: each rate starts at its observation, on the driver's clock (0 = epoch).
  std::vector<Vent> driverVents() const;

  /// The state a restart restores.
  NowcastSnapshot snapshot() const;
  /// Goes on from `s`. Throws InputError naming the mismatch, and changes nothing, when `s` is not a nowcast of
  /// this nowcaster's DEM grid and CRS or of its settings (e.g. thermal lava against isothermal).
  void restore(const NowcastSnapshot& s);

 private:
  std::vector<Vent> driverVents(const std::vector<VentObservation>& vents, double epoch) const;
  /// A driver at `t` with these vents and terrain, numerics derived from them (and, with a wall budget and lava
  /// about to erupt, the spacing chosen by chooseResolution); `log` receives the driver's build log.
  std::unique_ptr<ForecastDriver> build(double t, const std::vector<VentObservation>& vents,
                                        const std::shared_ptr<const Terrain>& terrain, std::string* log) const;
  /// A new nowcast at `t` with these vents and terrain; commits nothing when it throws.
  void rebuild(double t, const std::vector<VentObservation>& vents, std::shared_ptr<const Terrain> terrain);
  /// `driver` (at the forecast's start) run over the horizon, with or without the ensemble.
  NowcastForecast runForecast(std::unique_ptr<ForecastDriver> driver, double horizon, int members,
                              const NowcastProgress& progress) const;
  /// A fork of the nowcast on the settings' backend.
  std::unique_ptr<ForecastDriver> fork();
  void advanceTo(double t, const NowcastProgress& progress);

  Scene settings_;
  NowcastLog log_;
  std::shared_ptr<const Terrain> terrain_;
  std::vector<VentObservation> vents_;
  std::unique_ptr<ForecastDriver> nowcast_;
  double epoch_ = 0.0;  ///< the time of the nowcast's time 0 [s]
  std::string last_build_log_;
};

}  // namespace lava
