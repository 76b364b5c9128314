// The step controllers, on one thread a member (the CPU's step logic, on the host too for split forecasts), and
// the step limits the passes of a step fold in for them (Pass::fold).
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>
#include <math_constants.h>

#include "step_state.cuh"

namespace lava {
namespace {

/// The step controller's semi-implicit part, on one thread, from the reduced explicit and raised-floor limits
/// (the CPU's fields()): the step the surface is relaxed for, and whether it is relaxed at all. On the host too,
/// for split forecasts, whose limits are reduced over all strips there.
__host__ __device__ __forceinline__ void implicitControl(const double* dt_min, const NumParams& np, StepState* st) {
  if (finished(st)) return;
  DiffusiveLimits lim;
  lim.explicit_step = dt_min[kExplicitLimit];
  lim.implicit_step = dt_min[kImplicitLimit];
  const bool implicit = np.implicit_gain > 1;
  st->dt_free = implicit ? lim.semiImplicitStep(st->dt_prev) : lim.explicit_step;
  st->dt_solve = dmin(st->dt_free, st->t_target - st->t);
  st->solve = implicit && st->dt_solve > lim.explicit_step;
}

/// The CPU's step logic, on one thread: dt from the reduced stable step, time, statistics, error flag.
__host__ __device__ __forceinline__ void stepControl(const double* dt_min_p, const NumParams& np, StepState* st) {
  st->active = 0;
  if (st->error || !(st->t < st->t_target)) return;
  const double dt_adv = dt_min_p[kAdvectionLimit], dt_explicit = dt_min_p[kExplicitLimit];
  const double dt_stable = dmin(st->solve ? st->dt_solve : dt_explicit, dt_adv);
  if (np.implicit_gain > 1) st->dt_prev = dmin(st->dt_free, dt_adv);
  if (!(dt_stable > 0)) {
    st->error = 1;
    st->error_t = st->t;
    return;
  }
  const double remaining = st->t_target - st->t;
  const double dt = remaining <= 1.01 * dt_stable ? remaining : dt_stable;
  st->dt = dt;
  st->active = 1;
  st->t = dt == remaining ? st->t_target : st->t + dt;
  ++st->steps;
  if (isfinite(dt_stable)) {  // the CPU counts dt only while particles exist; then dt_stable is finite
    st->dt_min = dmin(st->dt_min, dt);
    st->dt_max = dmax(st->dt_max, dt);
  }
}

/// The controllers, one thread per member: member m's limits are its own, or member 0's slots (the batch's least)
/// where members share the step.
__device__ __forceinline__ const double* limitsOf(const double* dt_min, const NumParams& np, int m) {
  return dt_min + kLimits * (np.member_steps ? m : 0);
}
/// The thickness pass of a folding step: every member's limits to +inf before the passes after it fold theirs in.
__device__ __forceinline__ void resetFold(const Pass& c, std::size_t t) {
  if (!c.fold) return;
  const std::size_t count = kLimits * static_cast<std::size_t>(c.np.member_steps ? c.np.tiles.members : 1);
  for (std::size_t k = t; k < count; k += static_cast<std::size_t>(gridDim.x) * blockDim.x) c.fold[k] = CUDART_INF;
}
/// Folds particle limit v [s] into its member's slot of c.fold (member 0's where members share their steps): one
/// atomic per member among the lanes that reach this point together. Non-negative doubles order like their bit
/// patterns, so the least bits are the least limit, exact and independent of the order; a NaN or non-positive
/// limit counts as 0, which the controller reports as a failed step (memberMinDevice alike).
__device__ __forceinline__ void foldLimit(const Pass& c, double x, double v, int slot) {
  if (!c.fold) return;
  const unsigned long long bits = v > 0 ? static_cast<unsigned long long>(__double_as_longlong(v)) : 0ull;
  const int m = c.np.member_steps ? memberOf(c.np.tiles, x) : 0;
  const unsigned same = __match_any_sync(__activemask(), m);
  // __reduce_min_sync takes 32 bits: the least high word, then the least low word among the lanes that hold it.
  const unsigned hi = static_cast<unsigned>(bits >> 32);
  const unsigned hi_min = __reduce_min_sync(same, hi);
  const unsigned lo_min = __reduce_min_sync(same, hi == hi_min ? static_cast<unsigned>(bits) : ~0u);
  if ((threadIdx.x & 31u) == static_cast<unsigned>(__ffs(same) - 1))
    atomicMin(reinterpret_cast<unsigned long long*>(c.fold + kLimits * m + slot),
              static_cast<unsigned long long>(hi_min) << 32 | lo_min);
}

/// The pass that finds a step's last limits, on a folding step (Pass::fold_done set): the last of its blocks to
/// finish runs `control(limits, m)` for every member m once every block has folded its limits in, in place of a
/// controller's launch after the pass. Every thread of the block calls it, after its pass.
template <class Control>
__device__ __forceinline__ void controlAfterLastBlock(const Pass& c, Control&& control) {
  if (!c.fold_done) return;
  __shared__ bool last;
  __threadfence();  // this thread's folds before the block's count
  __syncthreads();
  if (threadIdx.x == 0) last = atomicAdd(c.fold_done, 1u) == gridDim.x - 1;
  __syncthreads();
  if (!last) return;
  __threadfence();
  for (int m = static_cast<int>(threadIdx.x); m < c.np.tiles.members; m += static_cast<int>(blockDim.x)) {
    const double* from = limitsOf(c.fold, c.np, m);
    double lim[kLimits];
    for (int k = 0; k < kLimits; ++k) lim[k] = __ldcg(from + k);  // from L2, where the folds' atomics are
    control(lim, m);
  }
  if (threadIdx.x == 0) *c.fold_done = 0;  // for the next pass that counts: launches later in the stream
}

}  // namespace
}  // namespace lava
