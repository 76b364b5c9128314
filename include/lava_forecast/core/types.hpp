// Vocabulary types shared by the whole core. Units are SI throughout: [m], [s], [m3/s], [Pa s], [kg/m3].
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

#if defined(__CUDACC__)
#define LAVA_HD __host__ __device__ inline
#else
#define LAVA_HD inline
#endif

namespace lava {

/// Which solver implementation runs the physics. `Auto` takes the GPU when one is usable.
enum class Backend { Auto, Cpu, Cuda };

/// How the depth-averaged velocity is obtained from the surface gradient.
///  - Green: the Kedadry & Cordonnier (2024) convolution with the screened-Poisson Green kernel
///           (keeps horizontal viscosity).
///  - Local: the 0-th order lubrication closed form ubar = -rho g h^2 grad S / (3 mu) (no horizontal viscosity).
enum class VelocityModel { Green, Local };

/// Which approximation of K0/K1 is used inside the Green kernel.
///  - Exact:  Abramowitz & Stegun polynomials (relative error < 2e-7 in double).
///  - Series: the paper's two-term small-argument series of K0, clipped at its first zero (kr = 1.7158).
enum class KernelKind { Exact, Series };

/// A scene, map or message that cannot be used. `what()` names the problem for a person.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A 2-D point or vector in map coordinates [m].
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

const char* toString(Backend b);
const char* toString(VelocityModel v);
const char* toString(KernelKind k);

}  // namespace lava
