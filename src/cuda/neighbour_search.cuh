// The neighbour grid on the device (core/neighbor_grid.cpp): ensemble tiles, cells, the lanes that share a
// particle's loops, the neighbour loop.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

#include "device_terrain.cuh"

namespace lava {
namespace {

// ------------------------------------------------------------------ ensemble tiles (core/solver_batch.hpp) ---
/// Members of a batched ensemble lie side by side in x: member k's map is tile 0's shifted by k * stride [m].
/// One member (stride 0) is the plain solver.
struct Tiling {
  double x0 = 0.0;      ///< left edge of tile 0 [m]
  double stride = 0.0;  ///< [m]
  int members = 1;
};
__device__ __forceinline__ int memberOf(const Tiling& t, double x) {
  if (t.members <= 1) return 0;
  const int m = static_cast<int>(floor((x - t.x0) / t.stride));
  return m < 0 ? 0 : (m >= t.members ? t.members - 1 : m);
}

// ------------------------------------------------------------------ neighbour grid (core/neighbor_grid.cpp) --
/// Cells of member m's own grid (in its tile's coordinates) are keyed m * nx * ny + cell, so that no neighbour
/// loop crosses into another member.
struct GridParams {
  double x0, y0, wx, wy, lx, ly;
  int nx, ny;
  int px, py;
  Tiling tiles;
};

__device__ __forceinline__ int clampIndex(double v, int n) {
  if (!(v > 0)) return 0;
  return v >= n - 1 ? n - 1 : static_cast<int>(v);
}
/// Cell index v along an axis of n cells: wrapped when periodic, -1 when off a bounded axis.
__device__ __forceinline__ int wrapCell(int v, int n, bool periodic) {
  if (periodic) {
    v %= n;
    return v < 0 ? v + n : v;
  }
  return v < 0 || v >= n ? -1 : v;
}

/// Cell of coordinate u along one axis: wrapped on a periodic axis, clamped otherwise.
__device__ __forceinline__ int cellIndex(double u, double origin, double width, int n, bool periodic) {
  const double v = floor((u - origin) / width);
  return periodic ? wrapCell(static_cast<int>(v), n, true) : clampIndex(v, n);
}
__device__ __forceinline__ int cellX(const GridParams& g, double x) { return cellIndex(x, g.x0, g.wx, g.nx, g.px); }
__device__ __forceinline__ int cellY(const GridParams& g, double y) { return cellIndex(y, g.y0, g.wy, g.ny, g.py); }

/// The threads that share one particle's neighbour loops: `size` consecutive threads of a warp (a power of two,
/// at most 32; kBlock is a multiple of 32, so a group never straddles a warp), `rank` this thread's place among
/// them, `mask` the group's lanes for the shuffles. Few particles with many neighbours (a deep pond, a batch of
/// small ensemble members) leave most of the device idle at one thread each; several threads per particle fill
/// it. lanesPerParticle() chooses the size.
struct Lane {
  unsigned rank = 0, size = 1, mask = 0xffffffffu;
};
/// Thread t's particle (may be >= n) and its place in the particle's group. Threads t of one warp are
/// consecutive (t counts in whole warps whichever loop hands it out), so a group never straddles a warp.
__device__ __forceinline__ std::size_t particleOf(std::size_t t, unsigned lanes, Lane& lane) {
  lane.size = lanes;
  lane.rank = static_cast<unsigned>(t) & (lanes - 1u);
  const unsigned first = (static_cast<unsigned>(t) & 31u) & ~(lanes - 1u);
  lane.mask = lanes == 32u ? 0xffffffffu : ((1u << lanes) - 1u) << first;
  return t / lanes;
}
/// The sum over the group, the same in every lane: a butterfly adds the same pairs in every lane (a + b = b + a),
/// so the lanes never disagree on a branch taken from the result.
template <class T>
__device__ __forceinline__ T groupSum(const Lane& lane, T v) {
  for (unsigned o = lane.size >> 1; o; o >>= 1) v += __shfl_xor_sync(lane.mask, v, o);
  return v;
}
__device__ __forceinline__ float groupMax(const Lane& lane, float v) {
  for (unsigned o = lane.size >> 1; o; o >>= 1) v = fmaxf(v, __shfl_xor_sync(lane.mask, v, o));
  return v;
}

/// NeighborGrid::forEach over sorted arrays: f(j, dx, dy, r2) with j the sorted index. No __restrict__ here or in
/// the passes: the persistent step loop writes these arrays within its launch, where read-only loads are wrong. With a group of lanes,
/// each lane visits every size-th particle of each cell, so the group visits each neighbour exactly once.
template <class F>
__device__ __forceinline__ void forEachNeighbour(const GridParams& g, const unsigned* cstart, const unsigned* cend,
                                                 const double* X, const double* Y, double px, double py,
                                                 double radius, F&& f, Lane lane = Lane{}) {
  const int rx = static_cast<int>(ceil(radius / g.wx)), ry = static_cast<int>(ceil(radius / g.wy));
  const int member = memberOf(g.tiles, px);
  const std::size_t base = static_cast<std::size_t>(member) * g.nx * g.ny;
  const int ci = cellX(g, px - member * g.tiles.stride), cj = cellY(g, py);
  const double r2max = radius * radius;
  const bool all_y = g.py && 2 * ry + 1 > g.ny, all_x = g.px && 2 * rx + 1 > g.nx;
  const int jlo = all_y ? 0 : cj - ry, jhi = all_y ? g.ny - 1 : cj + ry;
  const int ilo = all_x ? 0 : ci - rx, ihi = all_x ? g.nx - 1 : ci + rx;
  for (int jj = jlo; jj <= jhi; ++jj) {
    const int j = wrapCell(jj, g.ny, g.py);
    if (j < 0) continue;
    for (int ii = ilo; ii <= ihi; ++ii) {
      const int i = wrapCell(ii, g.nx, g.px);
      if (i < 0) continue;
      const std::size_t c = base + static_cast<std::size_t>(j) * g.nx + i;
      const unsigned s1 = cend[c];
      for (unsigned s = cstart[c] + lane.rank; s < s1; s += lane.size) {
        double dx = px - X[s], dy = py - Y[s];
        if (g.px) dx -= g.lx * rint(dx / g.lx);  // std::round rounds half away from zero; see below
        if (g.py) dy -= g.ly * rint(dy / g.ly);
        const double r2 = dx * dx + dy * dy;
        if (r2 < r2max) f(s, dx, dy, r2);
      }
    }
  }
}
// Note on the minimum image: the CPU uses std::round (half away from zero), rint is half to even; they differ only
// for |dx| exactly half a period, which the radius limit (<= half the period) excludes from every sum.

}  // namespace
}  // namespace lava
