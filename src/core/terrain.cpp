#include "lava_forecast/core/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lava {

Terrain::Terrain(Grid<double> elevation) : grid_(std::move(elevation)) {
  const RasterGeometry& g = grid_.geo;
  if (g.cols <= 0 || g.rows <= 0) throw InputError("terrain: empty grid");
  if (!(g.dx > 0) || !(g.dy > 0) || !std::isfinite(g.dx) || !std::isfinite(g.dy))
    throw InputError("terrain: cell size must be positive and finite (got " + std::to_string(g.dx) + " x " +
                     std::to_string(g.dy) + " m)");
  if (grid_.data.size() != g.size())
    throw InputError("terrain: " + std::to_string(grid_.data.size()) + " values for a " + std::to_string(g.cols) +
                     " x " + std::to_string(g.rows) + " grid");
  if (!std::isfinite(g.x_min) || !std::isfinite(g.y_max)) throw InputError("terrain: origin is not finite");
  min_z_ = std::numeric_limits<double>::max();
  max_z_ = -min_z_;
  for (double& z : grid_.data) {
    if (!std::isfinite(z)) {
      z = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    ++valid_cells_;
    min_z_ = std::min(min_z_, z);
    max_z_ = std::max(max_z_, z);
  }
  if (valid_cells_ == 0) throw InputError("terrain: no cell has finite elevation");
}

Vec2 Terrain::wrap(Vec2 p) const {
  const RasterGeometry& g = grid_.geo;
  if (periodic_x_) {
    const double L = g.cols * g.dx;
    p.x = g.x_min + (p.x - g.x_min) - L * std::floor((p.x - g.x_min) / L);
  }
  if (periodic_y_) {
    const double L = g.rows * g.dy;
    const double ymin = g.yMin();
    p.y = ymin + (p.y - ymin) - L * std::floor((p.y - ymin) / L);
  }
  return p;
}

bool Terrain::valid(double x, double y) const {
  const Vec2 p = wrap({x, y});
  const RasterGeometry& g = grid_.geo;
  if (!(p.x >= g.x_min && p.x < g.xMax() && p.y > g.yMin() && p.y <= g.y_max)) return false;
  const int c = std::min(g.colOf(p.x), g.cols - 1), r = std::min(g.rowOf(p.y), g.rows - 1);
  return !std::isnan(grid_.at(c, r));
}

bool Terrain::stencil(double x, double y, double v[4], double& tx, double& ty) const {
  const Vec2 p = wrap({x, y});
  const RasterGeometry& g = grid_.geo;
  if (!(p.x >= g.x_min && p.x < g.xMax() && p.y > g.yMin() && p.y <= g.y_max)) return false;
  const int cc = std::min(g.colOf(p.x), g.cols - 1), cr = std::min(g.rowOf(p.y), g.rows - 1);
  const double own = grid_.at(cc, cr);
  if (std::isnan(own)) return false;
  // Cell-centre coordinates; outside the outer half cells the interpolant is extrapolated linearly.
  const double fx = (p.x - g.x_min) / g.dx - 0.5, fy = (g.y_max - p.y) / g.dy - 0.5;
  int i0 = static_cast<int>(std::floor(fx)), j0 = static_cast<int>(std::floor(fy));
  auto pick = [&](int i, int j) {
    if (periodic_x_) i = (i % g.cols + g.cols) % g.cols;
    if (periodic_y_) j = (j % g.rows + g.rows) % g.rows;
    i = std::clamp(i, 0, g.cols - 1);
    j = std::clamp(j, 0, g.rows - 1);
    const double z = grid_.at(i, j);
    return std::isnan(z) ? own : z;
  };
  if (!periodic_x_) i0 = std::clamp(i0, 0, std::max(0, g.cols - 2));
  if (!periodic_y_) j0 = std::clamp(j0, 0, std::max(0, g.rows - 2));
  tx = g.cols > 1 || periodic_x_ ? fx - i0 : 0.0;
  ty = g.rows > 1 || periodic_y_ ? fy - j0 : 0.0;
  v[0] = pick(i0, j0);
  v[1] = pick(i0 + 1, j0);
  v[2] = pick(i0, j0 + 1);
  v[3] = pick(i0 + 1, j0 + 1);
  return true;
}

double Terrain::height(double x, double y) const {
  double v[4], tx, ty;
  if (!stencil(x, y, v, tx, ty)) return std::numeric_limits<double>::quiet_NaN();
  return (v[0] * (1 - tx) + v[1] * tx) * (1 - ty) + (v[2] * (1 - tx) + v[3] * tx) * ty;
}

Vec2 Terrain::gradient(double x, double y) const {
  double v[4], tx, ty;
  if (!stencil(x, y, v, tx, ty)) return {0.0, 0.0};
  const RasterGeometry& g = grid_.geo;
  const double dzdx = ((v[1] - v[0]) * (1 - ty) + (v[3] - v[2]) * ty) / g.dx;
  const double dzdrow = ((v[2] - v[0]) * (1 - tx) + (v[3] - v[1]) * tx) / g.dy;
  return {dzdx, -dzdrow};  // rows run southwards
}

}  // namespace lava
