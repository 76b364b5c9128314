// Elevation maps in a frame that is rotated against the DEM's: a survey gridded in its own site or vehicle frame
// (tf2's transform from that frame into the map frame turns it about the vertical, tilts it, lifts it) is resampled
// onto the north-up cells of the DEM. ROS-free: the node turns the tf2 transform into a RigidTransform.
#pragma once

#include <string>

#include "lava_forecast/core/raster.hpp"

namespace lava {

/// A rigid motion of 3-D points: p' = R p + t [m].
struct RigidTransform {
  double r[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};  ///< rotation matrix R, row-major
  double t[3] = {0.0, 0.0, 0.0};                                       ///< translation [m]

  /// The rotation of the unit quaternion (x, y, z, w) (normalised here; all zero: none) and the translation [m].
  static RigidTransform fromQuaternion(double qx, double qy, double qz, double qw, double tx, double ty, double tz);
  /// A rotation by `yaw` [rad] about the vertical (counter-clockwise seen from above) and the translation [m].
  static RigidTransform fromYaw(double yaw, double tx, double ty, double tz);

  /// Whether R differs from the identity by more than `tolerance` in any element (about an angle in [rad]).
  bool rotates(double tolerance = 1e-9) const;
  /// The angle between the vertical of the source frame moved by R and the target's vertical [rad], in [0, pi].
  double tilt() const;
};

/// An angle [rad] in degrees, to three significant digits, for messages.
std::string degreesText(double rad);

/// The largest tilt a map's frame may have [rad] (30 degrees): beyond it an elevation grid stops being a surface
/// over the target's horizontal plane, and the resampling's fixed point (below) may not converge on steep terrain.
constexpr double kMaxMapTilt = 0.5235987755982988;

/// The cells of a lattice of `dx` [m] squares with a corner at (x0, y0) [m] that the footprint of `map` (its outer
/// cell edges, between its lowest and highest finite elevation) moved by `to_target` touches: the smallest such
/// north-up geometry holding it, in the target frame, with `map`'s CRS text. Throws InputError when dx is not
/// positive and finite.
RasterGeometry transformedFootprint(const Grid<double>& map, const RigidTransform& to_target, double dx, double x0,
                                    double y0);

/// `map`, an elevation grid in its own frame (x, y its geometry's coordinates, z its values [m]), seen from the
/// target frame that `to_target` moves it into, on the cells of `onto` (a north-up geometry in the target frame):
/// each cell takes the elevation where its vertical line meets the moved surface. Where the transform turns the
/// map about the vertical only, that is the map's value at the cell centre moved back, bilinear between the map's
/// cell centres, plus t.z. A tilted frame's surface is met by a fixed-point iteration along the line (converging
/// where the terrain's slope times the tilt's tangent stays below 1). The sampling is patchGrid's: NaN corners do
/// not count (weights renormalised over finite ones), a point within half a cell of the map's edge takes its
/// nearest centre. NaN where the line misses the footprint, meets no data or does not converge. geo.crs is
/// `onto`'s. Throws InputError naming the problem: a tilt above kMaxMapTilt (in degrees), an empty grid.
Grid<double> resampleTransformed(const Grid<double>& map, const RigidTransform& to_target, const RasterGeometry& onto);

/// `map` moved into the target frame. A translation (R within 1e-9 of the identity) moves its corner and adds t.z
/// to its values: its own cells, exactly. A turn or tilt resamples it (resampleTransformed) onto the cells of the
/// lattice of `dx` [m] anchored at (x0, y0) that its moved footprint touches (transformedFootprint). Throws what
/// those throw.
Grid<double> moveGrid(Grid<double> map, const RigidTransform& to_target, double dx, double x0, double y0);

}  // namespace lava
