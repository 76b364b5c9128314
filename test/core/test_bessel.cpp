// K0/K1 approximations against libstdc++'s std::cyl_bessel_k (C++17 special functions).
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/bessel.hpp"

using namespace lava::bessel;

TEST(Bessel, K0K1DoubleWithin1e6OnLogGrid) {
  double worst0 = 0, worst1 = 0;
  for (int i = 0; i <= 2000; ++i) {
    const double x = 1e-4 * std::pow(2e5, i / 2000.0);  // 1e-4 .. 20
    const double r0 = std::cyl_bessel_k(0.0, x), r1 = std::cyl_bessel_k(1.0, x);
    worst0 = std::max(worst0, std::abs(k0(x) / r0 - 1));
    worst1 = std::max(worst1, std::abs(k1(x) / r1 - 1));
  }
  EXPECT_LT(worst0, 1e-6);
  EXPECT_LT(worst1, 1e-6);
}

TEST(Bessel, FloatVersionNearItsRoundingFloor) {
  double worst = 0;
  for (int i = 0; i <= 500; ++i) {
    const float x = 1e-4f * std::pow(2e5f, i / 500.0f);
    worst = std::max(worst, std::abs(double(k0(x)) / std::cyl_bessel_k(0.0, double(x)) - 1));
    worst = std::max(worst, std::abs(double(k1(x)) / std::cyl_bessel_k(1.0, double(x)) - 1));
  }
  EXPECT_LT(worst, 5e-6);  // docs/physics.md B measured 1.3e-6
}

TEST(Bessel, PaperSeriesErrorTableAndZero) {
  // docs/physics.md B: relative error -2.5e-3 at x = 0.5, -6.2e-2 at 1, zero at 1.7158.
  EXPECT_NEAR(k0PaperSeries(0.5) / std::cyl_bessel_k(0.0, 0.5) - 1, -2.5e-3, 1e-4);
  EXPECT_NEAR(k0PaperSeries(1.0) / std::cyl_bessel_k(0.0, 1.0) - 1, -6.2e-2, 1e-3);
  EXPECT_NEAR(k0PaperSeries(kPaperSeriesZero), 0.0, 1e-4);
  EXPECT_LT(k0PaperSeries(2.0), 0.0);
}
