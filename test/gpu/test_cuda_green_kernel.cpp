// The device's float Green functions (its fits and the hardware's log and exp, bessel.hpp) against the host's
// double ones: the error docs/physics.md B states for the convolution's weights.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/cuda/green_probe.hpp"
#include "require_gpu.hpp"

namespace lava {
namespace {

/// x from 1e-4 to 20, log-spaced below 1 and evenly above, both sides of the device's switch at x = 0.5 and of
/// the host's at x = 2.
std::vector<float> probePoints() {
  std::vector<float> x;
  for (int i = 0; i <= 4000; ++i) x.push_back(static_cast<float>(std::pow(10.0, -4.0 + 4.0 * i / 4000.0)));
  for (int i = 1; i <= 20000; ++i) x.push_back(static_cast<float>(1.0 + 19.0 * i / 20000.0));
  for (float v : {1.9999999f, 2.0f, 2.0000002f, 0.4999999f, 0.5f}) x.push_back(v);
  return x;
}

// docs/physics.md B: the Shepard ratio's weights to 2e-5 relative (the test of the fields holds the velocities to
// 2e-5 of the fastest against the CPU's double weights).
constexpr double kTolerance = 2e-5;

/// The largest relative error of `got` against f in double at the same (float) points within kTolerance, and
/// printed with where it is.
template <class F>
void expectWithinTolerance(const char* name, const std::vector<float>& x, const std::vector<float>& got, F f) {
  double worst = 0, at = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ref = f(static_cast<double>(x[i]));
    const double e = std::abs(got[i] - ref) / std::abs(ref);
    if (e > worst) {
      worst = e;
      at = x[i];
    }
  }
  EXPECT_LT(worst, kTolerance) << name << " at x = " << at;
  std::printf("%s: worst relative error %.3g at x = %.7g\n", name, worst, at);
}

TEST(CudaGreenKernel, FloatFunctionsOnTheDeviceStayWithinTheirStatedError) {
  REQUIRE_GPU();
  const std::vector<float> x = probePoints();
  const GreenProbe exact = probeGreenOnDevice(x, KernelKind::Exact);
  const GreenProbe series = probeGreenOnDevice(x, KernelKind::Series);
  expectWithinTolerance("K0", x, exact.k0, [](double v) { return bessel::k0(v); });
  expectWithinTolerance("x K1", x, exact.xk1, [](double v) { return bessel::xk1(v); });
  expectWithinTolerance("disc mass", x, exact.disc_mass, [](double v) { return green::discMass(v, KernelKind::Exact); });
  // The paper's series, below its zero where it is a kernel at all.
  std::vector<float> xs;
  std::vector<float> ms;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (x[i] < 0.9 * bessel::kPaperSeriesZero) {
      xs.push_back(x[i]);
      ms.push_back(series.disc_mass[i]);
    }
  expectWithinTolerance("series disc mass", xs, ms, [](double v) { return green::discMass(v, KernelKind::Series); });
}

}  // namespace
}  // namespace lava
