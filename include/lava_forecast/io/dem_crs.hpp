// The base DEM in metres, and vents given by latitude/longitude placed on it. The model works in metres on both
// axes (cell areas, slopes, speeds): a DEM in degrees read as metres has cells of 0.0003 m, and a forecast on it
// never ends. The CLI's scene and the node's ~dem_file both come through here.
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// A DEM with both horizontal axes and its elevations in metres, and what it took, for the log.
struct MetricDem {
  Grid<double> grid;
  std::string note;  ///< one line on what was checked or done ("" when nothing needs saying)
};

/// `dem` (as readRaster gives it; `elevation_unit` is its band's unit) in metres, `source` naming it in messages:
/// * no CRS: taken as metres, with a note; refused when its grid looks like degrees (cells under 0.01 and an
///   extent within +-180 x +-90), since it names nothing to convert from;
/// * geographic (degrees): warped bilinearly onto WGS 84 / UTM of its centre (utmEpsg), at about its resolution
///   (suggestedWarpGrid), with a note;
/// * projected in metres: as it is;
/// * projected in another unit (US survey feet...): its coordinates rescaled to metres in the same projection
///   (Crs::inMetres, exact), with a note.
/// Elevations: a band unit of metres (m, metre, meter) or none is metres; feet (ft, foot, US survey foot, ftUS)
/// are converted; none at all on a DEM whose axes are in feet is refused (feet or metres cannot be told), and so
/// is any other unit. Throws InputError naming the DEM and the problem.
MetricDem metricDem(Grid<double> dem, const std::string& elevation_unit, const std::string& source);

/// Metres per unit of a band's elevation unit: 1 for metres (m, metre, meter) and for an empty unit, 0.3048 for
/// feet (ft, foot), 1200/3937 for US survey feet (ftUS, us-ft); 0 for anything else (no length unit known).
double elevationUnitMetres(const std::string& unit);

/// metricDem(readRaster(path)).
MetricDem readMetricDem(const std::string& path);

/// Places every vent given by WGS 84 longitude/latitude (Vent::lonlat) at its position in the CRS of `dem`
/// (CrsTransform); the others are left as they are. Throws InputError naming the vent when `dem` has no CRS or
/// the point cannot be transformed. Whether it lands on the map is validateVents' question.
void placeVents(std::vector<Vent>& vents, const RasterGeometry& dem);

}  // namespace lava
