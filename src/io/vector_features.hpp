// Internal to lava_io: the forecast's vector layers as OGR geometries with attributes, built once and written by
// the GeoPackage and KML writers alike.
#pragma once

#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <ogr_geometry.h>

#include "lava_forecast/io/gis_vectors.hpp"

namespace lava::gis {

using FieldValue = std::variant<std::monostate, long long, double, std::string>;  ///< monostate: null

struct FieldDef {
  std::string name;
  OGRFieldType type;
};

struct Feature {
  std::unique_ptr<OGRGeometry> geometry;  ///< in the grid's CRS
  std::vector<FieldValue> values;         ///< one per FieldDef of its layer
  std::string name, description;          ///< what KML shows as the placemark's name and balloon
  std::string style;                      ///< OGR style string (KML)
};

struct FeatureLayer {
  std::string name;
  OGRwkbGeometryType type;
  std::vector<FieldDef> fields;
  std::vector<Feature> features;
};

/// inundation, inundation_probability (ensembles only), isochrones, vents.
std::vector<FeatureLayer> featureLayers(const ForecastVectors& v);

/// The cells where `mask` is 1 as one multipolygon, cell-exact (GDALPolygonize, 4-connected); null when none.
std::unique_ptr<OGRMultiPolygon> polygonize(const Grid<std::uint8_t>& mask);

}  // namespace lava::gis
