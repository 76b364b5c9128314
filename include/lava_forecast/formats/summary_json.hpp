// The run summary as JSON, for the CLI's summary.json and the ROS node's status. No JSON library: the formats
// build on machines without GDAL or ROS (the GPU machine).
#pragma once

#include <string>

#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/resolution.hpp"

namespace lava {

/// A pretty-printed JSON object (trailing newline included) with the volume budget [m3], particle and step
/// counts, times [s], speedup (simulated span / wall time), inundated area [m2], max thickness [m], step range
/// [s], backend, and a nested "numerics" object with the resolved numerical settings. Keys carry their unit
/// as a suffix (_m3, _s, ...). Numbers are written with the shortest text that parses back to the same double;
/// NaN and infinities become null. With an ensemble, a nested "ensemble" object: members, seed, threads, wall
/// time, and each member's seed, viscosity factor and erupted volume. With a wall budget, a nested "resolution"
/// object: the budget, the spacing chosen, its predicted wall time, the expected L1 thickness error, the probes.
std::string summaryJson(const ForecastSummary& s, const EnsembleResult* ensemble = nullptr,
                        const ResolutionChoice* resolution = nullptr);

}  // namespace lava
