#include "lava_forecast/core/terrain_update.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "lava_forecast/core/types.hpp"

namespace lava {

bool overlaps(const RasterGeometry& a, const RasterGeometry& b) {
  return std::min(a.xMax(), b.xMax()) > std::max(a.x_min, b.x_min) &&
         std::min(a.y_max, b.y_max) > std::max(a.yMin(), b.yMin());
}

bool covers(const RasterGeometry& o, const RasterGeometry& i) {
  return o.x_min <= i.x_min && o.xMax() >= i.xMax() && o.yMin() <= i.yMin() && o.y_max >= i.y_max;
}

namespace {
/// A fractional cell position within a millionth of a cell of a whole one, as that whole one. A base centre on a
/// patch centre (aligned grids, up to the rounding of x_min + (c + 0.5) dx) then takes that centre alone: left at
/// 5.9999999, a NaN neighbour at 6 would drop out of the renormalised weights and hand it the value of cell 5.
double snapped(double f) {
  const double w = std::round(f);
  return std::abs(f - w) < 1e-6 ? w : f;
}
}  // namespace

double sampleBilinear(const Grid<double>& g, double x, double y) {
  const RasterGeometry& p = g.geo;
  if (!(x > p.x_min && x < p.xMax() && y > p.yMin() && y < p.y_max)) return std::nan("");
  // Fractional row and column, measured between cell centres, clamped at the edges.
  const double fr = std::clamp(snapped((p.y_max - y) / p.dy - 0.5), 0.0, p.rows - 1.0);
  const double fc = std::clamp(snapped((x - p.x_min) / p.dx - 0.5), 0.0, p.cols - 1.0);
  const int r0 = std::min(static_cast<int>(std::floor(fr)), p.rows - 1), r1 = std::min(r0 + 1, p.rows - 1);
  const int c0 = std::min(static_cast<int>(std::floor(fc)), p.cols - 1), c1 = std::min(c0 + 1, p.cols - 1);
  const double wx = fc - c0, wy = fr - r0;
  const double v[4] = {g.at(c0, r0), g.at(c1, r0), g.at(c0, r1), g.at(c1, r1)};
  const double w[4] = {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy};
  double sum = 0, wsum = 0;
  for (int k = 0; k < 4; ++k) {
    if (std::isnan(v[k]) || w[k] <= 0) continue;
    sum += w[k] * v[k];
    wsum += w[k];
  }
  return wsum > 0 ? sum / wsum : std::nan("");
}

Grid<double> patchGrid(const Grid<double>& base, const Grid<double>& patch, std::size_t* changed) {
  Grid<double> out = base;
  const RasterGeometry& b = base.geo;
  std::size_t n = 0;
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.cols; ++c) {
      const double v = sampleBilinear(patch, b.cellCentreX(c), b.cellCentreY(r));
      if (std::isnan(v)) continue;  // off the patch, or no finite patch value with weight here: the base value stays
      out.at(c, r) = v;
      ++n;
    }
  if (changed) *changed = n;
  return out;
}

namespace {
std::string extent(const RasterGeometry& g) {
  std::ostringstream s;
  s.precision(10);
  s << "x " << g.x_min << " .. " << g.xMax() << ", y " << g.yMin() << " .. " << g.y_max;
  return s.str();
}
}  // namespace

TerrainUpdate terrainAfter(const Terrain& current, Grid<double> z, MapRole role) {
  const RasterGeometry& cur = current.geometry();
  TerrainUpdate u;
  if (role != MapRole::Replacement && !overlaps(cur, z.geo))
    throw InputError("the map (" + extent(z.geo) + ") does not overlap the terrain (" + extent(cur) +
                     "): it is no patch of it, and a map meant to replace the terrain must say so (replace: true)");
  const bool patch = role == MapRole::Patch || (role == MapRole::Auto && !covers(z.geo, cur));
  if (patch) {
    std::size_t changed = 0;
    u.terrain = std::make_shared<const Terrain>(patchGrid(current.elevation(), z, &changed));
    u.what = "patch of " + std::to_string(z.geo.cols) + " x " + std::to_string(z.geo.rows) + " cells updated " +
             std::to_string(changed) + " cells";
  } else {
    if (z.geo.crs.empty()) z.geo.crs = cur.crs;
    u.terrain = std::make_shared<const Terrain>(std::move(z));
    const RasterGeometry& g = u.terrain->geometry();
    std::ostringstream dx;
    dx << g.dx;
    u.what = "replaced by a " + std::to_string(g.cols) + " x " + std::to_string(g.rows) + " grid of " + dx.str() + " m";
  }
  return u;
}

}  // namespace lava
