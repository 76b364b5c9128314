// The finite-volume reference on the DEM grid (validation/grid_lubrication) against the closed forms of
// docs/physics.md C: Huppert's currents, a lake at rest to the bit, a filling bowl, and a volume budget with outflow.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/validation/cases.hpp"
#include "lava_forecast/validation/grid_lubrication.hpp"
#include "lava_forecast/validation/reference_solutions.hpp"

using namespace lava;
using namespace lava::validation;

namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

std::shared_ptr<Terrain> flat(int cols, int rows, double cell, double x0, double y0) {
  return analyticTerrain(cols, rows, cell, x0, y0, [](double, double) { return 0.0; });
}

/// sqrt(<r^2> / m2) [m] of the lava on the grid about (cx, cy), each cell's own second moment included.
double momentFront(const Grid<double>& h, double cx, double cy, double m2) {
  double m = 0, v = 0;
  for (int r = 0; r < h.geo.rows; ++r)
    for (int c = 0; c < h.geo.cols; ++c) {
      const double hh = h.at(c, r);
      if (!(hh > 0)) continue;
      const double x = h.geo.cellCentreX(c) - cx, y = h.geo.cellCentreY(r) - cy;
      m += hh * (x * x + y * y + (h.geo.dx * h.geo.dx + h.geo.dy * h.geo.dy) / 12);
      v += hh;
    }
  return std::sqrt(m / v / m2);
}

double volume(const Grid<double>& h) {
  double v = 0;
  for (double x : h.data)
    if (!std::isnan(x)) v += x;
  return v * h.geo.cellArea();
}

}  // namespace

TEST(GridLubrication, HuppertConstantVolumeFrontConvergesUnderRefinement) {
  // 1000 m3 released on Huppert's similarity profile (docs/physics.md C1) at r_N = 20 m, spread to r_N = 30 m on a
  // flat 120 m square of 4 m DEM cells, refined 1, 2 and 4 times.
  const LavaProperties lava;
  const double c = lava.mobility(), V = 1000;
  const SimilarityCurrent ref(Geometry::Axisymmetric, 0.0);
  const double t0 = std::pow(20 / (ref.eta() * std::pow(c * V * V * V, 0.125)), 8.0), t1 = std::pow(1.5, 8) * t0;
  const double r1 = ref.front(c, V, t1);
  ASSERT_NEAR(r1, 30.0, 1e-9);
  auto dem = flat(30, 30, 4.0, -60, -60);
  std::vector<double> front_err, profile_err;
  for (int refine : {1, 2, 4}) {
    GridLubrication g(dem, refine, lava, {});
    Grid<double> h0(g.geometry());
    for (int r = 0; r < h0.geo.rows; ++r)
      for (int cc = 0; cc < h0.geo.cols; ++cc) {  // cell averages over 4 x 4 points
        double s = 0;
        for (int j = 0; j < 4; ++j)
          for (int i = 0; i < 4; ++i)
            s += ref.thickness(c, V, t0,
                               std::hypot(h0.geo.x_min + (cc + (i + 0.5) / 4) * h0.geo.dx,
                                          h0.geo.y_max - (r + (j + 0.5) / 4) * h0.geo.dy));
        h0.at(cc, r) = s / 16;
      }
    const double scale = V / volume(h0);
    for (double& x : h0.data) x *= scale;
    g.setThickness(h0);
    const auto w = Clock::now();
    g.advance(t1 - t0);  // the solver's clock starts at 0
    const double wall = seconds(w);
    const Grid<double> h = g.thickness();
    double l1 = 0;
    for (int r = 0; r < h.geo.rows; ++r)
      for (int cc = 0; cc < h.geo.cols; ++cc)
        l1 += std::abs(h.at(cc, r) - ref.thickness(c, V, t1, std::hypot(h.geo.cellCentreX(cc), h.geo.cellCentreY(r))));
    front_err.push_back(std::abs(momentFront(h, 0, 0, ref.secondMomentRatio()) / r1 - 1));
    profile_err.push_back(l1 * h.geo.cellArea() / V);
    std::printf("refine %d (%.0f m cells): moment front error %.4f%%, L1 thickness error / V %.4f, %zu steps, %.2f s\n",
                refine, h.geo.dx, 100 * front_err.back(), profile_err.back(), g.steps(), wall);
    EXPECT_LT(g.budget().relativeError(), 1e-12);
    EXPECT_EQ(g.limitedOutflows(), 0u);
  }
  EXPECT_LT(front_err[0], 0.025);
  EXPECT_LT(front_err[2], 0.004);
  EXPECT_LT(front_err[1], 0.6 * front_err[0]);
  EXPECT_LT(front_err[2], 0.6 * front_err[1]);
  EXPECT_LT(profile_err[1], 0.7 * profile_err[0]);
  EXPECT_LT(profile_err[2], 0.7 * profile_err[1]);
}

