#include "lava_forecast/driver/forecast_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/deposit.hpp"
#include "lava_forecast/core/log.hpp"

namespace lava {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;
}  // namespace

double VolumeBudget::relativeError() const {
  return std::abs(erupted - resident - outflow - solidified) / std::max(erupted, 1e-300);
}

/// A vent, the lava it erupted but has not yet cut into a particle, and its candidate seeding sites.
struct ForecastDriver::VentState {
  Vent vent;
  double pending = 0.0;       ///< [m3]
  std::vector<Vec2> sites;    ///< candidate positions for new particles [m]
  bool warned_budget = false;
};

namespace {
/// Hexagonal candidate sites within `radius` of the vent, nearest first, on valid terrain only.
std::vector<Vec2> seedingSites(Vec2 c, double spacing, double radius, const Terrain& t) {
  std::vector<std::pair<double, Vec2>> s;
  const double a = 0.5 * spacing, row = a * std::sqrt(3.0) / 2.0;
  const int n = static_cast<int>(std::ceil(radius / row)) + 1;
  for (int j = -n; j <= n; ++j) {
    for (int i = -n; i <= n; ++i) {
      const Vec2 p{c.x + (i + 0.5 * (j & 1)) * a, c.y + j * row};
      const double d = std::hypot(p.x - c.x, p.y - c.y);
      if (d <= radius && t.valid(p.x, p.y)) s.push_back({d, p});
    }
  }
  std::stable_sort(s.begin(), s.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  std::vector<Vec2> out;
  for (const auto& e : s) out.push_back(e.second);
  if (out.empty()) out.push_back(c);
  return out;
}
}  // namespace

ForecastDriver::ForecastDriver(std::shared_ptr<const Terrain> terrain, const Scene& scene, std::string* log)
    : terrain_(terrain), base_terrain_(std::move(terrain)), scene_(scene) {
  validateScene(scene_);
  validateVents(scene_, *terrain_);
  num_ = deriveNumerics(scene_, *terrain_);
  Workload work;  // what the whole forecast erupts, in particles: the count the step cost grows to
  for (const Vent& v : scene_.vents) work.particles += v.rate.volume(0.0, scene_.duration) / num_.particle_volume;
  solver_ = makeSolver(scene_.solver.backend, num_, terrain_, log, &work, scene_.solver.strips);
  for (const Vent& v : scene_.vents) vents_.push_back({v, 0.0, seedingSites(v.position, num_.spacing, 1.5 * num_.spacing, *terrain_)});
  monitor_interval_ = scene_.output.monitor_interval > 0 ? scene_.output.monitor_interval : kAutoMonitorInterval;
  resetOutputs();
}

ForecastDriver::ForecastDriver(const ForecastDriver& o, const SolverMaker& make)
    : terrain_(o.terrain_), base_terrain_(o.base_terrain_), deposit_(o.deposit_), solidified_(o.solidified_),
      scene_(o.scene_), num_(o.num_), vents_(o.vents_), erupted_(o.erupted_),
      start_time_(o.start_time_), monitor_interval_(o.monitor_interval_), samples_(o.samples_),
      next_sample_(o.next_sample_), max_thickness_(o.max_thickness_), arrival_time_(o.arrival_time_),
      last_sample_(o.last_sample_), last_window_(o.last_window_), last_sample_since_(o.last_sample_since_),
      steps_(o.steps_), dt_min_(o.dt_min_),
      dt_max_(o.dt_max_) {
  solver_ = make(num_, terrain_);
  solver_->setParticles(o.solver_->particles());
  solver_->setTime(o.solver_->time());
  solver_->setOutflowVolume(o.solver_->outflowVolume());
}

ForecastDriver::~ForecastDriver() = default;

DriverState ForecastDriver::state() const {
  DriverState s;
  s.particles = solver_->particles();
  s.time = solver_->time();
  s.outflow = solver_->outflowVolume();
  for (const VentState& v : vents_) s.pending.push_back(v.pending);
  s.deposit = deposit_;
  s.solidified = solidified_;
  s.erupted = erupted_;
  s.start_time = start_time_;
  s.next_sample = next_sample_;
  s.samples = samples_;
  s.max_thickness = max_thickness_;
  s.arrival_time = arrival_time_;
  s.last_sample = last_sample_;
  s.last_sample_since = last_sample_since_;
  s.steps = steps_;
  s.dt_min = dt_min_;
  s.dt_max = dt_max_;
  return s;
}

void ForecastDriver::restore(const DriverState& s) {
  const RasterGeometry& geo = base_terrain_->geometry();
  auto onGrid = [&](const auto& g, const char* what) {
    if (!g.data.empty() && (!g.geo.sameGrid(geo) || g.data.size() != geo.size()))
      throw InputError(std::string("state: its ") + what + " is not on this DEM's grid");
  };
  if (s.pending.size() != vents_.size())
    throw InputError("state: it has " + std::to_string(s.pending.size()) + " vents, the scene " +
                     std::to_string(vents_.size()));
  onGrid(s.deposit, "solidified lava");
  onGrid(s.max_thickness, "maximum thickness");
  onGrid(s.arrival_time, "arrival time");
  onGrid(s.last_sample, "last thickness sample");
  const ParticleSet& p = s.particles;
  const std::size_t n = p.size();
  if (num_.thermal.enabled && p.T.size() != n)
    throw InputError("state: its particles carry no temperature, and this scene's lava is thermal");
  if (!num_.thermal.enabled && !p.T.empty())
    throw InputError("state: its particles carry a temperature (thermal lava), and this scene's lava is isothermal");
  if (p.y.size() != n || p.volume.size() != n || p.h.size() != n || p.ux.size() != n || p.uy.size() != n ||
      p.support.size() != n)
    throw InputError("state: its particle fields differ in length");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !(p.volume[i] > 0) || !std::isfinite(p.volume[i]))
      throw InputError("state: particle " + std::to_string(i) + " has a position or volume that is not finite");
  if (!std::isfinite(s.time) || !std::isfinite(s.outflow) || !std::isfinite(s.erupted))
    throw InputError("state: its time or volumes are not finite");
  for (std::size_t k = 0; k < vents_.size(); ++k) vents_[k].pending = s.pending[k];
  deposit_ = s.deposit;
  solidified_ = s.solidified;
  erupted_ = s.erupted;
  start_time_ = s.start_time;
  next_sample_ = s.next_sample;
  samples_ = s.samples;
  if (!s.max_thickness.data.empty()) max_thickness_ = s.max_thickness;
  if (!s.arrival_time.data.empty()) arrival_time_ = s.arrival_time;
  last_sample_ = s.last_sample;
  last_window_ = CellWindow::whole(last_sample_.geo);
  last_sample_since_ = s.last_sample_since;
  steps_ = s.steps;
  dt_min_ = s.dt_min;
  dt_max_ = s.dt_max;
  if (!deposit_.data.empty()) rebuildBed();
  solver_->setParticles(p);
  solver_->setTime(s.time);
  solver_->setOutflowVolume(s.outflow);
}

