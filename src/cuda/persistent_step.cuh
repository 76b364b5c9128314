// The persistent step loop: every pass of a batch of steps in one cooperative launch, with grid-wide barriers
// between the passes instead of kernel boundaries. Small forecasts (a few hundred to a few thousand particles)
// are bound by launches, not arithmetic: a step of the one-launch-per-pass path is some thirty dependent
// launches (CUB's sort and reductions included), about 0.2 ms whatever the particle count. Here a step costs
// about fifteen grid barriers plus one a Jacobi sweep. The loop runs over the whole cooperative grid, whose
// barriers cost microseconds over hundreds of blocks, or over one cluster of up to 16 blocks (sm_90), whose
// barrier is the hardware's.
//
// It computes what the launch-per-pass path computes, to the bit where that path is deterministic: the same
// pass bodies; the same neighbour grid; the same sorted order (a counting sort by cell whose buckets are then
// put in ascending source order, which is the order CUB's stable radix sort of (key, index) gives); exact
// minima for the step limits; and the same number of sorts, finished steps included (a sort on a finished
// step reorders the particles the last advection moved, and later sums follow that order).
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cooperative_groups.h>
#include <cuda_runtime.h>
#include <math_constants.h>

#include <cub/block/block_reduce.cuh>
#include <cub/block/block_scan.cuh>

#include "integration_kernels.cuh"
#include "interaction_kernels.cuh"
#include "sort_kernels.cuh"

