// What summary.json says about the DEM a forecast ran on: its file and checksums, and its CRS as an EPSG code
// and WKT, read through OGR.
#pragma once

#include <string>

#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/formats/summary_json.hpp"

namespace lava {

/// The EPSG code of a CRS (WKT or "EPSG:n"): its authority code, or the one OGR identifies; 0 when none or the
/// text is empty or not a CRS.
int epsgCode(const std::string& crs);

/// The CRS as WKT 2 (empty when `crs` is empty or not a CRS).
std::string crsWkt(const std::string& crs);

/// Fills the DEM's part of `p`: grid, CRS (EPSG code and WKT), the SHA-256 of `dem_file`'s bytes (when given) and
/// of the terrain's elevations (terrainSha256).
void describeDem(const Terrain& terrain, const std::string& dem_file, Provenance& p);

}  // namespace lava
