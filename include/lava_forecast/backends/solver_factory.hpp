// The one place a backend is chosen: the CPU backend of lava_core or, in builds with CUDA, the CUDA backend of
// lava_cuda. The core only knows the Solver interface; this layer knows every backend.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/solver_batch.hpp"
#include "lava_forecast/core/split_solver.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// True when a CUDA device is usable by this build (false in builds without CUDA, or with no driver / GPU).
bool cudaAvailable(std::string* why = nullptr);

/// What a forecast asks of its solver, for `backend: auto`.
struct Workload {
  double particles = 0;  ///< particles the solver will hold by the end, before merging [count]
};

/// The step cost of each backend: a fixed floor per step plus a cost per particle-step. Measured
/// (docs/benchmarks/gpu.md, "Which backend auto picks"); a neighbour pass costs about the same per particle at
/// any count, so the step is linear in the count beyond the floor.
struct BackendCosts {
  double cpu_particle_step = 2.0e-6;  ///< [s] per particle-step on one core (2-core VM: 1e6 particle-steps/s)
  /// [1] share of a CPU step that more cores do not speed up (Amdahl): the H200 host's 16 cores gave 2.3e6
  /// particle-steps/s from 1e3 to 1e5 particles, 4.5 cores' worth
  double cpu_serial_fraction = 0.17;
  double gpu_step_floor = 1.9e-4;     ///< [s] per step at any count (latency of launches and barriers)
  double gpu_particle_step = 2.0e-9;  ///< [s] per particle-step beyond the floor (H100, H200, 1e6 particles: 2.22 ms)
  /// Seconds per step of `particles` on the CPU with `threads` cores, and on the GPU.
  double cpuStep(double particles, int threads) const;
  double gpuStep(double particles) const;
};

/// The backend `auto` runs: CUDA when a GPU is usable and its step is the cheaper at the workload's particle
/// count, else the CPU. `why` (optional) gives both costs.
Backend chooseBackend(const Workload& work, int cpu_threads, bool gpu_usable, std::string* why = nullptr,
                      const BackendCosts& costs = {});

/// Builds the solver for `backend`. Auto takes the cheaper backend for `work` (chooseBackend; without a
/// workload, CUDA whenever a GPU is usable) and says which and why in `log`. `strips` > 1 splits the forecast by
/// space over that many solvers of the backend (SplitSolver), CUDA strips dealt round the usable GPUs.
/// Throws InputError when `Cuda` is asked for and none is usable.
std::unique_ptr<Solver> makeSolver(Backend backend, const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                   std::string* log = nullptr, const Workload* work = nullptr, int strips = 1);

/// The strips of a split forecast on `backend` (Cpu or Cuda, usable): CUDA strip k on device k mod the usable
/// GPUs.
SplitSolver::StripMaker makeStripMaker(Backend backend);

/// Members of an ensemble per batch when EnsembleOptions::batches_per_gpu is automatic, and the most batches a
/// GPU runs: more batches overlap one batch's host work with another's steps, fewer fill the GPU with each
/// launch. With each member on its own step, 100 members of the default scene's 6 h ran faster in 2 batches
/// than in 4, and 1000 members of its hour ran fastest in 4 (docs/benchmarks/gpu.md, "Ensembles").
constexpr int kMembersPerBatch = 50;
constexpr int kMaxBatchesPerGpu = 4;
/// Batches on each of `gpus` GPUs for `members` members: `asked` where set (> 0), else one per kMembersPerBatch
/// members a GPU, at least 1 and at most kMaxBatchesPerGpu.
int batchesPerGpu(int members, int gpus, int asked);

/// The CUDA batch, spread over min(gpus, usable GPUs, members) GPUs (gpus 0: all of them), batchesPerGpu tiled
/// batches on each (batch g on GPU g mod GPUs): null where no GPU is usable or the terrain is periodic (`why`
/// says which). With `costs` (one per member) the members are dealt by cost (dealMembersByCost), else in blocks
/// of equal count.
std::shared_ptr<SolverBatch> makeSolverBatch(int members, const Numerics& num, const Terrain& terrain,
                                             std::string* why = nullptr, int gpus = 0,
                                             const std::vector<MemberCost>* costs = nullptr, int batches_per_gpu = 0);

}  // namespace lava
