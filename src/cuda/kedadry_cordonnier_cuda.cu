// CUDA backend of the Kedadry & Cordonnier (2024) Green-kernel model: the physics of
// src/core/kedadry_cordonnier_cpu.cpp, kernel for kernel, with the particle state kept on the device.
//
// One step on the device (no host round trip):
//   sort        bbox (cub::DeviceReduce) -> gridSetupDevice -> keysDevice -> cub::DeviceRadixSort::SortPairs ->
//               gatherDevice (particle arrays into cell order, so neighbour loops read contiguous memory) ->
//               cellRangesDevice (start/end of each cell in the sorted order)
//   thickness   thicknessDevice   Wendland summation, int64 fixed point, adaptive support with the min-neighbour rule
//   gradient    gradientDevice    corrected surface gradient, fallback, spiky concentration gradient, q0, u0
//   convolution velocityDevice    Green-kernel Shepard flux, velocity cap, per-particle stable dt
//               -> cub::DeviceReduce::Min into device memory -> stepControlDevice (dt, t, stats on the device)
//   merging     mergeFindDevice, mergeApplyDevice   over-stacked particles merge in mutually nearest pairs; the
//                                 absorbed one dies without outflow (solver.merge_ratio; 0 launches none)
//   advection   advectDevice      forward Euler + shifting, wrap, nodata/off-map particles flagged dead and their
//                                 volume added to the device outflow (double)
// Dead particles keep their last valid position and get the key past the last cell, so they sort to the end and
// no neighbour loop sees them; cub::DeviceSelect::Flagged compacts them away once per batch of steps, which is
// also the only point where the host reads the step state (time, step count, error flag, particle count).
//
// Precision: positions, thickness and gradients in double (the CPU's arithmetic), int64 fixed point for
// thickness (bit-identical to the CPU for identical neighbourhoods), float32 Green-kernel weights in the
// convolution (relative difference from the CPU about 1e-6), double for every volume. The other intended
// difference from the CPU is the index used to part exactly coincident particles (sorted index here,
// insertion index there).
#include "lava_forecast/cuda/cuda_solver.hpp"

#include <cuda_runtime.h>
#include <math_constants.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_select.cuh>

#include "lava_forecast/core/deposit.hpp"
#include "lava_forecast/core/fixed_point.hpp"
#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/neighbor_grid.hpp"
#include "lava_forecast/core/sph_kernel.hpp"

#define LAVA_CUDA_CHECK(expr)                                                                                    \
  do {                                                                                                           \
    const cudaError_t lava_err_ = (expr);                                                                        \
    if (lava_err_ != cudaSuccess)                                                                                \
      throw std::runtime_error(std::string(__FILE__) + ":" + std::to_string(__LINE__) + ": " #expr ": " +        \
                               cudaGetErrorName(lava_err_) + " (" + cudaGetErrorString(lava_err_) + ")");        \
  } while (0)
/// After every kernel launch: configuration errors at once; LAVA_CUDA_SYNC_CHECK=1 builds also synchronise.
#ifdef LAVA_CUDA_SYNC_CHECK
#define LAVA_CUDA_LAUNCH_CHECK()                 \
  do {                                           \
    LAVA_CUDA_CHECK(cudaGetLastError());         \
    LAVA_CUDA_CHECK(cudaDeviceSynchronize());    \
  } while (0)
#else
#define LAVA_CUDA_LAUNCH_CHECK() LAVA_CUDA_CHECK(cudaGetLastError())
#endif

namespace lava {

namespace {

/// Makes `device` current for a scope and restores the caller's: every public call of a solver runs on the
/// solver's own GPU, whichever thread makes it (ensemble members spread over GPUs, core/solver_batch.hpp).
class DeviceScope {
 public:
  explicit DeviceScope(int device) {
    LAVA_CUDA_CHECK(cudaGetDevice(&caller_));
    if (caller_ == device) caller_ = -1;
    else LAVA_CUDA_CHECK(cudaSetDevice(device));
  }
  ~DeviceScope() {
    if (caller_ >= 0) cudaSetDevice(caller_);
  }
  DeviceScope(const DeviceScope&) = delete;
  DeviceScope& operator=(const DeviceScope&) = delete;

 private:
  int caller_ = -1;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMinNeighbours = 7;  // as the CPU
constexpr int kBlock = 128;

inline unsigned blocksFor(std::size_t n) { return static_cast<unsigned>((n + kBlock - 1) / kBlock); }

/// LAVA_CUDA_LANES fixes the threads per particle of the neighbour loops (for benchmarks and tests: the results
/// agree to rounding whatever the count); unset or empty, the solver chooses.
inline unsigned lanesFromEnvironment() {
  const char* v = std::getenv("LAVA_CUDA_LANES");
  if (!v || !*v) return 0;
  const std::string s(v);
  for (unsigned l = 1; l <= 32; l *= 2)
    if (s == std::to_string(l)) return l;
  throw std::invalid_argument("LAVA_CUDA_LANES must be 1, 2, 4, 8, 16 or 32, not '" + s + "'");
}

// ------------------------------------------------------------------ small device helpers (std:: semantics) --
__device__ __forceinline__ double dmin(double a, double b) { return b < a ? b : a; }  // std::min
__device__ __forceinline__ double dmax(double a, double b) { return a < b ? b : a; }  // std::max
__device__ __forceinline__ double dclamp(double v, double lo, double hi) { return v < lo ? lo : (hi < v ? hi : v); }
__device__ __forceinline__ int iclamp(int v, int lo, int hi) { return v < lo ? lo : (hi < v ? hi : v); }

// ------------------------------------------------------------------ terrain (core/terrain.cpp on the device) --
struct DevTerrain {
  const double* z = nullptr;
  int cols = 0, rows = 0;
  double x_min = 0, y_max = 0, dx = 1, dy = 1;
  bool px = false, py = false;

  __device__ double xMax() const { return x_min + cols * dx; }
  __device__ double yMin() const { return y_max - rows * dy; }
  __device__ double at(int c, int r) const { return z[static_cast<std::size_t>(r) * cols + c]; }
  __device__ int colOf(double x) const { return static_cast<int>(floor((x - x_min) / dx)); }
  __device__ int rowOf(double y) const { return static_cast<int>(floor((y_max - y) / dy)); }

