// Particle volume onto a raster: the one rule both backends use for the thickness outputs, so that CPU and GPU
// rasters of the same particles agree to the bit.
#pragma once

#include <vector>

#include "lava_forecast/core/particles.hpp"
#include "lava_forecast/core/raster.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// Adds every particle's volume [m3] to `cell_volume` (one value per cell of `geo`, resized if needed), spread by
/// the Wendland thickness kernel of the particle's support (`default_support` [m] where none is set yet) and
/// renormalised over the cells whose centre has terrain data; a particle whose kernel meets no such cell puts
/// its volume in its own cell. The sum over cells is the resident volume of the particles on `geo`.
void depositParticles(const ParticleSet& p, double default_support, const Terrain& terrain,
                      const RasterGeometry& geo, std::vector<double>& cell_volume);

}  // namespace lava
