// The neighbour passes of a step: thickness, corrected gradient, Jacobi relaxation, Green convolution.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>
#include <math_constants.h>

#include <cstdint>

#include "lava_forecast/core/corrected_gradient.hpp"
#include "lava_forecast/core/fixed_point.hpp"
#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/sph_kernel.hpp"
#include "step_control.cuh"
#include "step_state.cuh"

namespace lava {
namespace {

/// 1. Thickness and the next support radius (kAhead: forEachNeighbour's).
template <bool kAhead>
__device__ __forceinline__ void thicknessAt(std::size_t t, const Pass& c) {
  Lane lane;
  const std::size_t i = particleOf(t, c.lanes, lane);
  const Arrays& p = c.p;
  const Scratch& f = c.f;
  const NumParams& np = c.np;
  resetFold(c, t);
  if (i >= c.n || finished(stateOf(c, i)) || !p.alive[i]) return;
  const GridParams g = *c.grid;
  const double xi = p.x[i], yi = p.y[i];
  const double R = p.rs[i] > 0 ? p.rs[i] : np.support;
  const double* V = p.vol;
  std::int64_t acc = 0;
  int count = 0;
  unsigned long long visited = 0;
  const double distinct2 = 0.0025 * R * R;
  forEachNeighbour<kAhead>(g, c.cstart, c.cend, p.x, p.y, xi, yi, R, [&](unsigned j, double, double, double r2) {
    acc += fixedpoint::toFixed(V[j] * wendland::value(sqrt(r2), R));
    count += (r2 > distinct2 || j == static_cast<unsigned>(i)) ? 1 : 0;
    ++visited;
  }, lane);
  addPairs(c.pairs, visited);
  // Fixed point: the sum is exact, so the thickness does not depend on how the lanes split the neighbours.
  acc = static_cast<std::int64_t>(groupSum(lane, static_cast<long long>(acc)));
  count = groupSum(lane, count);
  if (lane.rank) return;
  const double h = fixedpoint::toDouble(acc) / np.quadrature;
  p.h[i] = h;
  f.rsu[i] = R;
  const double area = V[i] / h;
  f.area[i] = area;
  f.s[i] = c.terrain.height(xi, yi) + h;
  const CellOffset o = cellOffset(g, xi, yi);
  f.off[i] = o.off;
  f.cx[i] = o.ci;
  double next = np.eta * sqrt(area);
  if (count < kMinNeighbours) next = dmax(next, 1.3 * R);
  p.rs[i] = dclamp(next, np.min_support, np.max_support);
}

/// smoothedBedGradient on a particle's group: its seven terrain reads one a lane where the group has eight lanes
/// (a read is a dependent chain of loads, and lane 0 alone would take them one after another), the result on
/// lane 0 and 0 on the others, as the neighbour sums start.
__device__ __forceinline__ void bedPriorOnLanes(const DevTerrain& t, double x, double y, double d, const Lane& lane,
                                                double& ox, double& oy) {
  ox = oy = 0.0;
  if (lane.size < 8) {
    if (!lane.rank) smoothedBedGradient(t, x, y, d, ox, oy);
    return;
  }
  const double mine = lane.rank < 7 ? bedRead(t, x, y, d, lane.rank) : 0.0;
  double r[7];
  for (int k = 0; k < 7; ++k) r[k] = __shfl_sync(lane.mask, mine, k, lane.size);
  if (!lane.rank) bedGradientFrom(r, d, ox, oy);
}

/// 2. Corrected surface gradient (with the CPU's fallback), concentration gradient, 0-th order flux and speed.
/// The second pass of a semi-implicit step (`dS` = S* - S, not null) reads the relaxed surface S + dS and the
/// first pass's diffusivity, and leaves the concentration gradient and the mobility as they are.
template <bool kThermal>
__device__ __forceinline__ void gradientAt(std::size_t t, const Pass& c, const double* dS) {
  Lane lane;
  const std::size_t i = particleOf(t, c.lanes, lane);
  const Arrays& p = c.p;
  const Scratch& f = c.f;
  const NumParams& np = c.np;
  const bool first = dS == nullptr;
  if (i >= c.n) return;
  const StepState* st = stateOf(c, i);
  if (finished(st) || (!first && !st->solve)) return;
  if (!p.alive[i]) {
    if (first && !lane.rank) f.dtp[i] = f.dti[i] = CUDART_INF;
    return;
  }
  const GridParams g = *c.grid;
  const double xi = p.x[i], yi = p.y[i];
  const double* A = f.area;
  const double* S = f.s;
  const unsigned ui = static_cast<unsigned>(i);
  CorrectedGradient cg;
  double cx = 0, cy = 0;
  const double si = first ? S[i] : S[i] + dS[i], R = f.rsu[i];
  unsigned long long visited = 0;
  forEachNeighbour(g, c.cstart, c.cend, p.x, p.y, xi, yi, R, [&](unsigned j, double dx, double dy, double r2) {
    ++visited;
    if (j == ui) return;
    const double r = sqrt(r2);
    cg.add(A[j] * wendland::derivOverR(r, R), dx, dy, (first ? S[j] : S[j] + dS[j]) - si);
    if (first) addConcentration(A[j], r, R, dx, dy, ui, j, cx, cy);
  }, lane);
  addPairs(c.pairs, visited);
  cg.m00 = groupSum(lane, cg.m00); cg.m01 = groupSum(lane, cg.m01); cg.m11 = groupSum(lane, cg.m11);
  cg.gx = groupSum(lane, cg.gx); cg.gy = groupSum(lane, cg.gy);
  if (first) { cx = groupSum(lane, cx); cy = groupSum(lane, cy); }
  const double lmin = cg.smallestEigenvalue();
  double sx, sy;
  if (lmin >= CorrectedGradient::kTrusted) {
    cg.solve(sx, sy);
  } else {
    // The prior depends on the bed, the positions and the volumes, which the relaxed surface leaves as they were,
    // and the matrix's smallest eigenvalue sums the same terms in both passes: the second pass falls back where
    // the first did and reads the first's prior (semi-implicit steps store it, in f.pgx and f.pgy).
    double ghx = 0.0, ghy = 0.0;
    if (first || !f.pgx) {
      bedPriorOnLanes(c.terrain, xi, yi, 0.5 * R, lane, ghx, ghy);
      const double* V = p.vol;
      forEachNeighbour(g, c.cstart, c.cend, p.x, p.y, xi, yi, R, [&](unsigned j, double dx, double dy, double r2) {
        const double w = V[j] * wendland::derivOverR(sqrt(r2), R);
        ghx += w * dx;
        ghy += w * dy;
      }, lane);
      ghx = groupSum(lane, ghx);
      ghy = groupSum(lane, ghy);
      if (first && f.pgx && !lane.rank) {
        f.pgx[i] = ghx;
        f.pgy[i] = ghy;
      }
    } else {
      ghx = f.pgx[i];
      ghy = f.pgy[i];
    }
    cg.solveAroundPrior(lmin, ghx, ghy, sx, sy);
  }
  if (lane.rank) return;
  f.gsx[i] = sx;
  f.gsy[i] = sy;
  const double h = p.h[i];
  if (first) {
    f.cgx[i] = cx;
    f.cgy[i] = cy;
    double ci = np.mobility;
    if constexpr (kThermal) ci = rheology::binghamMobility(np.viscosity, np.yield, np.rho_g, p.T[i], h, hypot(sx, sy));
    ci *= mobilityFactor(np, xi);  // exactly 1 outside batched ensembles
    if constexpr (kThermal) f.mob[i] = ci;
    f.dif[i] = cappedDiffusivity(ci * h * h * h, R, np.relaxation_floor);
    // The diffusive limits, explicit and with the floor raised (the CPU's gradients()).
    const double hk = dmax(h, np.hmin);
    const double l_eff = greenSmoothingLength(np.green, hk, np.sqa, np.kernel_extent, np.max_green_radius,
                                              np.kernel == KernelKind::Series);
    const double Dk = ci * hk * hk * hk;
    const DiffusiveLimits li = particleDiffusiveLimits(np.diffusion_number, R, l_eff, Dk, np.relaxation_floor,
                                                       np.implicit_gain);
    f.dtp[i] = li.explicit_step;
    f.dti[i] = li.implicit_step;
    foldLimit(c, xi, li.explicit_step, kExplicitLimit);
    foldLimit(c, xi, li.implicit_step, kImplicitLimit);
  }
  const double D = f.dif[i];
  const double u0 = h > 0 ? D / h * hypot(sx, sy) : 0.0;
  f.q0x[i] = -D * sx;
  f.q0y[i] = -D * sy;
  f.conv[i] = make_float4(static_cast<float>(A[i]), static_cast<float>(-D * sx), static_cast<float>(-D * sy),
                          static_cast<float>(u0));
}

/// Thread t's row of stored couplings where the first sweep of the step left it (Couplings: slot k at k*stride + t).
/// Its loads go out kChunk slots at a time, before their sums: a row's terms are then kChunk dependent loads deep
/// a chunk instead of a term, where a thread holds many of them (one cluster's few lanes).
struct StoredRow {
  static constexpr unsigned kChunk = 4;
  const Couplings& cp;
  std::size_t t;
  __device__ __forceinline__ unsigned j(unsigned k) const { return cp.j[k * cp.stride + t]; }
  __device__ __forceinline__ double a(unsigned k) const { return cp.a[k * cp.stride + t]; }
};

/// sum_k a_k (S_j + d_j - S_i) over a stored row's first `stored` slots, in slot order, whatever the chunks.
template <class Row>
__device__ __forceinline__ double storedRowSum(const Row& row, unsigned stored, const double* S, const double* d_in,
                                               double si) {
  constexpr unsigned kChunk = Row::kChunk;
  double sum = 0.0;
  unsigned k = 0;
  for (; k + kChunk <= stored; k += kChunk) {
    unsigned j[kChunk];
    double a[kChunk];
#pragma unroll
    for (unsigned u = 0; u < kChunk; ++u) {
      j[u] = row.j(k + u);
      a[u] = row.a(k + u);
    }
#pragma unroll
    for (unsigned u = 0; u < kChunk; ++u) sum += a[u] * (S[j[u]] + d_in[j[u]] - si);
  }
  for (; k < stored; ++k) {
    const unsigned j = row.j(k);
    sum += row.a(k) * (S[j] + d_in[j] - si);
  }
  return sum;
}

/// One Jacobi sweep of the backward-Euler surface (the CPU's relaxSurface): S* - S from d_in (null: 0), handed to
/// write(i, value, lane) on each of the particle's lanes. S is the surface c.f.s or a copy of it, d_in the last sweep's
/// result (clusterSweepsDevice keeps both in shared memory). The first sweep of a step (d_in null) searches the
/// neighbours and stores this thread's row of couplings; the later ones read it through `stored_row` (StoredRow, or the
/// copy gridSweepsDevice keeps in shared memory). Both sum the same terms in the same order, so storing changes no
/// bit.
template <class Write, class Row>
__device__ __forceinline__ void relaxAt(std::size_t t, const Pass& c, const double* S, const double* d_in, Write&& write,
                                        const Row& stored_row) {
  Lane lane;
  const std::size_t i = particleOf(t, c.lanes, lane);
  const Arrays& p = c.p;
  if (i >= c.n) return;
  const StepState* st = stateOf(c, i);
  if (finished(st) || !st->solve || !p.alive[i]) return;
  const double* A = c.f.area;
  const double* D = c.f.dif;
  const double* RS = c.f.rsu;
  const Couplings& cp = c.cp;
  const bool has_row = t < cp.stride;
  const unsigned ui = static_cast<unsigned>(i);
  const double si = S[i], dt = st->dt_solve;
  double diag = 0.0, sum = 0.0;
  unsigned long long visited = 0;
  const unsigned stored = d_in && has_row ? cp.count[t] : Couplings::kUnstored;
  if (stored != Couplings::kUnstored) {
    sum = storedRowSum(stored_row, stored, S, d_in, si);
    diag = cp.diag[t];
    visited = stored;
  } else {
    const GridParams g = *c.grid;
    const double Ri = RS[i], Di = D[i];
    const bool store = !d_in && has_row;
    unsigned row = 0;
    forEachNeighbour(g, c.cstart, c.cend, p.x, p.y, p.x[i], p.y[i], Ri, [&](unsigned j, double, double, double r2) {
      ++visited;
      const double Rm = dmin(Ri, RS[j]);
      if (j == ui || r2 >= Rm * Rm) return;
      const double a = surfaceCoupling(A[j], Di, D[j], wendland::derivOverR(sqrt(r2), Rm));
      diag += a;
      sum += a * (S[j] + (d_in ? d_in[j] : 0.0) - si);
      if (store && row < cp.slots) {
        cp.j[row * cp.stride + t] = j;
        cp.a[row * cp.stride + t] = a;
      }
      ++row;
    }, lane);
    if (store) {
      cp.count[t] = row <= cp.slots ? row : Couplings::kUnstored;
      cp.diag[t] = diag;
      if (row > cp.slots) atomicMax(cp.longest, row);
    }
  }
  addPairs(c.pairs, visited);
  // The butterfly sums leave every lane the same bits: each lane hands them on, for writers that spread stores.
  diag = groupSum(lane, diag);
  sum = groupSum(lane, sum);
  write(i, dt * sum / (1.0 + dt * diag), lane);
}
/// relaxAt over the surface c.f.s into d_out, its stored row read through `row`.
template <class Row>
__device__ __forceinline__ void relaxAt(std::size_t t, const Pass& c, const double* d_in, double* d_out, const Row& row) {
  relaxAt(t, c, c.f.s, d_in, [d_out](std::size_t i, double v, const Lane& lane) {
    if (!lane.rank) d_out[i] = v;
  }, row);
}
__device__ __forceinline__ void relaxAt(std::size_t t, const Pass& c, const double* d_in, double* d_out) {
  relaxAt(t, c, d_in, d_out, StoredRow{c.cp, t});
}

// Minimum resident blocks per SM asked of the compiler (0: no bound at all; any bound changes the compiler's
// register choice). Registers, not memory, limit the neighbour passes' occupancy: 8 blocks of 128 cap a kernel at
// 64 registers, and the spills that costs are cheaper than the warps it adds where a launch fills the device.
// The Green convolution is always bounded (1-5% faster a step on the H100 and the H200). The thickness and
// gradient passes come in two builds, one without a bound for the launches the device holds at once (a few
// thousand particles and fewer, where spills are latency and nothing is gained), and one bounded for the launches
// that fill it: there, 9% and 30% faster at 10^6 particles (docs/benchmarks/gpu.md). The `variant` stage of
// bench/gpu_batch.sh builds other bounds.
#ifndef LAVA_VELOCITY_MIN_BLOCKS
#define LAVA_VELOCITY_MIN_BLOCKS 8
#endif
#ifndef LAVA_FULL_MIN_BLOCKS
#define LAVA_FULL_MIN_BLOCKS 8
#endif
#if LAVA_VELOCITY_MIN_BLOCKS > 0
#define LAVA_VELOCITY_BOUNDS __launch_bounds__(kBlock, LAVA_VELOCITY_MIN_BLOCKS)
#else
#define LAVA_VELOCITY_BOUNDS
#endif
#if LAVA_FULL_MIN_BLOCKS > 0
#define LAVA_FULL_BOUNDS __launch_bounds__(kBlock, LAVA_FULL_MIN_BLOCKS)
#else
#define LAVA_FULL_BOUNDS
#endif

/// 3. Green-kernel Shepard velocity (or the local closed form), the cap, and the particle's stable step.
template <bool kThermal>
__device__ __forceinline__ void velocityAt(std::size_t t, const Pass& c) {
  Lane lane;
  const std::size_t i = particleOf(t, c.lanes, lane);
  const Arrays& p = c.p;
  const Scratch& f = c.f;
  const NumParams& np = c.np;
  if (i >= c.n || finished(stateOf(c, i))) return;
  if (!p.alive[i]) {
    if (!lane.rank) f.dtp[i] = CUDART_INF;
    return;
  }
  const GridParams g = *c.grid;
  const unsigned ui = static_cast<unsigned>(i);
  const double* A = f.area;
  const double* QX = f.q0x;
  const double* QY = f.q0y;
  const float4* C = f.conv;
  const double h = dmax(p.h[i], np.hmin);
  double ux, uy;
  unsigned long long visited = 0;
  if (np.green) {
    const double k = np.sqa / h;
    const double Rg = greenSupportRadius(k, np.kernel_extent, np.max_green_radius, np.kernel == KernelKind::Series);
    // float32 weights (docs/physics.md B: A&S's series below x = 0.5 and fits beyond, the disc series below
    // ka = 0.5, the hardware's log and exp): the Bessel functions are most of this kernel's arithmetic, and a
    // Shepard ratio needs 2e-5. Distances are float too, from the offsets within cells the thickness pass leaves
    // (map coordinates of 5e6 m would have a float spacing of 0.5 m; offsets within a cell keep 1e-7 of it).
    const green::TruncatedWeights<float> w(static_cast<float>(k), static_cast<float>(Rg), np.kernel);
    const float4 ci = C[i];
    float sum = lane.rank ? 0.0f : w.self(ci.x);  // the self-term once per group
    float qx = sum * ci.y, qy = sum * ci.z;
    float umax = ci.w;
    forEachNeighbourNear(g, c.cstart, c.cend, f.off, f.cx, p.x[i], p.y[i], Rg, [&](unsigned j, float r2) {
      ++visited;
      if (j == ui) return;
      const float4 cj = C[j];
      const float wij = w.neighbour(r2 > 0.0f ? r2 * rsqrtf(r2) : 0.0f, cj.x);
      if (wij <= 0.0f) return;
      sum += wij;
      qx += wij * cj.y;
      qy += wij * cj.z;
      umax = fmaxf(umax, cj.w);
    }, lane);
    sum = groupSum(lane, sum);
    qx = groupSum(lane, qx);
    qy = groupSum(lane, qy);
    umax = groupMax(lane, umax);
    if (!(sum > 0.0f)) {
      sum = 1.0f;
      qx = ci.y;
      qy = ci.z;
    }
    ux = static_cast<double>(qx) / (static_cast<double>(sum) * h);
    uy = static_cast<double>(qy) / (static_cast<double>(sum) * h);
    capSpeed(ux, uy, umax);
  } else {
    ux = QX[i] / h;
    uy = QY[i] / h;
  }
  addPairs(c.pairs, visited);
  if (lane.rank) return;
  p.ux[i] = ux;
  p.uy[i] = uy;
  const double dt_advection = advectionStep(np.cfl, A[i], hypot(ux, uy));  // the diffusive limits came before
  f.dtp[i] = dt_advection;
  foldLimit(c, p.x[i], dt_advection, kAdvectionLimit);
}

// One launch per pass: thread t of the grid is thread t of the pass. `…FullDevice`: the bounded build, for launches
// that fill the device (fillsDevice()).
__global__ void thicknessDevice(const Pass c) { thicknessAt<true>(globalThread(), c); }
__global__ void LAVA_FULL_BOUNDS thicknessFullDevice(const Pass c) { thicknessAt<false>(globalThread(), c); }
/// The first gradient pass (dS null) finds the diffusive limits: on a folding step its last block then runs the
/// semi-implicit controller; the velocity pass finds the last limit, and its last block the step's controller.
template <bool kThermal>
__device__ __forceinline__ void gradientThenControl(const Pass& c, const double* dS) {
  gradientAt<kThermal>(globalThread(), c, dS);
  if (!dS) controlAfterLastBlock(c, [&](const double* lim, int m) { implicitControl(lim, c.np, c.st + m); });
}
template <bool kThermal>
__global__ void gradientDevice(const Pass c, const double* dS) { gradientThenControl<kThermal>(c, dS); }
template <bool kThermal>
__global__ void LAVA_FULL_BOUNDS gradientFullDevice(const Pass c, const double* dS) {
  gradientThenControl<kThermal>(c, dS);
}
__global__ void relaxDevice(const Pass c, const double* d_in, double* d_out) { relaxAt(globalThread(), c, d_in, d_out); }
template <bool kThermal>
__global__ void LAVA_VELOCITY_BOUNDS velocityDevice(const Pass c) {
  velocityAt<kThermal>(globalThread(), c);
  controlAfterLastBlock(c, [&](const double* lim, int m) { stepControl(lim, c.np, c.st + m); });
}

}  // namespace
}  // namespace lava