std::unique_ptr<ForecastDriver> ForecastDriver::fork() const { return fork(Backend::Auto); }

std::unique_ptr<ForecastDriver> ForecastDriver::fork(Backend backend) const {
  if (backend == Backend::Auto) backend = std::string(solver_->name()) == "cuda" ? Backend::Cuda : Backend::Cpu;
  const int strips = scene_.solver.strips;
  return fork([backend, strips](const Numerics& num, std::shared_ptr<const Terrain> t) {
    return makeSolver(backend, num, t, nullptr, nullptr, strips);
  });
}

std::unique_ptr<ForecastDriver> ForecastDriver::fork(const SolverMaker& make) const {
  return std::unique_ptr<ForecastDriver>(new ForecastDriver(*this, make));
}

double ForecastDriver::time() const { return solver_->time(); }

VolumeBudget ForecastDriver::budget() const {
  VolumeBudget b;
  b.erupted = erupted_;
  b.resident = solver_->residentVolume();
  for (const VentState& v : vents_) b.resident += v.pending;
  b.outflow = solver_->outflowVolume();
  b.solidified = solidified_;
  return b;
}

void ForecastDriver::setForecastOptions(double arrival_threshold, const EnsembleOptions& ensemble) {
  Scene next = scene_;
  next.output.arrival_threshold = arrival_threshold;
  next.ensemble = ensemble;
  validateScene(next);
  scene_ = std::move(next);
}

