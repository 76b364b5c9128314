#include "lava_forecast/io/map_georef.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <utility>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "lava_forecast/io/dem_crs.hpp"
#include "lava_forecast/io/gdal_raster.hpp"

namespace lava {
namespace {

/// A datum name as people write it: "NAVD 88", "navd88" and "NAVD88" are one.
std::string datumKey(const std::string& d) {
  std::string k;
  for (char c : d)
    if (!std::isspace(static_cast<unsigned char>(c)) && c != '_' && c != '-')
      k += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return k;
}

std::string describe(const RasterGeometry& g) {
  std::ostringstream s;
  s.precision(4);
  s << g.cols << " x " << g.rows << " cells of " << g.dx << " m";
  return s.str();
}

void applyVerticalDatum(IncomingMap& map, const TerrainCrsOptions& o, std::string& note) {
  if (map.vertical_datum.empty() || o.vertical_datum.empty()) return;
  if (datumKey(map.vertical_datum) == datumKey(o.vertical_datum)) return;
  if (!std::isfinite(o.vertical_offset))
    throw InputError("the map's vertical datum '" + map.vertical_datum + "' differs from the DEM's '" +
                     o.vertical_datum + "' (~terrain/vertical_datum), and no ~terrain/vertical_offset [m] is given "
                     "to convert it");
  for (double& z : map.grid.data) z += o.vertical_offset;
  note = "vertical datum " + map.vertical_datum + " -> " + o.vertical_datum + ": " + numberText(o.vertical_offset) +
         " m added";
}

/// The DEM cells that `e` (in the DEM's CRS) touches, as a sub-grid of `dem`; cols = 0 when it misses the DEM.
RasterGeometry cellsUnder(const Extent& e, const RasterGeometry& dem) {
  RasterGeometry w = dem;
  const int c0 = std::max(0, static_cast<int>(std::floor((e.x_min - dem.x_min) / dem.dx)));
  const int c1 = std::min(dem.cols, static_cast<int>(std::ceil((e.x_max - dem.x_min) / dem.dx)));
  const int r0 = std::max(0, static_cast<int>(std::floor((dem.y_max - e.y_max) / dem.dy)));
  const int r1 = std::min(dem.rows, static_cast<int>(std::ceil((dem.y_max - e.y_min) / dem.dy)));
  if (c1 <= c0 || r1 <= r0 || !(e.x_max > dem.x_min && e.x_min < dem.xMax() && e.y_max > dem.yMin() &&
                                e.y_min < dem.y_max)) {
    w.cols = w.rows = 0;
    return w;
  }
  w.x_min = dem.x_min + c0 * dem.dx;
  w.y_max = dem.y_max - r0 * dem.dy;
  w.cols = c1 - c0;
  w.rows = r1 - r0;
  return w;
}

}  // namespace

PlacedMap placeMap(IncomingMap map, const RasterGeometry& dem, const TerrainCrsOptions& o) {
  if (map.replace && map.patch) throw InputError("a map cannot be meant both as a replacement and as a patch");
  PlacedMap out;
  applyVerticalDatum(map, o, out.note);
  const auto addNote = [&](const std::string& n) { out.note += (out.note.empty() ? "" : "; ") + n; };
  const MapRole asIs = map.replace ? MapRole::Replacement : map.patch ? MapRole::Patch : MapRole::Auto;
  Grid<double>& g = map.grid;

  if (g.geo.crs.empty()) {
    if (!o.assume_dem_crs)
      throw InputError("the map names no CRS (crs is empty): name it (\"EPSG:n\" or WKT), or set "
                       "~terrain/assume_dem_crs to take the DEM's");
    g.geo.crs = dem.crs;
    out.grid = std::move(g);
    out.role = asIs;
    return out;
  }
  const Crs map_crs = Crs::parse(g.geo.crs);  // an invalid string is refused here, by its text
  if (dem.crs.empty())
    throw InputError("the map is in '" + map_crs.name() + "' but the DEM names no CRS, so the map cannot be placed "
                     "on it: send maps without crs (with ~terrain/assume_dem_crs), or load a DEM with a CRS");
  const Crs dem_crs = Crs::parse(dem.crs);
  if (map_crs.sameAs(dem_crs)) {
    g.geo.crs = dem.crs;
    out.grid = std::move(g);
    out.role = asIs;
    return out;
  }

  // Another CRS: where the map lies in the DEM's, then a warp onto DEM cells (a patch) or onto a grid of its own
  // resolution (a replacement).
  const CrsTransform to_dem(map_crs, dem_crs);
  const Extent e = transformedExtent(g.geo, to_dem);
  const bool covers_dem = e.x_min <= dem.x_min && e.x_max >= dem.xMax() && e.y_min <= dem.yMin() &&
                          e.y_max >= dem.y_max;
  const std::string from = map_crs.name() + (map_crs.isGeographic() ? ", in degrees" : "");
  if (map.replace || (covers_dem && !map.patch)) {
    RasterGeometry target = suggestedWarpGrid(g.geo, dem_crs);
    target.crs = dem.crs;
    if (static_cast<double>(target.size()) > 4.0 * static_cast<double>(g.geo.size()) + 1e6)
      throw InputError("the map in '" + from + "' would become " + describe(target) + " in '" + dem_crs.name() +
                       "': is its extent right?");
    out.grid = warpGrid(g, target);
    out.role = MapRole::Replacement;
    addNote("warped from " + from + " to " + dem_crs.name() + ", " + describe(target));
    return out;
  }
  RasterGeometry window = cellsUnder(e, dem);
  if (window.cols == 0)
    throw InputError("the map (in " + from + ") lies at x " + numberText(e.x_min) + " .. " + numberText(e.x_max) + ", y " +
                     numberText(e.y_min) + " .. " + numberText(e.y_max) + " in " + dem_crs.name() +
                     ", off the terrain (x " + numberText(dem.x_min) + " .. " + numberText(dem.xMax()) + ", y " + numberText(dem.yMin()) +
                     " .. " + numberText(dem.y_max) + "): it is no patch of it, and a map meant to replace the terrain "
                     "must say so (replace: true)");
  window.crs = dem.crs;
  out.grid = warpGrid(g, window);
  out.role = MapRole::Patch;
  addNote("warped from " + from + " onto " + std::to_string(window.cols) + " x " + std::to_string(window.rows) +
          " DEM cells");
  return out;
}

IncomingMap readIncomingRaster(const std::string& path, bool replace, const std::string& vertical_datum) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.empty()) throw InputError("no terrain file named (the path is empty)");
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw InputError("no terrain file '" + path + "': it does not exist on the node's machine");
  if (!fs::is_regular_file(st)) throw InputError("terrain file '" + path + "' is not a regular file");
  std::string unit;
  IncomingMap in;
  in.grid = readRaster(path, &unit);  // GDAL's reason when it cannot read it, by the path
  const double f = elevationUnitMetres(unit);
  if (f == 0.0)
    throw InputError("terrain file '" + path + "': elevation unit '" + unit + "' is neither metres nor feet");
  std::size_t finite = 0;
  for (double& z : in.grid.data)
    if (std::isfinite(z)) {
      z *= f;
      ++finite;
    }
  if (finite == 0) throw InputError("terrain file '" + path + "' holds no finite elevation (all no data)");
  in.replace = replace;
  in.patch = !replace;
  in.vertical_datum = vertical_datum;
  return in;
}

}  // namespace lava
