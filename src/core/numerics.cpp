#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/sph_kernel.hpp"

#include <algorithm>
#include <cmath>

#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

double kernelExtentForTail(double tail) {
  // kR K1(kR) falls monotonically from 1 (kR -> 0) to 0.
  double lo = 1e-6, hi = 60.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (green::tailMass(mid) > tail ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double autoRelaxationFloor(double support, double c, double h_ref) {
  const double h_deep = kFloorDepthRatio * h_ref;
  return support * support / (c * h_deep * h_deep * h_deep);
}

Numerics deriveNumerics(const Scene& scene, const Terrain& terrain) {
  const SolverOptions& o = scene.solver;
  Numerics n;
  n.lava = scene.lava;
  n.thermal = scene.thermal;
  n.velocity = o.velocity;
  n.kernel = o.kernel;
  n.alpha = o.alpha;
  n.cfl = o.cfl;
  n.diffusion_number = o.diffusion_number;
  n.min_thickness = o.min_thickness;
  n.shifting = o.shifting;
  n.implicit_gain = o.implicit_gain;
  n.implicit_sweeps = o.implicit_sweeps;
  n.max_particles = o.max_particles;
  n.threads = o.threads;

  // Nothing here depends on the duration asked: the state at time t is the same whatever the horizon
  // (docs/method.md, "Scale-aware defaults"). The schedule's peak rate is a property of the eruption.
  double qmax = 0.0;
  for (const Vent& v : scene.vents) qmax = std::max(qmax, v.rate.maxRate());
  // Thickness scale of a flow fed at qmax on a flat bed (Huppert's constant-flux current, docs/physics.md C1):
  // the mean of (Q/c)^(1/4) Phi over the current is about 0.8 (Q/c)^(1/4). Steeper beds give thinner flows.
  const double c = scene.lava.mobility();
  double h_ref = o.reference_thickness;
  if (h_ref <= 0) h_ref = qmax > 0 ? std::clamp(0.8 * std::pow(qmax / c, 0.25), 0.05, 50.0) : 1.0;

  // Spacing: half a DEM cell, so that the thickness kernel (2.5 spacings) resolves the terrain's own cell, or
  // finer (down to a quarter) where a vent at its peak rate would otherwise take more than kMaxReleaseInterval to
  // fill one particle, so that a trickle still moves. A wall budget (solver.wall_budget) chooses it instead.
  const double cell = std::min(terrain.geometry().dx, terrain.geometry().dy);
  double dx = o.particle_spacing;
  if (dx <= 0)
    dx = qmax > 0 ? std::clamp(std::sqrt(qmax * kMaxReleaseInterval / h_ref), cell / 4.0, cell / 2.0) : cell / 2.0;
  n.spacing = dx;
  n.particle_volume = h_ref * dx * dx;
  n.support = o.smoothing_ratio * dx;
  n.thickness_quadrature = wendland::latticeSum(o.smoothing_ratio);
  n.min_support = 0.5 * n.support;
  n.max_support = 4.0 * n.support;
  n.kernel_extent = kernelExtentForTail(o.kernel_tail);
  n.max_green_radius = o.max_kernel_ratio * n.support;
  n.merge_spacing = o.merge_ratio * dx;
  n.relaxation_floor = o.relaxation_floor < 0 ? autoRelaxationFloor(n.support, c, h_ref) : o.relaxation_floor;
  return n;
}

}  // namespace lava
