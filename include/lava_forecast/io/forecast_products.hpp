// The files of one forecast, written by the CLI (lava_sim --out) and the ROS node (~output_dir) alike: the layers
// as Cloud-Optimized GeoTIFFs, the maps as PNGs with world files, the inundation polygons, isochrones and vents
// as a GeoPackage and a KMZ, and the summary as JSON (docs/scene.md, "Outputs" and "GIS products").
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/resolution.hpp"

namespace lava {

struct ForecastProducts {
  const Terrain* terrain = nullptr;              ///< the DEM the forecast ran on (its grid and CRS)
  const ForecastFields* fields = nullptr;        ///< on the terrain's grid (required)
  const EnsembleResult* ensemble = nullptr;      ///< optional
  const ForecastSummary* summary = nullptr;      ///< summary.json's body (required)
  const ResolutionChoice* resolution = nullptr;  ///< optional: the wall budget's choice
  std::vector<Vent> vents;                       ///< the vents the forecast ran with
  std::string label = "lava forecast";           ///< what titles start with, e.g. the scene's name
  double start_unix = 0.0;                       ///< the forecast's start [s since the Unix epoch]
  double horizon = 0.0;                          ///< [s]
  double threshold = 0.1;                        ///< thickness that counts as inundated [m]
  std::string dem_file;                          ///< the file the DEM came from, for provenance; empty: none
  /// JSON members put first in summary.json, e.g. the node's stamp: indented lines `  "key": value` joined by
  /// ",\n", no trailing comma.
  std::string summary_head;
  int max_map_pixels = 1400;                     ///< longer side of the maps' map area [px]
};

/// What was written, and what could not be and why.
struct ProductReport {
  std::vector<std::string> written;  ///< file names, layers first
  std::vector<std::string> skipped;  ///< "forecast.kmz: the DEM has no CRS ...", each also logged as a warning
};

/// Writes into the folder `dir` (which must exist), replacing files of those names: each layer of the fields (and
/// of the ensemble) as NAME.tif (COG; a plain GeoTIFF where GDAL lacks the COG driver), forecast.png (and
/// inundation_probability.png) with its world file (.pgw) and CRS (.png.aux.xml), forecast.gpkg, forecast.kmz (or
/// .kml) and summary.json. Each file is written under a temporary name and renamed into place, so that a reader
/// never sees a half-written file. Products that need what is missing (a CRS, a GDAL driver) are skipped and
/// listed in the report. Throws InputError naming the file that could not be written.
ProductReport writeForecastProducts(const std::string& dir, const ForecastProducts& p);

/// The package version the products name (CMake's project version).
std::string packageVersion();

}  // namespace lava
