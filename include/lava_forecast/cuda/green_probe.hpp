// The Green kernel's float functions as the device evaluates them (bessel.hpp's hardware log and exp), for the
// tests that hold them to their stated error (docs/physics.md B). Plain C++, like cuda_solver.hpp.
#pragma once

#include <vector>

#include "lava_forecast/core/types.hpp"

namespace lava {

/// The device's float K0(x), x K1(x) and disc mass (kind `kind`) at each x > 0 [-], one launch.
struct GreenProbe {
  std::vector<float> k0, xk1, disc_mass;
};
GreenProbe probeGreenOnDevice(const std::vector<float>& x, KernelKind kind);

}  // namespace lava