TEST(GridLubrication, ConstantFluxCurrentFollowsHuppertFrontAndArrival) {
  // Q = 1 m3/s into a 1.5 m disc on a flat plane: r_N = 0.715 (c Q^3)^(1/8) t^(1/2) (docs/physics.md C1, a = 1).
  const LavaProperties lava;
  const double c = lava.mobility(), Q = 1.0, T = 300;
  const SimilarityCurrent ref(Geometry::Axisymmetric, 1.0);
  auto dem = flat(30, 30, 2.0, -30, -30);
  GridLubrication g(dem, 2, lava, {GridVent{{0.0, 0.0}, RateSchedule::constant(Q), 1.5}}, 0.1);
  const auto w = Clock::now();
  g.advance(T);
  const double wall = seconds(w);
  const Grid<double> h = g.thickness();
  const double rN = ref.front(c, Q, T), got = momentFront(h, 0, 0, ref.secondMomentRatio());
  std::printf("constant flux: moment front %.3f m, similarity %.3f m (%.3f%%), %zu steps, %zu limited, %.2f s\n", got,
              rN, 100 * (got / rN - 1), g.steps(), g.limitedOutflows(), wall);
  EXPECT_NEAR(got / rN, 1.0, 0.01);
  EXPECT_LT(g.budget().relativeError(), 1e-12);
  EXPECT_NEAR(g.budget().erupted, Q * T, 1e-9 * Q * T);
  // Arrival of 0.1 m: h = (Q/c)^(1/4) f(r / r_N(t)) reaches it at r_N(t) = r / xi*, so t = T (r / (xi* rN))^2.
  const double h_scale = std::pow(Q / c, 0.25);
  double lo = 0, hi = 1;  // f decreases: find xi* with f(xi*) = 0.1 / h_scale
  for (int k = 0; k < 60; ++k) (ref.f(0.5 * (lo + hi)) * h_scale > 0.1 ? lo : hi) = 0.5 * (lo + hi);
  const Grid<double> arrival = g.arrivalTime();
  for (double r : {6.0, 10.0, 14.0}) {
    const int col = arrival.geo.colOf(r + 0.25), row = arrival.geo.rowOf(0.25);
    const double x = arrival.geo.cellCentreX(col), y = arrival.geo.cellCentreY(row), rr = std::hypot(x, y);
    const double want = T * std::pow(rr / (lo * rN), 2);
    std::printf("arrival at r = %.2f m: %.2f s, similarity %.2f s\n", rr, arrival.at(col, row), want);
    EXPECT_NEAR(arrival.at(col, row), want, 0.03 * want) << "r " << rr;
  }
}