  __device__ void wrap(double& x, double& y) const {
    if (px) {
      const double L = cols * dx;
      x = x_min + (x - x_min) - L * floor((x - x_min) / L);
    }
    if (py) {
      const double L = rows * dy;
      const double ymin = yMin();
      y = ymin + (y - ymin) - L * floor((y - ymin) / L);
    }
  }
  __device__ bool valid(double x, double y) const {
    wrap(x, y);
    if (!(x >= x_min && x < xMax() && y > yMin() && y <= y_max)) return false;
    const int c = min(colOf(x), cols - 1), r = min(rowOf(y), rows - 1);
    return !isnan(at(c, r));
  }
  __device__ bool stencil(double x, double y, double v[4], double& tx, double& ty) const {
    wrap(x, y);
    if (!(x >= x_min && x < xMax() && y > yMin() && y <= y_max)) return false;
    const int cc = min(colOf(x), cols - 1), cr = min(rowOf(y), rows - 1);
    const double own = at(cc, cr);
    if (isnan(own)) return false;
    const double fx = (x - x_min) / dx - 0.5, fy = (y_max - y) / dy - 0.5;
    int i0 = static_cast<int>(floor(fx)), j0 = static_cast<int>(floor(fy));
    if (!px) i0 = iclamp(i0, 0, max(0, cols - 2));
    if (!py) j0 = iclamp(j0, 0, max(0, rows - 2));
    tx = cols > 1 || px ? fx - i0 : 0.0;
    ty = rows > 1 || py ? fy - j0 : 0.0;
    auto pick = [&](int i, int j) {
      if (px) i = (i % cols + cols) % cols;
      if (py) j = (j % rows + rows) % rows;
      i = iclamp(i, 0, cols - 1);
      j = iclamp(j, 0, rows - 1);
      const double zz = at(i, j);
      return isnan(zz) ? own : zz;
    };
    v[0] = pick(i0, j0);
    v[1] = pick(i0 + 1, j0);
    v[2] = pick(i0, j0 + 1);
    v[3] = pick(i0 + 1, j0 + 1);
    return true;
  }
  __device__ double height(double x, double y) const {
    double v[4], tx, ty;
    if (!stencil(x, y, v, tx, ty)) return CUDART_NAN;
    return (v[0] * (1 - tx) + v[1] * tx) * (1 - ty) + (v[2] * (1 - tx) + v[3] * tx) * ty;
  }
  __device__ void gradient(double x, double y, double& gx, double& gy) const {
    double v[4], tx, ty;
    if (!stencil(x, y, v, tx, ty)) {
      gx = gy = 0.0;
      return;
    }
    gx = ((v[1] - v[0]) * (1 - ty) + (v[3] - v[2]) * ty) / dx;
    gy = -(((v[2] - v[0]) * (1 - tx) + (v[3] - v[1]) * tx) / dy);
  }
};

/// The CPU's smoothedBedGradient.
__device__ void smoothedBedGradient(const DevTerrain& t, double x, double y, double d, double& ox, double& oy) {
  const double h0 = t.height(x, y);
  double gx, gy;
  t.gradient(x, y, gx, gy);
  auto axis = [&](double ax, double ay, double point) {
    const double hp = t.height(x + ax * d, y + ay * d), hm = t.height(x - ax * d, y - ay * d);
    if (!isnan(hp) && !isnan(hm)) return (hp - hm) / (2 * d);
    if (!isnan(hp)) return (hp - h0) / d;
    if (!isnan(hm)) return (h0 - hm) / d;
    return point;
  };
  ox = axis(1, 0, gx);
  oy = axis(0, 1, gy);
}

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
/// This thread's particle (may be >= n) and its place in the particle's group.
__device__ __forceinline__ std::size_t particleOf(unsigned lanes, Lane& lane) {
  const std::size_t t = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  lane.size = lanes;
  lane.rank = static_cast<unsigned>(t) & (lanes - 1u);
  const unsigned first = (threadIdx.x & 31u) & ~(lanes - 1u);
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

/// NeighborGrid::forEach over sorted arrays: f(j, dx, dy, r2) with j the sorted index. With a group of lanes,
/// each lane visits every size-th particle of each cell, so the group visits each neighbour exactly once.
template <class F>
__device__ __forceinline__ void forEachNeighbour(const GridParams& g, const unsigned* __restrict__ cstart,
                                                 const unsigned* __restrict__ cend, const double* __restrict__ X,
                                                 const double* __restrict__ Y, double px, double py, double radius,
                                                 F&& f, Lane lane = Lane{}) {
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
  double* member_outflow;         // [m3] per member, or null
  // Thermal scenes only (ThermalOptions); the isothermal kernels never read them.
  double rho_g, density;
  rheology::ViscosityModel viscosity;
  rheology::YieldModel yield;
  rheology::CoolingModel cooling;
};

/// Slots of the reduced step limits in Impl::d_dtmin.
constexpr int kAdvectionLimit = 0, kExplicitLimit = 1, kImplicitLimit = 2;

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
};

__device__ __forceinline__ bool finished(const StepState* st) { return st && (st->error || !(st->t < st->t_target)); }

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

// ------------------------------------------------------------------ kernels ----------------------------------
__global__ void gridSetupDevice(const double* bbox, std::size_t n, double cell, int px, int py, double per_x0,
                                double per_y0, double per_lx, double per_ly, unsigned cap, Tiling tiles,
                                GridParams* out) {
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
  *out = g;
}

__global__ void keysDevice(std::size_t n, const double* __restrict__ X, const double* __restrict__ Y,
                           const unsigned char* __restrict__ alive, const GridParams* gp, unsigned sentinel,
                           unsigned* __restrict__ key) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n) return;
  const GridParams g = *gp;
  const int m = memberOf(g.tiles, X[i]);
  key[i] = alive[i] ? static_cast<unsigned>((m * g.ny + cellY(g, Y[i])) * g.nx + cellX(g, X[i] - m * g.tiles.stride))
                    : sentinel;
}

/// x in its member's tile coordinates (tile 0's), for the grid's bounding box.
__global__ void localXDevice(std::size_t n, const double* __restrict__ X, Tiling t, double* __restrict__ out) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i < n) out[i] = X[i] - memberOf(t, X[i]) * t.stride;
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
__global__ void gatherDevice(std::size_t n, const unsigned* __restrict__ order, Arrays src, Arrays dst) {
  const std::size_t s = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (s >= n) return;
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

__global__ void cellRangesDevice(std::size_t n, const unsigned* __restrict__ key, unsigned sentinel,
                                 unsigned* __restrict__ cstart, unsigned* __restrict__ cend) {
  const std::size_t s = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (s >= n) return;
  const unsigned k = key[s];
  if (k >= sentinel) return;
  if (s == 0 || key[s - 1] != k) cstart[k] = static_cast<unsigned>(s);
  if (s == n - 1 || key[s + 1] != k) cend[k] = static_cast<unsigned>(s + 1);
}

/// 1. Thickness and the next support radius.
__global__ void thicknessDevice(std::size_t n, Arrays p, Scratch f, const GridParams* gp,
                                const unsigned* __restrict__ cstart, const unsigned* __restrict__ cend,
                                DevTerrain terrain, NumParams np, const StepState* st, unsigned long long* pairs,
                                unsigned lanes) {
  Lane lane;
  const std::size_t i = particleOf(lanes, lane);
  if (i >= n || finished(st) || !p.alive[i]) return;
  const GridParams g = *gp;
  const double xi = p.x[i], yi = p.y[i];
  const double R = p.rs[i] > 0 ? p.rs[i] : np.support;
  const double* __restrict__ V = p.vol;
  std::int64_t acc = 0;
  int count = 0;
  unsigned long long visited = 0;
  const double distinct2 = 0.0025 * R * R;
  forEachNeighbour(g, cstart, cend, p.x, p.y, xi, yi, R, [&](unsigned j, double, double, double r2) {
    acc += fixedpoint::toFixed(V[j] * wendland::value(sqrt(r2), R));
    count += (r2 > distinct2 || j == static_cast<unsigned>(i)) ? 1 : 0;
    ++visited;
  }, lane);
  addPairs(pairs, visited);
  // Fixed point: the sum is exact, so the thickness does not depend on how the lanes split the neighbours.
  acc = static_cast<std::int64_t>(groupSum(lane, static_cast<long long>(acc)));
  count = groupSum(lane, count);
  if (lane.rank) return;
  const double h = fixedpoint::toDouble(acc) / np.quadrature;
  p.h[i] = h;
  f.rsu[i] = R;
  const double area = V[i] / h;
  f.area[i] = area;
  f.s[i] = terrain.height(xi, yi) + h;
  double next = np.eta * sqrt(area);
  if (count < kMinNeighbours) next = dmax(next, 1.3 * R);
  p.rs[i] = dclamp(next, np.min_support, np.max_support);
}

/// 2. Corrected surface gradient (with the CPU's fallback), concentration gradient, 0-th order flux and speed.
/// The second pass of a semi-implicit step (`dS` = S* - S, not null) reads the relaxed surface S + dS and the
/// first pass's diffusivity, and leaves the concentration gradient and the mobility as they are.
template <bool kThermal>
__global__ void gradientDevice(std::size_t n, Arrays p, Scratch f, const GridParams* gp,
                               const unsigned* __restrict__ cstart, const unsigned* __restrict__ cend,
                               DevTerrain terrain, NumParams np, const StepState* st, const double* __restrict__ dS,
                               unsigned long long* pairs, unsigned lanes) {
  Lane lane;
  const std::size_t i = particleOf(lanes, lane);
  const bool first = dS == nullptr;
  if (i >= n || finished(st) || (!first && !st->solve)) return;
  if (!p.alive[i]) {
    if (first && !lane.rank) f.dtp[i] = f.dti[i] = CUDART_INF;
    return;
  }
  const GridParams g = *gp;
  const double xi = p.x[i], yi = p.y[i];
  const double* __restrict__ A = f.area;
  const double* __restrict__ S = f.s;
  const unsigned ui = static_cast<unsigned>(i);
  double m00 = 0, m01 = 0, m11 = 0, gx = 0, gy = 0, cx = 0, cy = 0;
  const double si = first ? S[i] : S[i] + dS[i], R = f.rsu[i];
  unsigned long long visited = 0;
  forEachNeighbour(g, cstart, cend, p.x, p.y, xi, yi, R, [&](unsigned j, double dx, double dy, double r2) {
    ++visited;
    if (j == ui) return;
    const double r = sqrt(r2);
    const double w = A[j] * wendland::derivOverR(r, R);
    m00 -= w * dx * dx; m01 -= w * dx * dy; m11 -= w * dy * dy;
    const double ds = ((first ? S[j] : S[j] + dS[j]) - si) * w;
    gx += ds * dx; gy += ds * dy;
    if (!first) return;
    if (r > 1e-9 * R) {
      const double wc = A[j] * spiky::derivOverR(r, R);
      cx += wc * dx; cy += wc * dy;
    } else {
      const double ang = 2.399963229728653 * static_cast<double>(min(ui, j) + 1) +
                         (j > ui ? 0.0 : 3.141592653589793);
      const double wc = A[j] * 9.549296585513721 / (R * R * R);
      cx -= wc * cos(ang); cy -= wc * sin(ang);
    }
  }, lane);
  addPairs(pairs, visited);
  m00 = groupSum(lane, m00); m01 = groupSum(lane, m01); m11 = groupSum(lane, m11);
  gx = groupSum(lane, gx); gy = groupSum(lane, gy);
  if (first) { cx = groupSum(lane, cx); cy = groupSum(lane, cy); }
  const double tr = 0.5 * (m00 + m11);
  const double det = m00 * m11 - m01 * m01;
  const double lmin = tr - sqrt(dmax(0.0, tr * tr - det));
  constexpr double tau = 0.5;
  double sx, sy;
  if (lmin >= tau) {
    sx = (m11 * gx - m01 * gy) / det;
    sy = (m00 * gy - m01 * gx) / det;
  } else {
    double ghx = 0.0, ghy = 0.0;
    if (!lane.rank) smoothedBedGradient(terrain, xi, yi, 0.5 * R, ghx, ghy);  // the bed once per group
    const double* __restrict__ V = p.vol;
    forEachNeighbour(g, cstart, cend, p.x, p.y, xi, yi, R, [&](unsigned j, double dx, double dy, double r2) {
      const double w = V[j] * wendland::derivOverR(sqrt(r2), R);
      ghx += w * dx;
      ghy += w * dy;
    }, lane);
    ghx = groupSum(lane, ghx);
    ghy = groupSum(lane, ghy);
    const double a = m00 + (tau - lmin), b = m01, d = m11 + (tau - lmin);
    const double rx = gx - (m00 * ghx + m01 * ghy), ry = gy - (m01 * ghx + m11 * ghy);
    const double dd = a * d - b * b;
    sx = ghx + (d * rx - b * ry) / dd;
    sy = ghy + (a * ry - b * rx) / dd;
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
  }
  const double D = f.dif[i];
  const double u0 = h > 0 ? D / h * hypot(sx, sy) : 0.0;
  f.q0x[i] = -D * sx;
  f.q0y[i] = -D * sy;
  f.conv[i] = make_float4(static_cast<float>(A[i]), static_cast<float>(-D * sx), static_cast<float>(-D * sy),
                          static_cast<float>(u0));
}

/// The step controller's semi-implicit part, on one thread, from the reduced explicit and raised-floor limits
/// (the CPU's fields()): the step the surface is relaxed for, and whether it is relaxed at all.
__global__ void implicitControlDevice(const double* dt_explicit_p, const double* dt_implicit_p, NumParams np,
                                      StepState* st) {
  if (finished(st)) return;
  DiffusiveLimits lim;
  lim.explicit_step = *dt_explicit_p;
  lim.implicit_step = *dt_implicit_p;
  const bool implicit = np.implicit_gain > 1;
  st->dt_free = implicit ? lim.semiImplicitStep(st->dt_prev) : lim.explicit_step;
  st->dt_solve = dmin(st->dt_free, st->t_target - st->t);
  st->solve = implicit && st->dt_solve > lim.explicit_step;
}

/// One Jacobi sweep of the backward-Euler surface (the CPU's relaxSurface): d_out = S* - S from d_in (null: 0).
__global__ void relaxDevice(std::size_t n, Arrays p, Scratch f, const GridParams* gp,
                            const unsigned* __restrict__ cstart, const unsigned* __restrict__ cend,
                            const StepState* st, const double* __restrict__ d_in, double* __restrict__ d_out,
                            unsigned long long* pairs, unsigned lanes) {
  Lane lane;
  const std::size_t i = particleOf(lanes, lane);
  if (i >= n || finished(st) || !st->solve || !p.alive[i]) return;
  const GridParams g = *gp;
  const double* __restrict__ A = f.area;
  const double* __restrict__ S = f.s;
  const double* __restrict__ D = f.dif;
  const double* __restrict__ RS = f.rsu;
  const unsigned ui = static_cast<unsigned>(i);
  const double si = S[i], Ri = RS[i], Di = D[i], dt = st->dt_solve;
  double diag = 0.0, sum = 0.0;
  unsigned long long visited = 0;
  forEachNeighbour(g, cstart, cend, p.x, p.y, p.x[i], p.y[i], Ri, [&](unsigned j, double, double, double r2) {
    ++visited;
    const double Rm = dmin(Ri, RS[j]);
    if (j == ui || r2 >= Rm * Rm) return;
    const double a = surfaceCoupling(A[j], Di, D[j], wendland::derivOverR(sqrt(r2), Rm));
    diag += a;
    sum += a * (S[j] + (d_in ? d_in[j] : 0.0) - si);
  }, lane);
  addPairs(pairs, visited);
  diag = groupSum(lane, diag);
  sum = groupSum(lane, sum);
  if (!lane.rank) d_out[i] = dt * sum / (1.0 + dt * diag);
}

// Minimum resident blocks per SM asked of the compiler for the Green convolution (0: no bound). The register
// count, not memory, limits this kernel's occupancy (docs/benchmarks/gpu.md); the benchmark builds both.
#ifndef LAVA_VELOCITY_MIN_BLOCKS
#define LAVA_VELOCITY_MIN_BLOCKS 0
#endif
#if LAVA_VELOCITY_MIN_BLOCKS > 0
#define LAVA_VELOCITY_BOUNDS __launch_bounds__(kBlock, LAVA_VELOCITY_MIN_BLOCKS)
#else
#define LAVA_VELOCITY_BOUNDS
#endif

/// 3. Green-kernel Shepard velocity (or the local closed form), the cap, and the particle's stable step.
template <bool kThermal>
__global__ void LAVA_VELOCITY_BOUNDS velocityDevice(std::size_t n, Arrays p, Scratch f, const GridParams* gp,
                               const unsigned* __restrict__ cstart, const unsigned* __restrict__ cend, NumParams np,
                               const StepState* st, unsigned long long* pairs, unsigned lanes) {
  Lane lane;
  const std::size_t i = particleOf(lanes, lane);
  if (i >= n) return;
  if (finished(st)) return;
  if (!p.alive[i]) {
    if (!lane.rank) f.dtp[i] = CUDART_INF;
    return;
  }
  const GridParams g = *gp;
  const unsigned ui = static_cast<unsigned>(i);
  const double* __restrict__ A = f.area;
  const double* __restrict__ QX = f.q0x;
  const double* __restrict__ QY = f.q0y;
  const float4* __restrict__ C = f.conv;
  const double h = dmax(p.h[i], np.hmin);
  double ux, uy;
  unsigned long long visited = 0;
  if (np.green) {
    const double k = np.sqa / h;
    const double Rg = greenSupportRadius(k, np.kernel_extent, np.max_green_radius, np.kernel == KernelKind::Series);
    // float32 weights (docs/physics.md B: A&S polynomials, the disc series below ka = 0.5): the Bessel functions are
    // most of this kernel's arithmetic, and a Shepard ratio needs no more than float's 1e-7. Distances come
    // from double positions (map coordinates of 5e6 m have a float spacing of 0.5 m).
    const green::TruncatedWeights<float> w(static_cast<float>(k), static_cast<float>(Rg), np.kernel);
    const float4 ci = C[i];
    float sum = lane.rank ? 0.0f : w.self(ci.x);  // the self-term once per group
    float qx = sum * ci.y, qy = sum * ci.z;
    float umax = ci.w;
    forEachNeighbour(g, cstart, cend, p.x, p.y, p.x[i], p.y[i], Rg, [&](unsigned j, double, double, double r2) {
      ++visited;
      if (j == ui) return;
      const float4 cj = C[j];
      const float wij = w.neighbour(sqrtf(static_cast<float>(r2)), cj.x);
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
  addPairs(pairs, visited);
  if (lane.rank) return;
  p.ux[i] = ux;
  p.uy[i] = uy;
  f.dtp[i] = advectionStep(np.cfl, A[i], hypot(ux, uy));  // the diffusive limits came before
}

/// The CPU's step logic, on one thread: dt from the reduced stable step, time, statistics, error flag.
__global__ void stepControlDevice(const double* dt_min_p, NumParams np, StepState* st) {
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

/// Merging over-stacked particles, part 1 (the CPU's mergeOverStacked): each over-stacked particle's nearest
/// over-stacked neighbour within the merge spacing, or kNoPartner, and its displacement from it.
constexpr unsigned kNoPartner = ~0u;
__global__ void mergeFindDevice(std::size_t n, Arrays p, Scratch f, const GridParams* gp,
                                const unsigned* __restrict__ cstart, const unsigned* __restrict__ cend, NumParams np,
                                const StepState* st, unsigned* partner, double* pdx, double* pdy) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n || !st->active) return;
  partner[i] = kNoPartner;
  const double m = np.merge_spacing;
  const double* __restrict__ A = f.area;
  if (!p.alive[i] || !overStacked(A[i], m)) return;
  const unsigned ui = static_cast<unsigned>(i);
  unsigned best = kNoPartner;
  double best_r2 = m * m, bx = 0.0, by = 0.0;
  forEachNeighbour(*gp, cstart, cend, p.x, p.y, p.x[i], p.y[i], m, [&](unsigned j, double dx, double dy, double r2) {
    if (j == ui || !overStacked(A[j], m) || !nearerPartner(r2, j, best_r2, best)) return;
    best = j;
    best_r2 = r2;
    bx = dx;
    by = dy;
  });
  partner[i] = best;
  pdx[i] = bx;
  pdy[i] = by;
}

/// Part 2: the lower index of each mutually nearest pair absorbs the other (pairs are disjoint, so no races);
/// the absorbed one dies without outflow and sorts away at the next step.
__global__ void mergeApplyDevice(std::size_t n, Arrays p, Scratch f, DevTerrain terrain, NumParams np,
                                 const StepState* st, const unsigned* __restrict__ partner,
                                 const double* __restrict__ pdx, const double* __restrict__ pdy) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n || !st->active) return;
  const unsigned j = partner[i];
  if (j == kNoPartner || j <= i || partner[j] != static_cast<unsigned>(i)) return;
  const double vi = p.vol[i], vj = p.vol[j];
  double x = p.x[i] - volumeMean(vi, 0.0, vj, pdx[i]), y = p.y[i] - volumeMean(vi, 0.0, vj, pdy[i]);
  terrain.wrap(x, y);
  p.x[i] = x;
  p.y[i] = y;
  p.ux[i] = volumeMean(vi, p.ux[i], vj, p.ux[j]);
  p.uy[i] = volumeMean(vi, p.uy[i], vj, p.uy[j]);
  if (p.T) p.T[i] = volumeMean(vi, p.T[i], vj, p.T[j]);
  p.rs[i] = dclamp(np.eta * sqrt(f.area[i] + f.area[j]), np.min_support, np.max_support);
  p.vol[i] = vi + vj;
  p.vol[j] = 0.0;
  p.alive[j] = 0;
}

/// 4. Forward Euler with particle shifting; particles landing on nodata or off the map become outflow. Thermal:
/// the CPU's cool(dt), on the thickness of the step.
template <bool kThermal>
__global__ void advectDevice(std::size_t n, Arrays p, Scratch f, DevTerrain terrain, NumParams np, StepState* st) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= n || !st->active || !p.alive[i]) return;
  const double dt = st->dt;
  const double ux = p.ux[i], uy = p.uy[i];
  double sx, sy;
  shiftDisplacement(np.shifting, f.rsu[i], hypot(ux, uy) * dt, f.cgx[i], f.cgy[i], sx, sy);
  if constexpr (kThermal) p.T[i] = np.cooling.cooled(p.T[i], dmax(p.h[i], np.hmin), np.density, dt);
  double x = p.x[i] + ux * dt + sx, y = p.y[i] + uy * dt + sy;
  terrain.wrap(x, y);
  if (terrain.valid(x, y)) {
    p.x[i] = x;
    p.y[i] = y;
  } else {  // keeps its last position, so it cannot stretch the grid's bounding box, and sorts to the end
    p.alive[i] = 0;
    addOutflow(st, np, p.x[i], p.vol[i]);
  }
}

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

