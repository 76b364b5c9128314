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
/// finite corner of positive weight keeps its base value. `changed` (optional) receives the number of cells written.
Grid<double> patchGrid(const Grid<double>& base, const Grid<double>& patch, std::size_t* changed = nullptr);

/// What a map, in the current terrain's frame, makes of the current terrain: a patch merged into it (patchGrid)
/// where the map overlaps it without covering it, else a replacement, which inherits the current CRS when it
/// names none. `what` says which, for the log.
struct TerrainUpdate {
  std::shared_ptr<const Terrain> terrain;
  std::string what;
};
TerrainUpdate terrainAfter(const Terrain& current, Grid<double> map);

}  // namespace lava
