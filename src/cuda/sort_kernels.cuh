// The kernels that build the neighbour grid each step: bounding box to grid, cell keys, gather into cell order,
// cell ranges; and the per-member bookkeeping of batched ensembles.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>

#include <cub/block/block_radix_sort.cuh>

#include "step_state.cuh"

namespace lava {
namespace {

/// What the grid of a step depends on besides the particles' bounding box.
struct GridSpec {
  double cell = 1.0;  ///< cell size before doubling [m]: the base support radius
  int px = 0, py = 0;  ///< periodic axes
  double x0 = 0.0, y0 = 0.0, lx = 0.0, ly = 0.0;  ///< periodic origin and period [m]
  unsigned cap = 0;  ///< cells allocated
  Tiling tiles;
};

/// The CPU's NeighborGrid layout for n particles in the box xmin..xmax, ymin..ymax (tile coordinates): cells of
/// the support radius, doubled until they fit 4n + 1024 per member and the allocation.
__device__ __forceinline__ GridParams gridFor(const double bbox[4], std::size_t n, const GridSpec& s) {
  const int px = s.px, py = s.py;
  const double per_x0 = s.x0, per_y0 = s.y0, per_lx = s.lx, per_ly = s.ly;
  const Tiling& tiles = s.tiles;
  const unsigned cap = s.cap;
  double cell = s.cell;
  GridParams g;
  g.tiles = tiles;
  g.px = px;
  g.py = py;
  g.lx = per_lx;
  g.ly = per_ly;
  const double xmin = bbox[0], xmax = bbox[1], ymin = bbox[2], ymax = bbox[3];
  const double max_cells = 4.0 * static_cast<double>(n) + 1024.0 * tiles.members;
  auto axis = [&](bool periodic, double lo, double hi, double period, double& origin, double& width, int& count) {
    if (periodic) {
      origin = lo;
      count = max(1, static_cast<int>(floor(period / cell)));
      width = period / count;
    } else {
      origin = lo;
      count = max(1, static_cast<int>(floor((hi - lo) / cell)) + 1);
      width = cell;
    }
  };
  axis(px, px ? per_x0 : xmin, xmax, per_lx, g.x0, g.wx, g.nx);
  axis(py, py ? per_y0 : ymin, ymax, per_ly, g.y0, g.wy, g.ny);
  while (static_cast<double>(g.nx) * g.ny * tiles.members > max_cells ||
         static_cast<double>(g.nx) * g.ny * tiles.members > cap) {
    cell *= 2.0;
    axis(px, px ? per_x0 : xmin, xmax, per_lx, g.x0, g.wx, g.nx);
    axis(py, py ? per_y0 : ymin, ymax, per_ly, g.y0, g.wy, g.ny);
  }
  return g;
}
/// The cell key of a live particle: member m's cells follow member m - 1's.
__device__ __forceinline__ unsigned cellKey(const GridParams& g, double x, double y) {
  const int m = memberOf(g.tiles, x);
  return static_cast<unsigned>((m * g.ny + cellY(g, y)) * g.nx + cellX(g, x - m * g.tiles.stride));
}

/// A double as an unsigned key that orders like the double (NaN aside): a min or max over keys is exact and does
/// not depend on the order, so the bounding box's atomics give what a tree reduction gives, to the bit.
__device__ __forceinline__ unsigned long long orderedKey(double v) {
  const auto b = static_cast<unsigned long long>(__double_as_longlong(v));
  return (b >> 63) ? ~b : b | (1ull << 63);
}
__device__ __forceinline__ double fromOrderedKey(unsigned long long k) {
  return __longlong_as_double(static_cast<long long>((k >> 63) ? k & ~(1ull << 63) : ~k));
}
/// Key q of the bounding box (xmin xmax ymin ymax) before any particle: +inf for a minimum, -inf for a maximum.
__host__ __device__ constexpr unsigned long long emptyBoxKey(int q) {
  return (q & 1) ? 0x000fffffffffffffull : 0xfff0000000000000ull;
}

/// Widens the box keys b (xmin xmax ymin ymax) to a particle's keys.
__device__ __forceinline__ void widenBox(unsigned long long (&b)[4], unsigned long long kx, unsigned long long ky) {
  b[0] = min(b[0], kx);
  b[1] = max(b[1], kx);
  b[2] = min(b[2], ky);
  b[3] = max(b[3], ky);
}
/// The box keys over a block of kWarps whole warps, on every thread: a butterfly within each warp, then each warp's
/// box through `warp_box` (ends with the block's barrier). Minima and maxima of keys do not depend on the order.
template <int kWarps>
__device__ __forceinline__ void blockBox(unsigned long long (&b)[4], unsigned long long (*warp_box)[4]) {
  for (int o = 16; o > 0; o >>= 1)
    for (int q = 0; q < 4; ++q) {
      const unsigned long long v = __shfl_xor_sync(0xffffffffu, b[q], o);
      b[q] = (q & 1) ? max(b[q], v) : min(b[q], v);
    }
  if ((threadIdx.x & 31u) == 0)
    for (int q = 0; q < 4; ++q) warp_box[threadIdx.x / 32][q] = b[q];
  __syncthreads();
  for (int w = 0; w < kWarps; ++w)
    for (int q = 0; q < 4; ++q) b[q] = (q & 1) ? max(b[q], warp_box[w][q]) : min(b[q], warp_box[w][q]);
}

/// The particles' bounding box in tile coordinates (tile 0's) into the keys `box` (xmin xmax ymin ymax), which
/// hold emptyBoxKey on entry: one pass over x and y in place of four reductions, and one atomic each per block.
/// A grid-stride loop over a few blocks a multiprocessor keeps the atomics on four words few.
__global__ void boxDevice(std::size_t n, const double* __restrict__ X, const double* __restrict__ Y, Tiling tiles,
                          unsigned long long* box) {
  unsigned long long k[4] = {~0ull, 0ull, ~0ull, 0ull};
  const std::size_t stride = static_cast<std::size_t>(gridDim.x) * blockDim.x;
  for (std::size_t i = globalThread(); i < n; i += stride)
    widenBox(k, orderedKey(X[i] - memberOf(tiles, X[i]) * tiles.stride), orderedKey(Y[i]));
  __shared__ unsigned long long warps[kBlock / 32][4];
  blockBox<kBlock / 32>(k, warps);
  if (threadIdx.x >= 4) return;
  const int q = static_cast<int>(threadIdx.x);
  if (q & 1) atomicMax(box + q, k[q]);
  else atomicMin(box + q, k[q]);
}

/// The step's grid from boxDevice's keys, which it leaves empty again (emptyBoxKey) for the next step.
__global__ void gridSetupDevice(unsigned long long* box, std::size_t n, GridSpec spec, GridParams* out) {
  double bbox[4];
  for (int q = 0; q < 4; ++q) {
    bbox[q] = fromOrderedKey(box[q]);
    box[q] = emptyBoxKey(q);
  }
  *out = gridFor(bbox, n, spec);
}

__global__ void keysDevice(std::size_t n, const double* __restrict__ X, const double* __restrict__ Y,
                           const unsigned char* __restrict__ alive, const GridParams* gp, unsigned sentinel,
                           unsigned* __restrict__ key) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n) return;
  key[i] = alive[i] ? cellKey(*gp, X[i], Y[i]) : sentinel;
}

