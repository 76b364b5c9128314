// The forecast as a PNG map, drawn with cairo: hillshaded terrain, lava thickness in the shared
// palette (core/colour_map.hpp), solidified lava (thermal forecasts) in basalt grey, arrival-time isochrones at
// round intervals, the vents, a colour bar, a scale bar and a north arrow. Written beside the GeoTIFFs by lava_sim
// and by the node's ~output_dir, with a world file that places the picture on the DEM's CRS.
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"

namespace lava {

struct MapImageOptions {
  int max_map_pixels = 1400;  ///< longer side of the map area [px]; cells are scaled by a whole factor or shrunk
  std::string title;          ///< top line, e.g. the scene and the horizon
  double threshold = 0.1;     ///< lava thinner than this [m] is not drawn
  double horizon = 0.0;       ///< [s]: isochrones run up to it
  /// Frame the lava (and vents) with this much of their extent around them on each side [-], at least
  /// `min_extent` [m]; a negative value shows the whole terrain.
  double crop_margin = 0.5;
  double min_extent = 2000.0;
  /// Colour bar: its top (0 = the round top of the largest thickness, core/colour_map.hpp), title and unit.
  double scale_top = 0.0;
  std::string scale_title = "lava thickness";
  std::string scale_unit = "m";
};

/// Where the map area lies in the picture, so callers and tests can place world points on it.
struct MapLayout {
  int width = 0, height = 0;  ///< whole picture [px]
  double x0 = 0, y0 = 0;      ///< pixel of the terrain's north-west corner
  double scale = 1;           ///< [px/m]
  double px(double x) const;  ///< picture column of map x [m]
  double py(double y) const;  ///< picture row of map y [m], given the terrain's y_max
  double y_max = 0;           ///< north edge of the map area [m]
  double x_min = 0;           ///< west edge of the map area [m]
  int c0 = 0, r0 = 0, cols = 0, rows = 0;  ///< the terrain cells shown
};

/// The six lines of an ESRI world file (.pgw) for a picture laid out as `L`: pixel size [m], rotations (0), and
/// the map coordinates [m] of the centre of the picture's top-left pixel. GIS programs place the PNG with it.
std::string worldFileText(const MapLayout& L);

/// Draws the fields (on the terrain's grid) and writes a PNG to `path`. Lava at least `threshold` thick at the
/// end is drawn in the thickness palette; where there is none, solidified lava at least that thick (thermal
/// forecasts: fields.solidified_thickness) is drawn in basalt grey, with its own legend entry, so that the map
/// shows the whole flow field. Throws InputError when the file cannot be written or the fields are not on the
/// terrain's grid.
MapLayout writeMapPng(const std::string& path, const Terrain& terrain, const ForecastFields& fields,
                      const std::vector<Vent>& vents, const MapImageOptions& options);

/// The ensemble's map: the inundation probability in the same palette, on a 0-1 bar, with cells below
/// 5% left bare, and isochrones of the median arrival (P50).
MapLayout writeProbabilityPng(const std::string& path, const Terrain& terrain, const EnsembleFields& ensemble,
                              const std::vector<Vent>& vents, MapImageOptions options);

}  // namespace lava
