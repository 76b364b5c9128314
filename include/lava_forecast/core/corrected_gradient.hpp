// The corrected surface gradient of a particle (docs/method.md, "Surface gradient"): its pair sums, the solve
// and the fallback where the neighbourhood cannot fix a plane, and the concentration gradient that particle
// shifting uses. Written once for the CPU loops and the CUDA passes (host-device).
#pragma once

#include <cmath>

#include "lava_forecast/core/sph_kernel.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {

/// Sums over neighbours j != i of the renormalisation matrix M = -sum w d d^T and of g = sum (S_j - S_i) w d,
/// with w = A_j W'(r)/r [1/m^2 of area] and d = x_i - x_j [m]. The gradient is M^-1 g: zero-order consistent
/// (exactly zero where every S_j == S_i) and exact for a plane.
struct CorrectedGradient {
  /// Smallest eigenvalue of M trusted (1 for a full, uniform neighbourhood).
  static constexpr double kTrusted = 0.5;
  double m00 = 0, m01 = 0, m11 = 0, gx = 0, gy = 0;

  /// Neighbour at (dx, dy) [m] with weight w and surface difference dS = S_j - S_i [m].
  LAVA_HD void add(double w, double dx, double dy, double dS) {
    m00 -= w * dx * dx;
    m01 -= w * dx * dy;
    m11 -= w * dy * dy;
    const double ds = dS * w;
    gx += ds * dx;
    gy += ds * dy;
  }
  LAVA_HD double smallestEigenvalue() const {
    const double tr = 0.5 * (m00 + m11);
    const double det = m00 * m11 - m01 * m01;
    const double d = tr * tr - det;
    return tr - std::sqrt(d > 0.0 ? d : 0.0);
  }
  /// M^-1 g [m/m], for lmin >= kTrusted.
  LAVA_HD void solve(double& sx, double& sy) const {
    const double det = m00 * m11 - m01 * m01;
    sx = (m11 * gx - m01 * gy) / det;
    sy = (m00 * gy - m01 * gx) / det;
  }
  /// For lmin < kTrusted: the prior (px, py) [m/m] corrected along what M resolves, with M lifted to kTrusted.
  /// The prior is the bed slope averaged over the support plus the slope of the reconstructed thickness.
  LAVA_HD void solveAroundPrior(double lmin, double px, double py, double& sx, double& sy) const {
    const double a = m00 + (kTrusted - lmin), b = m01, d = m11 + (kTrusted - lmin);
    const double rx = gx - (m00 * px + m01 * py), ry = gy - (m01 * px + m11 * py);
    const double dd = a * d - b * b;
    sx = px + (d * rx - b * ry) / dd;
    sy = py + (a * ry - b * rx) / dd;
  }
};

/// Neighbour j's share of particle i's concentration gradient (for shifting) at distance r < R [m], offset
/// (dx, dy), area A_j [m2]: the spiky kernel's gradient; exactly coincident pairs part along a direction drawn
/// from their indices (golden angle), opposite for the two of the pair.
LAVA_HD void addConcentration(double area_j, double r, double R, double dx, double dy, unsigned i, unsigned j,
                              double& cx, double& cy) {
  if (r > 1e-9 * R) {
    const double wc = area_j * spiky::derivOverR(r, R);
    cx += wc * dx;
    cy += wc * dy;
  } else {
    const double ang = 2.399963229728653 * static_cast<double>((i < j ? i : j) + 1) + (j > i ? 0.0 : 3.141592653589793);
    const double wc = area_j * 9.549296585513721 / (R * R * R);
    cx -= wc * std::cos(ang);
    cy -= wc * std::sin(ang);
  }
}

}  // namespace lava
