// CUDA backend of the Green-kernel lava model. Plain C++: no CUDA types cross this header, so the backend
// choice (backends/solver_factory.cpp), the tests and the benchmark include it with the host compiler. The device state lives behind `Impl`
// (src/cuda/kedadry_cordonnier_cuda.cu).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/halo.hpp"
#include "lava_forecast/core/solver_batch.hpp"

namespace lava {

/// True when the CUDA runtime reports at least one device. Never throws: with no driver (cudaGetDeviceCount
/// fails, e.g. error 35) or no device it returns false and says why in `why`.
bool cudaDeviceUsable(std::string* why);

/// Usable CUDA devices (0 where cudaDeviceUsable is false): an ensemble batch spreads its members over them.
int cudaDeviceCount();

/// The factory's seam (backends/solver_factory.cpp): a KedadryCordonnier2024Cuda on device 0.
std::unique_ptr<Solver> makeCudaSolver(const Numerics& num, std::shared_ptr<const Terrain> terrain);

/// `members` side-by-side tiles of one KedadryCordonnier2024Cuda on device `device` (makeTiledBatch): one launch
/// per kernel for all of them.
std::shared_ptr<SolverBatch> makeCudaTiledBatch(int members, const Numerics& num, int device);

/// Same physics as KedadryCordonnier2024Cpu (computeFields/advance), thermal terms included (as template
/// parameters of the kernels, so an isothermal scene runs none of them), with the state kept on the GPU.
/// Precision: double positions, thickness (int64 fixed point) and gradients; float32 Green-kernel weights in the
/// convolution; double volumes.
class KedadryCordonnier2024Cuda final : public TiledSolver {
 public:
  /// On CUDA device `device`: every call runs there, whichever device the calling thread had current.
  KedadryCordonnier2024Cuda(const Numerics& num, std::shared_ptr<const Terrain> terrain, int device = 0);
  ~KedadryCordonnier2024Cuda() override;
  KedadryCordonnier2024Cuda(const KedadryCordonnier2024Cuda&) = delete;
  KedadryCordonnier2024Cuda& operator=(const KedadryCordonnier2024Cuda&) = delete;

  const char* name() const override { return "cuda"; }
  void setTerrain(std::shared_ptr<const Terrain> terrain) override;
  void addParticles(const std::vector<Vec2>& positions, const std::vector<double>& volumes,
                    double temperature = std::numeric_limits<double>::quiet_NaN()) override;
  void setParticles(const ParticleSet& particles) override;
  ParticleSet particles() const override;
  std::size_t size() const override;
  double time() const override;
  void setTime(double t) override;
  StepStats advance(double t_target) override;
  double residentVolume() const override;
  double outflowVolume() const override;
  void setOutflowVolume(double v) override;
  std::vector<double> clearance(const std::vector<Vec2>& points, double radius) const override;

  /// One evaluation of the fields at the current positions (particles are not moved, none are removed);
  /// returns the stable step [s]. Mirrors KedadryCordonnier2024Cpu::computeFields for tests and the benchmark.
  double computeFields();