TEST(GridLubrication, DownAnInclineTheNearSourceBodyApproachesSmiths) {
  // 1 m3/s into a 6 m disc on a 20% incline: 40 m downslope of the vent the centreline thickness tends to
  // Smith's steady body (docs/physics.md C4) as 8 m DEM cells are refined to 4 and 2 m.
  const LavaProperties lava;
  const ListerCurrent smith{lava.mobility(), 1.0, 0.2};
  auto dem = analyticTerrain(60, 20, 8.0, 0, -80, [](double x, double) { return -0.2 * x; });
  std::vector<double> err;
  for (int refine : {1, 2, 4}) {
    GridLubrication g(dem, refine, lava, {GridVent{{20.0, 0.0}, RateSchedule::constant(1.0), 6.0}});
    g.advance(1200);
    const Grid<double> h = g.thickness();
    const int col = h.geo.colOf(60.0 - 1e-9), rn = h.geo.rowOf(1e-9), rs = h.geo.rowOf(-1e-9);
    const double x = h.geo.cellCentreX(col) - 20, got = 0.5 * (h.at(col, rn) + h.at(col, rs));
    err.push_back(std::abs(got / smith.smithThickness(x, 0) - 1));
    std::printf("incline refine %d: h %.4f m at %.1f m downslope, Smith %.4f m (%.1f%%), %zu steps\n", refine, got, x,
                smith.smithThickness(x, 0), 100 * err.back(), g.steps());
    EXPECT_EQ(g.limitedOutflows(), 0u);
  }
  EXPECT_LT(err[2], 0.05);
  EXPECT_LT(err[1], err[0]);
  EXPECT_LT(err[2], err[1]);
}

TEST(GridLubrication, DownASteepDiagonalTheFlowStaysMonotone) {
  // A thin flow down a 50% plane that falls along the diagonal, on 8 and 4 m cells (cell Peclet number
  // 3 |grad H| dx / h above 10): without the upwind-biased face thickness and the kinematic-wave limit on the
  // step, the thickness along the flow's axis rippled and the limiter had to stop cells emptying past zero.
  const LavaProperties lava;
  auto dem = analyticTerrain(40, 40, 8.0, 0, 0, [](double x, double y) { return -0.5 * (x + y) / std::sqrt(2.0); });
  for (int refine : {1, 2}) {
    GridLubrication g(dem, refine, lava, {GridVent{{30.0, 30.0}, RateSchedule::constant(1.0), 6.0}});
    g.advance(500);
    const Grid<double> h = g.thickness();
    int maxima = 0;
    double far = 0;
    std::vector<double> axis;  // the thickness along the diagonal through the vent, downslope of it
    for (int c = 0; c < h.geo.cols; ++c) {
      const double x = h.geo.cellCentreX(c);
      if (x < 40) continue;
      axis.push_back(h.at(c, h.geo.rows - 1 - c));
      if (axis.back() > 0.05) far = x;
    }
    for (std::size_t i = 1; i + 1 < axis.size(); ++i)
      maxima += axis[i] > 1e-3 && axis[i] > axis[i - 1] && axis[i] > axis[i + 1];
    std::printf("diagonal refine %d: %d local maxima along the axis, lava to %.0f m, %zu steps\n", refine, maxima,
                far * std::sqrt(2.0), g.steps());
    EXPECT_EQ(maxima, 0);
    EXPECT_GT(far, 80.0);  // the flow went well past the vent
    EXPECT_EQ(g.limitedOutflows(), 0u);
  }
}

