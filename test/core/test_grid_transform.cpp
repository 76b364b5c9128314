// core/grid_transform: an elevation grid in a frame rotated (and tilted, and lifted) against the target's lands where
// the transform says: a marked cell on the cell the rotation moves it to, a plane on the plane the rigid motion
// makes of it, cells off the moved footprint empty; a frame tilted past kMaxMapTilt is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "lava_forecast/core/grid_transform.hpp"
#include "lava_forecast/core/types.hpp"
#include "../common/raster_geometry.hpp"

using lava::Grid;
using lava::RasterGeometry;
using lava::RigidTransform;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A plane z = a x + b y + c on 40 x 30 cells of 10 m in the map's frame, its south-west corner at (-150, -100).
Grid<double> planeMap(double a, double b, double c) {
  Grid<double> g(lava_test::geo(40, 30, -150.0, 200.0, 10.0));
  for (int r = 0; r < g.geo.rows; ++r)
    for (int col = 0; col < g.geo.cols; ++col)
      g.at(col, r) = a * g.geo.cellCentreX(col) + b * g.geo.cellCentreY(r) + c;
  return g;
}

/// R^T (P - t): a target point in the map's frame.
void toSource(const RigidTransform& T, const double P[3], double p[3]) {
  for (int i = 0; i < 3; ++i) {
    p[i] = 0;
    for (int j = 0; j < 3; ++j) p[i] += T.r[j][i] * (P[j] - T.t[j]);
  }
}

/// Checks the resampled plane against the plane the motion makes of z = a x + b y + c: n . p = c with
/// n = (-a, -b, 1) becomes m . P = c + m . t, m = R n. Cells whose surface point lies between the map's outer cell
/// centres must hold it; cells whose point is off the map's footprint must be NaN. Returns the cells checked.
int expectPlane(const Grid<double>& out, const RigidTransform& T, double a, double b, double c,
                const RasterGeometry& map) {
  const double n[3] = {-a, -b, 1.0};
  double m[3], mt = 0;
  for (int i = 0; i < 3; ++i) {
    m[i] = T.r[i][0] * n[0] + T.r[i][1] * n[1] + T.r[i][2] * n[2];
    mt += m[i] * T.t[i];
  }
  int inside = 0;
  for (int r = 0; r < out.geo.rows; ++r)
    for (int col = 0; col < out.geo.cols; ++col) {
      const double X = out.geo.cellCentreX(col), Y = out.geo.cellCentreY(r);
      const double P[3] = {X, Y, (c + mt - m[0] * X - m[1] * Y) / m[2]};
      double p[3];
      toSource(T, P, p);
      const double h = 0.5 * map.dx + 1e-6;
      if (p[0] > map.x_min + h && p[0] < map.xMax() - h && p[1] > map.yMin() + h && p[1] < map.y_max - h) {
        EXPECT_NEAR(out.at(col, r), P[2], 1e-6) << "cell " << col << ", " << r;
        ++inside;
      } else if (!(p[0] > map.x_min && p[0] < map.xMax() && p[1] > map.yMin() && p[1] < map.y_max)) {
        EXPECT_TRUE(std::isnan(out.at(col, r))) << "cell " << col << ", " << r << " off the footprint";
      }
    }
  return inside;
}

}  // namespace

