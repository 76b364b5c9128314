// The one place a backend is chosen: the CPU backend of lava_core or, in builds with CUDA, the CUDA backend of
// lava_cuda. The core only knows the Solver interface; this layer knows every backend.
#pragma once

#include <memory>
#include <string>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/scene.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/solver_batch.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {

/// True when a CUDA device is usable by this build (false in builds without CUDA, or with no driver / GPU).
bool cudaAvailable(std::string* why = nullptr);

/// Builds the solver for `backend`. Auto picks CUDA when cudaAvailable(), else the CPU, and says so in `log`.
/// Throws InputError when `Cuda` is asked for and none is usable.
std::unique_ptr<Solver> makeSolver(Backend backend, const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                   std::string* log = nullptr);

/// The CUDA batch, spread over min(gpus, usable GPUs, members) GPUs (gpus 0: all of them), one tiled batch on
/// each: null where no GPU is usable or the terrain is periodic (`why` says which).
std::shared_ptr<SolverBatch> makeSolverBatch(int members, const Numerics& num, const Terrain& terrain,
                                             std::string* why = nullptr, int gpus = 0);

}  // namespace lava
