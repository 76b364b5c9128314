// Properties of the Green kernel against the closed forms of docs/physics.md B.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/numerics.hpp"

using namespace lava;

namespace {
/// int_0^x t K0(t) dt by Simpson's rule after t = x u^2 (removes the log singularity's effect).
double massQuadrature(double x) {
  const int n = 20000;
  auto f = [&](double u) { return u <= 0 ? 0.0 : 2.0 * x * x * u * u * u * std::cyl_bessel_k(0.0, x * u * u); };
  double s = f(0) + f(1);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(double(i) / n);
  return s / (3.0 * n);
}
}  // namespace

TEST(GreenKernel, DiscMassMatchesQuadrature) {
  for (double x : {1e-3, 0.01, 0.1, 0.3, 0.49, 0.51, 1.0, 3.0, 8.0}) {
    const double ref = massQuadrature(x);
    EXPECT_NEAR(green::discMass(x, KernelKind::Exact) / ref, 1.0, 2e-6) << "ka = " << x;
  }
}

TEST(GreenKernel, SelfTermSeriesJoinsClosedFormAtHalf) {
  // docs/physics.md B: the three-term series is 3.4e-6 relative off at ka = 0.5.
  const double series = green::discMass(0.4999999, KernelKind::Exact);
  const double closed = 1.0 - 0.5 * std::cyl_bessel_k(1.0, 0.5);
  EXPECT_NEAR(series / closed - 1.0, 0.0, 5e-6);
}

TEST(GreenKernel, FullPlaneMassIsOne) {
  EXPECT_NEAR(green::discMass(40.0, KernelKind::Exact), 1.0, 1e-12);
  EXPECT_NEAR(green::tailMass(1e-9), 1.0, 1e-6);
}

TEST(GreenKernel, TailRootsMatchTable) {
  const double tails[] = {1e-2, 1e-3, 1e-4, 1e-6, 1e-7};
  const double roots[] = {5.767, 8.231, 10.653, 15.433, 17.804};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(kernelExtentForTail(tails[i]), roots[i], 2e-3) << "tail " << tails[i];
}

TEST(GreenKernel, PaperSeriesMassUpToItsZero) {
  EXPECT_NEAR(green::discMass(bessel::kPaperSeriesZero, KernelKind::Series), 0.559, 1e-3);
  EXPECT_EQ(green::profile(2.0, KernelKind::Series), 0.0);  // clipped, never negative
}

TEST(GreenKernel, PositiveAndDecreasing) {
  double last = 1e300;
  for (double x = 1e-4; x < 20; x *= 1.1) {
    const double w = green::profile(x, KernelKind::Exact);
    EXPECT_GT(w, 0.0);
    EXPECT_LT(w, last);
    last = w;
  }
}

TEST(GreenKernel, PartitionOfUnityOnLattice) {
  // Point-sampled neighbours plus the disc self term, truncated at a 1e-6 tail (docs/physics.md B table).
  const double kdx[] = {0.1, 0.3, 0.6, 1.0, 2.0, 4.0};
  const double expect[] = {0.9996, 0.997, 0.988, 0.971, 0.926, 0.908};
  const double xR = kernelExtentForTail(1e-6);
  for (int t = 0; t < 6; ++t) {
    const double k = 1.0, dx = kdx[t] / k, R = xR / k;
    const int n = static_cast<int>(R / dx) + 1;
    double sum = green::discMass(k * dx / std::sqrt(M_PI), KernelKind::Exact);
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i) {
        const double r = dx * std::hypot(i, j);
        if ((i || j) && r < R) sum += dx * dx * k * k / (2 * M_PI) * bessel::k0(k * r);
      }
    EXPECT_NEAR(sum, expect[t], 2e-3) << "k dx = " << kdx[t];
  }
}

TEST(GreenKernel, TruncatedWeightsVanishAtTheEdgeAndAreCapped) {
  const green::TruncatedWeights<double> w(2.0, 3.0, KernelKind::Exact);
  EXPECT_NEAR(w.neighbour(3.0 - 1e-9, 0.5), 0.0, 1e-9);
  EXPECT_GT(w.neighbour(1.0, 0.5), 0.0);
  EXPECT_LE(w.neighbour(1e-6, 0.5), w.self(0.5));  // a coincident neighbour weighs as a disc, not a singularity
  EXPECT_EQ(w.neighbour(0.0, 0.5), w.self(0.5));
}

// neighbour() skips the cap once r >= sqrt(A/pi) (exact kernel); this pins that the skipped cap never binds there,
// so the shortcut changes no weight. A sweep over kr, ka and kR, with the cap evaluated every time.
template <class T>
void expectCapNeverBindsBeyondTheDisc() {
  const T k = T(1);
  for (T kR : {T(2), T(8), T(16.4)})
    for (T ka = T(0.01); ka < T(6); ka *= T(1.3)) {
      const green::TruncatedWeights<T> w(k, kR / k, KernelKind::Exact);
      const T a = ka / k, area = T(M_PI) * a * a, cap = w.self(area);
      for (T r = a; r < w.radius; r *= T(1.05)) {
        const T full = area * w.k2over2pi * (green::profile(k * r, KernelKind::Exact) - w.edge);
        const T expect = full <= T(0) ? T(0) : (full < cap ? full : cap);
        ASSERT_LE(full, cap * (T(1) + T(8) * std::numeric_limits<T>::epsilon())) << "kR " << kR << " ka " << ka << " kr " << k * r;
        ASSERT_NEAR(w.neighbour(r, area), expect, T(4) * std::numeric_limits<T>::epsilon() * cap)
            << "kR " << kR << " ka " << ka << " kr " << k * r;
      }
    }
}

TEST(GreenKernel, CapNeverBindsBeyondTheNeighboursDisc) {
  expectCapNeverBindsBeyondTheDisc<double>();
  expectCapNeverBindsBeyondTheDisc<float>();
}
