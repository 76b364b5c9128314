// Resolved numerical settings: every "auto" of SolverOptions turned into a number for one scene.
#pragma once

#include "lava_forecast/core/bessel.hpp"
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
  double implicit_gain = 40.0;    ///< SolverOptions::implicit_gain; 1 = explicit [-]
  int implicit_sweeps = 16;       ///< [-]
  /// Particles whose local spacing sqrt(V/h) is below this, and a neighbour as over-stacked within it, merge
  /// in pairs (docs/method.md, "Merging over-stacked particles") [m]; 0 = off.
  double merge_spacing = 0.0;
  std::size_t max_particles = 2000000;
  int threads = 0;
};

/// The lubrication diffusivity c h^3 = D [m2/s], capped so that a wave of the support radius R [m] relaxes no
/// faster than `floor_s` [s] (Numerics::relaxation_floor; 0 = no cap). Shared by the CPU and CUDA backends.
LAVA_HD double cappedDiffusivity(double D, double R, double floor_s) {
  return floor_s > 0 && D * floor_s > R * R ? R * R / floor_s : D;
}

/// Truncated support R_g [m] of the Green kernel of wavenumber k [1/m] (docs/method.md, "Truncation"): the
/// tail radius kernel_extent / k within the cap, and within the paper series' zero for the series kernel.
LAVA_HD double greenSupportRadius(double k, double kernel_extent, double max_green_radius, bool series) {
  double rg = max_green_radius < kernel_extent / k ? max_green_radius : kernel_extent / k;
  if (series && bessel::kPaperSeriesZero / k < rg) rg = bessel::kPaperSeriesZero / k;
  return rg;
}

/// Length over which the Green kernel smooths at thickness h [m] (the receiving particle's): min(1/k, R_g/3),
/// k = sqrt(alpha)/h; 0 for the local model.
LAVA_HD double greenSmoothingLength(bool green, double h, double sqa, double kernel_extent, double max_green_radius,
                                    bool series) {
  if (!green) return 0.0;
  const double k = sqa / h;
  const double rg = greenSupportRadius(k, kernel_extent, max_green_radius, series);
  return 1.0 / k < rg / 3.0 ? 1.0 / k : rg / 3.0;
}

/// Explicit diffusive step limit [s] of a particle of support R [m], Green smoothing length l [m] and
/// diffusivity D [m2/s] (docs/method.md, "Time step"): the shortest resolved wave, 2.5/R, relaxes at
/// D (2.5/R)^2 / (1 + (2.5 l/R)^2).
LAVA_HD double diffusiveStep(double diffusion_number, double R, double l, double D) {
  return diffusion_number * (R * R + 6.25 * l * l) / D;
}

/// Semi-implicit surface (docs/method.md): the coupling a_ij [1/s] of particles i and j in the backward-Euler
/// system S*_i - S_i = dt sum_j a_ij (S*_j - S*_i), Brookshaw's SPH form of div(D grad S) with the Wendland
/// kernel of the smaller support, so that a_ij A_i = a_ji A_j: the system is symmetric in the particles' areas.
/// `dwdr_over_r` is wendland::derivOverR(r, min(R_i, R_j)) [1/m4], `area_j` [m2], D [m2/s].
LAVA_HD double surfaceCoupling(double area_j, double D_i, double D_j, double dwdr_over_r) {
  return -area_j * (D_i + D_j) * dwdr_over_r;
}

