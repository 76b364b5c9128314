// The smoothing kernel for thickness and surface gradient: 2-D Wendland C2 (positive, compact, no pairing
// instability), W(r) = 7/(pi R^2) (1-q)^4 (1+4q), q = r/R <= 1. Its plane integral is 1.
#pragma once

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
}  // namespace lava
