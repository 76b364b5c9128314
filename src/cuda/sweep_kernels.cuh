// A semi-implicit step's Jacobi sweeps in one launch instead of a launch a sweep, for the launch-per-pass path:
// on the launches' own grid as one cooperative launch (gridSweepsDevice), or on one thread-block cluster
// (clusterSweepsDevice). On a small forecast a sweep's work is a fraction of its launch: the default scene's stored
// sweep keeps its multiprocessors busy for about half of it (docs/benchmarks/gpu.md).
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cooperative_groups.h>
#include <cuda_runtime.h>

#include "interaction_kernels.cuh"
#include "persistent_step.cuh"

namespace lava {
namespace {

/// A thread's row of stored couplings, copied into its block's shared memory for the stored sweeps of one launch:
/// slot k at k kBlock + threadIdx.x. Shared memory answers in a few cycles, so the chunks are longer: the
/// gathers of S and the iterate are what waits on memory.
struct SharedRow {
  static constexpr unsigned kChunk = 8;
  const unsigned* js;
  const double* as;
  __device__ __forceinline__ unsigned j(unsigned k) const { return js[k * kBlock + threadIdx.x]; }
  __device__ __forceinline__ double a(unsigned k) const { return as[k * kBlock + threadIdx.x]; }
};

/// Shared memory of a block of gridSweepsDevice for rows of `slots` slots [bytes].
constexpr std::size_t gridSweepBytes(unsigned slots) {
  return static_cast<std::size_t>(slots) * kBlock * (sizeof(double) + sizeof(unsigned));
}

/// The step's `sweeps` Jacobi sweeps over the grid of the sweeps' launches (thread t is relaxDevice's thread t, with
/// the same lanes), as one cooperative launch: a grid barrier ends each sweep. The first sweep searches and stores
/// the rows as relaxDevice does; each thread then copies its own row into shared memory, and the later sweeps read it
/// there. Sweep q writes d_out[q % 2]. Same terms in the same order as the launches, so the same bits.
__global__ void __launch_bounds__(kBlock) gridSweepsDevice(const __grid_constant__ Pass c, int sweeps, double* d_even,
                                                           double* d_odd) {
  // One forecast's step decides for every block alike: nothing to relax, and no barrier to wait at.
  if (c.np.tiles.members <= 1 && (finished(c.st) || !c.st->solve)) return;
  extern __shared__ double grid_sweep_shared[];
  cooperative_groups::grid_group grid = cooperative_groups::this_grid();
  const std::size_t t = globalThread();
  double* out[2] = {d_even, d_odd};
  relaxAt(t, c, nullptr, out[0]);
  const Couplings& cp = c.cp;
  double* as = grid_sweep_shared;
  unsigned* js = reinterpret_cast<unsigned*>(as + static_cast<std::size_t>(cp.slots) * kBlock);
  if (t < cp.stride && t < c.n * c.lanes) {
    // The thread's own writes of this launch: no barrier needed to read them. A row that did not fit is searched.
    // A thread that relaxes nothing this step wrote no count: what its slot holds is bounded, never used.
    const unsigned count = cp.count[t], stored = count <= cp.slots ? count : 0u;
    for (unsigned k = 0; k < stored; ++k) {
      as[k * kBlock + threadIdx.x] = cp.a[k * cp.stride + t];
      js[k * kBlock + threadIdx.x] = cp.j[k * cp.stride + t];
    }
  }
  const SharedRow row{js, as};
  for (int q = 1; q < sweeps; ++q) {
    grid.sync();  // the last sweep's results are everywhere before this one reads them
    relaxAt(t, c, out[(q - 1) & 1], out[q & 1], row);
  }
}

/// The Jacobi sweeps of a semi-implicit step on one thread-block cluster (sm_90), for small forecasts, in place of
/// the graph's 16 sweep launches. A sweep ends at the cluster's hardware barrier, and what a sweep gathers from
/// its neighbours lives in every block's shared memory: the surface S and the two iterates, each sweep writing its
/// result into every block's copy (distributed shared memory), the last one into d_out for the second gradient
/// pass. The terms and their order are relaxAt's, so with the graph's lanes this is the graph's surface to the bit.
/// `c.lanes` are the cluster's. Shared memory: 3 c.n doubles a block. It wins where a sweep is little work
/// (lava_bench's worlds) and loses on the default scene, whose sweeps are bound by each thread's dependent loads,
/// which 16 multiprocessors hold more of than the device's all: the solver takes it only where asked for
/// (KedadryCordonnier2024Cuda::kClusterSweepsMaxParticles).
__global__ void __launch_bounds__(kClusterBlock) clusterSweepsDevice(const __grid_constant__ Pass c, int sweeps,
                                                                    double* d_out) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 900
  // One forecast's step decides for every block alike: nothing to relax.
  if (c.np.tiles.members <= 1 && (finished(c.st) || !c.st->solve)) return;
  extern __shared__ double sweep_shared[];
  cooperative_groups::cluster_group cluster = cooperative_groups::this_cluster();
  ClusterGroup group;
  const std::size_t n = c.n, total = n * c.lanes;
  double* surface = sweep_shared;
  double* iterate[2] = {sweep_shared + n, sweep_shared + 2 * n};
  for (std::size_t i = threadIdx.x; i < n; i += blockDim.x) surface[i] = c.f.s[i];
  cluster.sync();  // every block has started, and holds S, before any block writes into its memory
  const unsigned blocks = cluster.num_blocks();
  const double* in = nullptr;
  for (int q = 0; q < sweeps; ++q) {
    const bool last = q + 1 == sweeps;
    double* out = iterate[q & 1];
    for (std::size_t t = group.thread_rank(); t < total; t += group.size())
      relaxAt(t, c, surface, in, [&](std::size_t i, double v, const Lane& lane) {
        if (last) {
          if (!lane.rank) d_out[i] = v;
          return;
        }
        for (unsigned b = lane.rank; b < blocks; b += lane.size) cluster.map_shared_rank(out, b)[i] = v;  // spread
      }, StoredRow{c.cp, t});
    if (last) break;
    cluster.sync();  // this sweep's results are in every block before the next reads them
    in = out;
  }
#else
  __trap();
#endif
}

}  // namespace
}  // namespace lava
