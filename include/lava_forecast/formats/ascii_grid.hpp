// ESRI ASCII grids (.asc) without GDAL: the GPU machine has no GDAL, and the core tests need a terrain format.
#pragma once

#include <string>

#include "lava_forecast/core/raster.hpp"

namespace lava {

/// Reads an ESRI ASCII grid. Header keys (any order, case-insensitive): ncols, nrows, xllcorner | xllcenter,
/// yllcorner | yllcenter, cellsize (or dx and dy, as GDAL writes for non-square cells), optional NODATA_value.
/// Values may wrap lines freely; cells equal to NODATA_value, and non-finite ones, become NaN.
/// The CRS is the text of a sibling `.prj` file (same name, extension `.prj`) when one exists, else empty.
/// Throws InputError naming the file and the problem: missing file, bad header, too few or too many values,
/// a non-numeric value.
Grid<double> readAsciiGrid(const std::string& path);

/// Writes `g` as an ESRI ASCII grid with xllcorner/yllcorner and NODATA_value -9999 (NaN and infinite cells).
/// A cell that really holds -9999 reads back as no data. When g.geo.crs is non-empty it is written verbatim
/// to the sibling `.prj` file (ESRI tools expect WKT there, not "EPSG:n"). Throws InputError when the file
/// cannot be written.
void writeAsciiGrid(const std::string& path, const Grid<float>& g);
/// As above, with enough digits for doubles to round-trip (synthetic DEMs in tests and tools).
void writeAsciiGrid(const std::string& path, const Grid<double>& g);

}  // namespace lava