/// Per member: live particles and resident volume (batched ensembles).
__global__ void memberTotalsDevice(std::size_t n, Arrays p, Tiling t, unsigned* count, double* volume) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n || !p.alive[i]) return;
  const int m = memberOf(t, p.x[i]);
  atomicAdd(&count[m], 1u);
  atomicAdd(&volume[m], p.vol[i]);
}

/// Removes member m's particles without counting them as outflow (the member has finished).
__global__ void dropMemberDevice(std::size_t n, Arrays p, Tiling t, int m) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i < n && memberOf(t, p.x[i]) == m) p.alive[i] = 0;
}

__global__ void iotaDevice(std::size_t n, unsigned* v) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i < n) v[i] = static_cast<unsigned>(i);
}

// Kernels that differ between isothermal and thermal scenes take kThermal: the isothermal instantiation compiles
// without the thermal terms, so it costs an isothermal scene nothing.
template <bool kThermal>
__device__ __forceinline__ void gatherAt(std::size_t s, const unsigned* order, const Arrays& src, const Arrays& dst) {
  const unsigned j = order[s];
  dst.x[s] = src.x[j];
  dst.y[s] = src.y[j];
  dst.vol[s] = src.vol[j];
  dst.h[s] = src.h[j];
  dst.ux[s] = src.ux[j];
  dst.uy[s] = src.uy[j];
  dst.rs[s] = src.rs[j];
  dst.alive[s] = src.alive[j];
  if constexpr (kThermal) dst.T[s] = src.T[j];
}
template <bool kThermal>
__global__ void gatherDevice(std::size_t n, const unsigned* __restrict__ order, Arrays src, Arrays dst) {
  const std::size_t s = globalThread();
  if (s < n) gatherAt<kThermal>(s, order, src, dst);
}

