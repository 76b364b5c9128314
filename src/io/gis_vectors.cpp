#include "lava_forecast/io/gis_vectors.hpp"

#include <cmath>
#include <cstdio>

#include <gdal_alg.h>
#include <ogrsf_frmts.h>

#include "lava_forecast/driver/flow_footprint.hpp"
#include "lava_forecast/formats/utc_time.hpp"
#include "gdal_session.hpp"
#include "vector_features.hpp"

namespace lava {

ForecastVectors forecastVectors(const ForecastFields& f, const EnsembleResult* ensemble, const std::vector<Vent>& vents,
                                double threshold, double start_unix, double horizon) {
  ForecastVectors v;
  v.grid = f.max_thickness.geo;
  v.start_unix = start_unix;
  v.horizon = horizon;
  v.threshold = threshold;
  v.vents = vents;
  FootprintMasks m = footprintMasks(f, threshold);
  v.inundation.push_back({"flow_field", 0.0, std::move(m.flow_field)});
  if (f.solidified_thickness.data.size() == v.grid.size()) {  // thermal: the two states of the lava told apart
    v.inundation.push_back({"molten", 0.0, std::move(m.molten)});
    v.inundation.push_back({"solidified", 0.0, std::move(m.solidified)});
  }
  if (ensemble && !ensemble->draws.empty()) {
    v.members = static_cast<int>(ensemble->draws.size());
    const Grid<float>& p = ensemble->fields.inundation_probability;
    for (double level : kProbabilityClasses) {
      InundationArea a{"probability", level, Grid<std::uint8_t>(p.geo, 0)};
      // A member share k/N stored as float: a class bound of 0.5 must take 1/2 exactly, not lose it to rounding.
      for (std::size_t i = 0; i < p.data.size(); ++i) a.mask.data[i] = p.data[i] >= level - 1e-6;
      v.probability.push_back(std::move(a));
    }
  }
  for (double level : roundLevels(horizon, kMaxIsochrones)) {
    std::vector<Polyline> lines = isolines(f.arrival_time, level);
    if (!lines.empty()) v.isochrones.push_back({level, std::move(lines)});
  }
  return v;
}

namespace gis {
namespace {

FieldValue real(double x) { return std::isfinite(x) ? FieldValue(x) : FieldValue(); }

std::string fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

const char* kindTitle(const std::string& kind) {
  if (kind == "molten") return "molten lava at the end";
  if (kind == "solidified") return "solidified lava";
  return "flow field";
}

/// KML colours as OGR styles (#RRGGBBAA): the map's lava orange, basalt grey for rock, yellow to red for
/// probability, the isochrones' blue.
std::string areaStyle(const InundationArea& a) {
  if (a.kind == "molten") return "PEN(c:#B42800FF,w:1px);BRUSH(fc:#FF6A00A0)";
  if (a.kind == "solidified") return "PEN(c:#302828FF,w:1px);BRUSH(fc:#5A5050A0)";
  if (a.kind == "probability")
    return a.probability_min >= 0.9 ? "PEN(c:#8C0000FF,w:2px);BRUSH(fc:#C8000080)"
           : a.probability_min >= 0.5 ? "PEN(c:#C85000FF,w:2px);BRUSH(fc:#F0781E60)"
                                      : "PEN(c:#C8A000FF,w:2px);BRUSH(fc:#FFDC3240)";
  return "PEN(c:#B42800FF,w:2px);BRUSH(fc:#E6501470)";
}

}  // namespace

std::unique_ptr<OGRMultiPolygon> polygonize(const Grid<std::uint8_t>& mask) {
  const RasterGeometry& g = mask.geo;
  bool any = false;
  for (std::uint8_t c : mask.data) any = any || c;
  if (!any) return nullptr;
  gdal::QuietErrors errors;
  GDALDriver* mem = gdal::driver("MEM");
  GDALDriver* vec = gdal::driver("Memory");
  if (!mem || !vec) throw InputError("polygons: this GDAL build has no MEM or Memory driver");
  gdal::DatasetPtr raster(mem->Create("", g.cols, g.rows, 1, GDT_Byte, nullptr));
  gdal::DatasetPtr shapes(vec->Create("", 0, 0, 0, GDT_Unknown, nullptr));
  if (!raster || !shapes) throw InputError("polygons: " + gdal::QuietErrors::message());
  double gt[6] = {g.x_min, g.dx, 0.0, g.y_max, 0.0, -g.dy};
  raster->SetGeoTransform(gt);
  GDALRasterBand* band = raster->GetRasterBand(1);
  if (band->RasterIO(GF_Write, 0, 0, g.cols, g.rows, const_cast<std::uint8_t*>(mask.data.data()), g.cols, g.rows,
                     GDT_Byte, 0, 0, nullptr) != CE_None)
    throw InputError("polygons: " + gdal::QuietErrors::message());
  OGRLayer* layer = shapes->CreateLayer("cells", nullptr, wkbPolygon, nullptr);
  // The band is its own mask: cells of 0 make no polygon. No attribute field: every polygon is a 1.
  if (!layer || GDALPolygonize(band, band, OGRLayer::ToHandle(layer), -1, nullptr, nullptr, nullptr) != CE_None)
    throw InputError("polygons: GDALPolygonize failed: " + gdal::QuietErrors::message());
  auto out = std::make_unique<OGRMultiPolygon>();
  layer->ResetReading();
  for (auto& feature : *layer)
    if (const OGRGeometry* geom = feature->GetGeometryRef())
      if (wkbFlatten(geom->getGeometryType()) == wkbPolygon) out->addGeometry(geom);
  return out;
}

std::vector<FeatureLayer> featureLayers(const ForecastVectors& v) {
  const std::string start = isoUtc(v.start_unix), end = isoUtc(v.start_unix + v.horizon);
  std::vector<FeatureLayer> layers;

  FeatureLayer inundation{"inundation", wkbMultiPolygon,
                          {{"kind", OFTString}, {"threshold_m", OFTReal}, {"area_m2", OFTReal},
                           {"start_utc", OFTString}, {"end_utc", OFTString}, {"horizon_s", OFTReal}},
                          {}};
  for (const InundationArea& a : v.inundation) {
    std::unique_ptr<OGRMultiPolygon> poly = polygonize(a.mask);
    if (!poly) continue;
    Feature f;
    const double area = poly->get_Area();
    f.values = {a.kind, v.threshold, area, start, end, v.horizon};
    f.name = std::string(kindTitle(a.kind)) + " >= " + fixed(v.threshold, 2) + " m";
    f.description = "lava at least " + fixed(v.threshold, 2) + " m thick between " + start + " and " + end + ", " +
                    fixed(area / 1e6, 3) + " km2";
    f.style = areaStyle(a);
    f.geometry = std::move(poly);
    inundation.features.push_back(std::move(f));
  }
  layers.push_back(std::move(inundation));

  if (v.members > 0) {
    FeatureLayer prob{"inundation_probability", wkbMultiPolygon,
                      {{"probability_min", OFTReal}, {"members", OFTInteger}, {"threshold_m", OFTReal},
                       {"area_m2", OFTReal}, {"start_utc", OFTString}, {"end_utc", OFTString}},
                      {}};
    for (const InundationArea& a : v.probability) {
      std::unique_ptr<OGRMultiPolygon> poly = polygonize(a.mask);
      if (!poly) continue;
      Feature f;
      const double area = poly->get_Area();
      f.values = {a.probability_min, static_cast<long long>(v.members), v.threshold, area, start, end};
      f.name = "P(inundation) >= " + fixed(100 * a.probability_min, 0) + "%";
      f.description = "at least " + fixed(100 * a.probability_min, 0) + "% of " + std::to_string(v.members) +
                      " members bring " + fixed(v.threshold, 2) + " m of lava here by " + end;
      f.style = areaStyle(a);
      f.geometry = std::move(poly);
      prob.features.push_back(std::move(f));
    }
    layers.push_back(std::move(prob));
  }

  FeatureLayer iso{"isochrones", wkbMultiLineString,
                   {{"arrival_s", OFTReal}, {"arrival_utc", OFTString}, {"label", OFTString}}, {}};
  for (const Isochrone& c : v.isochrones) {
    auto lines = std::make_unique<OGRMultiLineString>();
    for (const Polyline& pl : c.lines) {
      OGRLineString ls;
      for (const Vec2& p : pl.points) ls.addPoint(p.x, p.y);
      lines->addGeometry(&ls);
    }
    Feature f;
    const std::string label = isochroneLabel(c.arrival);
    f.values = {c.arrival, isoUtc(v.start_unix + c.arrival), label};
    f.name = "+" + label;
    f.description = "lava arrives here " + label + " after " + start + " (" + isoUtc(v.start_unix + c.arrival) + ")";
    f.style = "PEN(c:#1A4099FF,w:2px)";
    f.geometry = std::move(lines);
    iso.features.push_back(std::move(f));
  }
  layers.push_back(std::move(iso));

  FeatureLayer vents{"vents", wkbPoint,
                     {{"vent_id", OFTString}, {"rate_m3_s", OFTReal}, {"rate_stddev_m3_s", OFTReal},
                      {"temperature_k", OFTReal}},
                     {}};
  for (const Vent& vent : v.vents) {
    Feature f;
    f.values = {vent.id, vent.rate.maxRate(), vent.rate_stddev, real(vent.temperature)};
    f.name = vent.id;
    f.description = "vent " + vent.id + ": " + fixed(vent.rate.maxRate(), 1) + " m3/s";
    f.geometry = std::make_unique<OGRPoint>(vent.position.x, vent.position.y);
    vents.features.push_back(std::move(f));
  }
  layers.push_back(std::move(vents));
  return layers;
}

}  // namespace gis
}  // namespace lava
