// The Green kernel of Kedadry & Cordonnier (2024) as an SPH smoothing kernel (docs/physics.md B).
// W_k(r) = k^2 K0(kr) / (2 pi) = -k^2 G_k(r), with G_k = -K0(kr)/(2 pi) the Green function of (Laplacian - k^2).
// The plane integral of W is 1, so the Green velocity is a smoothed 0-th order flux (docs/method.md).
#pragma once

#include "lava_forecast/core/bessel.hpp"
#include "lava_forecast/core/types.hpp"

namespace lava {
namespace green {

constexpr double kTwoPi = 6.283185307179586;

/// K0-shaped profile of the chosen approximation at x = kr > 0 (zero beyond the series' first zero).
template <class T>
LAVA_HD T profile(T x, KernelKind kind) {
  if (kind == KernelKind::Series) {
    return x < T(bessel::kPaperSeriesZero) ? bessel::k0PaperSeries(x) : T(0);
  }
  return bessel::k0(x);
}

/// Mass of W inside the disc r < a, as a function of x = ka:
///   exact:  1 - x K1(x), from the three-term series below x = 0.5 where the difference cancels;
///   series: the closed-form integral of the two-term series, x^2/2 (c1 - ln x + 1/2) + x^4/16 (c2 - ln x + 1/4).
/// This is the weight of a particle's own disc in its sum: the integrated log singularity (the "self term").
template <class T>
LAVA_HD T discMass(T x, KernelKind kind) {
  if (kind == KernelKind::Series) {
    const T xs = x < T(bessel::kPaperSeriesZero) ? x : T(bessel::kPaperSeriesZero);
    const T l = -bessel::lnOf(xs);
    const T x2 = xs * xs;
    return T(0.5) * x2 * (T(0.11593151565841244) + l + T(0.5)) +
           T(0.0625) * x2 * x2 * (T(1.11593151565841244) + l + T(0.25));
  }
  if (x < T(0.5)) {  // four terms of 2 sum (x/2)^(2n+2)/(n!(n+1)!) [L + (H_n + H_{n+1})/2]
    const T L = -bessel::lnOf(T(0.5) * x) - T(0.57721566490153286);
    const T x2 = x * x;
    return x2 * (T(0.5) * (L + T(0.5)) + x2 * (T(1.0 / 16.0) * (L + T(1.25)) +
           x2 * (T(1.0 / 384.0) * (L + T(5.0 / 3.0)) + x2 * T(1.0 / 18432.0) * (L + T(47.0 / 24.0)))));
  }
  return T(1) - bessel::xk1(x);
}

/// Mass of W beyond radius R as a function of x = kR: kR K1(kR).
template <class T>
LAVA_HD T tailMass(T x) {
  return bessel::xk1(x);
}

/// Truncated, C0 weights of the Shepard sum for receiver wavenumber k [1/m] and support radius R [m]:
///   neighbour j at distance r with area A_j:  A_j k^2/(2 pi) (K0(kr) - K0(kR)),
///   capped by the weight of a disc of the same area centred on the receiver (overlapping particles),
///   own disc of radius a_i:                   discMass(k a_i) - (k a_i)^2/2 K0(kR).
/// Subtracting K0(kR) makes the weight vanish continuously at R, so neighbours crossing R cause no jumps.
template <class T>
struct TruncatedWeights {
  T k, k2over2pi, edge, radius;  // edge = K0(kR)
  KernelKind kind;

  LAVA_HD TruncatedWeights(T k_, T R, KernelKind kind_)
      : k(k_), k2over2pi(k_ * k_ / T(kTwoPi)), edge(profile(k_ * R, kind_)), radius(R), kind(kind_) {}

  /// Weight of the particle's own disc of area A [m2]; a disc wider than the support counts up to R only.
  LAVA_HD T self(T area) const {
    T a = std::sqrt(area / T(3.14159265358979));
    if (a > radius) a = radius;
    const T w = discMass(k * a, kind) - T(0.5) * (k * a) * (k * a) * edge;
    return w > T(0) ? w : T(0);
  }
  /// Weight of a neighbour of area A [m2] at distance r [m] (r < R).
  /// The cap (a second Bessel evaluation) is needed only while r < a = sqrt(A/pi) for the exact kernel: K0 is
  /// subharmonic off the origin (Laplacian K0 = k^2 K0 > 0), so a disc at distance r >= a holds at least A K0(kr),
  /// and a radially decreasing K0 puts the most mass in the disc centred on the origin, the cap. docs/method.md.
  LAVA_HD T neighbour(T r, T area) const {
    if (r <= T(0)) return self(area);
    const T w = area * k2over2pi * (profile(k * r, kind) - edge);
    if (w <= T(0)) return T(0);
    if (kind == KernelKind::Exact && T(3.14159265358979) * r * r >= area) return w;
    const T cap = self(area);
    return w < cap ? w : cap;
  }
};

}  // namespace green
}  // namespace lava