void ForecastDriver::resetOutputs() {
  start_time_ = solver_->time();
  samples_ = 0;
  next_sample_ = start_time_;
  max_thickness_ = Grid<float>(terrain_->geometry(), 0.0f);
  arrival_time_ = Grid<float>::filledNaN(terrain_->geometry());
  last_sample_ = Grid<float>();
  last_window_ = CellWindow();
  last_sample_since_ = 0.0;
  steps_ = 0;
  dt_min_ = dt_max_ = 0.0;
  wall_time_ = 0.0;
}

void ForecastDriver::setVents(const std::vector<Vent>& vents) {
  Scene next = scene_;
  next.vents = vents;
  validateScene(next);
  validateVents(next, *terrain_);
  std::vector<VentState> states;
  for (const Vent& v : vents) {
    VentState s{v, 0.0, seedingSites(v.position, num_.spacing, 1.5 * num_.spacing, *terrain_)};
    for (VentState& old : vents_) {
      if (old.vent.id == v.id && old.vent.position.x == v.position.x && old.vent.position.y == v.position.y) {
        s.pending = old.pending;  // same vent, revised rate: its pending lava stays with it
        old.pending = 0.0;
      }
    }
    states.push_back(std::move(s));
  }
  // Lava of vents that closed or moved is released where it erupted, as one last (smaller) particle.
  for (VentState& old : vents_) {
    if (old.pending > 0) solver_->addParticles({old.sites.front()}, {old.pending}, old.vent.temperature);
  }
  vents_ = std::move(states);
  scene_.vents = vents;
}

void ForecastDriver::setLava(const LavaProperties& lava) {
  Scene next = scene_;
  next.lava = lava;
  validateScene(next);
  scene_.lava = lava;
  num_.lava = lava;
  solver_->setLava(lava);
}

void ForecastDriver::scaleViscosity(double factor) {
  LavaProperties lava = scene_.lava;
  lava.viscosity *= factor;
  setLava(lava);
  if (!num_.thermal.enabled) return;
  rheology::ViscosityModel v = num_.thermal.viscosity;
  v.mu0 *= factor;
  v.A += std::log10(factor);
  scene_.thermal.viscosity = num_.thermal.viscosity = v;
  solver_->setViscosityModel(v);
}

void ForecastDriver::setTerrain(std::shared_ptr<const Terrain> terrain) {
  base_terrain_ = std::move(terrain);
  if (!deposit_.geo.sameGrid(base_terrain_->geometry())) deposit_ = Grid<double>();
  rebuildBed();
  for (VentState& v : vents_) {
    v.sites = seedingSites(v.vent.position, num_.spacing, 1.5 * num_.spacing, *terrain_);
    if (!terrain_->valid(v.vent.position.x, v.vent.position.y)) {
      // The vent's ground became no data: what it erupted leaves the domain with it.
      solver_->setOutflowVolume(solver_->outflowVolume() + v.pending);
      v.pending = 0.0;
    }
  }
  if (!max_thickness_.geo.sameGrid(terrain_->geometry())) resetOutputs();
}

void ForecastDriver::releaseVentVolume(double t0, double t1) {
  const double vp = num_.particle_volume;
  for (VentState& v : vents_) {
    const double dv = v.vent.rate.volume(t0, t1);
    erupted_ += dv;
    v.pending += dv;
    // A vent that will erupt no more releases its remainder now, so no lava waits at a dead vent.
    const bool finished = t1 >= v.vent.rate.end || (v.vent.rate.rate(t1) == 0 && v.vent.rate.points.back().first <= t1);
    std::size_t count = static_cast<std::size_t>(std::floor(v.pending / vp));
    const bool tail = finished && v.pending - count * vp > 1e-12 * vp;
    const std::size_t room = num_.max_particles > solver_->size() ? num_.max_particles - solver_->size() : 0;
    std::size_t want = count + (tail ? 1 : 0);
    if (want > room) {
      if (!v.warned_budget)
        logMessage(LogLevel::Warn, "particle budget of " + std::to_string(num_.max_particles) + " reached: vent '" +
                                       v.vent.id + "' holds its lava at the vent (counted as resident) until particles leave");
      v.warned_budget = true;
      want = room;
    }
    if (want == 0) continue;
    std::vector<double> clear = solver_->clearance(v.sites, 2.0 * num_.spacing);
    std::vector<Vec2> pos;
    std::vector<double> vol;
    for (std::size_t k = 0; k < want; ++k) {
      // The emptiest site, nearest to the vent on ties: new lava never lands on an existing particle.
      const std::size_t best = static_cast<std::size_t>(std::max_element(clear.begin(), clear.end()) - clear.begin());
      const Vec2 p = v.sites[best];
      const double volume = k < count ? vp : v.pending;
      pos.push_back(p);
      vol.push_back(volume);
      v.pending -= volume;
      for (std::size_t s = 0; s < v.sites.size(); ++s)
        clear[s] = std::min(clear[s], std::hypot(v.sites[s].x - p.x, v.sites[s].y - p.y));
    }
    if (v.pending < 0) v.pending = 0.0;  // the tail particle took everything
    solver_->addParticles(pos, vol, v.vent.temperature);
  }
}

