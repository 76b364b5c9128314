// The neighbour grid on the device (core/neighbor_grid.cpp): ensemble tiles, cells, the lanes that share a
// particle's loops, the neighbour loop.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

#include "device_terrain.cuh"
#include "lava_forecast/core/cell_runs.hpp"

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

/// The cells of the neighbour loop around (px, py) for `radius`: rows jlo..jhi and cells ilo..ihi of each, as
/// unwrapped indices, with `all_x`/`all_y` where the loop spans a whole periodic axis.
struct LoopCells {
  int ilo, ihi, jlo, jhi;
  bool all_x, all_y;
  std::size_t base;  // the member's first cell
};
__device__ __forceinline__ LoopCells loopCells(const GridParams& g, int ci, int cj, double px, double radius) {
  const int rx = static_cast<int>(ceil(radius / g.wx)), ry = static_cast<int>(ceil(radius / g.wy));
  LoopCells l;
  l.base = static_cast<std::size_t>(memberOf(g.tiles, px)) * g.nx * g.ny;
  l.all_y = g.py && 2 * ry + 1 > g.ny;
  l.all_x = g.px && 2 * rx + 1 > g.nx;
  l.jlo = l.all_y ? 0 : cj - ry;
  l.jhi = l.all_y ? g.ny - 1 : cj + ry;
  l.ilo = l.all_x ? 0 : ci - rx;
  l.ihi = l.all_x ? g.nx - 1 : ci + rx;
  return l;
}

/// NeighborGrid::forEach over sorted arrays: f(j, dx, dy, r2) with j the sorted index. No __restrict__ here or in
/// the passes: the persistent step loop writes these arrays within its launch, where read-only loads are wrong.
/// The cells of a row follow each other in the sorted order (cellStartsDevice), so each run of them is one loop
/// over consecutive particles, in the order a loop over the cells one by one visits them. With a group of lanes,
/// each lane visits every size-th particle of each run, so the group visits each neighbour exactly once.
/// kAhead: the next candidate's position is loaded before this one's body runs, so that its load overlaps the
/// body's own and a lane's loop is about one memory round trip a candidate deep instead of two. The two more doubles
/// it holds made the thickness pass bounded to 64 registers (`thicknessFullDevice`) 10% slower at 10^6 particles.
template <bool kAhead = true, class F>
__device__ __forceinline__ void forEachNeighbour(const GridParams& g, const unsigned* cstart, const unsigned* cend,
                                                 const double* X, const double* Y, double px, double py,
                                                 double radius, F&& f, Lane lane = Lane{}) {
  const int ci = cellX(g, px - memberOf(g.tiles, px) * g.tiles.stride), cj = cellY(g, py);
  const LoopCells l = loopCells(g, ci, cj, px, radius);
  const double r2max = radius * radius;
  for (int jj = l.jlo; jj <= l.jhi; ++jj) {
    const int j = wrapCell(jj, g.ny, g.py);
    if (j < 0) continue;
    const std::size_t row = l.base + static_cast<std::size_t>(j) * g.nx;
    for (int k = 0; k < 2; ++k) {
      const CellRun run = rowRun(k, l.ilo, l.ihi, g.nx, g.px && !l.all_x);
      if (run.first > run.last) continue;
      const unsigned s1 = cend[row + run.last];
      unsigned s = cstart[row + run.first] + lane.rank;
      if (s >= s1) continue;
      double xs = X[s], ys = Y[s];
      for (;;) {
        const unsigned next = s + lane.size;
        const bool more = next < s1;
        double xn = 0.0, yn = 0.0;
        if (kAhead && more) {
          xn = X[next];
          yn = Y[next];
        }
        double dx = px - xs, dy = py - ys;
        if (g.px) dx -= g.lx * rint(dx / g.lx);  // std::round rounds half away from zero; see below
        if (g.py) dy -= g.ly * rint(dy / g.ly);
        const double r2 = dx * dx + dy * dy;
        if (r2 < r2max) f(s, dx, dy, r2);
        if (!more) break;
        s = next;
        xs = kAhead ? xn : X[s];
        ys = kAhead ? yn : Y[s];
      }
    }
  }
}
// Note on the minimum image: the CPU uses std::round (half away from zero), rint is half to even; they differ only
// for |dx| exactly half a period, which the radius limit (<= half the period) excludes from every sum.

/// The position of (px, py) from the origin of its cell [m], in float, and that cell. Offsets within a cell are
/// small, so float keeps them to about 1e-7 of a cell whatever the map coordinates (5e6 m in UTM, where a float
/// coordinate would be 0.5 m coarse).
struct CellOffset {
  int ci, cj;  // the cell, in the member's grid
  float2 off;  // [m]
};
__device__ __forceinline__ CellOffset cellOffset(const GridParams& g, double px, double py) {
  const double lx = px - memberOf(g.tiles, px) * g.tiles.stride;
  CellOffset o;
  o.ci = cellX(g, lx);
  o.cj = cellY(g, py);
  double ox = lx - (g.x0 + o.ci * g.wx), oy = py - (g.y0 + o.cj * g.wy);
  if (g.px) ox -= g.lx * floor((lx - g.x0) / g.lx);  // a coordinate a period away lies in the wrapped cell
  if (g.py) oy -= g.ly * floor((py - g.y0) / g.ly);
  o.off = make_float2(static_cast<float>(ox), static_cast<float>(oy));
  return o;
}

/// forEachNeighbour in float: f(j, r2) with r2 [m2] from the cell offsets `off` and the cells along x `cx`
/// (cellOffset() of every sorted particle). The distance to a neighbour in cell (ii, jj) of the unwrapped loop
/// is (ci - ii, cj - jj) w + (off_i - off_j), the image the loop reaches it by; where the loop spans a whole
/// periodic axis, the minimum image.
template <class F>
__device__ __forceinline__ void forEachNeighbourNear(const GridParams& g, const unsigned* cstart, const unsigned* cend,
                                                     const float2* off, const int* cx, double px, double py,
                                                     double radius, F&& f, Lane lane = Lane{}) {
  const CellOffset me = cellOffset(g, px, py);
  const LoopCells l = loopCells(g, me.ci, me.cj, px, radius);
  const float r2max = static_cast<float>(radius * radius);
  const float wx = static_cast<float>(g.wx), lxf = static_cast<float>(g.lx), lyf = static_cast<float>(g.ly);
  for (int jj = l.jlo; jj <= l.jhi; ++jj) {
    const int j = wrapCell(jj, g.ny, g.py);
    if (j < 0) continue;
    const float sy = static_cast<float>((me.cj - jj) * g.wy) + me.off.y;
    const std::size_t row = l.base + static_cast<std::size_t>(j) * g.nx;
    for (int k = 0; k < 2; ++k) {
      const CellRun run = rowRun(k, l.ilo, l.ihi, g.nx, g.px && !l.all_x);
      if (run.first > run.last) continue;
      const int ci = me.ci - run.shift;  // ci - ii = (ci - shift) - stored index
      const unsigned s1 = cend[row + run.last];
      for (unsigned s = cstart[row + run.first] + lane.rank; s < s1; s += lane.size) {
        const float2 o = off[s];
        float dx = static_cast<float>(ci - cx[s]) * wx + (me.off.x - o.x), dy = sy - o.y;
        if (l.all_x) dx -= lxf * rintf(dx / lxf);
        if (l.all_y) dy -= lyf * rintf(dy / lyf);
        const float r2 = dx * dx + dy * dy;
        if (r2 < r2max) f(s, r2);
      }
    }
  }
}

}  // namespace
}  // namespace lava