// ------------------------------------------------------------------ host-side buffer helper -----------------
template <class T>
struct DBuf {
  T* p = nullptr;
  std::size_t cap = 0;
  DBuf() = default;
  DBuf(const DBuf&) = delete;
  DBuf& operator=(const DBuf&) = delete;
  ~DBuf() {
    if (p) cudaFree(p);
  }
  /// Grows to at least n elements; keeps the first `keep` elements (copied in order on `stream`; the free of the
  /// old buffer waits for the copy).
  void reserve(std::size_t n, cudaStream_t stream, std::size_t keep = 0) {
    if (n <= cap) return;
    const std::size_t nc = std::max<std::size_t>(n, cap + cap / 2);
    T* q = nullptr;
    LAVA_CUDA_CHECK(cudaMalloc(&q, nc * sizeof(T)));
    if (p && keep)
      LAVA_CUDA_CHECK(cudaMemcpyAsync(q, p, std::min(keep, cap) * sizeof(T), cudaMemcpyDeviceToDevice, stream));
    if (p) cudaFree(p);
    p = q;
    cap = nc;
  }
  void swap(DBuf& o) {
    std::swap(p, o.p);
    std::swap(cap, o.cap);
  }
};

struct ParticleBuffers {
  DBuf<double> x, y, vol, h, ux, uy, rs, T;
  DBuf<unsigned char> alive;
  /// T is allocated only for thermal scenes.
  void reserve(std::size_t n, std::size_t keep, bool thermal, cudaStream_t s) {
    x.reserve(n, s, keep); y.reserve(n, s, keep); vol.reserve(n, s, keep); h.reserve(n, s, keep);
    ux.reserve(n, s, keep); uy.reserve(n, s, keep); rs.reserve(n, s, keep); alive.reserve(n, s, keep);
    if (thermal) T.reserve(n, s, keep);
  }
  Arrays arrays() { return {x.p, y.p, vol.p, h.p, ux.p, uy.p, rs.p, alive.p, T.p}; }
  void swap(ParticleBuffers& o) {
    x.swap(o.x); y.swap(o.y); vol.swap(o.vol); h.swap(o.h); ux.swap(o.ux); uy.swap(o.uy); rs.swap(o.rs);
    T.swap(o.T); alive.swap(o.alive);
  }
};