/// Cell ranges as offsets into the sorted order, empty cells included: cstart[c] is the first sorted index whose
/// key is at least c, and cend[c] = cstart[c + 1]. So the cells of a row, which follow each other in the order,
/// are one range from the start of its first to the end of its last (forEachNeighbour). One thread per cell of
/// the step's grid and one past it, each a binary search in the sorted keys (dead particles carry the sentinel,
/// above every cell). The launch covers the cells allocated; the grid, known only on the device, says how many
/// the step uses.
__global__ void cellStartsDevice(std::size_t n, const unsigned* __restrict__ key, const GridParams* gp,
                                 unsigned* __restrict__ cstart, unsigned* __restrict__ cend) {
  const std::size_t t = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  const unsigned cells = static_cast<unsigned>(gp->nx) * gp->ny * gp->tiles.members;
  if (t > cells) return;
  const unsigned c = static_cast<unsigned>(t);
  std::size_t lo = 0, hi = n;
  while (lo < hi) {
    const std::size_t mid = (lo + hi) / 2;
    if (key[mid] < c) lo = mid + 1;
    else hi = mid;
  }
  if (c < cells) cstart[c] = static_cast<unsigned>(lo);
  if (c > 0) cend[c - 1] = static_cast<unsigned>(lo);
}

/// First sorted index whose key is at least c, for each cell c of a grid of `cells` and one past it, as
/// cellStartsDevice writes them, from the `n` sorted keys in shared memory: each thread takes a run of cells, one
/// binary search for the first and a walk for the rest.
__device__ __forceinline__ void cellRangesFromSorted(const unsigned* keys, unsigned n, unsigned cells,
                                                     unsigned* __restrict__ cstart, unsigned* __restrict__ cend) {
  const unsigned run = (cells + blockDim.x) / blockDim.x;  // cells + 1 starts over the block
  const unsigned first = threadIdx.x * run, last = min(cells + 1, first + run);
  if (first >= last) return;
  unsigned lo = 0, hi = n;
  while (lo < hi) {
    const unsigned mid = (lo + hi) / 2;
    if (keys[mid] < first) lo = mid + 1;
    else hi = mid;
  }
  for (unsigned c = first; c < last; ++c) {
    while (lo < n && keys[lo] < c) ++lo;
    if (c < cells) cstart[c] = lo;
    if (c > 0) cend[c - 1] = lo;
  }
}

