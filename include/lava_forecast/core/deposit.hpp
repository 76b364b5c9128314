// Particle volume onto a raster: the one rule both backends use for the thickness outputs, so that CPU and GPU
// rasters of the same particles agree to the bit.
#pragma once

#include <vector>

#include "lava_forecast/core/particles.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// A cell is covered by lava when its centre lies within this many local spacings sqrt(V_i/h_i) of a particle i
/// (or it holds one) [-] (docs/method.md, "Outputs"): beyond the largest gap of a lattice (0.71), so the interior
/// is covered, and about where the lava of the outermost particles ends (the flat-plane footprint lies within
/// 1% of Huppert's radius for 0.75-0.9).
constexpr double kCoverRatio = 0.8;

/// A block of a raster's cells, `rows` x `cols` from row `row0`, column `col0` [cells]; empty when either is 0.
struct CellWindow {
  int row0 = 0, col0 = 0, rows = 0, cols = 0;
  static CellWindow whole(const RasterGeometry& geo) { return {0, 0, geo.rows, geo.cols}; }
  std::size_t size() const { return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols); }
  bool contains(int r, int c) const { return r >= row0 && r < row0 + rows && c >= col0 && c < col0 + cols; }
  /// Place of cell (r, c) in the window's row-by-row values.
  std::size_t at(int r, int c) const { return static_cast<std::size_t>(r - row0) * cols + (c - col0); }
  /// The smallest window holding this one and cell (r, c).
  CellWindow with(int r, int c) const;
};

/// The cells of `geo` that a deposit of `p` can reach (every particle's kernel and cover radius), clipped to
/// `geo`: what depositParticles over a window needs, a few hundred cells for a small flow on a large DEM.
CellWindow depositWindow(const ParticleSet& p, double default_support, const RasterGeometry& geo);

/// Adds every particle's volume [m3] to `cell_volume` (one value per cell of `geo`, resized if needed), spread by
/// the Wendland thickness kernel of the particle's support (`default_support` [m] where none is set yet) and
/// renormalised over the covered cells (kCoverRatio) whose centre has terrain data: the interior is as smooth as
/// the thickness kernel, and the front as sharp as the particles. A particle whose kernel meets no such cell puts
/// its volume in its own cell. The sum over cells is the resident volume of the particles on `geo`.
void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume);
/// As above, over the cells of `window` only (depositWindow's, for the same result): `window_volume` holds a value
/// per cell of the window, row by row (resized if needed).
void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, const CellWindow& window, std::vector<double>& window_volume);

}  // namespace lava
