// The one place a backend is chosen (backends/solver_factory.hpp).
#include "lava_forecast/backends/solver_factory.hpp"

#include <algorithm>
#include <memory>

#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"

#ifdef LAVA_HAVE_CUDA
#include "lava_forecast/cuda/cuda_solver.hpp"
#endif

namespace lava {

bool cudaAvailable(std::string* why) {
#ifdef LAVA_HAVE_CUDA
  return cudaDeviceUsable(why);
#else
  if (why) *why = "this build has no CUDA backend";
  return false;
#endif
}

std::unique_ptr<Solver> makeSolver(Backend backend, const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                   std::string* log) {
  std::string why;
  if (backend == Backend::Cuda || backend == Backend::Auto) {
    if (cudaAvailable(&why)) {
#ifdef LAVA_HAVE_CUDA
      if (log) *log = "backend: cuda";
      return makeCudaSolver(num, std::move(terrain));
#endif
    }
    if (backend == Backend::Cuda) throw InputError("backend 'cuda' asked for, but no GPU is usable: " + why);
    if (log) *log = "backend: cpu (auto: no usable GPU, " + why + ")";
  } else if (log) {
    *log = "backend: cpu";
  }
  return std::make_unique<KedadryCordonnier2024Cpu>(num, std::move(terrain));
}

std::shared_ptr<SolverBatch> makeSolverBatch(int members, const Numerics& num, const Terrain& terrain,
                                             std::string* why, int gpus) {
  if (terrain.periodicX() || terrain.periodicY()) {
    if (why) *why = "a periodic terrain cannot be tiled";
    return nullptr;
  }
  if (!cudaAvailable(why)) return nullptr;
#ifdef LAVA_HAVE_CUDA
  const int usable = cudaDeviceCount();
  const int groups = std::max(1, std::min({gpus > 0 ? gpus : usable, usable, members}));
  return makeSpreadBatch(members, groups,
                         [&num](int device, int size) { return makeCudaTiledBatch(size, num, device); });
#else
  (void)members;
  (void)num;
  (void)gpus;
  return nullptr;
#endif
}

}  // namespace lava
