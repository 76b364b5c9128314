// The bed the lava flows over: a DEM with bilinear height and gradient.
#pragma once

#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// Bed elevation H(x, y) [m] from a north-up raster. NaN cells are no data and lie outside the domain:
/// lava that enters them, or leaves the raster's extent, is counted as outflow.
/// Height is bilinear between cell centres; a NaN corner takes the value of the cell that holds the point,
/// so height and gradient are defined everywhere inside the domain.
class Terrain {
 public:
  Terrain() = default;
  /// Throws InputError when the grid is empty, has a non-positive cell size, or holds no finite cell.
  /// Infinite elevations are turned into no data.
  explicit Terrain(Grid<double> elevation);

  const RasterGeometry& geometry() const { return grid_.geo; }
  const Grid<double>& elevation() const { return grid_; }

  /// Inside the extent and on a cell with data.
  bool valid(double x, double y) const;
  /// H [m]; NaN where !valid (or, when periodic, never).
  double height(double x, double y) const;
  /// grad H [m/m]; zero where !valid.
  Vec2 gradient(double x, double y) const;

  /// Test worlds only: wrap positions across the extent in x and/or y instead of treating the edges as outflow.
  void setPeriodic(bool px, bool py) { periodic_x_ = px; periodic_y_ = py; }
  bool periodicX() const { return periodic_x_; }
  bool periodicY() const { return periodic_y_; }
  /// Folds a position into the extent along the periodic axes.
  Vec2 wrap(Vec2 p) const;

  std::size_t validCells() const { return valid_cells_; }
  double minElevation() const { return min_z_; }
  double maxElevation() const { return max_z_; }

 private:
  /// Bilinear corner values around (x, y) and the local coordinates; false where !valid.
  bool stencil(double x, double y, double v[4], double& fx, double& fy) const;

  Grid<double> grid_;
  bool periodic_x_ = false;
  bool periodic_y_ = false;
  std::size_t valid_cells_ = 0;
  double min_z_ = 0.0, max_z_ = 0.0;
};

}  // namespace lava
