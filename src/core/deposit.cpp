#include "lava_forecast/core/deposit.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "lava_forecast/core/sph_kernel.hpp"

namespace lava {

namespace {

/// Cells whose centre lies within kCoverRatio sqrt(V_i/h_i) of some particle i, or that hold a particle: where the
/// lava is, as far as the particles resolve it.
std::vector<char> coveredCells(const ParticleSet& p, const RasterGeometry& geo) {
  std::vector<char> covered(geo.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int c0 = geo.colOf(p.x[i]), r0 = geo.rowOf(p.y[i]);
    if (c0 >= 0 && c0 < geo.cols && r0 >= 0 && r0 < geo.rows) covered[static_cast<std::size_t>(r0) * geo.cols + c0] = 1;
    if (!(p.h[i] > 0)) continue;
    const double rc = kCoverRatio * std::sqrt(p.volume[i] / p.h[i]);
    const int nc = static_cast<int>(std::ceil(rc / geo.dx)) + 1, nr = static_cast<int>(std::ceil(rc / geo.dy)) + 1;
    for (int r = std::max(0, r0 - nr); r <= std::min(geo.rows - 1, r0 + nr); ++r)
      for (int c = std::max(0, c0 - nc); c <= std::min(geo.cols - 1, c0 + nc); ++c)
        if (std::hypot(geo.cellCentreX(c) - p.x[i], geo.cellCentreY(r) - p.y[i]) <= rc)
          covered[static_cast<std::size_t>(r) * geo.cols + c] = 1;
  }
  return covered;
}

}  // namespace

void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume) {
  cell_volume.resize(geo.size(), 0.0);
  const std::vector<char> covered = coveredCells(p, geo);
  std::vector<std::pair<std::size_t, double>> w;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = p.x[i], y = p.y[i];
    const double R = p.support[i] > 0 ? p.support[i] : default_support;
    const int rc = static_cast<int>(std::ceil(R / geo.dx)) + 1, rr = static_cast<int>(std::ceil(R / geo.dy)) + 1;
    const int c0 = geo.colOf(x), r0 = geo.rowOf(y);
    w.clear();
    double sum = 0.0;
    for (int r = std::max(0, r0 - rr); r <= std::min(geo.rows - 1, r0 + rr); ++r) {
      for (int c = std::max(0, c0 - rc); c <= std::min(geo.cols - 1, c0 + rc); ++c) {
        const std::size_t cell = static_cast<std::size_t>(r) * geo.cols + c;
        const double cx = geo.cellCentreX(c), cy = geo.cellCentreY(r);
        const double wk = wendland::value(std::hypot(cx - x, cy - y), R);
        if (wk <= 0 || !covered[cell] || !terrain.valid(cx, cy)) continue;
        w.emplace_back(cell, wk);
        sum += wk;
      }
    }
    if (sum > 0) {
      for (const auto& [cell, wk] : w) cell_volume[cell] += p.volume[i] * (wk / sum);
    } else if (c0 >= 0 && c0 < geo.cols && r0 >= 0 && r0 < geo.rows) {
      cell_volume[static_cast<std::size_t>(r0) * geo.cols + c0] += p.volume[i];  // kernel smaller than a cell
    }
  }
}

}  // namespace lava
