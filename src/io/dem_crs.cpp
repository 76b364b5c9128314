#include "lava_forecast/io/dem_crs.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <utility>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"

namespace lava {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto a = s.find_first_not_of(' ');
  const auto b = s.find_last_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

constexpr double kFoot = 0.3048;
constexpr double kUsSurveyFoot = 1200.0 / 3937.0;

/// Metres per unit of a band's unit text; 0 when it names no length unit we know.
double metresPer(const std::string& unit) {
  const std::string u = lower(unit);
  for (const char* m : {"m", "metre", "metres", "meter", "meters"})
    if (u == m) return 1.0;
  for (const char* f : {"ft", "foot", "feet", "international foot"})
    if (u == f) return kFoot;
  for (const char* f : {"us survey foot", "us-ft", "ftus", "us_survey_foot", "foot_us", "us foot", "survey foot"})
    if (u == f) return kUsSurveyFoot;
  return 0.0;
}

/// Cells under a hundredth of a unit on an extent inside the globe's: degrees, not metres.
bool looksLikeDegrees(const RasterGeometry& g) {
  return g.dx < 0.01 && g.dy < 0.01 && g.x_min >= -360.0 && g.xMax() <= 360.0 && g.yMin() >= -90.0 &&
         g.y_max <= 90.0;
}

void append(std::string& note, const std::string& line) { note += (note.empty() ? "" : "; ") + line; }

std::string describeGrid(const RasterGeometry& g) {
  return std::to_string(g.cols) + " x " + std::to_string(g.rows) + " cells of " + numberText(g.dx, 4) + " m";
}

/// The grid in degrees, warped onto WGS 84 / UTM of its centre.
Grid<double> warpToUtm(const Grid<double>& dem, const Crs& crs, const std::string& source, std::string& note) {
  const RasterGeometry& g = dem.geo;
  const Vec2 centre_here{0.5 * (g.x_min + g.xMax()), 0.5 * (g.yMin() + g.y_max)};
  const Vec2 centre = CrsTransform(crs, Crs::wgs84()).apply(centre_here);
  const int epsg = utmEpsg(centre.x, centre.y);
  const Crs utm = Crs::utm(epsg % 100, epsg < 32700);
  const RasterGeometry target = suggestedWarpGrid(g, utm);
  // A DEM in degrees has about as many cells in metres; far more means the extent is not what it claims.
  if (static_cast<double>(target.size()) > 4.0 * static_cast<double>(g.size()) + 1e6)
    throw InputError("DEM '" + source + "' in degrees would become " + describeGrid(target) + " in " + utm.name() +
                     ": is its extent right?");
  Grid<double> out = warpGrid(dem, target);
  append(note, "DEM '" + source + "' is in degrees (" + crs.name() + "): warped to " + utm.name() + " (EPSG:" +
                   std::to_string(epsg) + "), " + describeGrid(target));
  return out;
}

}  // namespace

MetricDem metricDem(Grid<double> dem, const std::string& elevation_unit, const std::string& source) {
  MetricDem out;
  RasterGeometry& g = dem.geo;
  const double z_unit = elevation_unit.empty() ? 1.0 : metresPer(elevation_unit);
  if (z_unit == 0.0)
    throw InputError("DEM '" + source + "': elevation unit '" + elevation_unit + "' is neither metres nor feet");

  if (g.crs.empty()) {
    if (looksLikeDegrees(g))
      throw InputError("DEM '" + source + "' names no CRS, and its cells of " + numberText(g.dx) +
                       " look like degrees (extent x " + numberText(g.x_min) + " .. " + numberText(g.xMax()) + ", y " +
                       numberText(g.yMin()) + " .. " + numberText(g.y_max) +
                       "): give the file its CRS (e.g. gdal_edit -a_srs "
                       "EPSG:4326) so that it can be brought into metres");
    append(out.note, "DEM '" + source + "' names no CRS: its coordinates are taken as metres");
  } else {
    const Crs crs = [&] {
      try {
        return Crs::parse(g.crs);
      } catch (const InputError& e) {
        throw InputError("DEM '" + source + "': " + e.what());
      }
    }();
    if (crs.isGeographic()) {
      dem = warpToUtm(dem, crs, source, out.note);
    } else if (const double f = crs.linearUnitMetres(); f != 1.0) {
      // Feet on the axes often mean feet in the elevations too, but not always: only the band can say.
      if (elevation_unit.empty())
        throw InputError("DEM '" + source + "' is in " + crs.name() + " (" + crs.unitName() +
                         ") and its band names no elevation unit: are its elevations in feet or metres? Name it "
                         "(gdal_edit -units ft, or -units m)");
      const Crs metric = [&] {
        try {
          return crs.inMetres();
        } catch (const InputError& e) {
          throw InputError("DEM '" + source + "': " + e.what());
        }
      }();
      g.x_min *= f;
      g.y_max *= f;
      g.dx *= f;
      g.dy *= f;
      g.crs = metric.wkt();
      append(out.note, "DEM '" + source + "' is in " + crs.name() + " (" + crs.unitName() +
                           "): coordinates converted to metres, " + describeGrid(g));
    }
  }
  if (z_unit != 1.0) {
    for (double& v : dem.data) v *= z_unit;
    append(out.note, "DEM '" + source + "': elevations converted from " + elevation_unit + " to metres");
  }
  out.grid = std::move(dem);
  return out;
}

double elevationUnitMetres(const std::string& unit) { return unit.empty() ? 1.0 : metresPer(unit); }

MetricDem readMetricDem(const std::string& path) {
  std::string unit;
  Grid<double> g = readRaster(path, &unit);
  return metricDem(std::move(g), unit, path);
}

void placeVents(std::vector<Vent>& vents, const RasterGeometry& dem) {
  std::optional<CrsTransform> to_map;
  for (Vent& v : vents) {
    if (!v.givenByLonLat()) continue;
    const std::string who = "vent '" + v.id + "' (latitude " + numberText(v.lonlat.y, 9) + ", longitude " +
                            numberText(v.lonlat.x, 10) + " [deg])";
    if (dem.crs.empty())
      throw InputError(who + ": the DEM names no CRS, so a latitude/longitude cannot be placed on it; give the "
                             "vent's x and y in map coordinates, or a DEM with a CRS");
    if (!to_map) to_map.emplace(Crs::wgs84(), Crs::parse(dem.crs));
    try {
      v.position = to_map->apply(v.lonlat);
    } catch (const InputError& e) {
      throw InputError(who + ": " + e.what());
    }
  }
}

}  // namespace lava
