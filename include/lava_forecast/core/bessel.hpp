// Modified Bessel functions for the Green kernel, usable on host and device (float or double).
// Abramowitz & Stegun 9.8.1-9.8.8 polynomials (docs/physics.md B): relative error below 2e-7 in double,
// about 1.3e-6 in float with the library's functions (the host) and 1.5e-6 with the device's, for 0 < x <= 20.
#pragma once

#include <cmath>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace bessel {

// ln x, e^x, sqrt(x) and a/b for the polynomials. In float on the device they are the hardware's approximations
// (__logf: 2^-21.4 absolute on [0.5, 2], 3 ulp elsewhere; __expf: 2 + 1.2|x| ulp; rsqrtf, __fdividef: 2 ulp): the
// Green convolution, the only float user, is bound by issuing instructions, and its Shepard ratio needs 2e-5, not
// the library's correctly rounded results (docs/physics.md B). Double, and the host, keep the library's functions.
template <class T>
LAVA_HD T lnOf(T x) { return std::log(x); }
template <class T>
LAVA_HD T expOf(T x) { return std::exp(x); }
template <class T>
LAVA_HD T overSqrt(T a, T x) { return a / std::sqrt(x); }  // x > 0
template <class T>
LAVA_HD T sqrtOf(T x) { return std::sqrt(x); }  // x > 0
template <class T>
LAVA_HD T ratio(T a, T b) { return a / b; }
#ifdef __CUDA_ARCH__
__device__ inline float lnOf(float x) { return __logf(x); }
__device__ inline float expOf(float x) { return __expf(x); }
__device__ inline float overSqrt(float a, float x) { return a * rsqrtf(x); }
__device__ inline float sqrtOf(float x) { return x * rsqrtf(x); }
__device__ inline float ratio(float a, float b) { return __fdividef(a, b); }
#endif

/// I0(x) for |x| <= 3.75 (A&S 9.8.1), used inside K0 for x <= 2.
template <class T>
LAVA_HD T i0Small(T x) {
  const T t = ratio(x, T(3.75)) * ratio(x, T(3.75));
  return T(1) + t * (T(3.5156229) + t * (T(3.0899424) + t * (T(1.2067492) +
         t * (T(0.2659732) + t * (T(0.0360768) + t * T(0.0045813))))));
}

/// I1(x)/x for |x| <= 3.75 (A&S 9.8.3).
template <class T>
LAVA_HD T i1OverXSmall(T x) {
  const T t = ratio(x, T(3.75)) * ratio(x, T(3.75));
  return T(0.5) + t * (T(0.87890594) + t * (T(0.51498869) + t * (T(0.15084934) +
         t * (T(0.02658733) + t * (T(0.00301532) + t * T(0.00032411))))));
}

/// K0(x), x > 0 (A&S 9.8.5 for x <= 2, 9.8.6 beyond).
template <class T>
LAVA_HD T k0(T x) {
  if (x <= T(2)) {
    const T y = T(0.25) * x * x;
    return -lnOf(T(0.5) * x) * i0Small(x) + (T(-0.57721566) + y * (T(0.42278420) + y * (T(0.23069756) +
           y * (T(0.03488590) + y * (T(0.00262698) + y * (T(0.00010750) + y * T(0.00000740)))))));
  }
  const T s = ratio(T(2), x);
  return overSqrt(expOf(-x), x) * (T(1.25331414) + s * (T(-0.07832358) + s * (T(0.02189568) +
         s * (T(-0.01062446) + s * (T(0.00587872) + s * (T(-0.00251540) + s * T(0.00053208)))))));
}

/// x K1(x), x > 0 (A&S 9.8.7 for x <= 2, 9.8.8 beyond). Finite (-> 1) as x -> 0.
template <class T>
LAVA_HD T xk1(T x) {
  if (x <= T(2)) {
    const T y = T(0.25) * x * x;
    return x * x * lnOf(T(0.5) * x) * i1OverXSmall(x) + (T(1) + y * (T(0.15443144) + y * (T(-0.67278579) +
           y * (T(-0.18156897) + y * (T(-0.01919402) + y * (T(-0.00110404) + y * T(-0.00004686)))))));
  }
  const T s = ratio(T(2), x);
  return sqrtOf(x) * expOf(-x) * (T(1.25331414) + s * (T(0.23498619) + s * (T(-0.03655620) +
         s * (T(0.01504268) + s * (T(-0.00780353) + s * (T(0.00325614) + s * T(-0.00068245)))))));
}

template <class T>
LAVA_HD T k1(T x) {
  return ratio(xk1(x), x);
}

/// The paper's two-term series K0(x) ~ (-ln x - gamma + ln 2) + (x^2/4)(-ln x - gamma + 1 + ln 2).
template <class T>
LAVA_HD T k0PaperSeries(T x) {
  const T l = -lnOf(x) + T(0.11593151565841244);  // ln 2 - gamma
  return l + T(0.25) * x * x * (l + T(1));
}

/// First zero of the paper's series: it is negative beyond and is clipped there.
constexpr double kPaperSeriesZero = 1.7158;

}  // namespace bessel
}  // namespace lava
