// Real-terrain cases (docs/benchmarks/terrain_accuracy.md): forecasts on the bundled St Helens DEM that the
// refinement ladders and the grid reference solver score, and the scores themselves: footprint Jaccard, run-out,
// arrival times at points along the flow, L1 thickness.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {
namespace validation {

/// A scene on a real DEM and what it exercises.
struct TerrainCase {
  std::string id;     ///< flank, crater, pond400, breach, fissure, thermal
  std::string title;
  Scene scene;        ///< CPU backend, automatic numerics; the ladder sets the spacing and backend
};

/// The cases' ids, in report order.
std::vector<std::string> terrainCaseIds();
/// The case of that id (throws std::invalid_argument for another), with `duration` [s] (0: the case's own).
TerrainCase terrainCase(const std::string& id, double duration = 0.0);

/// What a forecast left on the DEM grid, for scoring.
struct FlowMaps {
  Grid<float> max_thickness;  ///< [m], NaN on no data
  Grid<float> arrival_time;   ///< [s], NaN where never
};

class GridLubrication;
/// The grid reference's maps on the DEM grid: each DEM cell's sub-cell mean of max thickness, and their earliest
/// arrival.
FlowMaps flowMapsOnDem(const GridLubrication& g);

/// Radius the grid reference spreads a vent over [m]: one cell of the bundled DEM, the particle solver's seeding
/// reach (1.5 dx_p) at half a cell to one.
constexpr double kGridVentRadius = 30.0;
/// The case's vents as the grid reference's (kGridVentRadius).
std::vector<struct GridVent> gridVents(const TerrainCase& c);

/// Scores of a forecast against a reference forecast on the same grid.
struct FlowScore {
  double jaccard_01 = 0.0;   ///< |A n B| / |A u B| of the cells with max thickness >= 0.1 m [-]
  double jaccard_1 = 0.0;    ///< the same at 1 m [-]
  double l1 = 0.0;           ///< sum |h - h_ref| / sum h_ref of max thickness [-]
  double runout = 0.0;       ///< run-out of the forecast [m]
  double runout_ref = 0.0;   ///< run-out of the reference [m]
  /// |arrival - arrival_ref| at the reference's first-reached cells at 1/4, 1/2 and 3/4 of its run-out [s]
  /// (NaN where the forecast never reached it).
  double arrival_error[3] = {0.0, 0.0, 0.0};
  double arrival_ref[3] = {0.0, 0.0, 0.0};  ///< the reference's arrival there [s]
};

/// Largest distance [m] from the nearest vent of a cell whose max thickness reaches `threshold` [m].
double runout(const Grid<float>& max_thickness, const std::vector<Vent>& vents, double threshold = 0.1);

/// Scores `got` against `ref` (same grid) for vents `vents`.
FlowScore scoreFlow(const FlowMaps& got, const FlowMaps& ref, const std::vector<Vent>& vents);

}  // namespace validation
}  // namespace lava