double ForecastDriver::nextEvent(double t, double t_end) const {
  double next = std::min(t_end, next_sample_ > t ? next_sample_ : t + monitor_interval_);
  double qsum = 0.0;
  for (const VentState& v : vents_) {
    for (double b : v.vent.rate.breakpoints(t, next)) next = std::min(next, b);
    qsum += v.vent.rate.rate(t);
  }
  // Release lava in portions of a few particles per vent, so new particles enter close to when they erupted.
  if (qsum > 0) next = std::min(next, t + 4.0 * num_.particle_volume / qsum * std::max<std::size_t>(1, vents_.size()));
  return next;
}

void ForecastDriver::sampleOutputs() {
  const ThicknessWindow th = thicknessWindow();
  const RasterGeometry& geo = terrain_->geometry();
  const float thr = static_cast<float>(scene_.output.arrival_threshold);
  const float since = static_cast<float>(solver_->time() - start_time_);
  const bool bracket = last_sample_.geo.sameGrid(geo) && since > last_sample_since_;
  if (!last_sample_.geo.sameGrid(geo)) {
    last_sample_ = Grid<float>(geo, 0.0f);
    last_window_ = CellWindow();
  }
  const CellWindow& w = th.cells;
  for (int r = w.row0; r < w.row0 + w.rows; ++r)
    for (int c = w.col0; c < w.col0 + w.cols; ++c) {
      const float h = th.h[w.at(r, c)];
      if (!(h > 0)) continue;
      const std::size_t i = static_cast<std::size_t>(r) * geo.cols + c;
      max_thickness_.data[i] = std::max(max_thickness_.data[i], h);
      if (h >= thr && std::isnan(arrival_time_.data[i])) {
        // The crossing lies between the last sample and this one: interpolated, the arrival time is as precise
        // as the thickness, not as the sampling interval.
        const float h0 = bracket && last_sample_.data[i] > 0 ? last_sample_.data[i] : 0.0f;
        const float f = bracket && h > h0 ? (thr - h0) / (h - h0) : 1.0f;
        arrival_time_.data[i] = bracket ? last_sample_since_ + std::clamp(f, 0.0f, 1.0f) * (since - last_sample_since_)
                                        : since;
      }
    }
  // The last sample is this one: no lava outside its window.
  const CellWindow& old = last_window_;
  for (int r = old.row0; r < old.row0 + old.rows; ++r)
    std::fill_n(last_sample_.data.begin() + static_cast<std::ptrdiff_t>(r) * geo.cols + old.col0, old.cols, 0.0f);
  th.pasteInto(last_sample_);
  last_window_ = w;
  last_sample_since_ = since;
}

void ForecastDriver::scheduleNextSample() {
  // Samples fall on start + k interval whatever the horizon, so a forecast and a longer one share them.
  const double t = solver_->time();
  while (next_sample_ <= t) next_sample_ = start_time_ + static_cast<double>(++samples_) * monitor_interval_;
}

void ForecastDriver::rebuildBed() {
  if (deposit_.data.empty()) {
    terrain_ = base_terrain_;
  } else {
    Grid<double> z = base_terrain_->elevation();
    for (std::size_t i = 0; i < z.data.size(); ++i) z.data[i] += deposit_.data[i];  // NaN stays no data
    auto bed = std::make_shared<Terrain>(std::move(z));
    bed->setPeriodic(base_terrain_->periodicX(), base_terrain_->periodicY());
    terrain_ = std::move(bed);
  }
  solver_->setTerrain(terrain_);
}

