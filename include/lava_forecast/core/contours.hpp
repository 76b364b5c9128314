// Isolines of a raster (marching squares) for isochrones of arrival time and the flow front, drawn by the rviz
// markers and the PNG map alike.
#pragma once

#include <string>
#include <vector>

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// One isoline: map coordinates [m] through cell centres' interpolation; closed when first == last.
struct Polyline {
  std::vector<Vec2> points;
  bool closed() const { return points.size() > 2 && points.front().x == points.back().x && points.front().y == points.back().y; }
  double length() const;  ///< [m]
};

/// The isolines of `grid` at `level` (same unit as the grid), by marching squares over the cell centres, with
/// segments chained into polylines. Squares with a NaN corner have no line (NaN means no data: for arrival
/// time, lava never came), so lines stop at nodata. Saddles are resolved by the square's mean value.
std::vector<Polyline> isolines(const Grid<float>& grid, double level);

/// Where a set of isolines is labelled: the middle point of its longest line. `lines` must not be empty.
Vec2 labelPoint(const std::vector<Polyline>& lines);

/// Isochrones a picture draws at most (rviz markers and PNG maps alike).
constexpr int kMaxIsochrones = 8;

/// Round levels for isochrones up to `t_max` [s]: the smallest clock-friendly step (1, 2, 5, 10, 15, 30 s or
/// min, 1, 2, 3, 6, 12 h, whole days) that gives at most `max_levels` levels. Empty for t_max <= 0.
std::vector<double> roundLevels(double t_max, int max_levels);

/// Label of an isochrone at t [s]: "2 h" on whole hours, else "90 min", "45 s".
std::string isochroneLabel(double t);

}  // namespace lava
