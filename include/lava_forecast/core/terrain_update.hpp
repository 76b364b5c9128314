// A new terrain from a map that arrives while the lava flows: a patch merged into the current DEM, or a
// replacement of it. ROS-free: the node converts a TerrainMap into a Grid and hands it over.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// Positive-area intersection of the two extents / `outer` covers `inner` entirely.
bool overlaps(const RasterGeometry& a, const RasterGeometry& b);
bool covers(const RasterGeometry& outer, const RasterGeometry& inner);

/// `base` with the cells whose centres lie inside `patch`'s extent replaced by the patch resampled bilinearly
/// between its cell centres (clamped to the nearest centre within half a cell of the patch's edge). NaN patch
/// cells do not count: the bilinear weights are renormalised over the finite corners, and a cell with no
/// finite corner of positive weight keeps its base value. A base centre within a millionth of a cell of a patch
/// centre takes that centre's value (or keeps its own where it is NaN): patches on the base's own cells (a
/// gridded cloud, a warp onto DEM cells) are copied exactly. `changed` (optional) receives the number of cells
/// written.
Grid<double> patchGrid(const Grid<double>& base, const Grid<double>& patch, std::size_t* changed = nullptr);

/// `g` at (x, y) [m] as patchGrid samples a patch: bilinear between cell centres (clamped to the nearest centre
/// within half a cell of the edge), renormalised over the finite corners, snapped to a centre within a millionth
/// of a cell; NaN off the grid or with no finite corner of positive weight.
double sampleBilinear(const Grid<double>& g, double x, double y);

/// What a map that arrives is meant to be.
enum class MapRole {
  Auto,         ///< by its extent: a patch where it overlaps the terrain without covering it, a replacement where
                ///< it covers it; refused where it misses it
  Patch,        ///< merged into the terrain (patchGrid) whatever its extent; refused where it misses it
  Replacement,  ///< the new terrain, wherever it lies
};

/// What a map, in the current terrain's CRS and frame, makes of the current terrain: a patch merged into it
/// (patchGrid) or a replacement, which inherits the current CRS when it names none, as `role` says. A map that
/// does not overlap the terrain is no patch of it: unless it is a Replacement it is refused (InputError naming
/// both extents), so that a survey sent to the wrong place cannot silently become the terrain. `what` says what
/// happened, for the log.
struct TerrainUpdate {
  std::shared_ptr<const Terrain> terrain;
  std::string what;
};
TerrainUpdate terrainAfter(const Terrain& current, Grid<double> map, MapRole role = MapRole::Auto);

}  // namespace lava
