// Internal to lava_io: how QGIS draws each layer of the forecast's GeoPackage, as QML (QGIS's own) and SLD (for
// other clients), stored in the GeoPackage's layer_styles table, which QGIS reads when it opens a layer.
#pragma once

#include <string>

namespace lava::gis {

struct LayerStyle {
  std::string name;  ///< styleName
  std::string qml;
  std::string sld;
};

/// The style of a layer of featureLayers() by its name; an empty qml for a layer without one.
LayerStyle layerStyle(const std::string& layer);

}  // namespace lava::gis
