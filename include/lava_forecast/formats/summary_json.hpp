// The run summary as JSON, for the CLI's summary.json and the ROS node's status. No JSON library: the formats
// build on machines without GDAL or ROS (the GPU machine).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/flow_footprint.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/resolution.hpp"

namespace lava {

/// Where a forecast comes from and what it covers, for summary.json's "provenance" and "footprint" objects. The
/// products' writer (io/forecast_products.hpp) fills it: it knows the DEM's file and CRS.
struct Provenance {
  std::string version;  ///< the package's
  double start_unix = std::numeric_limits<double>::quiet_NaN();  ///< forecast start [s since the Unix epoch]
  double horizon = 0.0;                                          ///< [s]
  std::string dem_file;         ///< empty when the terrain came from messages only
  std::string dem_file_sha256;  ///< of the file's bytes; empty without a file
  std::string terrain_sha256;   ///< of the elevations the forecast ran on (terrainSha256)
  int dem_epsg = 0;             ///< 0: none identified
  std::string dem_crs_wkt;      ///< empty: the DEM has no CRS
  RasterGeometry grid;          ///< the DEM's grid
  std::vector<Vent> vents;      ///< the vents the forecast ran with
  FootprintAreas footprint;
};

/// SHA-256 of a grid's elevations as IEEE float64, little-endian, row-major from the north-west corner (NaN for no
/// data, as one canonical quiet NaN): the same on any machine for the same terrain, whatever file it came from.
std::string terrainSha256(const Grid<double>& elevation);

/// A pretty-printed JSON object (trailing newline included) with the volume budget [m3], particle and step
/// counts, times [s], speedup (simulated span / wall time), inundated area [m2], max thickness [m], step range
/// [s], backend, and a nested "numerics" object with the resolved numerical settings. Keys carry their unit
/// as a suffix (_m3, _s, ...). Numbers are written with the shortest text that parses back to the same double;
/// NaN and infinities become null. With an ensemble, a nested "ensemble" object: members, seed, threads, wall
/// time, and each member's seed, viscosity factor and erupted volume. With a wall budget, a nested "resolution"
/// object: the budget, the spacing chosen, its predicted wall time, the expected L1 thickness error, the probes.
/// With provenance, a "provenance" object (package version, forecast start in UTC and Unix time, horizon, the
/// reference of arrival times, the DEM's file, checksums, EPSG code, WKT and grid, the vents: id, position [m],
/// peak rate [m3/s], rate stddev, temperature [K]) and a "footprint" object (threshold, areas of the flow field,
/// of the lava still molten at the end and of the solidified lava [m2]: driver/flow_footprint.hpp).
std::string summaryJson(const ForecastSummary& s, const EnsembleResult* ensemble = nullptr,
                        const ResolutionChoice* resolution = nullptr, const Provenance* provenance = nullptr);

}  // namespace lava
