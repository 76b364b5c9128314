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

/// Adds every particle's volume [m3] to `cell_volume` (one value per cell of `geo`, resized if needed), spread by
/// the Wendland thickness kernel of the particle's support (`default_support` [m] where none is set yet) and
/// renormalised over the covered cells (kCoverRatio) whose centre has terrain data: the interior is as smooth as
/// the thickness kernel, and the front as sharp as the particles. A particle whose kernel meets no such cell puts
/// its volume in its own cell. The sum over cells is the resident volume of the particles on `geo`.
void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume);

}  // namespace lava
