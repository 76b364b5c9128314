#include "product_bands.hpp"


#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/formats/utc_time.hpp"

namespace lava {
namespace {

struct Layer {
  const char* name;
  const char* description;
  const char* unit;
  bool arrival;  ///< a time since the start
  bool at_end;   ///< a state at the end, not over the span
};

constexpr Layer kLayers[] = {
    {"thickness", "lava thickness at the end of the forecast", "m", false, true},
    {"max_thickness", "largest lava thickness over the forecast", "m", false, false},
    {"arrival_time", "time the lava first reached the arrival threshold", "s", true, false},
    {"surface_temperature", "radiating surface temperature of the lava at the end", "K", false, true},
    {"solidified_thickness", "thickness of the lava solidified onto the terrain by the end", "m", false, true},
    {"inundation_probability", "share of ensemble members whose lava reached the arrival threshold", "1", false, false},
    {"arrival_time_p10", "10th percentile over the members of the arrival time", "s", true, false},
    {"arrival_time_p50", "median over the members of the arrival time", "s", true, false},
    {"arrival_time_p90", "90th percentile over the members of the arrival time", "s", true, false},
    {"thickness_mean", "mean over the members of the lava thickness at the end", "m", false, true},
    {"thickness_p90", "90th percentile over the members of the lava thickness at the end", "m", false, true},
};

const Layer* find(const std::string& name) {
  for (const Layer& l : kLayers)
    if (name == l.name) return &l;
  return nullptr;
}

}  // namespace

BandInfo productBand(const std::string& layer, const ProductTimes& t) {
  BandInfo b;
  const Layer* l = find(layer);
  if (!l) {
    b.description = layer;
    return b;
  }
  b.unit = l->unit;
  const std::string start = isoUtc(t.start_unix);
  b.description = std::string(l->description) + " [" + (l->arrival ? "s since " + start : b.unit) + "]";
  if (l->arrival) b.metadata.push_back({"TIME_REFERENCE", "seconds since " + start});
  return b;
}

MetadataItems productMetadata(const std::string& layer, const ProductTimes& t, const std::string& version) {
  const std::string start = isoUtc(t.start_unix), end = isoUtc(t.start_unix + t.horizon);
  MetadataItems m = {{"FORECAST_START_UTC", start},
                     {"FORECAST_END_UTC", end},
                     {"FORECAST_HORIZON_S", numberText(t.horizon, 15)},
                     {"ARRIVAL_THRESHOLD_M", numberText(t.threshold, 15)},
                     {"PRODUCER", "lava_forecast " + version}};
  const Layer* l = find(layer);
  m.push_back({"VALID_TIME_UTC", l && l->at_end ? end : start + "/" + end});
  return m;
}

}  // namespace lava