unsigned bitsFor(unsigned v) {
  unsigned b = 1;
  while (b < 32 && (1ull << b) <= v) ++b;
  return b;
}

}  // namespace

// ================================================================== Impl ====================================
struct KedadryCordonnier2024Cuda::Impl {
  Numerics num;
  NumParams np{};
  DevTerrain dterrain;
  DBuf<double> d_z;
  Periodicity per;

  ParticleBuffers d_p, d_alt;  // current state and the gather / compaction target
  DBuf<double> d_rsu, d_area, d_s, d_cgx, d_cgy, d_gsx, d_gsy, d_q0x, d_q0y, d_dtp, d_mob;
  DBuf<double> d_dif, d_dti, d_relax[2];  // semi-implicit surface: D_i, raised-floor limit, Jacobi iterates
  DBuf<unsigned> d_partner;                // merging: nearest over-stacked neighbour
  DBuf<double> d_pdx, d_pdy;               // merging: displacement from it [m]
  DBuf<float4> d_conv;
  DBuf<unsigned> d_key, d_key_sorted, d_iota, d_order, d_cstart, d_cend;
  DBuf<unsigned char> d_temp;
  DBuf<double> d_bbox;        // xmin xmax ymin ymax
  DBuf<double> d_dtmin;       // reduced step limits: kAdvectionLimit, kExplicitLimit, kImplicitLimit
  DBuf<double> d_sum;         // resident volume
  DBuf<GridParams> d_grid;
  DBuf<StepState> d_state;
  DBuf<unsigned long long> d_pairs;
  DBuf<int> d_nsel;
  // Batched ensembles (setMembers): per-member mobility factor, outflow, count and volume; tile-local x.
  Tiling tiles;
  DBuf<double> d_member_mobility, d_member_outflow, d_member_volume, d_lx;
  DBuf<unsigned> d_member_count;

  std::size_t n = 0;           // particles in the arrays (live ones, outside advance)
  double t = 0.0;
  double h_outflow = 0.0;      // mirror of d_state->outflow outside advance
  double dt_last = 0.0;        // last step taken, to size the next batch
  double dt_prev = 0.0;        // mirror of d_state->dt_prev outside advance (the semi-implicit step's growth)
  unsigned cap_cells = 0;
  std::size_t iota_n = 0;

  // Every launch and copy of this solver goes to its own stream, so that a batch of steps can be captured as a
  // CUDA graph (the legacy default stream cannot be captured). Non-blocking, and nothing here touches the
  // legacy stream: solvers driven from other threads (ensemble members) then share the device without
  // implicit dependencies, which would invalidate one another's graph captures.
  int device = 0;
  cudaStream_t stream = nullptr;
  bool use_graphs = true;
  cudaGraphExec_t graph = nullptr;
  std::vector<const void*> graph_key;  // what the captured launches baked in: sizes and buffer addresses
  unsigned terrain_generation = 0;
  unsigned numerics_generation = 0;  // NumParams are baked into the graph's launches too

  int multiprocessors = 1;
  unsigned lanes_override = 0;  // LAVA_CUDA_LANES; 0: lanesPerParticle() chooses

