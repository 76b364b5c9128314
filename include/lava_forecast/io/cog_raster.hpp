// Forecast layers as Cloud-Optimized GeoTIFFs (GDAL's COG driver): tiled, with overviews, and saying what they
// hold (band description, unit, metadata) so that QGIS, gdalinfo or a web map read them without our docs.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "lava_forecast/core/raster.hpp"

namespace lava {

/// Metadata items (GDAL's NAME=VALUE pairs).
using MetadataItems = std::vector<std::pair<std::string, std::string>>;

/// What a band holds.
struct BandInfo {
  std::string description;  ///< e.g. "lava thickness at the end of the forecast [m]"
  std::string unit;         ///< "m", "s", "K", "1" (a fraction)
  MetadataItems metadata;   ///< the band's own items, e.g. TIME_REFERENCE of an arrival time
};

/// True when this GDAL build has the COG driver.
bool cogDriverAvailable();

/// Writes `g` as a Cloud-Optimized GeoTIFF: one Float32 band, DEFLATE with the floating-point predictor, 256 px
/// tiles, overviews averaged down to one tile (NaN cells, the nodata value, left out of the averages), the grid's
/// geotransform and CRS (none when g.geo.crs is empty), the band's description, unit and items and the dataset's
/// `metadata`. Throws InputError naming the path and the reason (GDAL's message, a bad CRS, no COG driver).
void writeCog(const std::string& path, const Grid<float>& g, const BandInfo& band, const MetadataItems& metadata);

}  // namespace lava
