#include "terrain_frames.hpp"

#include <cmath>
#include <sstream>

#include "lava_forecast/core/grid_transform.hpp"
#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/terrain_update.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/io/crs.hpp"
#include "map_frame_tf.hpp"
#include "ros_conversions.hpp"

namespace lava::rosconv {

namespace {

/// The map names a CRS that is not the DEM's: its coordinates are that CRS's.
bool inAnotherCrs(const lava_forecast::TerrainMap& m, const RasterGeometry& dem) {
  return !m.crs.empty() && !dem.crs.empty() && !sameCrs(m.crs, dem.crs);
}

bool inMapFrame(const std::string& frame, const NodeFrames& f) { return frame.empty() || frame == f.map_frame; }

}  // namespace

bool needsTf(const lava_forecast::TerrainMap& m, const NodeFrames& f, const RasterGeometry& dem) {
  const std::string& frame = m.header.frame_id;
  return !inMapFrame(frame, f) && frame != f.crs_frame && !inAnotherCrs(m, dem);
}

PlacedMap placeTerrainMsg(const lava_forecast::TerrainMap& m, const tf2::Transform& to_map, const NodeFrames& f,
                          const RasterGeometry& dem, const TerrainCrsOptions& options) {
  const std::string& frame = m.header.frame_id;
  if (inAnotherCrs(m, dem)) {
    if (!frame.empty() && frame != f.crs_frame)
      throw InputError("a map in another CRS ('" + Crs::parse(m.crs).name() + "') has that CRS's coordinates, which "
                       "no tf2 transform moves: it must come in '" + f.crs_frame + "' (~crs_frame) or with an empty "
                       "frame_id, not in '" + frame + "'");
    return placeMap(incomingMapFromMsg(m), dem, options);  // warped from its CRS into the DEM's
  }
  // The DEM's CRS: the coordinates of the message's frame, moved into the CRS.
  const tf2::Transform to_crs = frame == f.crs_frame ? tf2::Transform::getIdentity()
                                : inMapFrame(frame, f) ? crsFromMap(f.map)
                                                       : crsFrom(f.map, to_map);
  IncomingMap in = incomingMapFromMsg(m);
  const RigidTransform T = rigidFromTf(to_crs);
  // A patch lands on the DEM's own cells; a replacement keeps about its own resolution, on a grid of its own.
  const double own_dx = in.grid.geo.dx;
  in.grid = m.replace ? moveGrid(std::move(in.grid), T, own_dx, 0.0, 0.0)
                      : moveGrid(std::move(in.grid), T, dem.dx, dem.x_min, dem.y_max);
  std::ostringstream note;
  if (T.rotates()) {
    note << "turned " << degreesText(std::atan2(T.r[1][0], T.r[0][0])) << " degrees";
    if (T.tilt() > 1e-9) note << ", tilted " << degreesText(T.tilt()) << " degrees";
    note << " from '" << frame << "' and resampled onto " << in.grid.geo.cols << " x " << in.grid.geo.rows
         << " cells";
  }
  if (T.t[2] != 0.0) note << (T.rotates() ? ", " : "") << "lifted " << T.t[2] << " m by its frame";
  if (!m.replace && inMapFrame(frame, f) && !overlaps(in.grid.geo, dem)) {
    const RasterGeometry& g = in.grid.geo;
    const Vec2 centre = f.map.toLocal({0.5 * (g.x_min + g.xMax()), 0.5 * (g.yMin() + g.y_max)});
    if (f.map.looksLikeCrs(centre, dem))
      throw InputError("the map does not overlap the terrain: its coordinates look like the DEM's CRS: send such a "
                       "map in '" + f.crs_frame + "' (~crs_frame); '" + f.map_frame + "' is local, its origin at (" +
                       numberText(f.map.origin.x) + ", " + numberText(f.map.origin.y) + ") of the CRS");
  }
  PlacedMap placed = placeMap(std::move(in), dem, options);
  if (!note.str().empty()) placed.note = note.str() + (placed.note.empty() ? "" : "; " + placed.note);
  return placed;
}

}  // namespace lava::rosconv