  bool profiling = false;
  std::array<double, kPhaseCount> ms{};
  cudaEvent_t ev[kPhaseCount + 1]{};
  unsigned long long h_pairs = 0;

  explicit Impl(int dev) : device(dev), lanes_override(lanesFromEnvironment()) {  // with `dev` current (DeviceScope)
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&multiprocessors, cudaDevAttrMultiProcessorCount, dev));
    LAVA_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
    d_bbox.reserve(4, stream);
    d_dtmin.reserve(3, stream);
    d_sum.reserve(1, stream);
    d_grid.reserve(1, stream);
    d_state.reserve(1, stream);
    d_pairs.reserve(1, stream);
    d_nsel.reserve(1, stream);
    for (auto& e : ev) LAVA_CUDA_CHECK(cudaEventCreate(&e));
    zero(d_pairs.p, 1);
  }
  // Copies in the stream's order. From the host: returns once the (pageable) source is staged. To the host:
  // returns once the copy is done.
  template <class T>
  void toDevice(T* dst, const T* src, std::size_t count) {
    if (count) LAVA_CUDA_CHECK(cudaMemcpyAsync(dst, src, count * sizeof(T), cudaMemcpyHostToDevice, stream));
  }
  template <class T>
  void toHost(T* dst, const T* src, std::size_t count) {
    if (!count) return;
    LAVA_CUDA_CHECK(cudaMemcpyAsync(dst, src, count * sizeof(T), cudaMemcpyDeviceToHost, stream));
    LAVA_CUDA_CHECK(cudaStreamSynchronize(stream));
  }
  template <class T>
  void fill(T* dst, int byte, std::size_t count) {
    if (count) LAVA_CUDA_CHECK(cudaMemsetAsync(dst, byte, count * sizeof(T), stream));
  }
  template <class T>
  void zero(T* dst, std::size_t count) { fill(dst, 0, count); }
  ~Impl() {
    if (graph) cudaGraphExecDestroy(graph);
    if (stream) cudaStreamDestroy(stream);
    for (auto& e : ev)
      if (e) cudaEventDestroy(e);
  }

  void setNumerics(const Numerics& nm) {
    num = nm;
    ++numerics_generation;
    np.support = nm.support;
    np.eta = nm.support / nm.spacing;
    np.quadrature = nm.thickness_quadrature;
    np.min_support = nm.min_support;
    np.max_support = nm.max_support;
    np.mobility = nm.lava.mobility();
    np.sqa = std::sqrt(nm.alpha);
    np.kernel_extent = nm.kernel_extent;
    np.max_green_radius = nm.max_green_radius;
    np.hmin = nm.min_thickness;
    np.cfl = nm.cfl;
    np.diffusion_number = nm.diffusion_number;
    np.relaxation_floor = nm.relaxation_floor;
    np.implicit_gain = nm.implicit_gain;
    np.merge_spacing = nm.merge_spacing;
    np.shifting = nm.shifting;
    np.kernel = nm.kernel;
    np.green = nm.velocity == VelocityModel::Green ? 1 : 0;
    np.rho_g = nm.lava.density * nm.lava.gravity;
    np.density = nm.lava.density;
    np.viscosity = nm.thermal.viscosity;
    np.yield = nm.thermal.yield;
    np.cooling = nm.thermal.cooling;
    applyTiling();
  }
  void applyTiling() {
    ++numerics_generation;
    np.tiles = tiles;
    const bool batch = tiles.members > 1;
    np.member_mobility = batch ? d_member_mobility.p : nullptr;
    np.member_outflow = batch ? d_member_outflow.p : nullptr;
  }
  bool thermal() const { return num.thermal.enabled; }

  /// Threads per particle in the neighbour loops (Lane): the fewest, a power of two up to a warp, that give every
  /// multiprocessor kThreadsPerSm threads. A million particles get one each, as before; the deep crater pond's
  /// few hundred, or a batch of 100 small members, get 8 to 32. n is in the graph key, so a captured graph keeps
  /// the lanes it was captured with.
  unsigned lanesPerParticle() const {
    if (lanes_override) return lanes_override;
    constexpr std::size_t kThreadsPerSm = 1024;
    unsigned lanes = 1;
    while (lanes < 32 && n * lanes < static_cast<std::size_t>(multiprocessors) * kThreadsPerSm) lanes *= 2;
    return lanes;
  }

  void uploadTerrain(const Terrain& t) {
    const RasterGeometry& g = t.geometry();
    d_z.reserve(g.size(), stream);
    toDevice(d_z.p, t.elevation().data.data(), g.size());
    dterrain.z = d_z.p;
    ++terrain_generation;
    dterrain.cols = g.cols;
    dterrain.rows = g.rows;
    dterrain.x_min = g.x_min;
    dterrain.y_max = g.y_max;
    dterrain.dx = g.dx;
    dterrain.dy = g.dy;
    dterrain.px = t.periodicX();
    dterrain.py = t.periodicY();
    per.x = t.periodicX();
    per.y = t.periodicY();
    per.x_min = g.x_min;
    per.y_min = g.yMin();
    per.lx = g.cols * g.dx;
    per.ly = g.rows * g.dy;
  }

  void reserveParticles(std::size_t m) {
    d_p.reserve(m, n, thermal(), stream);
    d_alt.reserve(m, 0, thermal(), stream);
  }

  void reserveScratch(std::size_t m) {
    for (DBuf<double>* b : {&d_rsu, &d_area, &d_s, &d_cgx, &d_cgy, &d_gsx, &d_gsy, &d_q0x, &d_q0y, &d_dtp, &d_dif, &d_dti})
      b->reserve(m, stream);
    if (num.implicit_gain > 1)
      for (DBuf<double>& b : d_relax) b.reserve(m, stream);
    if (thermal()) d_mob.reserve(m, stream);
    if (num.merge_spacing > 0) {
      d_partner.reserve(m, stream);
      d_pdx.reserve(m, stream);
      d_pdy.reserve(m, stream);
    }
    d_conv.reserve(m, stream);
    d_key.reserve(m, stream);
    d_key_sorted.reserve(m, stream);
    d_order.reserve(m, stream);
    d_iota.reserve(m, stream);
    if (iota_n < m) {
      iotaDevice<<<blocksFor(d_iota.cap), kBlock, 0, stream>>>(d_iota.cap, d_iota.p);
      LAVA_CUDA_LAUNCH_CHECK();
      iota_n = d_iota.cap;
    }
    if (tiles.members > 1) d_lx.reserve(m, stream);
    // Cells: the CPU's bound, 4n + 1024 (per member).
    const double want = 4.0 * static_cast<double>(m) + 1024.0 * tiles.members;
    cap_cells = static_cast<unsigned>(std::min(want, 2.0e9));
    d_cstart.reserve(cap_cells + 1, stream);
    d_cend.reserve(cap_cells + 1, stream);
    // CUB temporary storage: the largest of the calls made with m items.
    std::size_t bytes = 0, b = 0;
    const unsigned bits = bitsFor(cap_cells);
    LAVA_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, b, d_key.p, d_key_sorted.p, d_iota.p, d_order.p,
                                                    static_cast<int>(m), 0, bits));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(nullptr, b, d_p.x.p, d_bbox.p, static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceReduce::Max(nullptr, b, d_p.x.p, d_bbox.p, static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceReduce::Sum(nullptr, b, d_p.vol.p, d_sum.p, static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, b, d_p.x.p, d_p.alive.p, d_alt.x.p, d_nsel.p,
                                               static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, b, d_p.alive.p, d_p.alive.p, d_alt.alive.p, d_nsel.p,
                                               static_cast<int>(m)));
    bytes = std::max(bytes, b);
    d_temp.reserve(bytes + 256, stream);
  }

  void mark(int phase) {
    if (profiling) LAVA_CUDA_CHECK(cudaEventRecord(ev[phase], stream));
  }
  void collect(int first, int last) {  // events first..last bound phases first..last-1
    if (!profiling) return;
    LAVA_CUDA_CHECK(cudaEventSynchronize(ev[last]));
    for (int k = first; k < last; ++k) {
      float m = 0;
      LAVA_CUDA_CHECK(cudaEventElapsedTime(&m, ev[k], ev[k + 1]));
      ms[k] += m;
    }
  }
  unsigned long long* pairsPtr() { return profiling ? d_pairs.p : nullptr; }

  /// Grid, sort by cell key, gather into sorted order, cell ranges.
  template <bool kThermal>
  void sortStep() {
    const int m = static_cast<int>(n);
    std::size_t bytes = d_temp.cap;
    const double* x = d_p.x.p;  // the bounding box of one member's grid: tile coordinates in a batch
    if (tiles.members > 1) {
      localXDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.x.p, tiles, d_lx.p);
      LAVA_CUDA_LAUNCH_CHECK();
      x = d_lx.p;
    }
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(d_temp.p, bytes, x, d_bbox.p + 0, m, stream));
    bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceReduce::Max(d_temp.p, bytes, x, d_bbox.p + 1, m, stream));
    bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(d_temp.p, bytes, d_p.y.p, d_bbox.p + 2, m, stream));
    bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceReduce::Max(d_temp.p, bytes, d_p.y.p, d_bbox.p + 3, m, stream));
    gridSetupDevice<<<1, 1, 0, stream>>>(d_bbox.p, n, num.support, per.x, per.y, per.x_min, per.y_min, per.lx, per.ly,
                              cap_cells, tiles, d_grid.p);
    LAVA_CUDA_LAUNCH_CHECK();
    keysDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.x.p, d_p.y.p, d_p.alive.p, d_grid.p, cap_cells, d_key.p);
    LAVA_CUDA_LAUNCH_CHECK();
    bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(d_temp.p, bytes, d_key.p, d_key_sorted.p, d_iota.p, d_order.p,
                                                    m, 0, bitsFor(cap_cells), stream));
    gatherDevice<kThermal><<<blocksFor(n), kBlock, 0, stream>>>(n, d_order.p, d_p.arrays(), d_alt.arrays());
    LAVA_CUDA_LAUNCH_CHECK();
    d_p.swap(d_alt);
    LAVA_CUDA_CHECK(cudaMemsetAsync(d_cstart.p, 0, (cap_cells + 1) * sizeof(unsigned), stream));
    LAVA_CUDA_CHECK(cudaMemsetAsync(d_cend.p, 0, (cap_cells + 1) * sizeof(unsigned), stream));
    cellRangesDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_key_sorted.p, cap_cells, d_cstart.p, d_cend.p);
    LAVA_CUDA_LAUNCH_CHECK();
  }

  Scratch scratch() {
    return {d_rsu.p, d_area.p, d_s.p, d_cgx.p, d_cgy.p, d_gsx.p, d_gsy.p, d_q0x.p, d_q0y.p, d_dtp.p,
            d_dif.p, d_dti.p, d_conv.p, d_mob.p};
  }

  void reduceMin(const double* in, int slot) {
    std::size_t bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(d_temp.p, bytes, in, d_dtmin.p + slot, static_cast<int>(n), stream));
  }

  /// Sort + thickness + gradient (+ the relaxed surface's, on semi-implicit steps) + convolution, with the step
  /// limits reduced into d_dtmin and the semi-implicit decision in `st`.
  template <bool kThermal>
  void fields(StepState* st) {
    mark(kSort);
    sortStep<kThermal>();
    mark(kThickness);
    const Scratch f = scratch();
    const unsigned lanes = lanesPerParticle();
    const unsigned grid = blocksFor(n * lanes);
    thicknessDevice<<<grid, kBlock, 0, stream>>>(n, d_p.arrays(), f, d_grid.p, d_cstart.p, d_cend.p, dterrain, np, st,
                                                 pairsPtr(), lanes);
    LAVA_CUDA_LAUNCH_CHECK();
    mark(kGradient);
    gradientDevice<kThermal><<<grid, kBlock, 0, stream>>>(n, d_p.arrays(), f, d_grid.p, d_cstart.p, d_cend.p,
                                                          dterrain, np, st, nullptr, pairsPtr(), lanes);
    LAVA_CUDA_LAUNCH_CHECK();
    reduceMin(d_dtp.p, kExplicitLimit);
    reduceMin(d_dti.p, kImplicitLimit);
    mark(kSurface);
    implicitControlDevice<<<1, 1, 0, stream>>>(d_dtmin.p + kExplicitLimit, d_dtmin.p + kImplicitLimit, np, st);
    LAVA_CUDA_LAUNCH_CHECK();
    if (num.implicit_gain > 1) {  // every launch returns at once on a step that does not relax the surface
      const double* in = nullptr;
      for (int k = 0; k < num.implicit_sweeps; ++k) {
        double* out = d_relax[k % 2].p;
        relaxDevice<<<grid, kBlock, 0, stream>>>(n, d_p.arrays(), f, d_grid.p, d_cstart.p, d_cend.p, st, in, out,
                                                 pairsPtr(), lanes);
        LAVA_CUDA_LAUNCH_CHECK();
        in = out;
      }
      gradientDevice<kThermal><<<grid, kBlock, 0, stream>>>(n, d_p.arrays(), f, d_grid.p, d_cstart.p, d_cend.p,
                                                            dterrain, np, st, in, pairsPtr(), lanes);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    mark(kConvolution);
    velocityDevice<kThermal><<<grid, kBlock, 0, stream>>>(n, d_p.arrays(), f, d_grid.p, d_cstart.p, d_cend.p, np,
                                                          st, pairsPtr(), lanes);
    LAVA_CUDA_LAUNCH_CHECK();
    reduceMin(d_dtp.p, kAdvectionLimit);
  }

  /// One step of the device state machine: fields, dt on the device, advection. No host synchronisation.
  template <bool kThermal>
  void step() {
    fields<kThermal>(d_state.p);
    stepControlDevice<<<1, 1, 0, stream>>>(d_dtmin.p, np, d_state.p);
    LAVA_CUDA_LAUNCH_CHECK();
    mark(kAdvection);
    if (num.merge_spacing > 0) {
      mergeFindDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.arrays(), scratch(), d_grid.p, d_cstart.p, d_cend.p,
                                                           np, d_state.p, d_partner.p, d_pdx.p, d_pdy.p);
      LAVA_CUDA_LAUNCH_CHECK();
      mergeApplyDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.arrays(), scratch(), dterrain, np, d_state.p,
                                                            d_partner.p, d_pdx.p, d_pdy.p);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    advectDevice<kThermal><<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.arrays(), scratch(), dterrain, np, d_state.p);
    LAVA_CUDA_LAUNCH_CHECK();
    mark(kCompaction);
    collect(kSort, kCompaction);
  }
  void step() { thermal() ? step<true>() : step<false>(); }

  /// A CUDA graph of two steps (two, so that the gather's buffer swaps bring d_p back to where the capture
  /// found it), captured again whenever the particle count, a buffer or the terrain changed. Replaying it costs
  /// one launch instead of about twenty per step, which is what bounds small forecasts (the default scene has
  /// a few hundred particles).
  void ensureGraph() {
    const std::vector<const void*> key = {reinterpret_cast<const void*>(n), d_p.x.p, d_alt.x.p, d_p.T.p, d_alt.T.p, d_lx.p,
                                          d_temp.p, d_cstart.p, d_rsu.p, d_conv.p, d_mob.p, d_key.p, d_z.p, d_dif.p,
                                          d_relax[0].p, d_relax[1].p, d_partner.p, d_pdx.p, d_pdy.p,
                                          reinterpret_cast<const void*>(static_cast<std::size_t>(terrain_generation)),
                                          reinterpret_cast<const void*>(static_cast<std::size_t>(numerics_generation))};
    if (graph && key == graph_key) return;
    if (graph) LAVA_CUDA_CHECK(cudaGraphExecDestroy(graph));
    graph = nullptr;
    cudaGraph_t g = nullptr;
    LAVA_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
    step();
    step();
    LAVA_CUDA_CHECK(cudaStreamEndCapture(stream, &g));
    LAVA_CUDA_CHECK(cudaGraphInstantiate(&graph, g, 0));
    LAVA_CUDA_CHECK(cudaGraphDestroy(g));
    graph_key = key;
  }

  /// `count` steps (rounded up to even when replaying the graph: steps past t_target do nothing).
  void steps(std::size_t count) {
#ifdef LAVA_CUDA_SYNC_CHECK
    const bool graphs = false;  // a synchronising launch check cannot be captured
#else
    const bool graphs = use_graphs && !profiling;
#endif
    if (!graphs) {
      for (std::size_t k = 0; k < count; ++k) step();
      return;
    }
    ensureGraph();
    for (std::size_t k = 0; k < count; k += 2) LAVA_CUDA_CHECK(cudaGraphLaunch(graph, stream));
  }

  /// Removes dead particles (cub::DeviceSelect::Flagged) and returns the survivors' count (synchronises).
  void compact() {
    if (n == 0) return;
    const int m = static_cast<int>(n);
    Arrays a = d_p.arrays(), b = d_alt.arrays();
    double* src[] = {a.x, a.y, a.vol, a.h, a.ux, a.uy, a.rs, a.T};
    double* dst[] = {b.x, b.y, b.vol, b.h, b.ux, b.uy, b.rs, b.T};
    for (int k = 0; k < (thermal() ? 8 : 7); ++k) {
      std::size_t bytes = d_temp.cap;
      LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(d_temp.p, bytes, src[k], a.alive, dst[k], d_nsel.p, m, stream));
    }
    int kept = 0;
    toHost(&kept, d_nsel.p, 1);
    fill(b.alive, 1, d_alt.alive.cap);
    d_p.swap(d_alt);
    n = static_cast<std::size_t>(kept);
  }

  StepState hostState() {
    StepState s{};
    toHost(&s, d_state.p, 1);
    return s;
  }
  void putState(const StepState& s) {
    toDevice(d_state.p, &s, 1);
  }

  /// The CPU's removeOutflow: flag, count into the outflow, compact.
  void removeOutflow() {
    if (n == 0) return;
    StepState s{};
    s.outflow = h_outflow;
    s.t = t;
    s.t_target = t;
    putState(s);
    validateDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.arrays(), dterrain, np, d_state.p);
    LAVA_CUDA_LAUNCH_CHECK();
    reserveScratch(n);
    compact();
    h_outflow = hostState().outflow;
  }
};

