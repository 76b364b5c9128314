// Modified Bessel functions for the Green kernel, usable on host and device (float or double).
// Abramowitz & Stegun 9.8.1-9.8.8 polynomials (docs/physics.md B): relative error below 2e-7 in double,
// about 1.3e-6 in float, for 0 < x <= 20 and beyond.
#pragma once

#include <cmath>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace bessel {

/// I0(x) for |x| <= 3.75 (A&S 9.8.1), used inside K0 for x <= 2.
template <class T>
LAVA_HD T i0Small(T x) {
  const T t = (x / T(3.75)) * (x / T(3.75));
  return T(1) + t * (T(3.5156229) + t * (T(3.0899424) + t * (T(1.2067492) +
         t * (T(0.2659732) + t * (T(0.0360768) + t * T(0.0045813))))));
}

/// I1(x)/x for |x| <= 3.75 (A&S 9.8.3).
template <class T>
LAVA_HD T i1OverXSmall(T x) {
  const T t = (x / T(3.75)) * (x / T(3.75));
  return T(0.5) + t * (T(0.87890594) + t * (T(0.51498869) + t * (T(0.15084934) +
         t * (T(0.02658733) + t * (T(0.00301532) + t * T(0.00032411))))));
}

/// K0(x), x > 0 (A&S 9.8.5 for x <= 2, 9.8.6 beyond).
template <class T>
LAVA_HD T k0(T x) {
  if (x <= T(2)) {
    const T y = T(0.25) * x * x;
    return -std::log(T(0.5) * x) * i0Small(x) + (T(-0.57721566) + y * (T(0.42278420) + y * (T(0.23069756) +
           y * (T(0.03488590) + y * (T(0.00262698) + y * (T(0.00010750) + y * T(0.00000740)))))));
  }
  const T s = T(2) / x;
  return std::exp(-x) / std::sqrt(x) * (T(1.25331414) + s * (T(-0.07832358) + s * (T(0.02189568) +
         s * (T(-0.01062446) + s * (T(0.00587872) + s * (T(-0.00251540) + s * T(0.00053208)))))));
}

/// x K1(x), x > 0 (A&S 9.8.7 for x <= 2, 9.8.8 beyond). Finite (-> 1) as x -> 0.
template <class T>
LAVA_HD T xk1(T x) {
  if (x <= T(2)) {
    const T y = T(0.25) * x * x;
    return x * x * std::log(T(0.5) * x) * i1OverXSmall(x) + (T(1) + y * (T(0.15443144) + y * (T(-0.67278579) +
           y * (T(-0.18156897) + y * (T(-0.01919402) + y * (T(-0.00110404) + y * T(-0.00004686)))))));
  }
  const T s = T(2) / x;
  return std::sqrt(x) * std::exp(-x) * (T(1.25331414) + s * (T(0.23498619) + s * (T(-0.03655620) +
         s * (T(0.01504268) + s * (T(-0.00780353) + s * (T(0.00325614) + s * T(-0.00068245)))))));
}

template <class T>
LAVA_HD T k1(T x) {
  return xk1(x) / x;
}

/// The paper's two-term series K0(x) ~ (-ln x - gamma + ln 2) + (x^2/4)(-ln x - gamma + 1 + ln 2).
template <class T>
LAVA_HD T k0PaperSeries(T x) {
  const T l = -std::log(x) + T(0.11593151565841244);  // ln 2 - gamma
  return l + T(0.25) * x * x * (l + T(1));
}

/// First zero of the paper's series: it is negative beyond and is clipped there.
constexpr double kPaperSeriesZero = 1.7158;

}  // namespace bessel
}  // namespace lava