TEST(GridTransform, QuaternionAndYaw) {
  const RigidTransform q = RigidTransform::fromQuaternion(0, 0, std::sin(kPi / 4), std::cos(kPi / 4), 1, 2, 3);
  const RigidTransform y = RigidTransform::fromYaw(kPi / 2, 1, 2, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(q.r[i][j], y.r[i][j], 1e-15);
  EXPECT_NEAR(y.r[0][1], -1.0, 1e-15);  // counter-clockwise: east becomes north
  EXPECT_NEAR(y.r[1][0], 1.0, 1e-15);
  EXPECT_TRUE(y.rotates());
  EXPECT_NEAR(y.tilt(), 0.0, 1e-12);
  EXPECT_FALSE(RigidTransform::fromQuaternion(0, 0, 0, 0, 5, 6, 7).rotates());  // all zero: no rotation
  EXPECT_FALSE(RigidTransform::fromQuaternion(0, 0, 0, 2, 5, 6, 7).rotates());  // normalised
  EXPECT_NEAR(RigidTransform::fromQuaternion(std::sin(0.05), 0, 0, std::cos(0.05), 0, 0, 0).tilt(), 0.1, 1e-12);
}

TEST(GridTransform, QuarterTurnMovesEachCellWhereTheRotationSays) {
  // 6 x 4 cells of 10 m from (0, 0), one cell marked; turned 90 degrees counter-clockwise about the origin,
  // moved to (1000, 2000) and lifted 50 m, onto a lattice of 10 m aligned with the target's origin.
  Grid<double> map(lava_test::geo(6, 4, 0.0, 40.0, 10.0), 100.0);
  map.at(4, 3) = 130.0;  // centre (45, 5)
  const RigidTransform T = RigidTransform::fromYaw(kPi / 2, 1000.0, 2000.0, 50.0);
  const RasterGeometry onto = lava::transformedFootprint(map, T, 10.0, 0.0, 0.0);
  EXPECT_EQ(onto.cols, 4);  // the turned map: 4 x 6 cells over x 960 .. 1000, y 2000 .. 2060
  EXPECT_EQ(onto.rows, 6);
  EXPECT_DOUBLE_EQ(onto.x_min, 960.0);
  EXPECT_DOUBLE_EQ(onto.y_max, 2060.0);
  const Grid<double> out = lava::resampleTransformed(map, T, onto);
  // (45, 5) turned: (-5, 45), moved: (995, 2045): the target's column 3, row 1 (from the north).
  for (int r = 0; r < onto.rows; ++r)
    for (int c = 0; c < onto.cols; ++c)
      EXPECT_NEAR(out.at(c, r), (c == 3 && r == 1) ? 180.0 : 150.0, 1e-9) << "cell " << c << ", " << r;
}

TEST(GridTransform, YawedPlaneLandsOnItsPlane) {
  const double a = 0.12, b = -0.05, c = 1800.0;
  const Grid<double> map = planeMap(a, b, c);
  const RigidTransform T = RigidTransform::fromYaw(30.0 * kPi / 180.0, 562000.0, 5116000.0, -12.5);
  const RasterGeometry onto = lava::transformedFootprint(map, T, 7.0, 557955.0, 5108085.0);
  const Grid<double> out = lava::resampleTransformed(map, T, onto);
  // The lattice is the target's, anchored at its corner.
  EXPECT_NEAR(std::remainder(onto.x_min - 557955.0, 7.0), 0.0, 1e-6);
  EXPECT_NEAR(std::remainder(onto.y_max - 5108085.0, 7.0), 0.0, 1e-6);
  EXPECT_GT(expectPlane(out, T, a, b, c, map.geo), 1500);  // of 400 m x 300 m / 49 m2 = 2449 cells
}

TEST(GridTransform, TiltedPlaneLandsOnItsPlane) {
  const double a = 0.3, b = 0.2, c = 950.0;
  const Grid<double> map = planeMap(a, b, c);
  // 4 degrees of roll, 2 of pitch and 70 of yaw, lifted 1000 m.
  const double hr = 0.5 * 4 * kPi / 180, hp = 0.5 * 2 * kPi / 180, hy = 0.5 * 70 * kPi / 180;
  const double qx = std::sin(hr) * std::cos(hp) * std::cos(hy) - std::cos(hr) * std::sin(hp) * std::sin(hy);
  const double qy = std::cos(hr) * std::sin(hp) * std::cos(hy) + std::sin(hr) * std::cos(hp) * std::sin(hy);
  const double qz = std::cos(hr) * std::cos(hp) * std::sin(hy) - std::sin(hr) * std::sin(hp) * std::cos(hy);
  const double qw = std::cos(hr) * std::cos(hp) * std::cos(hy) + std::sin(hr) * std::sin(hp) * std::sin(hy);
  const RigidTransform T = RigidTransform::fromQuaternion(qx, qy, qz, qw, 300.0, -200.0, 1000.0);
  EXPECT_GT(T.tilt(), 0.07);
  const RasterGeometry onto = lava::transformedFootprint(map, T, 10.0, 0.0, 0.0);
  const Grid<double> out = lava::resampleTransformed(map, T, onto);
  EXPECT_GT(expectPlane(out, T, a, b, c, map.geo), 500);
}

TEST(GridTransform, NoDataAndRefusals) {
  Grid<double> map = planeMap(0.0, 0.0, 500.0);
  for (double& v : map.data) v = std::numeric_limits<double>::quiet_NaN();
  const RigidTransform T = RigidTransform::fromYaw(0.3, 0, 0, 0);
  const Grid<double> out = lava::resampleTransformed(map, T, lava::transformedFootprint(map, T, 10.0, 0.0, 0.0));
  for (double v : out.data) EXPECT_TRUE(std::isnan(v));

  const RigidTransform steep = RigidTransform::fromQuaternion(std::sin(0.3), 0, 0, std::cos(0.3), 0, 0, 0);  // 34 deg
  try {
    lava::resampleTransformed(planeMap(0, 0, 1), steep, lava_test::geo(4, 4, 0, 40, 10));
    FAIL() << "a frame tilted 34 degrees was resampled";
  } catch (const lava::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tilted 34.4 degrees"), std::string::npos) << e.what();
  }
  EXPECT_THROW(lava::transformedFootprint(map, T, 0.0, 0.0, 0.0), lava::InputError);
}
