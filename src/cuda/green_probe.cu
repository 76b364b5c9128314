// probeGreenOnDevice: the float Green functions through the device's code path, nothing else of the backend.
#include "lava_forecast/cuda/green_probe.hpp"

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

#include "lava_forecast/core/green_kernel.hpp"

namespace lava {
namespace {

__global__ void greenProbeDevice(const float* x, unsigned n, KernelKind kind, float* k0, float* xk1, float* disc) {
  const unsigned i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  k0[i] = bessel::k0(x[i]);
  xk1[i] = bessel::xk1(x[i]);
  disc[i] = green::discMass(x[i], kind);
}

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw std::runtime_error(std::string("probeGreenOnDevice: ") + what + ": " + cudaGetErrorString(e));
}

}  // namespace

GreenProbe probeGreenOnDevice(const std::vector<float>& x, KernelKind kind) {
  const unsigned n = static_cast<unsigned>(x.size());
  GreenProbe out{std::vector<float>(n), std::vector<float>(n), std::vector<float>(n)};
  if (!n) return out;
  float* d_buf = nullptr;  // x, then the three results
  check(cudaMalloc(&d_buf, 4 * n * sizeof(float)), "cudaMalloc");
  float* d_x = d_buf;
  check(cudaMemcpy(d_x, x.data(), n * sizeof(float), cudaMemcpyHostToDevice), "copy in");
  greenProbeDevice<<<(n + 255) / 256, 256>>>(d_x, n, kind, d_buf + n, d_buf + 2 * n, d_buf + 3 * n);
  check(cudaGetLastError(), "launch");
  cudaError_t e = cudaMemcpy(out.k0.data(), d_buf + n, n * sizeof(float), cudaMemcpyDeviceToHost);
  if (e == cudaSuccess) e = cudaMemcpy(out.xk1.data(), d_buf + 2 * n, n * sizeof(float), cudaMemcpyDeviceToHost);
  if (e == cudaSuccess) e = cudaMemcpy(out.disc_mass.data(), d_buf + 3 * n, n * sizeof(float), cudaMemcpyDeviceToHost);
  cudaFree(d_buf);
  check(e, "copy out");
  return out;
}

}  // namespace lava
