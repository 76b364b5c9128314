// The files of one forecast, written by the CLI (lava_sim --out) and the ROS node (~output_dir) alike: the layers
// as GeoTIFFs, the maps as PNGs and the summary as JSON.
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/io/map_image.hpp"

namespace lava {

struct ForecastProducts {
  const Terrain* terrain = nullptr;          ///< the DEM the forecast ran on
  const ForecastFields* fields = nullptr;
  const EnsembleResult* ensemble = nullptr;  ///< optional
  std::vector<Vent> vents;                   ///< the vents the forecast ran with, for the maps
  MapImageOptions map;                       ///< forecast.png's threshold, horizon and title
  std::string probability_title;             ///< inundation_probability.png's title; empty: map.title
  std::string summary_json;                  ///< summary.json's text
};

/// Writes into the folder `dir` (which must exist) each layer of the fields as NAME.tif, forecast.png, with an
/// ensemble its layers and inundation_probability.png, and summary.json, replacing files of those names. Each
/// file is written under a temporary name and renamed into place, so that a reader never sees a half-written
/// file. Returns the names written, layers first. Throws InputError naming the file that could not be written.
std::vector<std::string> writeForecastProducts(const std::string& dir, const ForecastProducts& p);

}  // namespace lava
