// What a step reads and writes on the device: numerics, the step state, particle arrays and per-step fields.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/rheology.hpp"
#include "lava_forecast/core/types.hpp"
#include "neighbour_search.cuh"

namespace lava {
namespace {

// ------------------------------------------------------------------ parameters and state --------------------
struct NumParams {
  double support, eta, min_support, max_support, quadrature;
  double mobility, sqa, kernel_extent, max_green_radius, hmin;
  double cfl, diffusion_number, shifting, relaxation_floor;
  double implicit_gain;  // 1: explicit
  double merge_spacing;  // 0: no merging
  KernelKind kernel;
  int green;
  Tiling tiles;
  const double* member_mobility;  // one factor per member (batched ensembles), or null
  int member_steps;               // 1: each batched member takes its own stable step (its limits at dt_min + 3 m)
  double* member_outflow;         // [m3] per member, or null
  // Thermal scenes only (ThermalOptions); the isothermal kernels never read them.
  double rho_g, density;
  rheology::ViscosityModel viscosity;
  rheology::YieldModel yield;
  rheology::CoolingModel cooling;
};

/// Slots of the reduced step limits in Impl::d_dtmin, kLimits a member.
constexpr int kAdvectionLimit = 0, kExplicitLimit = 1, kImplicitLimit = 2, kLimits = 3;

/// The step controller's state. A batch of members holds one per member (Pass::st[m]), so that each member steps
/// with its own stable step, as it would alone; one that has reached its target waits, its particles untouched,
/// while the others catch up.
struct StepState {
  double t, t_target, dt;
  double dt_min, dt_max;
  double outflow;
  unsigned long long steps;
  int active;  // this step moves particles
  int error;   // non-positive or NaN step
  double error_t;
  // Semi-implicit surface (the CPU's dt_prev_ and the locals of its fields()).
  double dt_prev;   // last stable step before output times clipped it [s]; 0: none yet
  double dt_free;   // this step's semi-implicit limit before output times [s]
  double dt_solve;  // the step the surface is relaxed for [s]
  int solve;        // this step relaxes the surface
};

struct Arrays {  // the persistent particle state, one buffer set
  double *x, *y, *vol, *h, *ux, *uy, *rs;
  unsigned char* alive;
  double* T;  // temperature [K]; null when the scene is isothermal
};

struct Scratch {  // per-step fields
  double *rsu, *area, *s, *cgx, *cgy, *gsx, *gsy, *q0x, *q0y, *dtp;
  double *dif, *dti;  // capped diffusivity D_i [m2/s]; the particle's semi-implicit diffusive limit [s]
  float4* conv;  // what the Green convolution reads of each neighbour, in one 16-byte load: area, q0x, q0y, u0
  double* mob;   // thermal only: c(T) times the plug factor [1/(m s)]
  float2* off;   // position from the origin of its cell [m], in float: the Green convolution's distances
  int* cx;       // that cell's index along x in its member's grid
  double *pgx, *pgy;  // the gradient fallback's prior, the smoothed bed's and the volumes' slope [m/m] (semi-implicit)
};

/// The semi-implicit surface's couplings a_ij of one step: the step's first Jacobi sweep searches the neighbours
/// and stores each thread's terms, in the order it visits them, for the later sweeps to read (the CPU's
/// relaxSurface stores them alike). Slot k of thread t lies at k * stride + t, so that a warp's loads of one slot
/// are coalesced. A thread whose row does not fit, or that has none (t >= stride), searches in every sweep: its
/// sums are then the same terms in the same order either way.
struct Couplings {
  static constexpr unsigned kUnstored = 0xffffffffu;  ///< count of a thread whose row did not fit
  unsigned* j = nullptr;      ///< [slots * stride] each slot's neighbour (sorted index)
  double* a = nullptr;        ///< [slots * stride] each slot's a_ij [1/s]
  unsigned* count = nullptr;  ///< [stride] slots the thread filled, or kUnstored
  double* diag = nullptr;     ///< [stride] the thread's share of sum_j a_ij [1/s]
  unsigned* longest = nullptr;  ///< [1] the longest row that did not fit, for the host to grow the rows to
  std::size_t stride = 0;     ///< threads with a row (0: none stored)
  unsigned slots = 0;         ///< slots a row holds
};

/// Everything a per-particle pass of a step reads: one value for every kernel of the step, so that the
/// one-launch-per-pass path and the persistent step loop (persistent_step.cuh) call the same bodies.
struct Pass {
  std::size_t n = 0;         ///< particles in the arrays, dead ones included
  Arrays p{};                ///< in cell order (after the step's gather)
  Scratch f{};
  const GridParams* grid = nullptr;
  const unsigned* cstart = nullptr;  ///< first sorted index of each cell
  const unsigned* cend = nullptr;    ///< one past the last
  DevTerrain terrain{};
  NumParams np{};
  StepState* st = nullptr;  ///< one per member (stateOf)
  unsigned long long* pairs = nullptr;  ///< profiling: neighbour pairs visited, or null
  unsigned lanes = 1;                   ///< threads per particle in the neighbour loops
  unsigned* partner = nullptr;          ///< merging: nearest over-stacked neighbour
  double *pdx = nullptr, *pdy = nullptr;  ///< merging: displacement from it [m]
  /// Split forecasts: each slot's place in the order all strips share (its slot before the sort), so that the
  /// strips on both sides of an edge break merge ties alike; null: the slot itself.
  const unsigned* rank = nullptr;
  Couplings cp{};  ///< semi-implicit steps: the rows of the Jacobi sweeps
  /// The step limits [s] (kLimits a member, as limitsOf reads them) that the passes finding them fold in as
  /// they go (foldLimit), reset by the thickness pass; null: the passes leave them to a reduction over the
  /// particles' limits (f.dtp, f.dti).
  double* fold = nullptr;
  /// With fold: the blocks of the pass that finished, for the last to run the controller (controlAfterLastBlock);
  /// null: a controller's launch after the pass does.
  unsigned* fold_done = nullptr;
};

/// The global index of this thread in a one-launch-per-pass kernel.
__device__ __forceinline__ std::size_t globalThread() {
  return blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
}

__host__ __device__ __forceinline__ bool finished(const StepState* st) { return st && (st->error || !(st->t < st->t_target)); }

/// The state of particle i's member (the only one without a batch).
__device__ __forceinline__ StepState* stateOf(const Pass& c, std::size_t i) { return c.st + memberOf(c.np.tiles, c.p.x[i]); }

/// The scene's mobility [1/(m s)] times the member's factor (a batched member's perturbed viscosity).
__device__ __forceinline__ double mobilityFactor(const NumParams& np, double x) {
  return np.member_mobility ? np.member_mobility[memberOf(np.tiles, x)] : 1.0;
}
/// A particle leaves the domain: its volume counts as its member's outflow.
__device__ __forceinline__ void addOutflow(StepState* st, const NumParams& np, double x, double vol) {
  atomicAdd(&st->outflow, vol);
  if (np.member_outflow) atomicAdd(&np.member_outflow[memberOf(np.tiles, x)], vol);
}

/// Profiling only: one atomic per converged group of lanes (the lanes that reach this point together).
__device__ __forceinline__ void addPairs(unsigned long long* pairs, unsigned long long n) {
  if (!pairs) return;
  const unsigned mask = __activemask();
  const unsigned sum = __reduce_add_sync(mask, static_cast<unsigned>(n));
  if ((threadIdx.x & 31u) == static_cast<unsigned>(__ffs(mask) - 1)) atomicAdd(pairs, static_cast<unsigned long long>(sum));
}

}  // namespace
}  // namespace lava