// ================================================================== public API ==============================
bool cudaDeviceUsable(std::string* why) {
  static int cached = -1;
  static std::string cached_why;
  if (cached < 0) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess) {
      cached = 0;
      cached_why = std::string("cudaGetDeviceCount failed: error ") + std::to_string(static_cast<int>(e)) + " " +
                   cudaGetErrorName(e) + " (" + cudaGetErrorString(e) + ")";
      cudaGetLastError();
    } else if (count == 0) {
      cached = 0;
      cached_why = "no CUDA device";
    } else {
      // A kernel of this build must run on device 0 (catches architectures the build has no code for).
      int* d = nullptr;
      int h = 0;
      cudaError_t r = cudaMalloc(&d, sizeof(int));
      if (r == cudaSuccess) {
        probeDevice<<<1, 1>>>(d);
        r = cudaGetLastError();
        if (r == cudaSuccess) r = cudaMemcpy(&h, d, sizeof(int), cudaMemcpyDeviceToHost);
        cudaFree(d);
      }
      if (r != cudaSuccess || h != 42) {
        cached = 0;
        cached_why = std::string("a CUDA device is present but a probe kernel failed: ") + cudaGetErrorName(r) +
                     " (" + cudaGetErrorString(r) + ")";
        cudaGetLastError();
      } else {
        cached = 1;
        cudaDeviceProp prop{};
        if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess) cached_why = prop.name;
      }
    }
  }
  if (why) *why = cached_why;
  return cached == 1;
}