  /// Phases timed with cudaEvents when profiling is on (adds a device synchronisation per phase).
  enum Phase { kSort = 0, kThickness, kGradient, kSurface, kConvolution, kAdvection, kCompaction, kPhaseCount };
  static const char* phaseName(int phase);
  void setProfiling(bool on);
  /// Replays batches of steps as a CUDA graph (default on; profiling runs launch one by one).
  void setGraphs(bool on);
  /// Up to this many particles, a batch of steps runs as one persistent cooperative launch
  /// (src/cuda/persistent_step.cuh) instead of a launch per pass; 0 never. The default is
  /// kPersistentMaxParticles, or LAVA_CUDA_PERSISTENT_MAX where set.
  void setPersistentMaxParticles(std::size_t n);
  /// Whether the last advance() ran its steps in the persistent loop over the whole device, or in the same loop on
  /// one thread-block cluster (for tests and the benchmark).
  bool lastAdvancePersistent() const;
  bool lastAdvanceCluster() const;
  /// Whether the last advance() ran the launch-per-pass path's Jacobi sweeps on one thread-block cluster
  /// (kClusterSweepsMaxParticles).
  bool lastAdvanceSweptOnCluster() const;
  /// Whether the last advance() ran them in one cooperative launch over their own grid (kGridSweepsMaxParticles).
  bool lastAdvanceSweptOnGrid() const;
  /// Slots of each thread's row of stored Jacobi couplings (src/cuda/step_state.cuh, Couplings): grown after each
  /// batch of steps to the longest row that did not fit; LAVA_CUDA_COUPLING_SLOTS fixes it (0: none stored).
  unsigned couplingSlots() const;
  /// 0: the persistent loop runs only where asked for (LAVA_CUDA_PERSISTENT_MAX, setPersistentMaxParticles)
  /// until the CudaPersistent tests and lava_bench's crossover have run on a GPU (docs/benchmarks/gpu.md).
  static constexpr std::size_t kPersistentMaxParticles = 0;
  /// Up to this many particles, on devices with thread-block clusters (sm_90), a batch of steps runs as the
  /// persistent loop on one cluster of up to 16 blocks, whose barriers are the hardware's
  /// (LAVA_CUDA_CLUSTER_MAX overrides it). 0: on an H100 it beats the graph on explicit steps but loses 34% on
  /// the default scene's semi-implicit 6 h, whose 16 Jacobi sweeps a step are 16 more barriers
  /// (docs/benchmarks/gpu.md).
  static constexpr std::size_t kClusterMaxParticles = 0;
  /// Up to this many particles, on devices with thread-block clusters (sm_90), the launch-per-pass path runs a
  /// semi-implicit step's Jacobi sweeps in one launch of one cluster instead of a launch a sweep, with their
  /// iterate in the blocks' shared memory (LAVA_CUDA_CLUSTER_SWEEPS_MAX overrides it). 0: on an H100 it makes
  /// lava_bench's steps of 100 to 4000 particles 25-35% faster, but the default scene's hour 3% and its 6 h 10%
  /// slower, whose sweeps take as long on 16 multiprocessors as in 16 launches (docs/benchmarks/gpu.md).
  static constexpr std::size_t kClusterSweepsMaxParticles = 0;
  /// Up to this many particles, where the device holds the sweeps' grid at once (and cooperative launches), the
  /// launch-per-pass path runs a semi-implicit step's Jacobi sweeps in one cooperative launch of that grid, with a
  /// grid barrier between sweeps and each thread's stored row in shared memory, in place of a launch a sweep
  /// (LAVA_CUDA_GRID_SWEEPS_MAX overrides it; 0 never). Same terms, same order: the same forecast.
  static constexpr std::size_t kGridSweepsMaxParticles = static_cast<std::size_t>(-1);
  /// Up to this many particles (and the one block's 2048 at most) the launch-per-pass path sorts each step in one
  /// launch of one block, a block radix sort, in place of CUB's device sort and the five launches around it
  /// (LAVA_CUDA_SMALL_SORT_MAX overrides it); both give the same order.
  static constexpr std::size_t kSmallSortMaxParticles = 2048;
  /// Accumulated milliseconds per phase since the last resetProfile(); and neighbour pairs visited (r < radius)
  /// by the neighbour loops (a Jacobi sweep that reads stored couplings counts the terms it reads).
  std::array<double, kPhaseCount> phaseMilliseconds() const;
  std::uint64_t pairInteractions() const;
  void resetProfile();
  /// Holds one strip of a forecast split by space (core/split_solver.hpp): each step is launched pass by pass,
  /// meeting the other strips through `halo` between the passes (null: a whole forecast).
  void setHalo(Halo* halo);
  /// Device name, for reports.
  std::string deviceName() const;

  // TiledSolver (core/solver_batch.hpp): batched ensembles.
  void setMembers(int members, double x0, double stride) override;
  void setMemberMobility(const std::vector<double>& factor) override;
  MemberTotals memberTotals() const override;
  void dropMember(int member) override;
  void copyParticles(ParticleSet& out) const override;

 protected:
  void numericsChanged() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> d_;
  std::shared_ptr<const Terrain> terrain_;
};

}  // namespace lava
