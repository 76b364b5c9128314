// Uniform cell grid for neighbour search on the CPU (the CUDA backend sorts by the same cell key with CUB).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "lava_forecast/core/cell_runs.hpp"

namespace lava {

/// Bins points into rectangular cells of sides >= `cell` [m]. Along periodic axes the grid tiles the period
/// exactly and distances use the minimum image (valid for radii up to half the period).
/// Which axes wrap, and the period box [m].
struct Periodicity {
  bool x = false, y = false;
  double x_min = 0, y_min = 0, lx = 0, ly = 0;
};

class NeighborGrid {
 public:
  using Periodicity = lava::Periodicity;

  /// Rebuilds from n points; the arrays must outlive the queries. O(n) counting sort.
  void build(const double* x, const double* y, std::size_t n, double cell, const Periodicity& per = {});

  /// Calls f(j, dx, dy, r2) for every point j with r2 = |p - x_j|^2 < radius^2, where (dx, dy) = p - x_j.
  template <class F>
  void forEach(double px, double py, double radius, F&& f) const {
    if (n_ == 0) return;
    const int rx = static_cast<int>(std::ceil(radius / wx_)), ry = static_cast<int>(std::ceil(radius / wy_));
    const int ci = cellX(px), cj = cellY(py);
    const double r2max = radius * radius;
    // Along a periodic axis shorter than the stencil every cell is visited exactly once.
    const bool all_y = per_.y && 2 * ry + 1 > ny_, all_x = per_.x && 2 * rx + 1 > nx_;
    const int jlo = all_y ? 0 : cj - ry, jhi = all_y ? ny_ - 1 : cj + ry;
    const int ilo = all_x ? 0 : ci - rx, ihi = all_x ? nx_ - 1 : ci + rx;
    for (int jj = jlo; jj <= jhi; ++jj) {
      int j = jj;
      if (per_.y) { j %= ny_; if (j < 0) j += ny_; } else if (j < 0 || j >= ny_) continue;
      const std::size_t row = static_cast<std::size_t>(j) * nx_;
      for (int k = 0; k < 2; ++k) {  // the row's cells, one range of the cell order per run (cell_runs.hpp)
        const CellRun run = rowRun(k, ilo, ihi, nx_, per_.x && !all_x);
        if (run.first > run.last) continue;
        const std::uint32_t s1 = start_[row + run.last + 1];
        for (std::uint32_t s = start_[row + run.first]; s < s1; ++s) {
          const std::uint32_t q = order_[s];
          double dx, dy;
          offset(px, py, q, dx, dy);
          const double r2 = dx * dx + dy * dy;
          if (r2 < r2max) f(q, dx, dy, r2);
        }
      }
    }
  }

  /// Calls f(j, dx, dy, r2) for the points js[0..count), with (dx, dy) and r2 as forEach gives them: a list
  /// forEach found for the same point replays its calls, in its order, without the search.
  template <class F>
  void forEachOf(double px, double py, const std::uint32_t* js, std::size_t count, F&& f) const {
    for (std::size_t m = 0; m < count; ++m) {
      double dx, dy;
      offset(px, py, js[m], dx, dy);
      f(js[m], dx, dy, dx * dx + dy * dy);
    }
  }

  std::size_t size() const { return n_; }

 private:
  /// p - x_k [m], the minimum image on periodic axes.
  void offset(double px, double py, std::uint32_t k, double& dx, double& dy) const {
    dx = px - xs_[k];
    dy = py - ys_[k];
    if (per_.x) dx -= per_.lx * std::round(dx / per_.lx);
    if (per_.y) dy -= per_.ly * std::round(dy / per_.ly);
  }
  int cellX(double x) const;
  int cellY(double y) const;

  std::size_t n_ = 0;
  double wx_ = 1.0, wy_ = 1.0, x0_ = 0.0, y0_ = 0.0;
  int nx_ = 0, ny_ = 0;
  Periodicity per_;
  const double* xs_ = nullptr;
  const double* ys_ = nullptr;
  std::vector<std::uint32_t> start_, order_, key_;
};

}  // namespace lava