std::unique_ptr<Solver> makeCudaSolver(const Numerics& num, std::shared_ptr<const Terrain> terrain) {
  return std::make_unique<KedadryCordonnier2024Cuda>(num, std::move(terrain));
}

std::shared_ptr<SolverBatch> makeCudaTiledBatch(int members, const Numerics& num, int device) {
  return makeTiledBatch(members, num, [device](const Numerics& n, std::shared_ptr<const Terrain> t) {
    return std::make_unique<KedadryCordonnier2024Cuda>(n, std::move(t), device);
  }, "cuda");
}

int cudaDeviceCount() {
  int count = 0;
  if (!cudaDeviceUsable(nullptr) || cudaGetDeviceCount(&count) != cudaSuccess) return 0;
  return count;
}

KedadryCordonnier2024Cuda::KedadryCordonnier2024Cuda(const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                                     int device)
    : TiledSolver(num), terrain_(std::move(terrain)) {
  if (!terrain_) throw std::invalid_argument("KedadryCordonnier2024Cuda: no terrain");
  const DeviceScope scope(device);
  d_ = std::make_unique<Impl>(device);
  d_->setNumerics(num);
  d_->uploadTerrain(*terrain_);
}

KedadryCordonnier2024Cuda::~KedadryCordonnier2024Cuda() {
  const DeviceScope scope(d_->device);  // the buffers and stream are freed on their own device
  d_.reset();
}

void KedadryCordonnier2024Cuda::setTerrain(std::shared_ptr<const Terrain> terrain) {
  const DeviceScope scope(d_->device);
  terrain_ = std::move(terrain);
  d_->uploadTerrain(*terrain_);
  d_->removeOutflow();
}

void KedadryCordonnier2024Cuda::addParticles(const std::vector<Vec2>& pos, const std::vector<double>& vol,
                                             double temperature) {
  const DeviceScope scope(d_->device);
  const std::size_t add = std::min(pos.size(), vol.size());
  if (add == 0) return;
  Impl& d = *d_;
  const std::size_t n0 = d.n, n1 = n0 + add;
  d.reserveParticles(n1);
  std::vector<double> hx(add), hy(add);
  for (std::size_t i = 0; i < add; ++i) {
    hx[i] = pos[i].x;
    hy[i] = pos[i].y;
  }
  d.toDevice(d.d_p.x.p + n0, hx.data(), add);
  d.toDevice(d.d_p.y.p + n0, hy.data(), add);
  d.toDevice(d.d_p.vol.p + n0, vol.data(), add);
  for (double* p : {d.d_p.h.p, d.d_p.ux.p, d.d_p.uy.p, d.d_p.rs.p}) d.zero(p + n0, add);
  d.fill(d.d_p.alive.p + n0, 1, add);
  if (d.thermal()) {
    const std::vector<double> hT(add, std::isnan(temperature) ? num_.thermal.eruption_temperature : temperature);
    d.toDevice(d.d_p.T.p + n0, hT.data(), add);
  }
  d.n = n1;
}

void KedadryCordonnier2024Cuda::setParticles(const ParticleSet& ps) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  const std::size_t m = ps.x.size();
  d.n = 0;
  d.reserveParticles(std::max<std::size_t>(m, 1));
  auto put = [&](double* dst, const std::vector<double>& src, double fill = 0.0) {
    std::vector<double> v(src.begin(), src.begin() + std::min(src.size(), m));
    v.resize(m, fill);  // diagnostics missing from the caller's set start at zero, temperatures at eruption
    d.toDevice(dst, v.data(), m);
  };
  put(d.d_p.x.p, ps.x);
  put(d.d_p.y.p, ps.y);
  put(d.d_p.vol.p, ps.volume);
  put(d.d_p.h.p, ps.h);
  put(d.d_p.ux.p, ps.ux);
  put(d.d_p.uy.p, ps.uy);
  put(d.d_p.rs.p, ps.support);
  if (d.thermal()) put(d.d_p.T.p, ps.T, num_.thermal.eruption_temperature);
  d.fill(d.d_p.alive.p, 1, m);
  d.n = m;
  d.dt_prev = 0.0;
}

ParticleSet KedadryCordonnier2024Cuda::particles() const {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  ParticleSet ps;
  if (d.thermal()) ps.T.resize(d.n);
  ps.resize(d.n);
  if (d.n == 0) return ps;
  auto get = [&](std::vector<double>& dst, const double* src) { d.toHost(dst.data(), src, d.n); };
  get(ps.x, d.d_p.x.p);
  get(ps.y, d.d_p.y.p);
  get(ps.volume, d.d_p.vol.p);
  get(ps.h, d.d_p.h.p);
  get(ps.ux, d.d_p.ux.p);
  get(ps.uy, d.d_p.uy.p);
  get(ps.support, d.d_p.rs.p);
  if (d.thermal()) get(ps.T, d.d_p.T.p);
  return ps;
}

std::size_t KedadryCordonnier2024Cuda::size() const { return d_->n; }
double KedadryCordonnier2024Cuda::time() const { return d_->t; }
void KedadryCordonnier2024Cuda::setTime(double t) { d_->t = t; }
double KedadryCordonnier2024Cuda::outflowVolume() const { return d_->h_outflow; }
void KedadryCordonnier2024Cuda::setOutflowVolume(double v) { d_->h_outflow = v; }

double KedadryCordonnier2024Cuda::residentVolume() const {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return 0.0;
  d.reserveScratch(d.n);
  std::size_t bytes = d.d_temp.cap;
  LAVA_CUDA_CHECK(
      cub::DeviceReduce::Sum(d.d_temp.p, bytes, d.d_p.vol.p, d.d_sum.p, static_cast<int>(d.n), d.stream));
  double s = 0.0;
  d.toHost(&s, d.d_sum.p, 1);
  return s;
}

double KedadryCordonnier2024Cuda::computeFields() {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return kInf;
  d.reserveScratch(d.n);
  StepState s{};  // no target: the fields of a step of any length, as the CPU's computeFields()
  s.t = d.t;
  s.t_target = kInf;
  s.outflow = d.h_outflow;
  s.dt_prev = d.dt_prev;
  d.putState(s);
  d.thermal() ? d.fields<true>(d.d_state.p) : d.fields<false>(d.d_state.p);
  d.mark(kAdvection);
  d.collect(kSort, kAdvection);
  double lim[3];
  d.toHost(lim, d.d_dtmin.p, 3);
  s = d.hostState();
  if (d.num.implicit_gain > 1) d.dt_prev = std::min(s.dt_free, lim[kAdvectionLimit]);
  return std::min(s.solve ? s.dt_solve : lim[kExplicitLimit], lim[kAdvectionLimit]);
}

