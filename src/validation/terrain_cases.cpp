#include "lava_forecast/validation/terrain_cases.hpp"

#include "lava_forecast/validation/grid_lubrication.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lava {
namespace validation {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// 50 m3/s of 1000 Pa s basalt, the bundled DEM's lava (config/scenes/st_helens.yaml).
Scene baseScene(double duration) {
  Scene s;
  s.lava.density = 2600.0;
  s.lava.viscosity = 1000.0;
  s.duration = duration;
  s.solver.backend = Backend::Cpu;
  s.output.arrival_threshold = 0.1;
  return s;
}

double nearestVent(double x, double y, const std::vector<Vent>& vents) {
  double d = HUGE_VAL;
  for (const Vent& v : vents) d = std::min(d, std::hypot(x - v.position.x, y - v.position.y));
  return d;
}

}  // namespace

std::vector<std::string> terrainCaseIds() { return {"flank", "crater", "pond400", "breach", "fissure", "thermal"}; }

TerrainCase terrainCase(const std::string& id, double duration) {
  TerrainCase c;
  c.id = id;
  // 2 h, except the breach: the crater's closed depression holds 3.4e6 m3, which 400 m3/s fills in 2 h 22 min.
  const double t = duration > 0 ? duration : id == "breach" ? 14400.0 : 7200.0;
  c.scene = baseScene(t);
  if (id == "flank") {
    c.title = "Channel flow down the north flank (50 m3/s)";
    c.scene.vents.push_back({"north_flank", {562500.0, 5117400.0}, RateSchedule::constant(50.0)});
  } else if (id == "crater") {
    c.title = "Crater pond of the default scene (50 m3/s)";
    c.scene.vents.push_back({"crater_floor", {562650.0, 5116370.0}, RateSchedule::constant(50.0)});
  } else if (id == "pond400") {
    c.title = "Deep crater pond (400 m3/s)";
    c.scene.vents.push_back({"crater_floor", {562650.0, 5116370.0}, RateSchedule::constant(400.0)});
  } else if (id == "breach") {
    c.title = "Crater pond that fills and overflows (400 m3/s for 4 h)";
    c.scene.vents.push_back({"crater_floor", {562650.0, 5116370.0}, RateSchedule::constant(400.0)});
  } else if (id == "fissure") {
    c.title = "Fissure of five vents across the north flank (5 x 10 m3/s)";
    for (int k = 0; k < 5; ++k)
      c.scene.vents.push_back({"fissure_" + std::to_string(k), {562300.0 + 100.0 * k, 5117400.0},
                               RateSchedule::constant(10.0)});
  } else if (id == "thermal") {
    c.title = "Cooling flow down the north flank (50 m3/s, VFT viscosity, Dragoni yield strength, solidus)";
    c.scene.vents.push_back({"north_flank", {562500.0, 5117400.0}, RateSchedule::constant(50.0)});
    ThermalOptions& th = c.scene.thermal;  // config/scenes/st_helens_thermal.yaml
    th.enabled = true;
    th.eruption_temperature = 1423.15;
    th.solidus = 1273.15;
    th.viscosity.law = rheology::ViscosityLaw::Vft;
    th.viscosity.A = -4.7;
    th.viscosity.B = 5429.7;
    th.viscosity.C = 595.5;
    th.yield.law = rheology::YieldLaw::Dragoni;
    th.yield.t_liquidus = 1473.15;
    th.cooling.emissivity = 0.95;
    th.cooling.crust_fraction = 0.5;
    th.cooling.crust_temperature = 1273.15;
  } else {
    throw std::invalid_argument("unknown terrain case '" + id + "'");
  }
  return c;
}

FlowMaps flowMapsOnDem(const GridLubrication& g) {
  const Grid<double> hmax = g.onDemGrid(g.maxThickness()), fine_arrival = g.arrivalTime();
  FlowMaps m;
  m.max_thickness = Grid<float>(hmax.geo);
  for (std::size_t i = 0; i < hmax.data.size(); ++i) m.max_thickness.data[i] = static_cast<float>(hmax.data[i]);
  m.arrival_time = Grid<float>::filledNaN(hmax.geo);
  const int k = g.refine();
  for (int row = 0; row < fine_arrival.geo.rows; ++row)
    for (int col = 0; col < fine_arrival.geo.cols; ++col) {
      const double a = fine_arrival.at(col, row);
      float& cell = m.arrival_time.at(col / k, row / k);
      if (std::isfinite(a) && !(cell <= a)) cell = static_cast<float>(a);
    }
  return m;
}

std::vector<GridVent> gridVents(const TerrainCase& c) {
  std::vector<GridVent> out;
  for (const Vent& v : c.scene.vents) out.push_back({v.position, v.rate, kGridVentRadius});
  return out;
}

double runout(const Grid<float>& max_thickness, const std::vector<Vent>& vents, double threshold) {
  const RasterGeometry& g = max_thickness.geo;
  double r = 0.0;
  for (int row = 0; row < g.rows; ++row)
    for (int col = 0; col < g.cols; ++col)
      if (max_thickness.at(col, row) >= threshold)
        r = std::max(r, nearestVent(g.cellCentreX(col), g.cellCentreY(row), vents));
  return r;
}

FlowScore scoreFlow(const FlowMaps& got, const FlowMaps& ref, const std::vector<Vent>& vents) {
  if (!got.max_thickness.geo.sameGrid(ref.max_thickness.geo)) throw std::invalid_argument("scoreFlow: grids differ");
  FlowScore s;
  std::size_t and01 = 0, or01 = 0, and1 = 0, or1 = 0;
  double diff = 0.0, sum = 0.0;
  for (std::size_t i = 0; i < ref.max_thickness.data.size(); ++i) {
    const float a = got.max_thickness.data[i], b = ref.max_thickness.data[i];
    if (std::isnan(a) || std::isnan(b)) continue;
    and01 += a >= 0.1f && b >= 0.1f;
    or01 += a >= 0.1f || b >= 0.1f;
    and1 += a >= 1.0f && b >= 1.0f;
    or1 += a >= 1.0f || b >= 1.0f;
    diff += std::abs(double(a) - double(b));
    sum += b;
  }
  s.jaccard_01 = or01 ? double(and01) / or01 : 1.0;
  s.jaccard_1 = or1 ? double(and1) / or1 : 1.0;
  s.l1 = sum > 0 ? diff / sum : kNaN;
  s.runout = runout(got.max_thickness, vents);
  s.runout_ref = runout(ref.max_thickness, vents);
  // Points along the flow: at each fraction of the reference's run-out, the reference's first-reached cell within
  // half a cell of that distance from the vents.
  const RasterGeometry& g = ref.arrival_time.geo;
  for (int k = 0; k < 3; ++k) {
    const double d = 0.25 * (k + 1) * s.runout_ref;
    double best = HUGE_VAL;
    std::size_t at = 0;
    for (int row = 0; row < g.rows; ++row)
      for (int col = 0; col < g.cols; ++col) {
        const float a = ref.arrival_time.at(col, row);
        if (std::isnan(a) || std::abs(nearestVent(g.cellCentreX(col), g.cellCentreY(row), vents) - d) > 0.5 * g.dx)
          continue;
        if (a < best) {
          best = a;
          at = static_cast<std::size_t>(row) * g.cols + col;
        }
      }
    s.arrival_ref[k] = std::isfinite(best) ? best : kNaN;
    s.arrival_error[k] = std::isfinite(best) ? std::abs(double(got.arrival_time.data[at]) - best) : kNaN;
  }
  return s;
}

}  // namespace validation
}  // namespace lava