void ForecastDriver::solidify() {
  const ThermalOptions& th = num_.thermal;
  if (!th.enabled || !(th.solidus > 0) || solver_->size() == 0) return;
  const ParticleSet p = solver_->particles();
  const double v2 = th.stop_speed * th.stop_speed;
  std::vector<char> solid(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    solid[i] = p.T[i] < th.solidus && p.ux[i] * p.ux[i] + p.uy[i] * p.uy[i] <= v2;
  if (std::find(solid.begin(), solid.end(), 1) == solid.end()) return;  // the usual sample: nothing to split
  ParticleSet rock, fluid;
  for (std::size_t i = 0; i < p.size(); ++i) (solid[i] ? rock : fluid).append(p, i);
  // The rock's volume is spread by the thickness kernel, as the thickness output is, so the bed rises by what
  // the lava's surface stood at and the volume moves from resident to solidified exactly.
  const RasterGeometry& geo = base_terrain_->geometry();
  std::vector<double> cell_volume;
  depositParticles(rock, num_.support, *terrain_, geo, cell_volume);
  if (deposit_.data.empty()) deposit_ = Grid<double>(geo, 0.0);
  const double inv_area = 1.0 / geo.cellArea();
  for (std::size_t i = 0; i < cell_volume.size(); ++i) deposit_.data[i] += cell_volume[i] * inv_area;
  solidified_ += rock.totalVolume();
  solver_->setParticles(fluid);
  rebuildBed();
}

void ForecastDriver::run(double t_end, const std::function<void(const Progress&)>& progress, double period) {
  const auto wall0 = Clock::now();
  auto last_report = wall0;
  const double t_start = solver_->time();
  auto report = [&]() {
    if (!progress) return;
    Progress p;
    p.sim_time = solver_->time();
    p.start_time = t_start;
    p.end_time = t_end;
    p.wall_time = std::chrono::duration<double>(Clock::now() - wall0).count();
    p.particles = solver_->size();
    p.steps = steps_;
    p.budget = budget();
    progress(p);
  };
  if (solver_->time() >= next_sample_) {
    sampleOutputs();
    scheduleNextSample();
  }
  while (solver_->time() < t_end) {
    const double t0 = solver_->time();
    const double t1 = nextEvent(t0, t_end);
    const StepStats st = solver_->advance(t1);
    releaseVentVolume(t0, t1);
    if (st.steps > 0 && st.dt_max > 0) {
      dt_min_ = dt_min_ > 0 ? std::min(dt_min_, st.dt_min) : st.dt_min;
      dt_max_ = std::max(dt_max_, st.dt_max);
    }
    steps_ += st.steps;
    if (solver_->time() >= next_sample_ || solver_->time() >= t_end) {
      solidify();
      sampleOutputs();
      scheduleNextSample();
    }
    if (std::chrono::duration<double>(Clock::now() - last_report).count() >= period) {
      last_report = Clock::now();
      report();
    }
  }
  wall_time_ += std::chrono::duration<double>(Clock::now() - wall0).count();
  report();
}

void ForecastDriver::ThicknessWindow::pasteInto(Grid<float>& g) const {
  for (int r = cells.row0; r < cells.row0 + cells.rows; ++r)
    std::copy_n(h.begin() + static_cast<std::ptrdiff_t>(cells.at(r, cells.col0)), cells.cols,
                g.data.begin() + static_cast<std::ptrdiff_t>(r) * g.geo.cols + cells.col0);
}

ForecastDriver::ThicknessWindow ForecastDriver::thicknessWindow() const {
  const RasterGeometry& geo = terrain_->geometry();
  const ParticleSet p = solver_->particles();
  const double support = solver_->numerics().support;
  ThicknessWindow out;
  CellWindow& w = out.cells;
  w = depositWindow(p, support, geo);
  // Lava still held at a vent shows in the vent's cell.
  struct Held {
    int r, c;
    double volume;  // [m3]
  };
  std::vector<Held> held;
  for (const VentState& v : vents_) {
    const int r = geo.rowOf(v.sites.front().y), c = geo.colOf(v.sites.front().x);
    if (!(v.pending > 0) || !CellWindow::whole(geo).contains(r, c)) continue;
    held.push_back({r, c, v.pending});
    w = w.with(r, c);
  }
  std::vector<double> vol;
  depositParticles(p, support, *terrain_, geo, w, vol);
  for (const Held& h : held) vol[w.at(h.r, h.c)] += h.volume;
  out.h.resize(vol.size());
  const double inv_area = 1.0 / geo.cellArea();
  const Grid<double>& z = terrain_->elevation();
  for (int r = w.row0; r < w.row0 + w.rows; ++r)
    for (int c = w.col0; c < w.col0 + w.cols; ++c) {
      const std::size_t j = w.at(r, c);
      out.h[j] = std::isnan(z.data[static_cast<std::size_t>(r) * geo.cols + c]) ? static_cast<float>(kNaN)
                                                                                : static_cast<float>(vol[j] * inv_area);
    }
  return out;
}

Grid<float> ForecastDriver::thicknessNow() const {
  const RasterGeometry& geo = terrain_->geometry();
  const Grid<double>& z = terrain_->elevation();
  Grid<float> out(geo);
  for (std::size_t i = 0; i < z.data.size(); ++i) out.data[i] = std::isnan(z.data[i]) ? static_cast<float>(kNaN) : 0.0f;
  thicknessWindow().pasteInto(out);
  return out;
}

Grid<float> ForecastDriver::surfaceTemperatureNow() const {
  if (!num_.thermal.enabled) return {};
  // The same splat as the thickness, of volume and of volume x temperature, so their ratio is the cell's
  // volume-mean temperature.
  const RasterGeometry& geo = terrain_->geometry();
  ParticleSet p = solver_->particles();
  std::vector<double> vol, heat;
  depositParticles(p, num_.support, *terrain_, geo, vol);
  for (std::size_t i = 0; i < p.size(); ++i) p.volume[i] *= p.T[i];
  depositParticles(p, num_.support, *terrain_, geo, heat);
  Grid<float> out = Grid<float>::filledNaN(geo);
  const double min_volume = 1e-6 * geo.cellArea();  // a micrometre of lava has no temperature worth showing
  for (std::size_t i = 0; i < vol.size(); ++i)
    if (vol[i] > min_volume) out.data[i] = static_cast<float>(num_.thermal.cooling.surfaceTemperature(heat[i] / vol[i]));
  return out;
}

NamedLayers ForecastFields::layers() const {
  NamedLayers out = {
      {"thickness", &thickness}, {"max_thickness", &max_thickness}, {"arrival_time", &arrival_time}};
  if (surface_temperature.geo.size() > 0) out.push_back({"surface_temperature", &surface_temperature});
  if (solidified_thickness.geo.size() > 0) out.push_back({"solidified_thickness", &solidified_thickness});
  return out;
}

ForecastFields ForecastDriver::fields() const {
  ForecastFields f;
  f.surface_temperature = surfaceTemperatureNow();
  if (num_.thermal.enabled) {
    f.solidified_thickness = Grid<float>(terrain_->geometry(), 0.0f);
    const Grid<double>& z = terrain_->elevation();
    for (std::size_t i = 0; i < z.data.size(); ++i) {
      if (std::isnan(z.data[i])) f.solidified_thickness.data[i] = static_cast<float>(kNaN);
      else if (!deposit_.data.empty()) f.solidified_thickness.data[i] = static_cast<float>(deposit_.data[i]);
    }
  }
  f.thickness = thicknessNow();
  f.max_thickness = max_thickness_;
  f.arrival_time = arrival_time_;
  for (std::size_t i = 0; i < f.thickness.data.size(); ++i) {
    if (std::isnan(f.thickness.data[i])) f.max_thickness.data[i] = static_cast<float>(kNaN);
    else f.max_thickness.data[i] = std::max(f.max_thickness.data[i], f.thickness.data[i]);
  }
  return f;
}

ForecastSummary ForecastDriver::summary() const {
  ForecastSummary s;
  s.budget = budget();
  s.particles = solver_->size();
  s.steps = steps_;
  s.start_time = start_time_;
  s.sim_time = solver_->time() - start_time_;
  s.wall_time = wall_time_;
  s.dt_min = dt_min_;
  s.dt_max = dt_max_;
  s.backend = solver_->name();
  s.numerics = num_;
  const double area = terrain_->geometry().cellArea();
  for (std::size_t i = 0; i < arrival_time_.data.size(); ++i) {
    if (!std::isnan(arrival_time_.data[i])) s.inundated_area += area;
    if (max_thickness_.data[i] > s.max_thickness) s.max_thickness = max_thickness_.data[i];
  }
  return s;
}

}  // namespace lava
