// Internal to lava_io: what each forecast layer holds, for its GeoTIFF's band description, unit and metadata.
#pragma once

#include <string>

#include "lava_forecast/io/cog_raster.hpp"

namespace lava {

/// What the forecast says about all its files: start, end, horizon, threshold, producer.
struct ProductTimes {
  double start_unix = 0.0;  ///< [s since the Unix epoch]
  double horizon = 0.0;     ///< [s]
  double threshold = 0.1;   ///< [m]
};

/// The band of the layer named `layer` (ForecastFields::layers, EnsembleFields::layers): description, unit, and
/// for arrival times TIME_REFERENCE = "seconds since <start>"; a layer of another name is described by its name.
BandInfo productBand(const std::string& layer, const ProductTimes& t);

/// The dataset items every layer carries: FORECAST_START_UTC, FORECAST_END_UTC, FORECAST_HORIZON_S,
/// ARRIVAL_THRESHOLD_M, PRODUCER; and VALID_TIME_UTC, when the layer is a state at one time, or the span it covers.
MetadataItems productMetadata(const std::string& layer, const ProductTimes& t, const std::string& version);

}  // namespace lava
