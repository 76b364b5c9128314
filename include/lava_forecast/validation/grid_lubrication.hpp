// An independent reference for the particle solver on real terrain: a finite-volume solution of the 0-th order
// lubrication equation h_t = div(c h^3 grad S) + sources, S = H + h (docs/physics.md C), on the DEM's cells refined
// `refine` times (docs/method.md, "Reference solver on the DEM grid (validation/grid_lubrication)").
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {
class Terrain;
namespace validation {

/// A source of lava on the grid: its volume is spread uniformly over the fine cells with data whose centres lie
/// within `radius` of `position` (at least the cell holding it), so the source does not sharpen with refinement.
struct GridVent {
  Vec2 position;      ///< map coordinates [m]
  RateSchedule rate;  ///< effusion rate [m3/s], integrated exactly over each step
  double radius = 0;  ///< [m], >= 0
};

/// Where the lava went [m3]. placed + erupted = resident + outflow_edge + outflow_nodata up to round-off.
struct GridBudget {
  double placed = 0;                                                ///< net volume set by setThickness [m3]
  double erupted = 0;                                               ///< sum over vents of the integrated rate [m3]
  double resident = 0;                                              ///< sum of thickness x cell area [m3]
  double outflow_edge = 0;                                          ///< left across the grid's outer boundary [m3]
  double outflow_nodata = 0;                                        ///< left into nodata cells [m3]
  double outflow() const { return outflow_edge + outflow_nodata; }  ///< [m3]
  /// |placed + erupted - resident - outflow| / (placed + erupted) [-]; 0 when no lava was ever added.
  double relativeError() const;
};

/// Explicit finite volumes on a regular grid of the DEM's cells split refine x refine (cell edges on the DEM's),
/// isothermal Newtonian lava of mobility c = LavaProperties::mobility(). The bed at a fine cell centre is the
/// package's bilinear Terrain::height; a fine cell whose centre is not Terrain::valid is nodata, an outflow sink
/// that lava never enters. The outer boundary is open (a periodic terrain's wrap is not used): lava that crosses
/// it leaves. Only the bounding box of wet cells plus 2 cells is computed (the active window), so a small flow on
/// a large DEM stays affordable; the state takes about 33 bytes per fine cell of the whole grid.
class GridLubrication {
 public:
  /// Fraction of the explicit diffusive limit dx^2 / (4 max c h^3) [s] taken per step [-] (docs/method.md).
  static constexpr double kSafety = 0.25;
  /// Fraction of a cell the kinematic wave 3 c h^2 |grad S| [m/s] may cross per step in each direction [-]
  /// (docs/method.md).
  static constexpr double kCfl = 0.25;

  /// Throws InputError when dem is null, refine < 1, the lava's density, viscosity or gravity is not positive,
  /// the threshold is not positive [m], or a vent is off the map, on nodata, has a negative or non-finite radius
  /// [m], or a schedule without points, with a negative or non-finite rate [m3/s], with times not strictly
  /// increasing or an end not after its start [s].
  GridLubrication(std::shared_ptr<const Terrain> dem, int refine, const LavaProperties& lava,
                  std::vector<GridVent> vents, double arrival_threshold = 0.1);

  /// The fine cells: the DEM's extent with cells of DEM dx / refine [m].
  const RasterGeometry& geometry() const { return geo_; }
  int refine() const { return refine_; }
  double mobility() const { return c_; }  ///< c [1/(m s)]

  /// Replaces the lava on the fine grid by `h` [m] (geometry(); nodata cells are ignored), at the current time.
  /// The volume difference counts as placed. Throws InputError on another geometry or a negative or non-finite
  /// thickness on a cell with data.
  void setThickness(const Grid<double>& h);

  /// Steps to t_end [s]; no-op when t_end <= time(). Throws std::runtime_error should the step [s] fall below the
  /// clock's resolution.
  void advance(double t_end);
  double time() const { return t_; }  ///< [s]
  std::size_t steps() const { return steps_; }
  double lastStep() const { return last_dt_; }  ///< the last step's length [s]
  /// Cell-steps in which a cell's outflow would have exceeded its lava and was scaled down to it (positivity).
  std::size_t limitedOutflows() const { return limited_; }

  /// Thickness [m] on geometry(); NaN on nodata.
  Grid<double> thickness() const;
  /// Largest thickness reached [m], checked after every step; NaN on nodata.
  Grid<double> maxThickness() const;
  /// First time [s] the thickness reached the arrival threshold, interpolated linearly within the step that
  /// crossed it; NaN where it never did and on nodata.
  Grid<double> arrivalTime() const;
  /// The bed H at the fine cell centres [m]; NaN on nodata.
  Grid<double> bed() const;
  /// The mean of each DEM cell's refine x refine sub-cells of a field on geometry(), on the DEM's geometry:
  /// volume-conserving for thickness, the identity for refine = 1; NaN where any sub-cell is NaN.
  Grid<double> onDemGrid(const Grid<double>& fine) const;

  GridBudget budget() const;

 private:
  struct Source {
    RateSchedule rate;
    std::vector<std::size_t> cells;  // fine cells that receive its lava
  };
  struct Window {
    int c0 = 0, c1 = -1, r0 = 0, r1 = -1;  // inclusive fine-cell bounds; empty when c1 < c0
    bool empty() const { return c1 < c0 || r1 < r0; }
  };

  double rawFluxes();
  double sourceStep(double t, double dt) const;
  void step(double dt);
  void applyFluxes(double dt);
  void addWet(int c, int r);
  void setWindowFromWet();
  void resetWindow();

  std::shared_ptr<const Terrain> dem_;
  int refine_;
  double c_, threshold_;
  RasterGeometry geo_;
  int nx_, ny_;
  double dx_, dy_, area_;
  std::vector<Source> sources_;
  std::vector<double> events_;           // times where a rate changes slope [s], sorted
  std::vector<std::size_t> vent_cells_;  // every source's cells, once each
  std::vector<double> vent_h0_;          // their thickness at the start of a step [m]

  std::vector<double> h_, bed_, hmax_, arrival_;  // per fine cell; h = 0 on nodata
  std::vector<std::uint8_t> valid_;               // per fine cell: has data, receives a vent, borders a ghost

  Window win_;                                   // cells the next step computes
  int wc0_ = 0, wc1_ = -1, wr0_ = 0, wr1_ = -1;  // bounding box of wet cells, gathered during a step

  // Per step, on the window: x-face fluxes (cols + 1 per row), y-face fluxes (rows + 1 rows of cols) [m3/s],
  // each cell's outflow scale with a border of ones [-], and each row's outflow [m3].
  std::vector<double> fx_, fy_, scale_, row_edge_, row_nodata_;

  double t_ = 0, last_dt_ = 0;
  std::size_t steps_ = 0, limited_ = 0;
  double placed_ = 0, erupted_ = 0, out_edge_ = 0, out_nodata_ = 0;
};

}  // namespace validation
}  // namespace lava
