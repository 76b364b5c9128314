#include "lava_forecast/core/deposit.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "lava_forecast/core/sph_kernel.hpp"

namespace lava {

namespace {

/// Cells beyond a point's own whose centre can lie within r of it, along an axis of cells d wide: a centre k cells
/// away is more than (k - 1/2) d from any point of the cell, so k < r/d + 1/2, with a cell to spare.
int cellReach(double r, double d) { return static_cast<int>(std::ceil(r / d + 0.5)); }

double distance(double dx, double dy) { return std::sqrt(dx * dx + dy * dy); }

/// Reach of particle i's deposit beyond its own cell, in columns and rows: its thickness kernel and its cover
/// radius, as the loops below visit them.
std::pair<int, int> reachOf(const ParticleSet& p, std::size_t i, double default_support, const RasterGeometry& geo) {
  double r = p.support[i] > 0 ? p.support[i] : default_support;
  if (p.h[i] > 0) r = std::max(r, kCoverRatio * std::sqrt(p.volume[i] / p.h[i]));
  return {cellReach(r, geo.dx), cellReach(r, geo.dy)};
}

/// Cells of `w` whose centre lies within kCoverRatio sqrt(V_i/h_i) of some particle i, or that hold a particle:
/// where the lava is, as far as the particles resolve it.
std::vector<char> coveredCells(const ParticleSet& p, const RasterGeometry& geo, const CellWindow& w) {
  std::vector<char> covered(w.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int c0 = geo.colOf(p.x[i]), r0 = geo.rowOf(p.y[i]);
    if (w.contains(r0, c0)) covered[w.at(r0, c0)] = 1;
    if (!(p.h[i] > 0)) continue;
    const double rc = kCoverRatio * std::sqrt(p.volume[i] / p.h[i]);
    const int nc = cellReach(rc, geo.dx), nr = cellReach(rc, geo.dy);
    for (int r = std::max(w.row0, r0 - nr); r <= std::min(w.row0 + w.rows - 1, r0 + nr); ++r)
      for (int c = std::max(w.col0, c0 - nc); c <= std::min(w.col0 + w.cols - 1, c0 + nc); ++c)
        if (distance(geo.cellCentreX(c) - p.x[i], geo.cellCentreY(r) - p.y[i]) <= rc) covered[w.at(r, c)] = 1;
  }
  return covered;
}

}  // namespace

CellWindow CellWindow::with(int r, int c) const {
  if (size() == 0) return {r, c, 1, 1};
  const int r1 = std::max(row0 + rows, r + 1), c1 = std::max(col0 + cols, c + 1);
  CellWindow w;
  w.row0 = std::min(row0, r);
  w.col0 = std::min(col0, c);
  w.rows = r1 - w.row0;
  w.cols = c1 - w.col0;
  return w;
}

CellWindow depositWindow(const ParticleSet& p, double default_support, const RasterGeometry& geo) {
  int rlo = geo.rows, rhi = -1, clo = geo.cols, chi = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto [nc, nr] = reachOf(p, i, default_support, geo);
    const int c0 = geo.colOf(p.x[i]), r0 = geo.rowOf(p.y[i]);
    const int a = std::max(0, r0 - nr), b = std::min(geo.rows - 1, r0 + nr);
    const int l = std::max(0, c0 - nc), u = std::min(geo.cols - 1, c0 + nc);
    if (a > b || l > u) continue;  // off the raster
    rlo = std::min(rlo, a);
    rhi = std::max(rhi, b);
    clo = std::min(clo, l);
    chi = std::max(chi, u);
  }
  if (rhi < 0) return {};
  return {rlo, clo, rhi - rlo + 1, chi - clo + 1};
}

void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume) {
  depositParticles(p, default_support, terrain, geo, CellWindow::whole(geo), cell_volume);
}

void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, const CellWindow& win, std::vector<double>& cell_volume) {
  cell_volume.resize(win.size(), 0.0);
  const std::vector<char> covered = coveredCells(p, geo, win);
  std::vector<std::pair<std::size_t, double>> w;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = p.x[i], y = p.y[i];
    const double R = p.support[i] > 0 ? p.support[i] : default_support;
    const int rc = cellReach(R, geo.dx), rr = cellReach(R, geo.dy);
    const int c0 = geo.colOf(x), r0 = geo.rowOf(y);
    w.clear();
    double sum = 0.0;
    for (int r = std::max(win.row0, r0 - rr); r <= std::min(win.row0 + win.rows - 1, r0 + rr); ++r) {
      for (int c = std::max(win.col0, c0 - rc); c <= std::min(win.col0 + win.cols - 1, c0 + rc); ++c) {
        const std::size_t cell = win.at(r, c);
        const double cx = geo.cellCentreX(c), cy = geo.cellCentreY(r);
        const double wk = wendland::value(distance(cx - x, cy - y), R);
        if (wk <= 0 || !covered[cell] || !terrain.valid(cx, cy)) continue;
        w.emplace_back(cell, wk);
        sum += wk;
      }
    }
    if (sum > 0) {
      for (const auto& [cell, wk] : w) cell_volume[cell] += p.volume[i] * (wk / sum);
    } else if (win.contains(r0, c0)) {
      cell_volume[win.at(r0, c0)] += p.volume[i];  // kernel smaller than a cell
    }
  }
}

}  // namespace lava
