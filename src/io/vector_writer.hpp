// Internal to lava_io: one layer of featureLayers() into an OGR dataset, shared by the GeoPackage and KML writers.
#pragma once

#include <string>

#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include "vector_features.hpp"

namespace lava::gis {

struct LayerTarget {
  OGRSpatialReference* srs = nullptr;             ///< the layer's CRS (null: undefined)
  OGRCoordinateTransformation* to_srs = nullptr;  ///< from the grid's CRS to srs; null: none needed
  bool kml = false;  ///< add Name and Description fields, and the features' OGR styles
};

/// Creates `layer` in `ds` and writes its features. Throws InputError naming `path` and GDAL's message.
void writeLayer(GDALDataset& ds, const FeatureLayer& layer, const LayerTarget& target, const std::string& path);

}  // namespace lava::gis
