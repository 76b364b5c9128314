#include "lava_forecast/core/neighbor_grid.hpp"

#include <algorithm>
#include <limits>

namespace lava {

namespace {
int clampIndex(double v, int n) {
  if (!(v > 0)) return 0;  // also NaN
  return v >= n - 1 ? n - 1 : static_cast<int>(v);
}
}  // namespace

int NeighborGrid::cellX(double x) const {
  const double v = std::floor((x - x0_) / wx_);
  if (per_.x) {
    int i = static_cast<int>(v) % nx_;
    return i < 0 ? i + nx_ : i;
  }
  return clampIndex(v, nx_);
}

int NeighborGrid::cellY(double y) const {
  const double v = std::floor((y - y0_) / wy_);
  if (per_.y) {
    int j = static_cast<int>(v) % ny_;
    return j < 0 ? j + ny_ : j;
  }
  return clampIndex(v, ny_);
}

void NeighborGrid::build(const double* x, const double* y, std::size_t n, double cell, const Periodicity& per) {
  xs_ = x;
  ys_ = y;
  n_ = n;
  per_ = per;
  if (n == 0) return;
  double xmin = std::numeric_limits<double>::max(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (std::size_t i = 0; i < n; ++i) {
    xmin = std::min(xmin, x[i]); xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]); ymax = std::max(ymax, y[i]);
  }
  // Bound the cell count so a few far-flung particles cannot blow up memory: cells grow instead.
  const double max_cells = 4.0 * static_cast<double>(n) + 1024.0;
  auto axis = [&](bool periodic, double lo, double hi, double period, double& origin, double& width, int& count) {
    if (periodic) {
      origin = lo;
      count = std::max(1, static_cast<int>(std::floor(period / cell)));
      width = period / count;
    } else {
      origin = lo;
      count = std::max(1, static_cast<int>(std::floor((hi - lo) / cell)) + 1);
      width = cell;
    }
  };
  axis(per.x, per.x ? per.x_min : xmin, xmax, per.lx, x0_, wx_, nx_);
  axis(per.y, per.y ? per.y_min : ymin, ymax, per.ly, y0_, wy_, ny_);
  while (static_cast<double>(nx_) * ny_ > max_cells) {
    cell *= 2.0;
    axis(per.x, per.x ? per.x_min : xmin, xmax, per.lx, x0_, wx_, nx_);
    axis(per.y, per.y ? per.y_min : ymin, ymax, per.ly, y0_, wy_, ny_);
  }
  const std::size_t ncell = static_cast<std::size_t>(nx_) * ny_;
  start_.assign(ncell + 1, 0);
  key_.resize(n);
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    key_[i] = static_cast<std::uint32_t>(static_cast<std::size_t>(cellY(y[i])) * nx_ + cellX(x[i]));
    ++start_[key_[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[fill[key_[i]]++] = static_cast<std::uint32_t>(i);
}

}  // namespace lava
