#include "lava_forecast/core/deposit.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "lava_forecast/core/sph_kernel.hpp"

namespace lava {

void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume) {
  cell_volume.resize(geo.size(), 0.0);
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
        const double cx = geo.cellCentreX(c), cy = geo.cellCentreY(r);
        const double wk = wendland::value(std::hypot(cx - x, cy - y), R);
        if (wk <= 0 || !terrain.valid(cx, cy)) continue;
        w.emplace_back(static_cast<std::size_t>(r) * geo.cols + c, wk);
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
