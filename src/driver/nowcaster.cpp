#include "lava_forecast/driver/nowcaster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/driver/resolution.hpp"

namespace lava {

namespace {
bool sameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

bool sameVent(const VentObservation& a, const VentObservation& b) {
  return a.vent.position.x == b.vent.position.x && a.vent.position.y == b.vent.position.y && a.rate() == b.rate() &&
         sameValue(a.vent.temperature, b.vent.temperature) && a.vent.rate_stddev == b.vent.rate_stddev;
}
}  // namespace

void checkObservation(const VentObservation& o) {
  const Vent& v = o.vent;
  if (v.id.empty()) throw InputError("vent_id is empty");
  if (!std::isfinite(v.position.x) || !std::isfinite(v.position.y)) throw InputError("position is not finite");
  if (!o.active) return;
  const double q = o.rate();
  if (v.rate.points.size() != 1 || !std::isfinite(q) || q < 0)
    throw InputError("effusion rate must be finite and >= 0 m3/s (got " + numberText(q) + ")");
  if (!std::isfinite(v.rate_stddev) || v.rate_stddev < 0)
    throw InputError("effusion rate stddev must be finite and >= 0 m3/s (got " + numberText(v.rate_stddev) + ")");
  if (!std::isnan(v.temperature) && !(std::isfinite(v.temperature) && v.temperature >= 0))
    throw InputError("temperature must be finite and positive [K], or 0 when not observed (got " +
                     numberText(v.temperature) + ")");
}

// ------------------------------------------------------------------------------------------ NowcastInputs --

NowcastInputs::NowcastInputs(std::shared_ptr<const Terrain> terrain, Scene settings)
    : terrain_(std::move(terrain)), settings_(std::move(settings)) {
  settings_.vents.clear();
}

std::vector<VentObservation> NowcastInputs::activeVents() const {
  std::vector<VentObservation> out;
  for (const auto& kv : vents_) out.push_back(kv.second);
  return out;
}

VentChange NowcastInputs::observe(VentObservation o, NowcastEvent* event) {
  checkObservation(o);
  if (!settings_.thermal.enabled) o.vent.temperature = std::numeric_limits<double>::quiet_NaN();  // informational
  auto it = vents_.find(o.vent.id);
  if (!o.active) {
    if (it == vents_.end()) return VentChange::NotErupting;
    vents_.erase(it);
  } else {
    Scene s = settings_;
    s.vents = {o.vent};
    validateScene(s);             // a temperature at or below the ambient: InputError
    validateVents(s, *terrain_);  // off the map or on nodata: InputError
    if (it != vents_.end() && sameVent(it->second, o)) return VentChange::Unchanged;
    vents_[o.vent.id] = o;
  }
  if (event) *event = NowcastEvent{NowcastEvent::Vents, o.time, activeVents(), nullptr};
  return o.active ? VentChange::Started : VentChange::Stopped;
}

TerrainUpdate NowcastInputs::updateTerrain(double time, Grid<double> map, NowcastEvent* event, MapRole role) {
  auto patch = std::make_shared<const Grid<double>>(std::move(map));
  TerrainUpdate u = terrainAfter(*terrain_, *patch, role);
  Scene s = settings_;  // active vents must stay on the map
  for (const auto& kv : vents_) s.vents.push_back(kv.second.vent);
  validateVents(s, *u.terrain);
  terrain_ = u.terrain;
  if (event) *event = NowcastEvent{NowcastEvent::Terrain, time, {}, std::move(patch), role};
  return u;
}

void NowcastInputs::checkWhatIf(const VentObservation& o) const {
  checkObservation(o);
  if (!o.active) throw InputError("a what-if vent must be active");
  if (vents_.count(o.vent.id))
    throw InputError("the what-if vent's id '" + o.vent.id + "' is an observed vent's");
  Scene s = settings_;
  s.vents = {o.vent};
  if (!s.thermal.enabled) s.vents.front().temperature = std::numeric_limits<double>::quiet_NaN();
  validateScene(s);
  validateVents(s, *terrain_);
}

NowcastEvent NowcastInputs::reset(double time) {
  vents_.clear();
  return NowcastEvent{NowcastEvent::Reset, time, {}, nullptr};
}

// ---------------------------------------------------------------------------------------------- Nowcaster --

Nowcaster::Nowcaster(std::shared_ptr<const Terrain> terrain, Scene settings, NowcastLog log)
    : settings_(std::move(settings)), log_(std::move(log)), terrain_(std::move(terrain)) {
  settings_.vents.clear();
}

Nowcaster::~Nowcaster() = default;

double Nowcaster::time() const { return epoch_ + (nowcast_ ? nowcast_->time() : 0.0); }

bool Nowcaster::pristine() const {
  if (!nowcast_) return true;
  const VolumeBudget b = nowcast_->budget();
  if (b.erupted > 0 || b.resident > 0) return false;
  for (const VentObservation& v : vents_)
    if (v.rate() > 0) return false;
  return true;
}

std::vector<Vent> Nowcaster::driverVents(const std::vector<VentObservation>& vents, double epoch) const {
  std::vector<Vent> out;
  for (const VentObservation& o : vents) {
    Vent v = o.vent;
    v.rate = RateSchedule::constant(o.rate(), std::max(0.0, o.time - epoch));
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<Vent> Nowcaster::driverVents() const { return driverVents(vents_, epoch_); }

std::unique_ptr<ForecastDriver> Nowcaster::build(double t, const std::vector<VentObservation>& vents,
                                                 const std::shared_ptr<const Terrain>& terrain,
                                                 std::string* log) const {
  Scene s = settings_;
  s.vents = driverVents(vents, t);
  s.solver.wall_budget = 0.0;
  bool erupting = false;
  for (const Vent& v : s.vents) erupting = erupting || v.rate.maxRate() > 0;
  if (settings_.solver.wall_budget > 0 && erupting) {
    // The spacing is chosen once, when the first lava is about to erupt: later forecasts fork this nowcast.
    const ResolutionChoice c = chooseResolution(s, terrain, settings_.solver.wall_budget);
    s.solver.particle_spacing = c.spacing;
    if (log_) log_(c.describe());
  }
  return std::make_unique<ForecastDriver>(terrain, s, log);
}

void Nowcaster::rebuild(double t, const std::vector<VentObservation>& vents, std::shared_ptr<const Terrain> terrain) {
  std::string log;
  auto nowcast = build(t, vents, terrain, &log);
  if (log_ && !log.empty() && log != last_build_log_) log_(log);
  last_build_log_ = log;
  nowcast_ = std::move(nowcast);
  epoch_ = t;
  vents_ = vents;
  terrain_ = std::move(terrain);
}

void Nowcaster::advanceTo(double t, const NowcastProgress& progress) {
  if (pristine()) {
    if (!nowcast_ || t > epoch_) rebuild(t, vents_, terrain_);
    return;
  }
  const double rel = t - epoch_;
  if (rel > nowcast_->time()) nowcast_->run(rel, progress, 0.5);
}

void Nowcaster::catchUp(double t, const NowcastProgress& progress) { advanceTo(t, progress); }

void Nowcaster::apply(const NowcastEvent& e, const NowcastProgress& progress) {
  advanceTo(e.time, progress);
  const double t = std::max(e.time, time());
  switch (e.kind) {
    case NowcastEvent::Reset:
      rebuild(t, {}, terrain_);
      break;
    case NowcastEvent::Terrain: {
      TerrainUpdate u = terrainAfter(*terrain_, *e.map, e.role);
      Scene s = settings_;
      s.vents = driverVents();
      validateVents(s, *u.terrain);
      if (pristine()) {
        rebuild(t, vents_, u.terrain);
      } else {
        nowcast_->setTerrain(u.terrain);
        terrain_ = u.terrain;
      }
      break;
    }
    case NowcastEvent::Vents:
      if (pristine()) {
        rebuild(t, e.vents, terrain_);  // numerics from the new vents
      } else {
        nowcast_->setVents(driverVents(e.vents, epoch_));  // changes nothing when it throws
        vents_ = e.vents;
      }
      break;
  }
}

void NowcastInputs::restore(std::shared_ptr<const Terrain> terrain, const std::vector<VentObservation>& vents) {
  terrain_ = std::move(terrain);
  vents_.clear();
  for (const VentObservation& v : vents)
    if (v.active) vents_[v.vent.id] = v;
}

NowcastSnapshot Nowcaster::snapshot() const {
  NowcastSnapshot s;
  s.epoch = epoch_;
  s.vents = vents_;
  s.terrain = terrain_->elevation();
  s.periodic_x = terrain_->periodicX();
  s.periodic_y = terrain_->periodicY();
  if (nowcast_) {
    s.built = true;
    s.spacing = nowcast_->summary().numerics.spacing;
    s.driver = nowcast_->state();
  }
  return s;
}

void Nowcaster::restore(const NowcastSnapshot& s) {
  const RasterGeometry& geo = terrain_->geometry();
  if (!s.terrain.geo.sameGrid(geo) || s.terrain.geo.crs != geo.crs || s.terrain.data.size() != geo.size())
    throw InputError("checkpoint: it is of another DEM (" + std::to_string(s.terrain.geo.cols) + " x " +
                     std::to_string(s.terrain.geo.rows) + " cells at (" + std::to_string(s.terrain.geo.x_min) + ", " +
                     std::to_string(s.terrain.geo.y_max) + "), not this DEM's " + std::to_string(geo.cols) + " x " +
                     std::to_string(geo.rows) + " at (" + std::to_string(geo.x_min) + ", " +
                     std::to_string(geo.y_max) + "), or another CRS)");
  if (s.built && !(s.spacing > 0 && std::isfinite(s.spacing)))
    throw InputError("checkpoint: its particle spacing is not positive");
  for (const VentObservation& v : s.vents) checkObservation(v);
  auto terrain = std::make_shared<Terrain>(s.terrain);
  terrain->setPeriodic(s.periodic_x, s.periodic_y);
  std::unique_ptr<ForecastDriver> nowcast;
  if (s.built) {
    Scene sc = settings_;
    sc.vents = driverVents(s.vents, s.epoch);
    sc.solver.wall_budget = 0.0;
    sc.solver.particle_spacing = s.spacing;
    nowcast = std::make_unique<ForecastDriver>(terrain, sc);
    nowcast->restore(s.driver);  // throws on a state of other settings (vents, thermal fields, grids)
  }
  terrain_ = std::move(terrain);
  vents_ = s.vents;
  epoch_ = s.epoch;
  nowcast_ = std::move(nowcast);
}

const ForecastDriver& Nowcaster::driver() {
  if (!nowcast_) rebuild(epoch_, vents_, terrain_);
  return *nowcast_;
}

std::unique_ptr<ForecastDriver> Nowcaster::fork() { return driver().fork(settings_.solver.backend); }

NowcastForecast Nowcaster::runForecast(std::unique_ptr<ForecastDriver> driver, double horizon, int members,
                                       const NowcastProgress& progress) const {
  NowcastForecast f;
  f.driver = std::move(driver);
  EnsembleOptions ensemble = settings_.ensemble;
  ensemble.members = members;
  f.driver->setForecastOptions(settings_.output.arrival_threshold, ensemble);
  f.driver->resetOutputs();
  const double t0 = f.driver->time();
  // The ensemble's members fork the forecast's start: from the same nowcast, each with its perturbations.
  if (members > 0) f.ensemble = runEnsemble(*f.driver, t0 + horizon, {}, progress);
  f.driver->run(t0 + horizon, progress, 0.5);
  f.fields = f.driver->fields();
  f.summary = f.driver->summary();
  f.terrain = terrain_;
  f.horizon = horizon;
  f.threshold = settings_.output.arrival_threshold;
  return f;
}

NowcastForecast Nowcaster::forecast(const NowcastProgress& progress) { return forecast(ForecastScenario{}, progress); }

NowcastForecast Nowcaster::whatIf(const VentObservation& extra, const NowcastProgress& progress) {
  ForecastScenario s;
  s.members = 0;
  s.extra = {extra};
  return forecast(s, progress);
}

NowcastForecast Nowcaster::forecast(const ForecastScenario& sc, const NowcastProgress& progress) {
  const double horizon = sc.horizon > 0 ? sc.horizon : settings_.duration;
  const int members = sc.members >= 0 ? sc.members : settings_.ensemble.members;
  if (!std::isfinite(horizon)) throw InputError("the forecast's horizon must be finite [s]");
  if (sc.extra.empty() && !sc.map) {
    const double t0 = driver().time();
    NowcastForecast f = runForecast(fork(), horizon, members, progress);
    f.start = epoch_ + t0;
    f.vents = driverVents();
    return f;
  }
  const double start = time();
  std::vector<VentObservation> extra;
  for (VentObservation x : sc.extra) {
    checkObservation(x);
    if (!x.active) throw InputError("a what-if vent must be active");
    for (const VentObservation& v : vents_)
      if (v.vent.id == x.vent.id) throw InputError("the what-if vent's id '" + x.vent.id + "' is an observed vent's");
    for (const VentObservation& v : extra)
      if (v.vent.id == x.vent.id) throw InputError("two what-if vents have the id '" + x.vent.id + "'");
    x.time = start;  // it erupts from the forecast's start, whenever it was asked for
    if (!settings_.thermal.enabled) x.vent.temperature = std::numeric_limits<double>::quiet_NaN();  // informational
    extra.push_back(std::move(x));
  }
  const std::shared_ptr<const Terrain> terrain = sc.map ? terrainAfter(*terrain_, *sc.map, sc.role).terrain : terrain_;
  std::unique_ptr<ForecastDriver> d;
  std::vector<Vent> vents;
  if (pristine()) {
    // Nothing erupted yet: a driver of its own, with numerics for this eruption, as rebuild() would make it.
    std::vector<VentObservation> with = vents_;
    with.insert(with.end(), extra.begin(), extra.end());
    std::string log;
    d = build(start, with, terrain, &log);
    vents = driverVents(with, start);
  } else {
    d = fork();
    vents = driverVents();
    for (const VentObservation& x : extra) vents.push_back(driverVents({x}, epoch_).front());
    if (sc.map) {
      Scene s = settings_;
      s.vents = vents;
      validateVents(s, *terrain);  // the edit may not put a vent on no data
      d->setTerrain(terrain);
    }
    d->setVents(vents);  // throws (and the nowcast is untouched) when a vent is off the terrain
  }
  NowcastForecast f = runForecast(std::move(d), horizon, members, progress);
  f.start = start;
  f.vents = std::move(vents);
  f.terrain = terrain;
  return f;
}

ForecastSettings Nowcaster::forecastSettings() const {
  ForecastSettings f;
  f.horizon = settings_.duration;
  f.arrival_threshold = settings_.output.arrival_threshold;
  f.members = settings_.ensemble.members;
  f.backend = settings_.solver.backend;
  f.particle_spacing = settings_.solver.particle_spacing;
  f.wall_budget = settings_.solver.wall_budget;
  return f;
}

void Nowcaster::setForecastSettings(const ForecastSettings& f) { settings_ = withForecastSettings(settings_, f); }

Scene withForecastSettings(Scene s, const ForecastSettings& f) {
  if (!(f.horizon > 0 && std::isfinite(f.horizon)))
    throw InputError("horizon must be positive [s] (got " + numberText(f.horizon) + ")");
  s.duration = f.horizon;
  s.output.arrival_threshold = f.arrival_threshold;
  s.ensemble.members = f.members;
  s.solver.backend = f.backend;
  s.solver.particle_spacing = f.particle_spacing;
  s.solver.wall_budget = f.wall_budget;
  validateScene(s);
  return s;
}

}  // namespace lava