TEST(GridLubrication, LakeAtRestInAParaboloidStaysToTheBit) {
  // A lake at S = 2 m in H = r^2 / 64 with an island poking 0.5 m above it. Elevations are multiples of 2^-10 m
  // on 1 m cells at half-integer centres, so the bilinear bed at the refined centres, h = S - H and H + h are all
  // exact and the lake's surface is the same double everywhere.
  auto bowl = [](double x, double y) {
    const double island = std::abs(x - 5) < 1 && std::abs(y) < 1 ? 2.5 : 0.0;
    return std::max(island, std::round((x * x + y * y) / 64 * 1024) / 1024);
  };
  auto dem = analyticTerrain(48, 48, 1.0, -24, -24, bowl);
  const LavaProperties lava;
  GridLubrication g(dem, 2, lava, {});
  const Grid<double> bed = g.bed();
  Grid<double> h0(g.geometry());
  int wet = 0, shore = 0;
  for (std::size_t i = 0; i < h0.data.size(); ++i) {
    h0.data[i] = std::max(0.0, 2.0 - bed.data[i]);
    if (h0.data[i] > 0) {
      ++wet;
      ASSERT_EQ(bed.data[i] + h0.data[i], 2.0) << "cell " << i;
    }
  }
  g.setThickness(h0);
  g.advance(0.5);
  const Grid<double> h = g.thickness();
  for (std::size_t i = 0; i < h.data.size(); ++i) ASSERT_EQ(h.data[i], h0.data[i]) << "cell " << i;
  for (int r = 1; r + 1 < h0.geo.rows; ++r)  // dry cells above the surface beside the lake: the rim and the island
    for (int c = 1; c + 1 < h0.geo.cols; ++c)
      shore += h0.at(c, r) == 0 && bed.at(c, r) > 2.0 &&
               (h0.at(c - 1, r) > 0 || h0.at(c + 1, r) > 0 || h0.at(c, r - 1) > 0 || h0.at(c, r + 1) > 0);
  std::printf("lake at rest: %d wet cells, %d dry shore cells, %zu steps\n", wet, shore, g.steps());
  EXPECT_GT(g.steps(), 1000u);
  EXPECT_GT(wet, 1500);
  EXPECT_GT(shore, 100);
  EXPECT_EQ(g.budget().resident, g.budget().placed);
  EXPECT_EQ(g.limitedOutflows(), 0u);  // the face mobility itself, not the limiter, keeps the dry cells dry
}

TEST(GridLubrication, VentFillsParaboloidToTheLakeLevel) {
  // 628 m3 erupted in 0.5 s into H = r^2 / 100 (R_c = 50 m) sampled on 2 m DEM cells: the lake settles where its
  // volume fills the solver's own bed, which tends to S = sqrt(V / (pi R_c)) = 2 m (docs/physics.md C5) as the DEM is
  // refined. Low viscosity (100 Pa s) makes the lake relax in seconds.
  LavaProperties lava;
  lava.viscosity = 100;
  const double Rc = 50, V = M_PI * Rc * 4, S = paraboloidLakeLevel(V, Rc);
  auto bowl = [&](double cell) {
    const int n = static_cast<int>(40 / cell);
    return analyticTerrain(n, n, cell, -20, -20, [&](double x, double y) { return (x * x + y * y) / (2 * Rc); });
  };
  auto equilibrium = [&](const Grid<double>& bed) {  // the level whose lake over `bed` holds V
    double lo = 0, hi = 4;
    for (int k = 0; k < 60; ++k) {
      const double m = 0.5 * (lo + hi);
      double v = 0;
      for (double z : bed.data) v += std::max(0.0, m - z) * bed.geo.cellArea();
      (v > V ? hi : lo) = m;
    }
    return lo;
  };
  const double eq1 = equilibrium(GridLubrication(bowl(1.0), 1, lava, {}).bed());
  auto dem = bowl(2.0);
  GridLubrication g(dem, 1, lava, {GridVent{{0.0, 0.0}, RateSchedule::constant(V / 0.5, 0.0, 0.5), 2.0}});
  const Grid<double> bed = g.bed();
  const double eq2 = equilibrium(bed);
  std::printf("bowl: lake level of the 2 m DEM %.5f m, of the 1 m DEM %.5f m, closed form %.5f m\n", eq2, eq1, S);
  EXPECT_LT(std::abs(eq2 - S), 1e-3 * S);  // the 2 m cells' quadrature of the bowl's volume
  EXPECT_LT(std::abs(eq1 - S), 0.5 * std::abs(eq2 - S));
  const int cc = bed.geo.colOf(0.01), rc = bed.geo.rowOf(0.01);
  double last = INFINITY;
  const auto w = Clock::now();
  for (double t : {1.0, 2.0, 4.0, 8.0}) {
    g.advance(t);
    const Grid<double> h = g.thickness();
    double smin = INFINITY, smax = -INFINITY;
    for (std::size_t i = 0; i < h.data.size(); ++i)
      if (h.data[i] > 0.05) {
        smin = std::min(smin, bed.data[i] + h.data[i]);
        smax = std::max(smax, bed.data[i] + h.data[i]);
      }
    const double off = std::abs(bed.at(cc, rc) + h.at(cc, rc) - eq2);
    std::printf("t %.0f s: centre level %.6f m, %.1e m off the equilibrium, surface spread %.1e m, %zu steps\n", t,
                bed.at(cc, rc) + h.at(cc, rc), off, smax - smin, g.steps());
    EXPECT_LT(off, 0.5 * last) << "t " << t;
    last = off;
    if (t == 8.0) {
      EXPECT_LT(off, 1e-4);
      EXPECT_LT(smax - smin, 1e-3);
      EXPECT_LT(std::abs(bed.at(cc, rc) + h.at(cc, rc) - S), 1e-3 * S);
    }
  }
  std::printf("bowl: %zu limited, %.2f s\n", g.limitedOutflows(), seconds(w));
  EXPECT_LT(g.budget().relativeError(), 1e-12);
}