namespace lava {
namespace {

/// What the persistent loop needs besides the passes. Buffers are the solver's own, shared with the
/// launch-per-pass path where they mean the same.
struct Persistent {
  Pass pass[2];             ///< pass[b] reads particle buffer set b; step k gathers set k%2 into set 1-k%2
  GridSpec spec;
  GridParams* grid = nullptr;         ///< the step's grid (the passes' `grid`)
  unsigned* cstart = nullptr;         ///< the passes' cell ranges, written here
  unsigned* cend = nullptr;
  unsigned* key = nullptr;            ///< [n] bucket of each particle: its cell, or the dead bucket past them
  unsigned* order = nullptr;          ///< [n] source slot of each sorted slot
  unsigned* cursor = nullptr;         ///< [cap + 2] bucket counts, then scatter cursors
  unsigned* block_sums = nullptr;     ///< [gridDim] the scan's block totals
  double* partials = nullptr;         ///< [4 gridDim] block partials: bounding box, then step limits
  double* dt_min = nullptr;           ///< [3] the reduced step limits (kAdvectionLimit, ...)
  double* relax[2] = {nullptr, nullptr};  ///< Jacobi iterates of the semi-implicit surface
  int sweeps = 0;                     ///< Jacobi sweeps (0: explicit steps only)
  int merge = 0;                      ///< merging of over-stacked particles on
  unsigned steps = 0;                 ///< steps of this launch (finished ones only sort)
};

/// CUB's block collectives for blocks of kThreads threads, and their shared storage.
template <int kThreads>
struct BlockCub {
  using ReduceD = cub::BlockReduce<double, kThreads>;
  using ScanU = cub::BlockScan<unsigned, kThreads>;
  using ReduceU = cub::BlockReduce<unsigned, kThreads>;
};
template <int kThreads>
union PersistentShared {
  typename BlockCub<kThreads>::ReduceD::TempStorage reduce;
  typename BlockCub<kThreads>::ReduceU::TempStorage reduce_u;
  typename BlockCub<kThreads>::ScanU::TempStorage scan;
};

struct MinOp {
  __device__ double operator()(double a, double b) const { return dmin(a, b); }
};
struct MaxOp {
  __device__ double operator()(double a, double b) const { return dmax(a, b); }
};

/// The block's minimum (maximum), valid in thread 0; the shared storage is free again on return.
template <int kThreads>
__device__ __forceinline__ double blockMin(PersistentShared<kThreads>& s, double v) {
  const double r = typename BlockCub<kThreads>::ReduceD(s.reduce).Reduce(v, MinOp{});
  __syncthreads();
  return r;
}
template <int kThreads>
__device__ __forceinline__ double blockMax(PersistentShared<kThreads>& s, double v) {
  const double r = typename BlockCub<kThreads>::ReduceD(s.reduce).Reduce(v, MaxOp{});
  __syncthreads();
  return r;
}

/// Block 0 reduces the blocks' partial minima partials[stride b + slot] into dt_min[to] (thread 0 holds it).
template <int kThreads>
__device__ __forceinline__ void finishMin(PersistentShared<kThreads>& s, const Persistent& a, int stride, int slot,
                                          int to) {
  double v = CUDART_INF;
  for (unsigned b = threadIdx.x; b < gridDim.x; b += blockDim.x) v = dmin(v, a.partials[stride * b + slot]);
  v = blockMin(s, v);
  if (threadIdx.x == 0) a.dt_min[to] = v;
}

/// Sort: bounding box, grid, keys, counting sort into buckets, buckets in source order, gather, cell ranges.
/// `grid` is the whole cooperative grid (the persistent loop) or one cluster.
template <bool kThermal, class Group, int kThreads>
__device__ __forceinline__ void persistentSort(Group& grid, PersistentShared<kThreads>& s, const Persistent& a,
                                               const Pass& src, const Pass& dst) {
  __shared__ double box[4];
  const std::size_t n = src.n, tid = grid.thread_rank(), threads = grid.size();
  const Tiling& tiles = a.spec.tiles;
  double lo_x = CUDART_INF, hi_x = -CUDART_INF, lo_y = CUDART_INF, hi_y = -CUDART_INF;
  for (std::size_t i = tid; i < n; i += threads) {
    const double x = src.p.x[i], y = src.p.y[i];
    const double lx = tiles.members > 1 ? x - memberOf(tiles, x) * tiles.stride : x;
    lo_x = dmin(lo_x, lx);
    hi_x = dmax(hi_x, lx);
    lo_y = dmin(lo_y, y);
    hi_y = dmax(hi_y, y);
  }
  lo_x = blockMin(s, lo_x);
  hi_x = blockMax(s, hi_x);
  lo_y = blockMin(s, lo_y);
  hi_y = blockMax(s, hi_y);
  if (threadIdx.x == 0) {
    double* q = a.partials + 4 * blockIdx.x;
    q[0] = lo_x; q[1] = hi_x; q[2] = lo_y; q[3] = hi_y;
  }
  for (std::size_t b = tid; b < a.spec.cap + 2; b += threads) a.cursor[b] = 0;
  grid.sync();

  // Every block reduces the partials itself: no barrier for the broadcast.
  lo_x = lo_y = CUDART_INF;
  hi_x = hi_y = -CUDART_INF;
  for (unsigned b = threadIdx.x; b < gridDim.x; b += blockDim.x) {
    const double* q = a.partials + 4 * b;
    lo_x = dmin(lo_x, q[0]); hi_x = dmax(hi_x, q[1]); lo_y = dmin(lo_y, q[2]); hi_y = dmax(hi_y, q[3]);
  }
  lo_x = blockMin(s, lo_x);
  hi_x = blockMax(s, hi_x);
  lo_y = blockMin(s, lo_y);
  hi_y = blockMax(s, hi_y);
  if (threadIdx.x == 0) {
    box[0] = lo_x; box[1] = hi_x; box[2] = lo_y; box[3] = hi_y;
  }
  __syncthreads();
  const GridParams g = gridFor(box, n, a.spec);
  if (tid == 0) *a.grid = g;
  const unsigned dead = static_cast<unsigned>(g.nx) * g.ny * tiles.members;  // the bucket past the last cell
  for (std::size_t i = tid; i < n; i += threads) {
    const unsigned k = src.p.alive[i] ? cellKey(g, src.p.x[i], src.p.y[i]) : dead;
    a.key[i] = k;
    atomicAdd(&a.cursor[k], 1u);
  }
  grid.sync();

  // Exclusive scan of the bucket counts: block totals, then each block its own chunk from its offset.
  const unsigned buckets = dead + 1;
  const unsigned chunk = (buckets + gridDim.x - 1) / gridDim.x;
  const unsigned first = min(buckets, blockIdx.x * chunk), last = min(buckets, first + chunk);
  unsigned part = 0;
  for (unsigned b = first + threadIdx.x; b < last; b += blockDim.x) part += a.cursor[b];
  part = typename BlockCub<kThreads>::ReduceU(s.reduce_u).Sum(part);
  __syncthreads();
  if (threadIdx.x == 0) a.block_sums[blockIdx.x] = part;
  grid.sync();

  unsigned offset = 0;
  for (unsigned b = threadIdx.x; b < blockIdx.x; b += blockDim.x) offset += a.block_sums[b];
  offset = typename BlockCub<kThreads>::ReduceU(s.reduce_u).Sum(offset);
  __syncthreads();
  __shared__ unsigned running;
  if (threadIdx.x == 0) running = offset;
  __syncthreads();
  for (unsigned base = first; base < last; base += blockDim.x) {
    const unsigned b = base + threadIdx.x;
    const unsigned count = b < last ? a.cursor[b] : 0u;
    unsigned before = 0, tile = 0;
    typename BlockCub<kThreads>::ScanU(s.scan).ExclusiveSum(count, before, tile);
    const unsigned start = running + before;
    if (b < last) {
      a.cstart[b] = start;
      a.cend[b] = start + count;
      a.cursor[b] = start;
    }
    __syncthreads();
    if (threadIdx.x == 0) running += tile;
    __syncthreads();
  }
  grid.sync();

  for (std::size_t i = tid; i < n; i += threads) a.order[atomicAdd(&a.cursor[a.key[i]], 1u)] = static_cast<unsigned>(i);
  grid.sync();

  // Each cell's particles in ascending source slot (cells hold a few; insertion sort). The dead bucket keeps
  // its arbitrary order: dead particles are in no neighbour loop and are compacted away.
  for (std::size_t b = tid; b < dead; b += threads) {
    unsigned* o = a.order;
    const unsigned lo = a.cstart[b], hi = a.cend[b];
    for (unsigned u = lo + 1; u < hi; ++u) {
      const unsigned v = o[u];
      unsigned w = u;
      for (; w > lo && o[w - 1] > v; --w) o[w] = o[w - 1];
      o[w] = v;
    }
  }
  grid.sync();

  for (std::size_t i = tid; i < n; i += threads) gatherAt<kThermal>(i, a.order, src.p, dst.p);
  grid.sync();
}

/// A neighbour pass over every (particle, lane) thread; `after(i)` runs on each particle's first lane once the
/// pass body returned (to fold the limits it wrote into this thread's partial minimum).
template <class Group, class Body, class After>
__device__ __forceinline__ void eachLane(Group& grid, const Pass& c, Body body, After after) {
  const std::size_t total = c.n * c.lanes, threads = grid.size();
  for (std::size_t t = grid.thread_rank(); t < total; t += threads) {
    body(t);
    if ((t & (c.lanes - 1)) == 0) after(t / c.lanes);
  }
}

/// The step loop over `grid`, in blocks of kThreads: the whole cooperative grid (persistentStepsDevice) or one
/// cluster of blocks (clusterStepsDevice).
template <bool kThermal, int kThreads, class Group>
__device__ __forceinline__ void stepLoop(Group& grid, const Persistent& a) {
  __shared__ PersistentShared<kThreads> s;
  const std::size_t n = a.pass[0].n, tid = grid.thread_rank(), threads = grid.size();
  StepState* st = a.pass[0].st;
  const NumParams& np = a.pass[0].np;
  const bool lead = tid == 0;
  auto none = [](std::size_t) {};
  for (unsigned k = 0; k < a.steps; ++k) {
    const Pass& c = a.pass[(k & 1) ^ 1];
    persistentSort<kThermal>(grid, s, a, a.pass[k & 1], c);
    if (finished(st)) continue;  // uniform: the state changes only on one thread between barriers

    eachLane(grid, c, [&](std::size_t t) { thicknessAt<true>(t, c); }, none);
    grid.sync();

    double lim_e = CUDART_INF, lim_i = CUDART_INF;
    eachLane(grid, c, [&](std::size_t t) { gradientAt<kThermal>(t, c, nullptr); }, [&](std::size_t i) {
      lim_e = dmin(lim_e, c.f.dtp[i]);
      lim_i = dmin(lim_i, c.f.dti[i]);
    });
    lim_e = blockMin(s, lim_e);
    lim_i = blockMin(s, lim_i);
    if (threadIdx.x == 0) {
      a.partials[2 * blockIdx.x] = lim_e;
      a.partials[2 * blockIdx.x + 1] = lim_i;
    }
    grid.sync();
    if (blockIdx.x == 0) {
      finishMin(s, a, 2, 0, kExplicitLimit);
      finishMin(s, a, 2, 1, kImplicitLimit);
      if (lead) implicitControl(a.dt_min, np, st);
    }
    grid.sync();

    if (a.sweeps > 0 && st->solve) {
      const double* in = nullptr;
      for (int q = 0; q < a.sweeps; ++q) {
        double* out = a.relax[q % 2];
        eachLane(grid, c, [&](std::size_t t) { relaxAt(t, c, in, out); }, none);
        grid.sync();
        in = out;
      }
      eachLane(grid, c, [&](std::size_t t) { gradientAt<kThermal>(t, c, in); }, none);
      grid.sync();
    }

    double lim_a = CUDART_INF;
    eachLane(grid, c, [&](std::size_t t) { velocityAt<kThermal>(t, c); },
             [&](std::size_t i) { lim_a = dmin(lim_a, c.f.dtp[i]); });
    lim_a = blockMin(s, lim_a);
    if (threadIdx.x == 0) a.partials[blockIdx.x] = lim_a;
    grid.sync();
    if (blockIdx.x == 0) {
      finishMin(s, a, 1, 0, kAdvectionLimit);
      if (lead) stepControl(a.dt_min, np, st);
    }
    grid.sync();

    if (a.merge) {
      eachLane(grid, c, [&](std::size_t t) { mergeFindAt(t, c); }, none);
      grid.sync();
      for (std::size_t i = tid; i < n; i += threads) mergeApplyAt(i, c);
      grid.sync();
    }
    for (std::size_t i = tid; i < n; i += threads) advectAt<kThermal>(i, c);
    grid.sync();
  }
}

template <bool kThermal>
__global__ void __launch_bounds__(kBlock) persistentStepsDevice(const __grid_constant__ Persistent a) {
  cooperative_groups::grid_group grid = cooperative_groups::this_grid();
  stepLoop<kThermal, kBlock>(grid, a);
}

/// A grid of one thread-block cluster (sm_90) as the step loop's group: its barrier is the cluster's, in hardware,
/// where the cooperative grid's is a software barrier through global memory over every block of the device. The
/// barrier releases and acquires at cluster scope, which orders the blocks' global-memory writes and reads.
struct ClusterGroup {
  __device__ unsigned long long thread_rank() const { return blockIdx.x * static_cast<unsigned long long>(blockDim.x) + threadIdx.x; }
  __device__ unsigned long long size() const { return gridDim.x * static_cast<unsigned long long>(blockDim.x); }
  __device__ void sync() const {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 900
    cooperative_groups::this_cluster().sync();
#endif
  }
};

/// Threads of a block of the cluster loop. A cluster holds at most 16 blocks, so its blocks are large: 512 threads
/// give 8192 in all, 16 warps an SM to hide the neighbour loops' latency, and still 128 registers a thread.
constexpr int kClusterBlock = 512;

/// The step loop on one cluster of blocks, the whole grid (launched with the grid's size as its cluster size).
/// Devices before sm_90 have no clusters; the host never launches it there.
template <bool kThermal>
__global__ void __launch_bounds__(kClusterBlock) clusterStepsDevice(const __grid_constant__ Persistent a) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 900
  ClusterGroup cluster;
  stepLoop<kThermal, kClusterBlock>(cluster, a);
#else
  __trap();
#endif
}

}  // namespace
}  // namespace lava