/// How much a semi-implicit step may grow over the last one [-] (docs/method.md).
constexpr double kImplicitGrowth = 1.25;
/// A step's diffusive limits [s] (docs/method.md, "Semi-implicit surface step"): the explicit one, and the one a
/// semi-implicit step keeps, the same limit with the relaxation floor raised implicit_gain times. Only particles
/// that relax faster than that raised floor (deep ponds) step past their explicit limit.
struct DiffusiveLimits {
  double explicit_step = HUGE_VAL;
  double implicit_step = HUGE_VAL;
  /// The longest semi-implicit step before output times clip it [s], no more than kImplicitGrowth times the
  /// last stable step `dt_prev` [s] (0: none yet, grow from the explicit limit), so that the surface is relaxed
  /// for about the step the advection limit then lets through.
  LAVA_HD double semiImplicitStep(double dt_prev) const {
    const double grown = kImplicitGrowth * (dt_prev > 0 ? dt_prev : explicit_step);
    return implicit_step < grown ? implicit_step : grown;
  }
};

/// One particle's DiffusiveLimits [s] at diffusivity D = c h^3 [m2/s]: diffusiveStep with D capped by the
/// relaxation floor `floor_s` [s], and with it capped by that floor raised `gain` times.
LAVA_HD DiffusiveLimits particleDiffusiveLimits(double diffusion_number, double R, double l, double D, double floor_s,
                                                double gain) {
  DiffusiveLimits lim;
  lim.explicit_step = diffusiveStep(diffusion_number, R, l, cappedDiffusivity(D, R, floor_s));
  lim.implicit_step = diffusiveStep(diffusion_number, R, l, cappedDiffusivity(D, R, gain * floor_s));
  return lim;
}

/// Bounds the depth-averaged velocity (ux, uy) [m/s] to the speed umax [m/s], keeping its direction.
LAVA_HD void capSpeed(double& ux, double& uy, double umax) {
  const double u = hypot(ux, uy);
  if (u > umax) {
    ux *= umax / u;
    uy *= umax / u;
  }
}

/// Advective step limit [s]: `cfl` local spacings sqrt(area) [m2] per step at speed u [m/s]; infinite at rest.
LAVA_HD double advectionStep(double cfl, double area, double u) { return u > 0 ? cfl * sqrt(area) / u : HUGE_VAL; }

/// Merging over-stacked particles (docs/method.md): a particle of area V/h [m2] below merge_spacing^2 packs
/// closer than its thickness kernel's floor support resolves.
LAVA_HD bool overStacked(double area, double merge_spacing) { return area < merge_spacing * merge_spacing; }
/// The preferred partner of two at squared distances r2 < best_r2 [m2], or as near and of lower index.
LAVA_HD bool nearerPartner(double r2, unsigned j, double best_r2, unsigned best) {
  return r2 < best_r2 || (r2 == best_r2 && j < best);
}
/// Volume-weighted mean of a and b carried by volumes vi and vj [m3]: the merged particle's position offset,
/// velocity and temperature, so that its momentum and heat are the pair's.
LAVA_HD double volumeMean(double vi, double a, double vj, double b) { return (vi * a + vj * b) / (vi + vj); }

class Terrain;
/// Derives the numerics of a scene on a terrain: the particle spacing follows the DEM cell and a lubrication
/// estimate of the flow thickness, unless the scene sets them.
Numerics deriveNumerics(const Scene& scene, const Terrain& terrain);

/// Longest time a vent at its peak rate takes to fill one particle at the automatic spacing [s].
constexpr double kMaxReleaseInterval = 60.0;
/// Lava this many reference thicknesses deep is the thinnest the automatic relaxation floor slows [-].
constexpr double kFloorDepthRatio = 10.0;
/// The automatic relaxation floor [s] (docs/method.md, "Relaxation floor"): the relaxation time R^2 / (c h^3) of a
/// wave of the nominal support R [m] in lava kFloorDepthRatio times the reference thickness h_ref [m] deep, for
/// mobility c [1/(m s)]. Set by the lava and the resolution, never by the horizon: flows up to ten times their
/// vent-fed thickness keep their own diffusivity, and only deeper ponds relax at that pace.
double autoRelaxationFloor(double support, double c, double h_ref);

/// Solves kR K1(kR) = tail for kR (the truncation radius in units of 1/k).
double kernelExtentForTail(double tail);

}  // namespace lava