TEST(GridLubrication, VolumeConservedWithOutflowAtEdgesAndIntoNodata) {
  // A 20% incline running off the low (east) edge, a nodata block in the flow path.
  auto dem = analyticTerrain(40, 20, 5.0, 0, -50,
                             [](double x, double y) { return x > 90 && x < 110 && y > -12 && y < 0 ? NAN : -0.2 * x; });
  const LavaProperties lava;
  GridLubrication g(dem, 2, lava, {GridVent{{20.0, 0.0}, RateSchedule::constant(5.0, 0.0, 600.0), 3.0}});
  for (double t = 100; t <= 1200; t += 100) {
    g.advance(t);
    ASSERT_LT(g.budget().relativeError(), 1e-12) << "t = " << t;
  }
  const GridBudget b = g.budget();
  std::printf("budget: erupted %.3f, resident %.3f, edge %.3f, nodata %.3f m3, error %.1e, %zu steps, %zu limited\n",
              b.erupted, b.resident, b.outflow_edge, b.outflow_nodata, b.relativeError(), g.steps(),
              g.limitedOutflows());
  EXPECT_GT(b.outflow_edge, 0.05 * b.erupted);
  EXPECT_GT(b.outflow_nodata, 0.05 * b.erupted);
  const Grid<double> h = g.thickness();
  for (int r = 0; r < h.geo.rows; ++r)
    for (int c = 0; c < h.geo.cols; ++c) {
      if (dem->valid(h.geo.cellCentreX(c), h.geo.cellCentreY(r)))
        ASSERT_GE(h.at(c, r), 0.0);
      else
        ASSERT_TRUE(std::isnan(h.at(c, r)));
    }
  // The DEM-grid average keeps the volume.
  const Grid<double> coarse = g.onDemGrid(h);
  EXPECT_TRUE(coarse.geo.sameGrid(dem->geometry()));
  EXPECT_NEAR(volume(coarse), b.resident, 1e-12 * b.erupted);
}

TEST(GridLubrication, OnDemGridIsTheIdentityWithoutRefinement) {
  auto dem = analyticTerrain(12, 10, 3.0, 0, 0, [](double x, double) { return x < 6 ? NAN : 0.1 * x; });
  GridLubrication g(dem, 1, LavaProperties{}, {GridVent{{20.0, 15.0}, RateSchedule::constant(2.0), 4.0}});
  g.advance(50);
  const Grid<double> h = g.thickness(), back = g.onDemGrid(h);
  ASSERT_EQ(back.data.size(), h.data.size());
  for (std::size_t i = 0; i < h.data.size(); ++i)
    if (std::isnan(h.data[i]))
      EXPECT_TRUE(std::isnan(back.data[i]));
    else
      EXPECT_EQ(back.data[i], h.data[i]);
}

