// The step controllers' launches, merging, advection and the per-particle bookkeeping kernels.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>
#include <math_constants.h>

#include "lava_forecast/core/sph_kernel.hpp"
#include "step_control.cuh"
#include "step_state.cuh"

namespace lava {
namespace {

/// Merging over-stacked particles, part 1 (the CPU's mergeOverStacked): each over-stacked particle's nearest
/// over-stacked neighbour within the merge spacing, or kNoPartner, and its displacement from it. Thread t is a
/// lane of its particle's group (particleOf), as in the neighbour passes: a stacked pond's cells hold tens of
/// particles each, which one thread a particle visits one after another.
constexpr unsigned kNoPartner = ~0u;
__device__ __forceinline__ void mergeFindAt(std::size_t t, const Pass& c) {
  Lane lane;
  const std::size_t i = particleOf(t, c.lanes, lane);
  const Arrays& p = c.p;
  unsigned* partner = c.partner;
  if (i >= c.n || !stateOf(c, i)->active) return;
  if (!lane.rank) partner[i] = kNoPartner;
  const double m = c.np.merge_spacing;
  const double* A = c.f.area;
  if (!p.alive[i] || !overStacked(A[i], m)) return;
  const unsigned ui = static_cast<unsigned>(i);
  unsigned best = kNoPartner, best_rank = kNoPartner;
  double best_r2 = m * m, bx = 0.0, by = 0.0;
  forEachNeighbour(*c.grid, c.cstart, c.cend, p.x, p.y, p.x[i], p.y[i], m, [&](unsigned j, double dx, double dy, double r2) {
    const unsigned rj = c.rank ? c.rank[j] : j;
    if (j == ui || !overStacked(A[j], m) || !nearerPartner(r2, rj, best_r2, best_rank)) return;
    best = j;
    best_rank = rj;
    best_r2 = r2;
    bx = dx;
    by = dy;
  }, lane);
  // (distance, rank) orders the candidates totally, so every lane ends with the one a single thread finds.
  for (unsigned o = lane.size >> 1; o; o >>= 1) {
    const double r2 = __shfl_xor_sync(lane.mask, best_r2, o), dx = __shfl_xor_sync(lane.mask, bx, o),
                 dy = __shfl_xor_sync(lane.mask, by, o);
    const unsigned j = __shfl_xor_sync(lane.mask, best, o), rj = __shfl_xor_sync(lane.mask, best_rank, o);
    if (!nearerPartner(r2, rj, best_r2, best_rank)) continue;
    best = j;
    best_rank = rj;
    best_r2 = r2;
    bx = dx;
    by = dy;
  }
  if (lane.rank) return;
  partner[i] = best;
  c.pdx[i] = bx;
  c.pdy[i] = by;
}

/// Part 2: the lower rank of each mutually nearest pair absorbs the other (pairs are disjoint, so no races);
/// the absorbed one dies without outflow and sorts away at the next step.
__device__ __forceinline__ void mergeApplyAt(std::size_t i, const Pass& c) {
  const Arrays& p = c.p;
  const unsigned* partner = c.partner;
  if (i >= c.n || !stateOf(c, i)->active) return;
  const unsigned j = partner[i];
  if (j == kNoPartner || partner[j] != static_cast<unsigned>(i)) return;
  if (c.rank ? c.rank[j] <= c.rank[i] : j <= i) return;
  const double vi = p.vol[i], vj = p.vol[j];
  double x = p.x[i] - volumeMean(vi, 0.0, vj, c.pdx[i]), y = p.y[i] - volumeMean(vi, 0.0, vj, c.pdy[i]);
  c.terrain.wrap(x, y);
  p.x[i] = x;
  p.y[i] = y;
  p.ux[i] = volumeMean(vi, p.ux[i], vj, p.ux[j]);
  p.uy[i] = volumeMean(vi, p.uy[i], vj, p.uy[j]);
  if (p.T) p.T[i] = volumeMean(vi, p.T[i], vj, p.T[j]);
  p.rs[i] = dclamp(c.np.eta * sqrt(c.f.area[i] + c.f.area[j]), c.np.min_support, c.np.max_support);
  p.vol[i] = vi + vj;
  p.vol[j] = 0.0;
  p.alive[j] = 0;
}

/// 4. Forward Euler with particle shifting; particles landing on nodata or off the map become outflow. Thermal:
/// the CPU's cool(dt), on the thickness of the step.
template <bool kThermal>
__device__ __forceinline__ void advectAt(std::size_t i, const Pass& c) {
  const Arrays& p = c.p;
  const NumParams& np = c.np;
  if (i >= c.n) return;
  StepState* st = stateOf(c, i);
  if (!st->active || !p.alive[i]) return;
  const double dt = st->dt;
  const double ux = p.ux[i], uy = p.uy[i];
  double sx, sy;
  shiftDisplacement(np.shifting, c.f.rsu[i], hypot(ux, uy) * dt, c.f.cgx[i], c.f.cgy[i], sx, sy);
  if constexpr (kThermal) p.T[i] = np.cooling.cooled(p.T[i], dmax(p.h[i], np.hmin), np.density, dt);
  double x = p.x[i] + ux * dt + sx, y = p.y[i] + uy * dt + sy;
  c.terrain.wrap(x, y);
  if (c.terrain.valid(x, y)) {
    p.x[i] = x;
    p.y[i] = y;
  } else {  // keeps its last position, so it cannot stretch the grid's bounding box, and sorts to the end
    p.alive[i] = 0;
    addOutflow(st, np, p.x[i], p.vol[i]);
  }
}

/// The controllers, one thread per member.
__global__ void implicitControlDevice(const double* dt_min, NumParams np, StepState* st) {
  const int m = static_cast<int>(globalThread());
  if (m < np.tiles.members) implicitControl(limitsOf(dt_min, np, m), np, st + m);
}
__global__ void stepControlDevice(const double* dt_min, NumParams np, StepState* st) {
  const int m = static_cast<int>(globalThread());
  if (m < np.tiles.members) stepControl(limitsOf(dt_min, np, m), np, st + m);
}

/// Every member's limits to +inf, before memberMinDevice reduces a step's.
__global__ void resetLimitsDevice(double* dt_min, int count) {
  const int k = static_cast<int>(globalThread());
  if (k < count) dt_min[k] = CUDART_INF;
}
/// Member m's least of `in` over its particles into dt_min[kLimits m + slot]. Non-negative doubles order like
/// their bit patterns, so a min on the bits is exact and independent of the order; a NaN or a non-positive
/// limit counts as 0, which the controller reports as a failed step. Particles sort by member, so nearly every
/// warp holds one member and makes one atomic.
__global__ void memberMinDevice(std::size_t n, const double* __restrict__ in, const double* __restrict__ x,
                                Tiling tiles, double* dt_min, int slot) {
  const std::size_t i = globalThread();
  const bool have = i < n;
  const double v = have ? in[i] : CUDART_INF;
  unsigned long long bits = v > 0 ? static_cast<unsigned long long>(__double_as_longlong(v)) : 0ull;
  const int m = have ? memberOf(tiles, x[i]) : -1;
  const int m0 = __shfl_sync(0xffffffffu, m, 0);
  auto at = [&](int k) { return reinterpret_cast<unsigned long long*>(dt_min + kLimits * k + slot); };
  if (__all_sync(0xffffffffu, m == m0 || m < 0)) {
    for (int o = 16; o > 0; o >>= 1) bits = min(bits, __shfl_xor_sync(0xffffffffu, bits, o));
    if ((threadIdx.x & 31u) == 0 && m0 >= 0) atomicMin(at(m0), bits);
  } else if (m >= 0) {
    atomicMin(at(m), bits);
  }
}
__global__ void mergeFindDevice(const Pass c) { mergeFindAt(globalThread(), c); }
__global__ void mergeApplyDevice(const Pass c) { mergeApplyAt(globalThread(), c); }
template <bool kThermal>
__global__ void advectDevice(const Pass c) { advectAt<kThermal>(globalThread(), c); }

/// Flags particles that stand on no data or off the map (the CPU's removeOutflow at the start of advance and
/// after setTerrain).
__global__ void validateDevice(std::size_t n, Arrays p, DevTerrain terrain, NumParams np, StepState* st) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n || !p.alive[i]) return;
  if (!terrain.valid(p.x[i], p.y[i])) {
    p.alive[i] = 0;
    addOutflow(st, np, p.x[i], p.vol[i]);
  }
}

/// Squared distance from each query point to its nearest particle within `radius` (as bit patterns: non-negative
/// doubles order like their 64-bit integers, so atomicMin on the bits is a min on the values).
__global__ void clearanceDevice(std::size_t n, const double* __restrict__ X, const double* __restrict__ Y,
                                const double* __restrict__ qx, const double* __restrict__ qy, int nq, double radius,
                                int px, int py, double lx, double ly, unsigned long long* best) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n) return;
  const double xi = X[i], yi = Y[i], r2max = radius * radius;
  for (int q = 0; q < nq; ++q) {
    double dx = qx[q] - xi, dy = qy[q] - yi;
    if (px) dx -= lx * round(dx / lx);
    if (py) dy -= ly * round(dy / ly);
    const double r2 = __dadd_rn(__dmul_rn(dx, dx), __dmul_rn(dy, dy));  // no FMA: the CPU's rounding
    if (r2 < r2max) atomicMin(&best[q], static_cast<unsigned long long>(__double_as_longlong(r2)));
  }
}

__global__ void probeDevice(int* out) { *out = 42; }

}  // namespace
}  // namespace lava
