// Rasters through GDAL: terrain in (GeoTIFF, USGS DEM, ESRI ASCII, anything GDAL opens) and GeoTIFF layers out.
#pragma once

#include <string>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// Band 1 of any raster GDAL opens, as doubles (scale and offset applied). Keeps the geotransform and the CRS
/// (WKT in geo.crs, empty when the file has none). Cells GDAL masks out (nodata value, alpha or mask band)
/// and non-finite cells become NaN. South-up rasters are flipped into the north-up Grid.
/// Throws InputError naming the path and GDAL's message when the file cannot be read, has no georeferencing,
/// or is rotated. `elevation_unit`, when given, receives the band's unit ("m", "ft", "metre", ...; empty when the
/// file names none).
Grid<double> readRaster(const std::string& path, std::string* elevation_unit = nullptr);

/// Terrain(readRaster(path)), the grid as it is in the file: io/dem_crs.hpp's loadDem brings a DEM in degrees or
/// feet into metres first.
Terrain loadTerrain(const std::string& path);

/// Writes a Float32 GeoTIFF, DEFLATE compressed, with NaN as the band's nodata value, the geotransform of
/// g.geo and, when g.geo.crs is non-empty, its CRS (WKT or "EPSG:n", anything OGR's SetFromUserInput takes
/// short of file names and URLs). Throws InputError naming the path and GDAL's message.
void writeGeoTiff(const std::string& path, const Grid<float>& g);

}  // namespace lava
