// The CPU neighbour grid against brute force: every point within the radius exactly once, with the minimum
// image on periodic axes. And the runs of cells both backends' loops walk (core/cell_runs.hpp): they cover a
// window in the order of a loop over its cells one by one, the order the backends' sums depend on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "lava_forecast/core/cell_runs.hpp"
#include "lava_forecast/core/neighbor_grid.hpp"

using namespace lava;

namespace {

struct Case {
  double lx, ly, cell, radius;
  bool px, py;
};

/// The minimum image of a - b on an axis of period L (no wrap when L is 0).
double image(double d, double L) { return L > 0 ? d - L * std::round(d / L) : d; }

void expectBruteForce(const Case& c) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(0.0, c.lx), uy(0.0, c.ly);
  std::vector<double> x(400), y(400);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = 100.0 + ux(rng);
    y[i] = -50.0 + uy(rng);
  }
  Periodicity per;
  per.x = c.px;
  per.y = c.py;
  per.x_min = 100.0;
  per.y_min = -50.0;
  per.lx = c.lx;
  per.ly = c.ly;
  NeighborGrid g;
  g.build(x.data(), y.data(), x.size(), c.cell, per);
  for (std::size_t i = 0; i < x.size(); i += 7) {
    std::vector<int> seen(x.size(), 0);
    g.forEach(x[i], y[i], c.radius, [&](std::uint32_t j, double dx, double dy, double r2) {
      ++seen[j];
      EXPECT_NEAR(dx, image(x[i] - x[j], c.px ? c.lx : 0), 1e-9);
      EXPECT_NEAR(dy, image(y[i] - y[j], c.py ? c.ly : 0), 1e-9);
      EXPECT_NEAR(r2, dx * dx + dy * dy, 1e-9);
    });
    for (std::size_t j = 0; j < x.size(); ++j) {
      const double dx = image(x[i] - x[j], c.px ? c.lx : 0), dy = image(y[i] - y[j], c.py ? c.ly : 0);
      ASSERT_EQ(seen[j], dx * dx + dy * dy < c.radius * c.radius ? 1 : 0) << "point " << j << " from " << i;
    }
  }
}

}  // namespace

TEST(NeighborGrid, BoundedGridFindsExactlyThePointsWithinTheRadius) {
  expectBruteForce({40.0, 30.0, 2.0, 5.0, false, false});
}

TEST(NeighborGrid, PeriodicAxesUseTheMinimumImageAcrossTheWrap) {
  expectBruteForce({40.0, 30.0, 2.0, 5.0, true, true});
  expectBruteForce({40.0, 30.0, 2.0, 5.0, true, false});
}

TEST(NeighborGrid, PeriodShorterThanTheWindowVisitsEveryCellOnce) {
  expectBruteForce({9.0, 30.0, 2.0, 4.4, true, true});  // 4 cells along x, a window of 7
}

TEST(CellRuns, RunsCoverTheWindowInLoopOrderWithItsUnwrappedIndices) {
  // Every window of every axis: concatenating the runs gives the cells a loop over ii = ilo..ihi visits, each
  // with ii = stored + shift (periodic) or the clamped cells (bounded).
  for (int n = 1; n <= 9; ++n)
    for (int periodic = 0; periodic <= 1; ++periodic)
      for (int ci = 0; ci < n; ++ci)
        for (int r = 0; 2 * r + 1 <= (periodic ? n : 2 * n + 1); ++r) {
          std::vector<int> want, got;
          for (int ii = ci - r; ii <= ci + r; ++ii)
            if (periodic || (ii >= 0 && ii < n)) want.push_back(ii);
          for (int k = 0; k < 2; ++k) {
            const CellRun run = rowRun(k, ci - r, ci + r, n, periodic);
            for (int i = run.first; i <= run.last; ++i) {
              ASSERT_GE(i, 0);
              ASSERT_LT(i, n);
              got.push_back(i + run.shift);
            }
          }
          ASSERT_EQ(got, want) << "n " << n << " periodic " << periodic << " cell " << ci << " radius " << r;
        }
}

TEST(NeighborGrid, AListReplaysTheSearchThatFoundItExactly) {
  // The CPU solver records each particle's neighbours in its thickness pass and replays them in the gradient
  // passes and the sweeps' couplings: the same points, in the same order, with the same bits of dx, dy and r2.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 30.0);
  std::vector<double> x(300), y(300);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = 562000.0 + u(rng);
    y[i] = 5120000.0 + u(rng);
  }
  for (bool periodic : {false, true}) {
    Periodicity per;
    per.x = per.y = periodic;
    per.x_min = 562000.0;
    per.y_min = 5120000.0;
    per.lx = per.ly = 30.0;
    NeighborGrid g;
    g.build(x.data(), y.data(), x.size(), 2.0, per);
    for (std::size_t i = 0; i < x.size(); i += 13) {
      struct Call {
        std::uint32_t j;
        double dx, dy, r2;
      };
      std::vector<Call> searched, replayed;
      std::vector<std::uint32_t> list;
      g.forEach(x[i], y[i], 4.0, [&](std::uint32_t j, double dx, double dy, double r2) {
        searched.push_back({j, dx, dy, r2});
        list.push_back(j);
      });
      g.forEachOf(x[i], y[i], list.data(), list.size(), [&](std::uint32_t j, double dx, double dy, double r2) {
        replayed.push_back({j, dx, dy, r2});
      });
      ASSERT_EQ(searched.size(), replayed.size());
      ASSERT_FALSE(searched.empty());
      for (std::size_t k = 0; k < searched.size(); ++k) {
        EXPECT_EQ(searched[k].j, replayed[k].j);
        EXPECT_EQ(searched[k].dx, replayed[k].dx);
        EXPECT_EQ(searched[k].dy, replayed[k].dy);
        EXPECT_EQ(searched[k].r2, replayed[k].r2);
      }
    }
  }
}
