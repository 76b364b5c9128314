// Resolved numerical settings: every "auto" of SolverOptions turned into a number for one scene.
#pragma once

#include "lava_forecast/core/scene.hpp"

namespace lava {

/// What a solver needs to run, all derived once from a Scene (see deriveNumerics and docs/method.md).
struct Numerics {
  LavaProperties lava;
  ThermalOptions thermal;  ///< the scene's, as it is
  VelocityModel velocity = VelocityModel::Green;
  KernelKind kernel = KernelKind::Exact;
  double alpha = 2.5;             ///< [-]
  double spacing = 1.0;           ///< nominal particle spacing dx_p [m]
  double particle_volume = 1.0;   ///< volume a vent gives each new particle [m3]
  double support = 2.0;           ///< nominal thickness-kernel (Wendland C2) support radius R_s [m]
  /// Lattice sum of the thickness kernel at the smoothing ratio R_s / dx_p [-]: thickness = sum_j V_j W_ij / this,
  /// so well-spread particles read their volume per area instead of 1.4% more (wendland::latticeSum).
  double thickness_quadrature = 1.0;
  double min_support = 1.0;       ///< adaptive support radius bounds [m]: R_i = eta sqrt(V_i/h_i) clamped
  double max_support = 8.0;
  double kernel_extent = 8.231;   ///< kR at which the Green tail equals the tolerance [-]
  double max_green_radius = 6.0;  ///< cap of the Green support radius [m]
  double cfl = 0.25;              ///< [-]
  double diffusion_number = 0.2;  ///< [-]
  double min_thickness = 1e-3;    ///< [m]
  double shifting = 0.1;          ///< [-]
  /// Shortest relaxation time R_i^2 / D_i of a particle-scale surface wave [s]: caps the lubrication
  /// diffusivity D_i = c h_i^3 at R_i^2 / floor (0 = off).
  double relaxation_floor = 0.0;
  std::size_t max_particles = 2000000;
  int threads = 0;
};

/// The lubrication diffusivity c h^3 = D [m2/s], capped so that a wave of the support radius R [m] relaxes no
/// faster than `floor_s` [s] (Numerics::relaxation_floor; 0 = no cap). Shared by the CPU and CUDA backends.
LAVA_HD double cappedDiffusivity(double D, double R, double floor_s) {
  return floor_s > 0 && D * floor_s > R * R ? R * R / floor_s : D;
}

class Terrain;
/// Derives the numerics of a scene on a terrain: the particle spacing follows the DEM cell and a lubrication
/// estimate of the flow thickness, unless the scene sets them.
Numerics deriveNumerics(const Scene& scene, const Terrain& terrain);

/// Solves kR K1(kR) = tail for kR (the truncation radius in units of 1/k).
double kernelExtentForTail(double tail);

}  // namespace lava