/// The launch-per-pass path's whole sort for small counts, in one block: bounding box, grid, keys, a stable block
/// radix sort of (key, source slot), gather and cell ranges, in place of CUB's device sort and the five launches
/// around it. A stable sort of the keys in source order is the order CUB's device radix sort of (key, index)
/// gives, and the box's minima and maxima are exact, so both sorts give the same grid, order and cell ranges.
/// A block of kThreads threads sorts all its kThreads * kSmallSortItems slots, padding included: counts up to a
/// quarter of kSmallSortCapacity take a block a quarter the size.
constexpr int kSmallSortThreads = 512, kSmallSortItems = 4;
constexpr std::size_t kSmallSortCapacity = static_cast<std::size_t>(kSmallSortThreads) * kSmallSortItems;
template <bool kThermal, int kThreads>
__global__ void __launch_bounds__(kThreads)
    smallSortDevice(std::size_t count, Arrays src, Arrays dst, GridSpec spec, GridParams* grid, unsigned* order,
                    unsigned* __restrict__ cstart, unsigned* __restrict__ cend) {
  constexpr std::size_t kSlots = static_cast<std::size_t>(kThreads) * kSmallSortItems;
  using Sort = cub::BlockRadixSort<unsigned, kThreads, kSmallSortItems, unsigned>;
  constexpr int kWarps = kThreads / 32;
  __shared__ union {
    typename Sort::TempStorage sort;
    unsigned keys[kSlots];  // sorted, once the sort is done
  } s;
  __shared__ unsigned sorted_order[kSlots];
  __shared__ unsigned long long warp_box[kWarps][4];
  const unsigned n = static_cast<unsigned>(count), t = threadIdx.x;
  const Tiling& tiles = spec.tiles;

  // Blocked arrangement: thread t holds slots t * kSmallSortItems + k, so its rank order is the source order.
  double x[kSmallSortItems], y[kSmallSortItems];
  unsigned long long b[4] = {~0ull, 0ull, ~0ull, 0ull};
  for (int k = 0; k < kSmallSortItems; ++k) {
    const unsigned i = t * kSmallSortItems + k;
    if (i >= n) continue;
    x[k] = src.x[i];
    y[k] = src.y[i];
    widenBox(b, orderedKey(tiles.members > 1 ? x[k] - memberOf(tiles, x[k]) * tiles.stride : x[k]), orderedKey(y[k]));
  }
  blockBox<kWarps>(b, warp_box);
  double box[4];
  for (int q = 0; q < 4; ++q) box[q] = fromOrderedKey(b[q]);
  const GridParams g = gridFor(box, n, spec);
  if (t == 0) *grid = g;

  // Dead particles take the bucket past the last cell; the slots past n a key above every bucket.
  const unsigned cells = static_cast<unsigned>(g.nx) * g.ny * tiles.members;
  const int end_bit = 32 - __clz(cells);  // cells < 2^end_bit
  const unsigned pad = (1u << end_bit) - 1u;
  unsigned key[kSmallSortItems], slot[kSmallSortItems];
  for (int k = 0; k < kSmallSortItems; ++k) {
    const unsigned i = t * kSmallSortItems + k;
    slot[k] = i;
    key[k] = i >= n ? pad : src.alive[i] ? cellKey(g, x[k], y[k]) : cells;
  }
  Sort(s.sort).Sort(key, slot, 0, end_bit);
  __syncthreads();
  for (int k = 0; k < kSmallSortItems; ++k) {
    const unsigned u = t * kSmallSortItems + k;
    s.keys[u] = key[k];
    sorted_order[u] = slot[k];
  }
  __syncthreads();

  for (unsigned u = t; u < n; u += kThreads) {
    order[u] = sorted_order[u];
    gatherAt<kThermal>(u, sorted_order, src, dst);
  }
  cellRangesFromSorted(s.keys, n, cells, cstart, cend);
}

}  // namespace
}  // namespace lava
