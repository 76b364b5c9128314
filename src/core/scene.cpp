#include "lava_forecast/core/scene.hpp"

#include <algorithm>
#include <cmath>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

RateSchedule RateSchedule::constant(double rate, double start, double end) {
  RateSchedule s;
  s.points = {{start, rate}};
  s.start = start;
  s.end = end;
  return s;
}

double RateSchedule::rate(double t) const {
  if (points.empty() || t < start || t >= end || t < points.front().first) return 0.0;
  if (t >= points.back().first) return points.back().second;
  const auto it = std::upper_bound(points.begin(), points.end(), t,
                                   [](double v, const std::pair<double, double>& p) { return v < p.first; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  return a.second + (b.second - a.second) * (t - a.first) / (b.first - a.first);
}

std::vector<double> RateSchedule::breakpoints(double t0, double t1) const {
  std::vector<double> out;
  auto add = [&](double t) {
    if (t > t0 && t < t1) out.push_back(t);
  };
  add(start);
  add(end);
  for (const auto& p : points) add(p.first);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

double RateSchedule::volume(double t0, double t1) const {
  if (!(t1 > t0)) return 0.0;
  // Linear between breakpoints, so the midpoint rule is exact on each piece.
  std::vector<double> t = breakpoints(t0, t1);
  t.insert(t.begin(), t0);
  t.push_back(t1);
  double v = 0.0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) v += (t[i + 1] - t[i]) * rate(0.5 * (t[i] + t[i + 1]));
  return v;
}

double RateSchedule::maxRate() const {
  double m = 0.0;
  for (const auto& p : points) m = std::max(m, p.second);
  return m;
}

namespace {
void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}
}  // namespace

void validateScene(const Scene& s) {
  require(std::isfinite(s.duration) && s.duration > 0,
          "duration must be a positive number of seconds (got " + numberText(s.duration) + ")");
  const LavaProperties& l = s.lava;
  require(std::isfinite(l.density) && l.density > 0,
          "lava.density must be positive [kg/m3] (got " + numberText(l.density) + ")");
  require(std::isfinite(l.viscosity) && l.viscosity > 0,
          "lava.viscosity must be positive [Pa s] (got " + numberText(l.viscosity) + ")");
  require(std::isfinite(l.gravity) && l.gravity > 0, "gravity must be positive");
  for (const Vent& v : s.vents) {
    const std::string who = "vent '" + v.id + "'";
    const bool to_place = v.givenByLonLat() && std::isnan(v.position.x) && std::isnan(v.position.y);
    require(to_place || (std::isfinite(v.position.x) && std::isfinite(v.position.y)), who + ": position is not finite");
    require(!v.rate.points.empty(), who + ": no effusion rate given");
    require(std::isnan(v.temperature) || (std::isfinite(v.temperature) && v.temperature > s.thermal.cooling.ambient),
            who + ": temperature must be above the ambient temperature [K]");
    require(std::isfinite(v.rate_stddev) && v.rate_stddev >= 0, who + ": rate_stddev must be finite and >= 0 [m3/s]");
    require(std::isfinite(v.rate.start) && !std::isnan(v.rate.end) && v.rate.end > v.rate.start,
            who + ": end must come after start");
    double last = -1e300;
    for (const auto& p : v.rate.points) {
      require(std::isfinite(p.first), who + ": schedule time is not finite");
      require(p.first > last, who + ": schedule times must increase strictly");
      require(std::isfinite(p.second), who + ": effusion rate is not finite");
      require(p.second >= 0, who + ": negative effusion rate " + numberText(p.second) + " m3/s");
      last = p.first;
    }
  }
  const SolverOptions& o = s.solver;
  require(o.alpha > 0 && std::isfinite(o.alpha), "solver.alpha must be positive");
  require(o.particle_spacing >= 0 && std::isfinite(o.particle_spacing), "solver.particle_spacing must be >= 0 [m]");
  require(o.reference_thickness >= 0 && std::isfinite(o.reference_thickness),
          "solver.reference_thickness must be >= 0 [m]");
  require(o.smoothing_ratio >= 1 && o.smoothing_ratio <= 5, "solver.smoothing_ratio must lie in [1, 5]");
  require(o.kernel_tail > 0 && o.kernel_tail < 0.5, "solver.kernel_tail must lie in (0, 0.5)");
  require(o.max_kernel_ratio >= 1 && o.max_kernel_ratio <= 100, "solver.max_kernel_ratio must lie in [1, 100]");
  require(o.cfl > 0 && o.cfl <= 1, "solver.cfl must lie in (0, 1]");
  require(o.diffusion_number > 0 && o.diffusion_number <= 1, "solver.diffusion_number must lie in (0, 1]");
  require(o.min_thickness > 0 && std::isfinite(o.min_thickness), "solver.min_thickness must be positive [m]");
  require(o.shifting >= 0 && o.shifting <= 1, "solver.shifting must lie in [0, 1]");
  require(o.relaxation_floor == -1.0 || (o.relaxation_floor >= 0 && std::isfinite(o.relaxation_floor)),
          "solver.relaxation_floor must be >= 0 [s] (0 = off) or auto");
  require(o.implicit_gain >= 1 && o.implicit_gain <= 1000, "solver.implicit_gain must lie in [1, 1000] (1 = explicit)");
  require(o.implicit_sweeps >= 1 && o.implicit_sweeps <= 200, "solver.implicit_sweeps must lie in [1, 200]");
  require(o.strips >= 1 && o.strips <= 64, "solver.strips must lie in [1, 64]");
  require(o.merge_ratio >= 0 && o.merge_ratio <= 1, "solver.merge_ratio must lie in [0, 1] (0 = no merging)");
  require(o.max_particles >= 1, "solver.max_particles must be at least 1");
  require(o.threads >= 0, "solver.threads must be >= 0");
  require(o.wall_budget >= 0 && std::isfinite(o.wall_budget), "solver.wall_budget must be >= 0 [s] (0 = off)");
  require(o.wall_budget == 0 || o.particle_spacing <= 0,
          "solver.wall_budget chooses the particle spacing: leave solver.particle_spacing at auto");
  if (s.thermal.enabled) {
    const ThermalOptions& th = s.thermal;
    const rheology::CoolingModel& c = th.cooling;
    require(std::isfinite(c.ambient) && c.ambient > 0, "thermal.cooling.ambient must be a positive temperature [K]");
    require(std::isfinite(th.eruption_temperature) && th.eruption_temperature > c.ambient,
            "thermal.eruption_temperature must be above the ambient temperature [K]");
    require(c.emissivity >= 0 && c.emissivity <= 1, "thermal.cooling.emissivity must lie in [0, 1]");
    require(c.crust_fraction >= 0 && c.crust_fraction <= 1, "thermal.cooling.crust_fraction must lie in [0, 1]");
    require(c.convection >= 0 && c.ground_conductivity >= 0 && c.basal_layer > 0 && c.heat_capacity > 0,
            "thermal.cooling: convection and ground conductivity must be >= 0, basal layer and heat capacity > 0");
    require(th.viscosity.law != rheology::ViscosityLaw::Vft || th.eruption_temperature > th.viscosity.C,
            "thermal.viscosity: the eruption temperature must lie above the VFT constant C");
    require(th.viscosity.mu0 > 0 && std::isfinite(th.viscosity.mu0), "thermal.viscosity.mu0 must be positive [Pa s]");
    require(th.yield.tau0 >= 0 && std::isfinite(th.yield.tau0), "thermal.yield.tau0 must be >= 0 [Pa]");
    require(std::isfinite(th.solidus) && th.solidus >= 0 && th.solidus < th.eruption_temperature,
            "thermal.solidus must lie in [0, eruption_temperature) [K] (0 = lava never solidifies)");
    require(std::isfinite(th.stop_speed) && th.stop_speed >= 0, "thermal.stop_speed must be >= 0 [m/s]");
  }
  const EnsembleOptions& e = s.ensemble;
  require(e.members >= 0 && e.members <= 10000, "ensemble.members must lie in [0, 10000]");
  require(std::isfinite(e.vent_position_stddev) && e.vent_position_stddev >= 0 &&
              std::isfinite(e.viscosity_log10_stddev) && e.viscosity_log10_stddev >= 0 &&
              std::isfinite(e.dem_noise_amplitude) && e.dem_noise_amplitude >= 0 &&
              std::isfinite(e.dem_noise_correlation) && e.dem_noise_correlation >= 0,
          "ensemble: vent_position_stddev, viscosity_log10_stddev and the DEM noise's amplitude and correlation "
          "must be finite and >= 0");
  require(e.threads >= 0, "ensemble.threads must be >= 0");
  require(e.gpus >= 0, "ensemble.gpus must be >= 0 (0 = every usable GPU)");
  require(e.batches_per_gpu >= 0, "ensemble.batches_per_gpu must be >= 0 (0 = automatic)");
  require(s.output.arrival_threshold > 0 && std::isfinite(s.output.arrival_threshold),
          "output.arrival_threshold must be positive [m]");
  require(s.output.monitor_interval >= 0 && std::isfinite(s.output.monitor_interval),
          "output.monitor_interval must be >= 0 [s]");
}

void validateVents(const Scene& s, const Terrain& t) {
  const RasterGeometry& g = t.geometry();
  for (const Vent& v : s.vents) {
    std::string at = "vent '" + v.id + "'";
    if (v.givenByLonLat()) {
      require(std::isfinite(v.position.x) && std::isfinite(v.position.y),
              at + " is given by latitude " + numberText(v.lonlat.y) + ", longitude " + numberText(v.lonlat.x) +
                  " [deg] and has not been placed on the map");
      at += " (latitude " + numberText(v.lonlat.y) + ", longitude " + numberText(v.lonlat.x) + " [deg])";
    }
    at += " at (" + numberText(v.position.x) + ", " + numberText(v.position.y) + ")";
    require(g.contains(v.position.x, v.position.y), at + " is outside the map (x " + numberText(g.x_min) + " .. " +
                                                        numberText(g.xMax()) + ", y " + numberText(g.yMin()) + " .. " +
                                                        numberText(g.y_max) + ")");
    require(t.valid(v.position.x, v.position.y), at + " is on a nodata cell of the map");
  }
}

}  // namespace lava
