// Where a TerrainMap lies: its header.frame_id and its crs decide how its grid reaches the DEM's CRS, in which
// io/map_georef.hpp places it. A map in the DEM's CRS has the coordinates of its frame: the map frame (local, also
// for an empty frame_id), the CRS's own frame (~crs_frame), or any frame tf2 moves into the map frame, rotations
// and the vertical offset included. A map in another CRS has that CRS's coordinates, which no tf2 transform moves.
#pragma once

#include <string>

#include <lava_forecast/TerrainMap.h>
#include <tf2/LinearMath/Transform.h>

#include "lava_forecast/core/map_frame.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/io/map_georef.hpp"

namespace lava::rosconv {

/// The node's frames.
struct NodeFrames {
  std::string map_frame = "map";  ///< local: the DEM's CRS less `map.origin`
  std::string crs_frame = "utm";  ///< the DEM's CRS itself
  MapFrame map;
};

/// Whether the map's frame_id needs a tf2 transform into the map frame: a frame other than map_frame, crs_frame and
/// empty, on a map whose coordinates are its frame's (its crs is the DEM's, or it names none). Throws InputError for
/// an invalid CRS text.
bool needsTf(const lava_forecast::TerrainMap& m, const NodeFrames& frames, const RasterGeometry& dem);

/// The map placed on the DEM (placeMap), from `to_map`, the transform of its frame into the map frame (used only
/// when needsTf). A transform that turns or tilts the grid resamples it (core/grid_transform.hpp, bilinear) onto the
/// DEM's cells its footprint covers, or, for a map that says `replace`, onto a north-up grid of its own resolution;
/// a translation moves its corner exactly; the vertical offset is added to its elevations either way. Throws
/// InputError naming the problem: what placeMap and incomingMapFromMsg refuse, a map in another CRS in a frame other
/// than crs_frame or empty, a frame tilted by more than kMaxMapTilt; a map sent in the map frame with what look like
/// the CRS's coordinates is told to come in crs_frame.
PlacedMap placeTerrainMsg(const lava_forecast::TerrainMap& m, const tf2::Transform& to_map, const NodeFrames& frames,
                          const RasterGeometry& dem, const TerrainCrsOptions& options);

}  // namespace lava::rosconv
