#include "lava_forecast/core/grid_transform.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

RigidTransform RigidTransform::fromQuaternion(double x, double y, double z, double w, double tx, double ty,
                                              double tz) {
  RigidTransform T;
  T.t[0] = tx, T.t[1] = ty, T.t[2] = tz;
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(n > 0)) return T;  // an all-zero quaternion (a default message) is no rotation
  x /= n, y /= n, z /= n, w /= n;
  T.r[0][0] = 1 - 2 * (y * y + z * z), T.r[0][1] = 2 * (x * y - z * w), T.r[0][2] = 2 * (x * z + y * w);
  T.r[1][0] = 2 * (x * y + z * w), T.r[1][1] = 1 - 2 * (x * x + z * z), T.r[1][2] = 2 * (y * z - x * w);
  T.r[2][0] = 2 * (x * z - y * w), T.r[2][1] = 2 * (y * z + x * w), T.r[2][2] = 1 - 2 * (x * x + y * y);
  return T;
}

RigidTransform RigidTransform::fromYaw(double yaw, double tx, double ty, double tz) {
  return fromQuaternion(0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw), tx, ty, tz);
}

bool RigidTransform::rotates(double tolerance) const {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (std::abs(r[i][j] - (i == j ? 1.0 : 0.0)) > tolerance) return true;
  return false;
}

double RigidTransform::tilt() const { return std::acos(std::clamp(r[2][2], -1.0, 1.0)); }

namespace {

/// A fractional cell position within a millionth of a cell of a whole one, as that whole one (sampleBilinear's
/// rule, for the footprint's edges).
double snapped(double f) {
  const double w = std::round(f);
  return std::abs(f - w) < 1e-6 ? w : f;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::string degreesText(double rad) {
  std::ostringstream s;
  s.precision(3);
  s << rad * 180.0 / M_PI;
  return s.str();
}

RasterGeometry transformedFootprint(const Grid<double>& map, const RigidTransform& T, double dx, double x0,
                                    double y0) {
  if (!(std::isfinite(dx) && dx > 0)) throw InputError("the lattice's cell size must be positive and finite [m]");
  const RasterGeometry& m = map.geo;
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const double v : map.data)
    if (std::isfinite(v)) z_lo = std::min(z_lo, v), z_hi = std::max(z_hi, v);
  if (!(z_lo <= z_hi)) z_lo = z_hi = 0.0;
  double lo[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  double hi[2] = {-lo[0], -lo[1]};
  // The footprint's corners at its lowest and highest elevation: a tilt moves the surface sideways by z sin(tilt).
  for (const double x : {m.x_min, m.xMax()})
    for (const double y : {m.yMin(), m.y_max})
      for (const double z : {z_lo, z_hi})
        for (int i = 0; i < 2; ++i) {
          const double v = T.r[i][0] * x + T.r[i][1] * y + T.r[i][2] * z + T.t[i];
          lo[i] = std::min(lo[i], v), hi[i] = std::max(hi[i], v);
        }
  // Whole cells of the lattice, with the same millionth-of-a-cell tolerance as the sampling: an edge on a lattice
  // line does not add a cell.
  const int c0 = static_cast<int>(std::floor(snapped((lo[0] - x0) / dx)));
  const int c1 = static_cast<int>(std::ceil(snapped((hi[0] - x0) / dx)));
  const int r0 = static_cast<int>(std::floor(snapped((lo[1] - y0) / dx)));
  const int r1 = static_cast<int>(std::ceil(snapped((hi[1] - y0) / dx)));
  RasterGeometry g;
  g.dx = g.dy = dx;
  g.cols = std::max(1, c1 - c0);
  g.rows = std::max(1, r1 - r0);
  g.x_min = x0 + c0 * dx;
  g.y_max = y0 + r1 * dx;
  g.crs = m.crs;
  return g;
}

Grid<double> resampleTransformed(const Grid<double>& map, const RigidTransform& T, const RasterGeometry& onto) {
  if (map.geo.size() == 0 || onto.size() == 0) throw InputError("an empty grid cannot be resampled");
  if (T.tilt() > kMaxMapTilt)
    throw InputError("the map's frame is tilted " + degreesText(T.tilt()) + " degrees from the vertical (at most " +
                     degreesText(kMaxMapTilt) + "): its grid is no elevation map of the target's ground");
  // Target (X, Y, s) in the map's frame: R^T ((X, Y, s) - t) = a + s d, with d = R^T e_z, the target's vertical.
  const auto& R = T.r;
  const double d[3] = {R[2][0], R[2][1], R[2][2]};
  const bool tilted = std::abs(d[0]) + std::abs(d[1]) > 1e-12;
  double mean = 0;
  std::size_t finite = 0;
  for (const double v : map.data)
    if (std::isfinite(v)) mean += v, ++finite;
  mean = finite ? mean / finite : 0.0;

  // Inside the map's footprint by a nanometre: where the iterates are held.
  const RasterGeometry& m = map.geo;
  const double x_lo = m.x_min + 1e-9, x_hi = m.xMax() - 1e-9, y_lo = m.yMin() + 1e-9, y_hi = m.y_max - 1e-9;
  Grid<double> out = Grid<double>::filledNaN(onto);
  for (int r = 0; r < onto.rows; ++r) {
    const double Y = onto.cellCentreY(r) - T.t[1];
    for (int c = 0; c < onto.cols; ++c) {
      const double X = onto.cellCentreX(c) - T.t[0];
      const double Z = -T.t[2];
      const double a[3] = {R[0][0] * X + R[1][0] * Y + R[2][0] * Z, R[0][1] * X + R[1][1] * Y + R[2][1] * Z,
                           R[0][2] * X + R[1][2] * Y + R[2][2] * Z};
      if (!tilted) {  // the vertical is the map's own: one sample, the surface lifted by t.z (d = (0, 0, +-1))
        const double h = sampleBilinear(map, a[0], a[1]);
        out.at(c, r) = (h - a[2]) / d[2];
        continue;
      }
      // Where the line meets the surface: a_z + s d_z = h(a_x + s d_x, a_y + s d_y), s the target's elevation.
      // The iterates are kept on the map (a start at its mean elevation may lie beside it near its edges); the
      // point they converge to must be on it.
      double s = (mean - a[2]) / d[2];
      bool converged = false;
      for (int k = 0; k < 50 && !converged && std::isfinite(s); ++k) {
        const double x = std::clamp(a[0] + s * d[0], x_lo, x_hi), y = std::clamp(a[1] + s * d[1], y_lo, y_hi);
        const double next = (sampleBilinear(map, x, y) - a[2]) / d[2];
        converged = std::abs(next - s) < 1e-6;
        s = next;
      }
      // No fixed point (a cliff steeper than the tilt allows), no data, or the line passes beside the map.
      if (!converged || std::isnan(sampleBilinear(map, a[0] + s * d[0], a[1] + s * d[1])))
        s = kNaN;
      out.at(c, r) = s;
    }
  }
  return out;
}

Grid<double> moveGrid(Grid<double> map, const RigidTransform& T, double dx, double x0, double y0) {
  if (T.rotates()) return resampleTransformed(map, T, transformedFootprint(map, T, dx, x0, y0));  // map's CRS text
  map.geo.x_min += T.t[0];
  map.geo.y_max += T.t[1];
  if (T.t[2] != 0.0)
    for (double& v : map.data) v += T.t[2];
  return map;
}

}  // namespace lava
