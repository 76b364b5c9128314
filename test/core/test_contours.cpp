// Isolines (marching squares) on analytic rasters, and the isochrone levels.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/contours.hpp"

using namespace lava;

namespace {

Grid<float> field(int n, double cell, double (*f)(double, double)) {
  RasterGeometry g;
  g.cols = g.rows = n;
  g.x_min = -0.5 * n * cell;
  g.y_max = 0.5 * n * cell;
  g.dx = g.dy = cell;
  Grid<float> out(g);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) out.at(c, r) = static_cast<float>(f(g.cellCentreX(c), g.cellCentreY(r)));
  return out;
}

}  // namespace

TEST(Contours, ConeGivesOneClosedCircle) {
  const Grid<float> g = field(60, 1.0, [](double x, double y) { return std::hypot(x, y); });
  const std::vector<Polyline> lines = isolines(g, 20.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(lines[0].closed());
  for (const Vec2& p : lines[0].points) EXPECT_NEAR(std::hypot(p.x, p.y), 20.0, 0.05);  // chord error < 1/(8 r)
  EXPECT_NEAR(lines[0].length(), 2 * M_PI * 20.0, 0.01 * 2 * M_PI * 20.0);
  const Vec2 at = labelPoint(isolines(g, 20.0));
  EXPECT_NEAR(std::hypot(at.x, at.y), 20.0, 0.05) << "the label sits on the line";
}

TEST(Contours, PlaneGivesOneOpenStraightLine) {
  const Grid<float> g = field(30, 2.0, [](double x, double y) { return 0.5 * x + 0.25 * y; });
  const std::vector<Polyline> lines = isolines(g, 3.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_FALSE(lines[0].closed());
  for (const Vec2& p : lines[0].points) EXPECT_NEAR(0.5 * p.x + 0.25 * p.y, 3.0, 1e-4);  // linear: exact
}

TEST(Contours, NanCellsCutTheLineAndLevelsOutsideGiveNone) {
  Grid<float> g = field(40, 1.0, [](double x, double y) { return std::hypot(x, y); });
  for (int r = 0; r < 40; ++r) g.at(20, r) = NAN;  // a nodata column through the centre
  const std::vector<Polyline> lines = isolines(g, 10.0);
  ASSERT_EQ(lines.size(), 2u);
  for (const Polyline& l : lines) {
    EXPECT_FALSE(l.closed());
    // The column's centres lie at x = 0.5; its neighbours' at -0.5 and 1.5: no square reaches into it.
    for (const Vec2& p : l.points) EXPECT_GE(std::abs(p.x - 0.5), 1.0 - 1e-9) << "a line crossed the NaN column";
  }
  EXPECT_TRUE(isolines(g, 1e6).empty());
  EXPECT_TRUE(isolines(Grid<float>::filledNaN(g.geo), 1.0).empty());
}

TEST(Contours, SaddleFollowsTheCentreValue) {
  // 2 x 2 values with the high pair on one diagonal: the centre (mean 0.5) decides how the lines part.
  RasterGeometry geo;
  geo.cols = geo.rows = 2;
  Grid<float> g(geo);
  g.at(0, 0) = 1; g.at(1, 1) = 1; g.at(1, 0) = 0; g.at(0, 1) = 0;
  // Level 0.4: the centre (0.5) is inside, so the lines cut off the two low corners.
  for (double level : {0.4, 0.6}) {
    const std::vector<Polyline> lines = isolines(g, level);
    ASSERT_EQ(lines.size(), 2u) << level;
    for (const Polyline& l : lines) {
      ASSERT_EQ(l.points.size(), 2u);
      const Vec2 mid{0.5 * (l.points[0].x + l.points[1].x), 0.5 * (l.points[0].y + l.points[1].y)};
      // The corner a line cuts off is the one nearest its midpoint.
      const int c = mid.x > 1.0 ? 1 : 0, r = mid.y < -1.0 ? 1 : 0;  // centres at x 0.5, 1.5 and y -0.5, -1.5
      EXPECT_EQ(g.at(c, r) >= level, level > 0.5) << "level " << level;
    }
  }
}

TEST(Contours, RoundIsochroneLevels) {
  EXPECT_EQ(roundLevels(6 * 3600.0, 12), (std::vector<double>{1800, 3600, 5400, 7200, 9000, 10800, 12600, 14400,
                                                              16200, 18000, 19800, 21600}));
  EXPECT_EQ(roundLevels(3600.0, 5), (std::vector<double>{900, 1800, 2700, 3600}));
  EXPECT_EQ(roundLevels(30.0, 4), (std::vector<double>{10, 20, 30}));
  EXPECT_EQ(roundLevels(10 * 86400.0, 4), (std::vector<double>{4 * 86400.0, 8 * 86400.0}));
  EXPECT_TRUE(roundLevels(0.0, 5).empty());
  EXPECT_EQ(isochroneLabel(7200), "2 h");
  EXPECT_EQ(isochroneLabel(5400), "90 min");
  EXPECT_EQ(isochroneLabel(45), "45 s");
}
