// Terrain maps that arrive while the node runs, brought into the DEM's CRS and vertical datum before they patch or
// replace it (core/terrain_update.hpp). A map in the wrong place is worse than none: a survey in WGS 84 / UTM
// lands about 200 m off a NAD27 DEM if its CRS is ignored, and one in degrees read as metres is a grid of
// millimetre cells. So every map is compared with the DEM and warped, shifted or refused, never taken on trust.
// ROS-free: the node converts a TerrainMap into an IncomingMap.
#pragma once

#include <limits>
#include <string>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain_update.hpp"

namespace lava {

/// How the node treats maps' CRSs and vertical datums (its ~terrain/* parameters).
struct TerrainCrsOptions {
  /// A map that names no CRS is taken to be in the DEM's; false: such a map is refused.
  bool assume_dem_crs = false;
  /// The DEM's vertical datum ("NGVD29", "EGM96"); empty: unknown, and maps' datums are not compared.
  std::string vertical_datum;
  /// Added to the elevations of a map whose vertical datum differs from the DEM's, to bring them into the DEM's
  /// [m]; NaN: not given, and such a map is refused.
  double vertical_offset = std::numeric_limits<double>::quiet_NaN();
};

/// A map as it arrived.
struct IncomingMap {
  /// Elevations [m] on the map's own grid; geo.crs is the map's CRS text (empty when it names none), and geo's
  /// coordinates are in that CRS's units (degrees for a geographic CRS).
  Grid<double> grid;
  std::string vertical_datum;  ///< empty: not stated, taken as the DEM's
  bool replace = false;        ///< meant to replace the DEM, wherever it lies
  /// Meant to patch the DEM only, whatever its extent: never a replacement, even where it covers the whole DEM
  /// (a file loaded as a patch, a gridded cloud). Exclusive with `replace`.
  bool patch = false;
};

/// A map in the DEM's CRS, ready for terrainAfter.
struct PlacedMap {
  Grid<double> grid;  ///< geo.crs is the DEM's CRS text (or empty, when neither names one)
  MapRole role = MapRole::Auto;
  std::string note;   ///< what was done to it, for the log; empty when nothing
};

/// `map` in the CRS of `dem` (the current terrain's geometry):
/// * vertical datum: when both the map and options.vertical_datum name one and they differ (case and spaces
///   ignored), options.vertical_offset is added, or the map is refused when none is given;
/// * no CRS: the DEM's with options.assume_dem_crs, else refused; a CRS on a map while the DEM has none: refused;
/// * the DEM's CRS (Crs::sameAs): as it is, its role Replacement when `replace`, Patch when `patch`, else Auto;
/// * another CRS, projected or geographic: warped (warpGrid, bilinear) onto the DEM cells its footprint covers,
///   as a Patch; as a Replacement (onto a grid of about its own resolution in the DEM's CRS) when `replace` or
///   when its footprint covers the DEM and it is not meant as a `patch`; refused when its footprint misses the
///   DEM and it is no replacement.
/// Throws InputError naming the problem (an invalid CRS string by its text, both `replace` and `patch`).
PlacedMap placeMap(IncomingMap map, const RasterGeometry& dem, const TerrainCrsOptions& options);

/// A terrain file as it arrives (the node's ~load_terrain): band 1 of any raster GDAL reads (readRaster: its CRS
/// as the file names it, nodata as NaN), its elevations in metres (a band unit of feet converted, another unit
/// refused), meant as a replacement when `replace`, else as a patch (IncomingMap::patch); `vertical_datum` as
/// given. Throws InputError naming the path: no such file (or not a regular file), a file GDAL cannot read, an
/// elevation unit that is no length, no finite elevation.
IncomingMap readIncomingRaster(const std::string& path, bool replace, const std::string& vertical_datum = "");

}  // namespace lava
