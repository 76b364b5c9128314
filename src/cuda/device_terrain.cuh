// The terrain on the device (core/terrain.cpp) and the std:: helpers its arithmetic uses.
// Included only by kedadry_cordonnier_cuda.cu: the backend is one translation unit (device code without
// relocatable linking), split into headers by role.
#pragma once

#include <cuda_runtime.h>
#include <math_constants.h>

namespace lava {
namespace {

// ------------------------------------------------------------------ small device helpers (std:: semantics) --
__host__ __device__ __forceinline__ double dmin(double a, double b) { return b < a ? b : a; }  // std::min
__host__ __device__ __forceinline__ double dmax(double a, double b) { return a < b ? b : a; }  // std::max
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

/// The terrain reads of the CPU's smoothedBedGradient at distance d [m]: k = 0 the height at (x, y), 1 and 2 the
/// point slope along x and y, 3 to 6 the heights at x + d, x - d, y + d and y - d.
__device__ __forceinline__ double bedRead(const DevTerrain& t, double x, double y, double d, unsigned k) {
  if (k == 1 || k == 2) {
    double gx, gy;
    t.gradient(x, y, gx, gy);
    return k == 1 ? gx : gy;
  }
  if (k == 0) return t.height(x, y);
  const double ax = k == 3 || k == 4 ? 1.0 : 0.0, ay = k >= 5 ? 1.0 : 0.0;
  return (k & 1) ? t.height(x + ax * d, y + ay * d) : t.height(x - ax * d, y - ay * d);
}
/// The CPU's smoothedBedGradient [m/m] from its seven reads r (bedRead): a central difference over 2 d where both
/// sides have data, one-sided where one has, else the point slope.
__device__ __forceinline__ void bedGradientFrom(const double r[7], double d, double& ox, double& oy) {
  auto axis = [&](double hp, double hm, double point) {
    if (!isnan(hp) && !isnan(hm)) return (hp - hm) / (2 * d);
    if (!isnan(hp)) return (hp - r[0]) / d;
    if (!isnan(hm)) return (r[0] - hm) / d;
    return point;
  };
  ox = axis(r[3], r[4], r[1]);
  oy = axis(r[5], r[6], r[2]);
}
/// The CPU's smoothedBedGradient.
__device__ void smoothedBedGradient(const DevTerrain& t, double x, double y, double d, double& ox, double& oy) {
  double r[7];
  t.gradient(x, y, r[1], r[2]);
  for (unsigned k : {0u, 3u, 4u, 5u, 6u}) r[k] = bedRead(t, x, y, d, k);
  bedGradientFrom(r, d, ox, oy);
}

}  // namespace
}  // namespace lava
