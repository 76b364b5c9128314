// Modified Bessel functions for the Green kernel, usable on host and device (float or double).
// Abramowitz & Stegun 9.8.1-9.8.8 polynomials (docs/physics.md B): relative error below 2e-7 in double,
// about 1.3e-6 in float with the library's functions (the host), for 0 < x <= 20. The device's float K0 and x K1
// take fits of their own beyond x = 0.5 (below).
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

/// K0(x) for 0 < x <= 2 (A&S 9.8.5).
template <class T>
LAVA_HD T k0Small(T x) {
  const T y = T(0.25) * x * x;
  return -lnOf(T(0.5) * x) * i0Small(x) + (T(-0.57721566) + y * (T(0.42278420) + y * (T(0.23069756) +
         y * (T(0.03488590) + y * (T(0.00262698) + y * (T(0.00010750) + y * T(0.00000740)))))));
}

/// x K1(x) for 0 < x <= 2 (A&S 9.8.7).
template <class T>
LAVA_HD T xk1Small(T x) {
  const T y = T(0.25) * x * x;
  return x * x * lnOf(T(0.5) * x) * i1OverXSmall(x) + (T(1) + y * (T(0.15443144) + y * (T(-0.67278579) +
         y * (T(-0.18156897) + y * (T(-0.01919402) + y * (T(-0.00110404) + y * T(-0.00004686)))))));
}

/// K0(x), x > 0 (A&S 9.8.5 for x <= 2, 9.8.6 beyond).
template <class T>
LAVA_HD T k0(T x) {
  if (x <= T(2)) return k0Small(x);
  const T s = ratio(T(2), x);
  return overSqrt(expOf(-x), x) * (T(1.25331414) + s * (T(-0.07832358) + s * (T(0.02189568) +
         s * (T(-0.01062446) + s * (T(0.00587872) + s * (T(-0.00251540) + s * T(0.00053208)))))));
}

/// x K1(x), x > 0 (A&S 9.8.7 for x <= 2, 9.8.8 beyond). Finite (-> 1) as x -> 0.
template <class T>
LAVA_HD T xk1(T x) {
  if (x <= T(2)) return xk1Small(x);
  const T s = ratio(T(2), x);
  return sqrtOf(x) * expOf(-x) * (T(1.25331414) + s * (T(0.23498619) + s * (T(-0.03655620) +
         s * (T(0.01504268) + s * (T(-0.00780353) + s * (T(0.00325614) + s * T(-0.00068245)))))));
}

#ifdef __CUDA_ARCH__
/// Below this x the device's float K0 and x K1 take the series (A&S 9.8.5, 9.8.7); from it on, their fits.
constexpr float kDeviceFitFrom = 0.5f;

/// K0(x) and x K1(x) in float on the device, from x = 0.5 on: e^-x x^-1/2 P(1/x) and e^-x x^1/2 Q(1/x), P and Q
/// Chebyshev fits of degree 10 over 1/x in [0, 2] (docs/physics.md B), relative error 3.3e-7 and 3.5e-7 in float
/// arithmetic. A&S switch at x = 2, and the convolution's pairs (x = kr up to kR <= 8.2) fall below 2 for 6% of
/// them: most warps ran both branches. Below 0.5 lie 0.4% of pairs. x^-1/2 is one rsqrt and 1/x its square,
/// so a pair takes no division.
__device__ inline float k0(float x) {
  if (x < kDeviceFitFrom) return k0Small(x);
  const float t = rsqrtf(x);
  const float s = t * t;
  return __expf(-x) * t * (1.25331377f + s * (-0.156618758f + s * (0.0871218834f + s * (-0.0823958132f +
         s * (0.0892234511f + s * (-0.0853865523f + s * (0.0625236664f + s * (-0.0322275361f +
         s * (0.0108549919f + s * (-0.00213000671f + s * 0.000183985147f))))))))));
}
__device__ inline float xk1(float x) {
  if (x < kDeviceFitFrom) return xk1Small(x);
  const float t = rsqrtf(x);
  const float s = t * t;
  return __expf(-x) * (x * t) * (1.25331459f + s * (0.469937279f + s * (-0.145653238f + s * (0.117118819f +
         s * (-0.118922912f + s * (0.110654711f + s * (-0.0799313888f + s * (0.04089905f +
         s * (-0.0137159346f + s * (0.00268390336f + s * -0.000231390929f))))))))));
}
#endif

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
