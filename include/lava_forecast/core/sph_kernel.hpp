// The smoothing kernel for thickness and surface gradient: 2-D Wendland C2 (positive, compact, no pairing
// instability), W(r) = 7/(pi R^2) (1-q)^4 (1+4q), q = r/R <= 1. Its plane integral is 1.
#pragma once

#include <cmath>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace wendland {

/// W(r) [1/m2] for support radius R [m].
template <class T>
LAVA_HD T value(T r, T R) {
  const T q = r / R;
  if (q >= T(1)) return T(0);
  const T a = T(1) - q;
  const T a2 = a * a;
  return T(2.228169203286535) / (R * R) * a2 * a2 * (T(1) + T(4) * q);  // 7/pi
}

/// sum_j W(|x_j|) a^2 over a square lattice of spacing a, the particle at the origin included, for support
/// R = eta a [-]. The continuum integral is 1; a lattice reads about 1 + 0.09/eta^2 (1.0138 at eta = 2.5, a
/// hexagonal lattice within 0.3% of it): the self term's peak over-counts. The solver divides its thickness sums
/// by it (docs/method.md, "Quadrature correction").
inline double latticeSum(double eta) {
  const int m = static_cast<int>(std::ceil(eta));
  double s = 0;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j) s += value(std::hypot(double(i), double(j)), eta);
  return s;
}

/// dW/dr divided by r [1/m4] (so grad_i W_ij = (x_i - x_j) * derivOverR); finite at r = 0.
template <class T>
LAVA_HD T derivOverR(T r, T R) {
  const T q = r / R;
  if (q >= T(1)) return T(0);
  const T a = T(1) - q;
  return T(-20) * T(2.228169203286535) / (R * R * R * R) * a * a * a;
}

}  // namespace wendland

namespace spiky {
/// dW/dr / r of the 2-D spiky kernel 10/(pi R^2) (1-q)^3: its slope does not vanish at r = 0, so it pushes
/// apart even particles that nearly coincide (used only for particle shifting).
template <class T>
LAVA_HD T derivOverR(T r, T R) {
  const T q = r / R;
  if (q >= T(1) || r <= T(0)) return T(0);
  const T a = T(1) - q;
  return T(-9.549296585513721) / (R * R * R) * a * a / r;  // -30/pi
}
}  // namespace spiky

/// Particle shifting (after Skillen et al. 2013): the displacement [m] that moves a particle of support R [m]
/// down its concentration gradient (cgx, cgy) = sum_j A_j grad_i W_ij [1/m], by `coeff` x R x the step's own
/// displacement `step` [m], capped at a quarter of it. Down the gradient: up it, neighbours pair up (the
/// validation suite's Nusselt case caught that sign).
template <class T>
LAVA_HD void shiftDisplacement(T coeff, T R, T step, T cgx, T cgy, T& sx, T& sy) {
  sx = -coeff * R * step * cgx;
  sy = -coeff * R * step * cgy;
  const T s = std::sqrt(sx * sx + sy * sy), smax = T(0.25) * step;
  if (s > smax) {
    sx *= smax / s;
    sy *= smax / s;
  }
}
}  // namespace lava
