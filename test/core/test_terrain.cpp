#include <gtest/gtest.h>

#include <cmath>

#include "error_of.hpp"
#include "test_worlds.hpp"

using namespace lava;

TEST(Terrain, BilinearIsExactForAPlaneIncludingEdges) {
  auto t = testing_worlds::makeTerrain(20, 10, 5.0, 100.0, 200.0, [](double x, double y) { return 0.3 * x - 0.2 * y + 7; });
  for (double x : {100.1, 102.0, 137.3, 199.9})
    for (double y : {200.1, 223.7, 249.9}) {
      EXPECT_NEAR(t->height(x, y), 0.3 * x - 0.2 * y + 7, 1e-9) << x << "," << y;
      EXPECT_NEAR(t->gradient(x, y).x, 0.3, 1e-12);
      EXPECT_NEAR(t->gradient(x, y).y, -0.2, 1e-12);
    }
  EXPECT_FALSE(t->valid(99.9, 210));
  EXPECT_FALSE(t->valid(150, 250.1));
  EXPECT_TRUE(std::isnan(t->height(201, 210)));
}

TEST(Terrain, AVentOffTheMapIsNamedWithItsCoordinatesToTheCentimetre) {
  // UTM coordinates of seven digits: six significant digits would give 5.11637e+06, ten give the centimetre.
  auto t = testing_worlds::makeTerrain(10, 10, 30.0, 557955.0, 5108085.0, [](double, double) { return 1000.0; });
  Scene s;
  s.vents.push_back({"crater", {562650.25, 5116370.75}, RateSchedule::constant(1.0)});
  const std::string e = testing_worlds::errorOf([&] { validateVents(s, *t); });
  EXPECT_NE(e.find("vent 'crater' at (562650.25, 5116370.75) is outside the map (x 557955 .. 558255, y 5108085 .. "
                   "5108385)"),
            std::string::npos)
      << e;
}

TEST(Terrain, NodataCellsAreOutsideTheDomain) {
  Grid<double> g;
  g.geo.cols = g.geo.rows = 4;
  g.geo.dx = g.geo.dy = 1.0;
  g.geo.y_max = 4.0;
  g.data.assign(16, 10.0);
  g.at(1, 1) = std::nan("");
  g.at(2, 2) = INFINITY;  // not finite: also no data
  Terrain t(g);
  EXPECT_EQ(t.validCells(), 14u);
  EXPECT_FALSE(t.valid(1.5, 2.5));  // cell (1, 1)
  EXPECT_FALSE(t.valid(2.5, 1.5));  // cell (2, 2)
  EXPECT_TRUE(t.valid(0.5, 0.5));
  EXPECT_DOUBLE_EQ(t.height(0.9, 2.1), 10.0);  // a NaN corner takes the holding cell's value
}

TEST(Terrain, RejectsUnusableGrids) {
  Grid<double> g;
  g.geo.cols = g.geo.rows = 2;
  g.data.assign(4, std::nan(""));
  EXPECT_THROW(Terrain{g}, InputError);
  g.data.assign(4, 1.0);
  g.geo.dx = 0.0;
  EXPECT_THROW(Terrain{g}, InputError);
  g.geo.dx = 1.0;
  g.data.resize(3);
  EXPECT_THROW(Terrain{g}, InputError);
}

TEST(Terrain, PeriodicWrap) {
  auto t = testing_worlds::makeTerrain(10, 10, 1.0, 0.0, 0.0, [](double, double) { return 0.0; });
  t->setPeriodic(true, true);
  EXPECT_TRUE(t->valid(-0.5, 10.5));
  const Vec2 w = t->wrap({-0.5, 10.5});
  EXPECT_NEAR(w.x, 9.5, 1e-12);
  EXPECT_NEAR(w.y, 0.5, 1e-12);
}
