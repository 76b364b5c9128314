// The forecast as vector data for GIS users: inundation polygons (GDALPolygonize of the cells at or above the
// threshold, exact to the cell), isochrone lines with their times and the vents as points with their rates, in
// a GeoPackage (the DEM's CRS, QGIS styles in its layer_styles table) and in KML for Google Earth and
// ground-control geofences (WGS 84).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lava_forecast/core/contours.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {

/// One set of cells to outline.
struct InundationArea {
  std::string kind;              ///< "flow_field", "molten", "solidified" or "probability"
  double probability_min = 0.0;  ///< kind "probability": cells whose inundation probability is >= this [0..1]
  Grid<std::uint8_t> mask;       ///< 1 inside
};

/// One isochrone: where the lava arrived `arrival` [s] after the start.
struct Isochrone {
  double arrival = 0.0;  ///< [s since the forecast's start]
  std::vector<Polyline> lines;
};

/// Everything the vector products hold, on the DEM's grid and in its CRS (grid.crs; empty: none).
struct ForecastVectors {
  RasterGeometry grid;
  double start_unix = 0.0;  ///< [s since the Unix epoch]
  double horizon = 0.0;     ///< [s]
  double threshold = 0.1;   ///< [m]
  int members = 0;          ///< ensemble members behind the probability areas; 0: none
  std::vector<InundationArea> inundation;   ///< flow field, and in thermal forecasts molten and solidified lava
  std::vector<InundationArea> probability;  ///< ensembles: probability >= each of kProbabilityClasses
  std::vector<Isochrone> isochrones;        ///< arrival at round intervals (core/contours.hpp, roundLevels)
  std::vector<Vent> vents;
};

/// The lower bounds of the probability classes outlined for ensembles (nested: 0.5 lies inside 0.1).
constexpr double kProbabilityClasses[] = {0.1, 0.5, 0.9};

/// The vector content of a forecast at `threshold` [m]: the flow field (driver/flow_footprint.hpp), molten
/// and solidified lava when the forecast is thermal, probability classes when an ensemble is given, isochrones of
/// the deterministic arrival time up to the horizon.
ForecastVectors forecastVectors(const ForecastFields& f, const EnsembleResult* ensemble, const std::vector<Vent>& vents,
                                double threshold, double start_unix, double horizon);

/// True when this GDAL build writes GeoPackages.
bool geoPackageAvailable();
/// Writes a GeoPackage with the layers inundation, inundation_probability (ensembles), isochrones and vents (see
/// docs/scene.md, "GIS products", for the fields) and a layer_styles table QGIS applies on opening. Throws
/// InputError naming the path and GDAL's message.
void writeGeoPackage(const std::string& path, const ForecastVectors& v);

/// "kmz" when this GDAL build writes KML (LIBKML, with styles, or else the KML driver, without), "" otherwise.
std::string kmlExtension();
/// Writes the same layers as one KML document, a folder per layer, transformed to WGS 84; a `path` ending in .kmz
/// gets it zipped as doc.kml. Throws InputError naming the path when the grid has no CRS, no driver writes KML, or
/// GDAL fails.
void writeKml(const std::string& path, const ForecastVectors& v);

}  // namespace lava