TEST(GridLubrication, ThreadCountChangesNoBit) {
#ifndef _OPENMP
  GTEST_SKIP() << "built without OpenMP";
#else
  // A 130 x 130 cell sheet (above the fork threshold) on a 10% incline, over the edge and a nodata hole.
  auto dem = analyticTerrain(70, 70, 2.0, 0, 0,
                             [](double x, double y) { return std::hypot(x - 100, y - 70) < 8 ? NAN : -0.1 * x; });
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    GridLubrication g(dem, 2, LavaProperties{}, {GridVent{{60.0, 70.0}, RateSchedule::constant(3.0), 5.0}});
    Grid<double> h0(g.geometry());
    for (int r = 0; r < h0.geo.rows; ++r)
      for (int c = 0; c < h0.geo.cols; ++c)
        h0.at(c, r) = std::hypot(h0.geo.cellCentreX(c) - 10, h0.geo.cellCentreY(r) - 70) < 130 ? 0.5 : 0.0;
    g.setThickness(h0);
    g.advance(4);
    return g;
  };
  const int saved = omp_get_max_threads();
  const GridLubrication one = run(1), two = run(2), three = run(3);
  omp_set_num_threads(saved);
  std::printf("threads: %zu steps, %zu limited\n", one.steps(), one.limitedOutflows());
  EXPECT_GT(one.steps(), 20u);
  for (const GridLubrication* o : {&two, &three}) {
    EXPECT_EQ(o->steps(), one.steps());
    const Grid<double> a = one.thickness(), b = o->thickness(), ta = one.arrivalTime(), tb = o->arrivalTime();
    for (std::size_t i = 0; i < a.data.size(); ++i) {
      ASSERT_TRUE(a.data[i] == b.data[i] || (std::isnan(a.data[i]) && std::isnan(b.data[i]))) << "cell " << i;
      ASSERT_TRUE(ta.data[i] == tb.data[i] || (std::isnan(ta.data[i]) && std::isnan(tb.data[i]))) << "cell " << i;
    }
    EXPECT_EQ(o->budget().outflow_edge, one.budget().outflow_edge);
    EXPECT_EQ(o->budget().outflow_nodata, one.budget().outflow_nodata);
  }
  EXPECT_GT(one.budget().outflow_edge, 0.0);
  EXPECT_GT(one.budget().outflow_nodata, 0.0);
#endif
}

TEST(GridLubrication, BadInputsThrowInputErrorNamingTheProblem) {
  auto dem = analyticTerrain(10, 10, 2.0, 0, 0, [](double x, double) { return x > 16 ? NAN : 0.0; });
  const LavaProperties lava;
  auto vent = [](double x, double y, double radius = 1.0) {
    return GridVent{{x, y}, RateSchedule::constant(1.0), radius};
  };
  auto expectThrow = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no InputError for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expectThrow([&] { (void)GridLubrication(dem, 0, lava, {}); }, "refine");
  LavaProperties thick = lava;
  thick.viscosity = 0;
  expectThrow([&] { (void)GridLubrication(dem, 1, thick, {}); }, "viscosity");
  thick.viscosity = -5;
  expectThrow([&] { (void)GridLubrication(dem, 1, thick, {}); }, "viscosity");
  expectThrow([&] { (void)GridLubrication(nullptr, 1, lava, {}); }, "terrain");
  expectThrow([&] { (void)GridLubrication(dem, 1, lava, {vent(-1, 5)}); }, "outside the map");
  expectThrow([&] { (void)GridLubrication(dem, 1, lava, {vent(18, 5)}); }, "nodata");
  expectThrow([&] { (void)GridLubrication(dem, 1, lava, {vent(5, 5, -1)}); }, "radius");
  expectThrow([&] { (void)GridLubrication(dem, 1, lava, {}, 0.0); }, "threshold");
  GridVent negative = vent(5, 5);
  negative.rate.points[0].second = -1;
  expectThrow([&] { (void)GridLubrication(dem, 1, lava, {negative}); }, "effusion rate");
  GridLubrication g(dem, 2, lava, {});
  Grid<double> wrong(dem->geometry());
  expectThrow([&] { g.setThickness(wrong); }, "geometry");
  Grid<double> neg(g.geometry());
  neg.data[3] = -1;
  expectThrow([&] { g.setThickness(neg); }, "thickness");
}
