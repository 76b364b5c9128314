// The one place a backend is chosen (backends/solver_factory.hpp).
#include "lava_forecast/backends/solver_factory.hpp"

#include <algorithm>
#include <cstdio>
#include <memory>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"

#ifdef LAVA_HAVE_CUDA
#include "lava_forecast/cuda/cuda_solver.hpp"
#endif

namespace lava {

namespace {
int cpuThreads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}
}  // namespace

bool cudaAvailable(std::string* why) {
#ifdef LAVA_HAVE_CUDA
  return cudaDeviceUsable(why);
#else
  if (why) *why = "this build has no CUDA backend";
  return false;
#endif
}

double BackendCosts::cpuStep(double particles, int threads) const {
  const double s = cpu_serial_fraction;
  return particles * cpu_particle_step * (s + (1.0 - s) / std::max(1, threads));
}
double BackendCosts::gpuStep(double particles) const { return gpu_step_floor + particles * gpu_particle_step; }

Backend chooseBackend(const Workload& work, int cpu_threads, bool gpu_usable, std::string* why,
                      const BackendCosts& costs) {
  const double cpu = costs.cpuStep(work.particles, cpu_threads), gpu = costs.gpuStep(work.particles);
  const Backend b = gpu_usable && gpu < cpu ? Backend::Cuda : Backend::Cpu;
  if (why) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "about %.0f particles: %.3g ms a step on %d CPU cores, %.3g ms on the GPU",
                  work.particles, 1e3 * cpu, cpu_threads, 1e3 * gpu);
    *why = gpu_usable ? buf : std::string(buf) + " (no usable GPU)";
  }
  return b;
}

SplitSolver::StripMaker makeStripMaker(Backend backend) {
#ifdef LAVA_HAVE_CUDA
  if (backend == Backend::Cuda) {
    const int gpus = std::max(1, cudaDeviceCount());
    return [gpus](int k, const Numerics& num, std::shared_ptr<const Terrain> t, Halo* halo) {
      auto s = std::make_unique<KedadryCordonnier2024Cuda>(num, std::move(t), k % gpus);
      s->setHalo(halo);
      return std::unique_ptr<Solver>(std::move(s));
    };
  }
#endif
  (void)backend;
  return [](int, const Numerics& num, std::shared_ptr<const Terrain> t, Halo* halo) {
    auto s = std::make_unique<KedadryCordonnier2024Cpu>(num, std::move(t));
    s->setHalo(halo);
    return std::unique_ptr<Solver>(std::move(s));
  };
}

std::unique_ptr<Solver> makeSolver(Backend backend, const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                   std::string* log, const Workload* work, int strips) {
  std::string why;
  if (backend == Backend::Auto) {
    const bool gpu = cudaAvailable(&why);
    if (work) {
      std::string cost;
      backend = chooseBackend(*work, cpuThreads(), gpu, &cost);
      if (log) *log = std::string("backend: ") + (backend == Backend::Cuda ? "cuda" : "cpu") + " (auto: " + cost + ")";
    } else {
      backend = gpu ? Backend::Cuda : Backend::Cpu;
      if (log) *log = gpu ? "backend: cuda" : "backend: cpu (auto: no usable GPU, " + why + ")";
    }
  } else if (log) {
    *log = backend == Backend::Cuda ? "backend: cuda" : "backend: cpu";
  }
  if (backend == Backend::Cuda && !cudaAvailable(&why))
    throw InputError("backend 'cuda' asked for, but no GPU is usable: " + why);
  if (strips > 1) {
    if (log) *log += ", split into " + std::to_string(strips) + " strips";
    return std::make_unique<SplitSolver>(strips, num, std::move(terrain), makeStripMaker(backend));
  }
#ifdef LAVA_HAVE_CUDA
  if (backend == Backend::Cuda) return makeCudaSolver(num, std::move(terrain));
#endif
  return std::make_unique<KedadryCordonnier2024Cpu>(num, std::move(terrain));
}

int batchesPerGpu(int members, int gpus, int asked) {
  if (asked > 0) return asked;
  const int per_gpu = members / std::max(1, gpus);
  return std::clamp(per_gpu / kMembersPerBatch, 1, kMaxBatchesPerGpu);
}

std::shared_ptr<SolverBatch> makeSolverBatch(int members, const Numerics& num, const Terrain& terrain,
                                             std::string* why, int gpus, const std::vector<MemberCost>* costs,
                                             int batches_per_gpu) {
  if (terrain.periodicX() || terrain.periodicY()) {
    if (why) *why = "a periodic terrain cannot be tiled";
    return nullptr;
  }
  if (!cudaAvailable(why)) return nullptr;
#ifdef LAVA_HAVE_CUDA
  const int usable = cudaDeviceCount();
  const int devices = std::max(1, std::min({gpus > 0 ? gpus : usable, usable, members}));
  const int groups = std::min(members, devices * batchesPerGpu(members, devices, batches_per_gpu));
  const BatchMaker make = [&num, devices](int g, int size) { return makeCudaTiledBatch(size, num, g % devices); };
  if (costs && groups > 1 && static_cast<int>(costs->size()) == members)
    return makeSpreadBatch(dealMembersByCost(*costs, groups), make);
  return makeSpreadBatch(members, groups, make);
#else
  (void)members;
  (void)num;
  (void)gpus;
  (void)costs;
  (void)batches_per_gpu;
  return nullptr;
#endif
}

}  // namespace lava