StepStats KedadryCordonnier2024Cuda::advance(double t_target) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  StepStats st;
  st.dt_min = kInf;
  d.removeOutflow();
  if (!(d.t < t_target)) {
    st.dt_min = 0.0;
    return st;
  }
  if (d.n == 0) {  // the CPU takes one step of the whole remainder
    d.t = t_target;
    st.steps = 1;
    st.dt_min = 0.0;
    return st;
  }
  StepState s{};
  s.t = d.t;
  s.t_target = t_target;
  s.dt_min = kInf;
  s.dt_max = 0.0;
  s.outflow = d.h_outflow;
  s.dt_prev = d.dt_prev;
  d.putState(s);
  std::size_t batch = 4;
  if (d.dt_last > 0) batch = static_cast<std::size_t>(std::ceil((t_target - d.t) / d.dt_last * 1.05)) + 1;
  for (;;) {
    batch = std::clamp<std::size_t>(batch, 1, 128);
    d.reserveScratch(d.n);
    d.steps(batch);
    d.mark(kCompaction);
    d.compact();  // synchronises
    d.mark(kPhaseCount);
    d.collect(kCompaction, kPhaseCount);
    s = d.hostState();
    d.t = s.t;
    d.h_outflow = s.outflow;
    d.dt_prev = s.dt_prev;
    if (s.error) throw std::runtime_error("solver: non-positive or NaN time step at t = " + std::to_string(s.error_t));
    if (!(s.t < t_target)) break;
    if (d.n == 0) {  // everything left the map: the remainder in one step, as the CPU
      ++s.steps;
      d.t = t_target;
      break;
    }
    // The next batch from the last step: steps past t_target are wasted work, one batch too few costs only a
    // host round trip.
    const double dt_now = s.steps > 0 && s.dt > 0 ? s.dt : 0.0;
    batch = dt_now > 0 ? static_cast<std::size_t>(std::ceil((t_target - s.t) / dt_now)) + 1 : 4;
  }
  st.steps = static_cast<std::size_t>(s.steps);
  st.dt_min = s.dt_min == kInf ? 0.0 : s.dt_min;
  st.dt_max = s.dt_max;
  if (st.dt_max > 0) d.dt_last = st.dt_max;
  return st;
}

std::vector<double> KedadryCordonnier2024Cuda::clearance(const std::vector<Vec2>& points, double radius) const {
  const DeviceScope scope(d_->device);
  // Brute force on the device over all particles for the few query points (vent sites): no grid to build, and
  // only the answers cross the bus. Same distances as the CPU's grid query (minimum image on periodic axes).
  std::vector<double> out(points.size(), kInf);
  Impl& d = *d_;
  if (d.n == 0 || points.empty()) return out;
  const std::size_t nq = points.size();
  std::vector<double> hq(2 * nq);
  for (std::size_t q = 0; q < nq; ++q) {
    hq[q] = points[q].x;
    hq[nq + q] = points[q].y;
  }
  std::vector<unsigned long long> best(nq);
  const double inf = kInf;
  unsigned long long inf_bits;
  std::memcpy(&inf_bits, &inf, sizeof inf);
  std::fill(best.begin(), best.end(), inf_bits);
  DBuf<double> d_q;
  DBuf<unsigned long long> d_best;
  d_q.reserve(2 * nq, d.stream);
  d_best.reserve(nq, d.stream);
  d.toDevice(d_q.p, hq.data(), 2 * nq);
  d.toDevice(d_best.p, best.data(), nq);
  clearanceDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.x.p, d.d_p.y.p, d_q.p, d_q.p + nq, static_cast<int>(nq),
                                              radius, d.per.x, d.per.y, d.per.lx, d.per.ly, d_best.p);
  LAVA_CUDA_LAUNCH_CHECK();
  d.toHost(best.data(), d_best.p, nq);
  for (std::size_t q = 0; q < nq; ++q) {
    double r2;
    std::memcpy(&r2, &best[q], sizeof r2);
    out[q] = std::sqrt(r2);
  }
  return out;
}

void KedadryCordonnier2024Cuda::depositVolume(const RasterGeometry& geo, std::vector<double>& cell_volume) const {
  const DeviceScope scope(d_->device);
  // Once per output, on the host with the CPU backend's rule: the copy is a few arrays, and the scatter done in
  // order makes CPU and GPU rasters of the same particles agree to the bit.
  depositParticles(particles(), num_.support, *terrain_, geo, cell_volume);
}

void KedadryCordonnier2024Cuda::setMembers(int members, double x0, double stride) {
  const DeviceScope scope(d_->device);
  if (members < 1 || (members > 1 && !(stride > 0)))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMembers: members >= 1 and stride > 0");
  if (members > 1 && (terrain_->periodicX() || terrain_->periodicY()))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMembers: tiles need a terrain without periodic axes");
  Impl& d = *d_;
  d.tiles = {x0, members > 1 ? stride : 0.0, members};
  const std::size_t m = static_cast<std::size_t>(members);
  d.d_member_mobility.reserve(m, d.stream);
  d.d_member_outflow.reserve(m, d.stream);
  d.d_member_volume.reserve(m, d.stream);
  d.d_member_count.reserve(m, d.stream);
  setMemberMobility(std::vector<double>(m, 1.0));
  d.zero(d.d_member_outflow.p, m);
  d.applyTiling();
}

void KedadryCordonnier2024Cuda::setMemberMobility(const std::vector<double>& factor) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (factor.size() != static_cast<std::size_t>(d.tiles.members))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMemberMobility: one factor per member");
  d.toDevice(d.d_member_mobility.p, factor.data(), factor.size());
}

KedadryCordonnier2024Cuda::MemberTotals KedadryCordonnier2024Cuda::memberTotals() const {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  const std::size_t m = static_cast<std::size_t>(d.tiles.members);
  MemberTotals t;
  t.count.assign(m, 0);
  t.outflow.assign(m, 0.0);
  t.resident.assign(m, 0.0);
  if (m == 1) {
    t.count[0] = d.n;
    t.outflow[0] = d.h_outflow;
    t.resident[0] = residentVolume();
    return t;
  }
  d.zero(d.d_member_count.p, m);
  d.zero(d.d_member_volume.p, m);
  if (d.n) {
    memberTotalsDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.arrays(), d.tiles, d.d_member_count.p,
                                                                 d.d_member_volume.p);
    LAVA_CUDA_LAUNCH_CHECK();
  }
  std::vector<unsigned> c(m);
  d.toHost(c.data(), d.d_member_count.p, m);
  d.toHost(t.resident.data(), d.d_member_volume.p, m);
  d.toHost(t.outflow.data(), d.d_member_outflow.p, m);
  std::copy(c.begin(), c.end(), t.count.begin());
  return t;
}

void KedadryCordonnier2024Cuda::dropMember(int member) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return;
  dropMemberDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.arrays(), d.tiles, member);
  LAVA_CUDA_LAUNCH_CHECK();
  d.reserveScratch(d.n);
  d.compact();
}

const char* KedadryCordonnier2024Cuda::phaseName(int phase) {
  static const char* names[] = {"sort", "thickness", "gradient", "surface", "convolution", "advection", "compaction"};
  return phase >= 0 && phase < kPhaseCount ? names[phase] : "?";
}

void KedadryCordonnier2024Cuda::setProfiling(bool on) { d_->profiling = on; }
void KedadryCordonnier2024Cuda::numericsChanged() {
  const DeviceScope scope(d_->device);
  d_->setNumerics(num_);
}
void KedadryCordonnier2024Cuda::setGraphs(bool on) { d_->use_graphs = on; }

std::array<double, KedadryCordonnier2024Cuda::kPhaseCount> KedadryCordonnier2024Cuda::phaseMilliseconds() const {
  return d_->ms;
}

std::uint64_t KedadryCordonnier2024Cuda::pairInteractions() const {
  const DeviceScope scope(d_->device);
  unsigned long long v = 0;
  d_->toHost(&v, d_->d_pairs.p, 1);
  return v;
}

void KedadryCordonnier2024Cuda::resetProfile() {
  const DeviceScope scope(d_->device);
  d_->ms.fill(0.0);
  d_->zero(d_->d_pairs.p, 1);
}

std::string KedadryCordonnier2024Cuda::deviceName() const {
  cudaDeviceProp prop{};
  LAVA_CUDA_CHECK(cudaGetDeviceProperties(&prop, d_->device));
  return prop.name;
}

}  // namespace lava
