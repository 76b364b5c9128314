// CUDA backend of the Kedadry & Cordonnier (2024) Green-kernel model: the physics of
// src/core/kedadry_cordonnier_cpu.cpp, kernel for kernel, with the particle state kept on the device.
// This file holds the solver (buffers, step loops, graphs) and its public API; the device code lives in headers
// by role, all compiled here as one translation unit:
//   cuda_check.cuh           checks after every call and launch, the device scope, device buffers and their registry
//   device_terrain.cuh       the terrain on the device
//   neighbour_search.cuh     ensemble tiles, the cell grid, lanes per particle, the neighbour loop
//   step_state.cuh           numerics, step state, particle arrays, per-step fields, the Pass every kernel reads
//   sort_kernels.cuh         grid, cell keys, gather into cell order, cell ranges, the one-block sort of small
//                            counts; per-member bookkeeping
//   interaction_kernels.cuh  the neighbour passes: thickness, corrected gradient, Jacobi sweeps, Green convolution
//   integration_kernels.cuh  step control, merging, advection, validation, clearance
//   persistent_step.cuh      a batch of whole steps in one cooperative launch, for small particle counts
//   sweep_kernels.cuh        a step's Jacobi sweeps in one launch: on the launches' grid, or on one cluster
// At about 1000 lines this file is longer than the tree's usual 500: it is one class, the solver's device state
// (Impl) with the host loop that drives it, and the API that forwards to it; splitting Impl would spread one
// object's invariants (which buffers a graph captured, when the host reads the step state) over files.
// Each pass is a body `xAt(thread, pass)` that both step loops call: one kernel per pass (captured as a CUDA
// graph), or the persistent loop with grid barriers between passes.
//
// One step on the device (no host round trip):
//   sort        boxDevice (bounding box) -> gridSetupDevice -> keysDevice -> cub::DeviceRadixSort::SortPairs ->
//               gatherDevice (particle arrays into cell order, so neighbour loops read contiguous memory) ->
//               cellStartsDevice (start/end of each cell in the sorted order, empty cells included); up to 2048
//               particles all of it in one block (smallSortDevice, a block radix sort)
//   thickness   thicknessDevice   Wendland summation, int64 fixed point, adaptive support with the min-neighbour rule
//   gradient    gradientDevice    corrected surface gradient, fallback, spiky concentration gradient, q0, u0, the
//                                 diffusive step limits folded into each member's minimum as they are found, and
//                                 in the last block to finish the semi-implicit controller (step_control.cuh)
//   surface     gridSweepsDevice  semi-implicit steps: the Jacobi sweeps of the backward-Euler surface in one
//                                 cooperative launch (or relaxDevice, a launch each, where its grid does not fit the
//                                 device at once; or clusterSweepsDevice), then gradientDevice again on S*
//   convolution velocityDevice    Green-kernel Shepard flux, velocity cap, per-particle stable dt folded in alike,
//                                 and in the last block the step controller (dt, t, stats on the device);
//                                 LAVA_CUDA_FOLDED_LIMITS=0: cub::DeviceReduce::Min and a controller's launch
//                                 after each pass instead
//   merging     mergeFindDevice, mergeApplyDevice   over-stacked particles merge in mutually nearest pairs; the
//                                 absorbed one dies without outflow (solver.merge_ratio; 0 launches none); the
//                                 search runs on each particle's lanes, as the neighbour passes
//   advection   advectDevice      forward Euler + shifting, wrap, nodata/off-map particles flagged dead and their
//                                 volume added to the device outflow (double)
// Dead particles keep their last valid position and get the key past the last cell, so they sort to the end and
// no neighbour loop sees them; cub::DeviceSelect::Flagged compacts them away once per batch of steps, which is
// also the only point where the host reads the step state (time, step count, error flag, particle count).
//
// Precision: positions, thickness and gradients in double (the CPU's arithmetic), int64 fixed point for
// thickness (bit-identical to the CPU for identical neighbourhoods), float32 Green-kernel weights in the
// convolution (relative difference from the CPU about 1e-6), double for every volume. The other intended
// difference from the CPU is the index used to part exactly coincident particles (sorted index here,
// insertion index there).
#include "lava_forecast/cuda/cuda_solver.hpp"

#include <cuda_runtime.h>
#include <math_constants.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_select.cuh>

#include "lava_forecast/core/neighbor_grid.hpp"

#include "cuda_check.cuh"
#include "device_terrain.cuh"
#include "halo_kernels.cuh"
#include "integration_kernels.cuh"
#include "interaction_kernels.cuh"
#include "neighbour_search.cuh"
#include "particle_buffers.cuh"
#include "persistent_step.cuh"
#include "sort_kernels.cuh"
#include "step_state.cuh"
#include "sweep_kernels.cuh"

namespace lava {

namespace {

/// A LAVA_CUDA_* override (benchmarks and tests), or `unset` where the variable is unset or empty. Anything but
/// a number that `valid` accepts throws, naming the variable and `what` it must be.
template <class Valid>
double fromEnvironment(const char* name, double unset, const char* what, Valid valid) {
  const char* v = std::getenv(name);
  if (!v || !*v) return unset;
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end || !valid(x)) throw std::invalid_argument(std::string(name) + " must be " + what + ", not '" + v + "'");
  return x;
}
bool whole(double x) { return std::isfinite(x) && x == std::floor(x); }

/// LAVA_CUDA_LANES fixes the threads per particle of the neighbour loops (the results agree to rounding whatever
/// the count); 0 where unset: the solver chooses.
unsigned lanesFromEnvironment(const char* name = "LAVA_CUDA_LANES") {
  return static_cast<unsigned>(fromEnvironment(name, 0, "1, 2, 4, 8, 16 or 32", [](double x) {
    return x >= 1 && x <= 32 && whole(x) && (static_cast<unsigned>(x) & (static_cast<unsigned>(x) - 1)) == 0;
  }));
}

/// LAVA_CUDA_COUPLING_SLOTS fixes the slots of each thread's row of stored couplings (Couplings: 0 stores none,
/// so every Jacobi sweep searches); -1 where unset: the rows grow to the longest the forecast needs.
long couplingSlotsFromEnvironment() {
  return static_cast<long>(fromEnvironment("LAVA_CUDA_COUPLING_SLOTS", -1, "a slot count from 0 to 4096",
                                           [](double x) { return whole(x) && x >= 0 && x <= 4096; }));
}

/// A particle-count threshold (0 never, a large number always), or `fallback` where unset: LAVA_CUDA_PERSISTENT_MAX,
/// up to which steps run in the persistent loop; LAVA_CUDA_CLUSTER_MAX, up to which they run in it on one cluster
/// of blocks; LAVA_CUDA_CLUSTER_SWEEPS_MAX, up to which the launch-per-pass path runs the Jacobi sweeps on one
/// cluster; LAVA_CUDA_SMALL_SORT_MAX, up to which it sorts in one block.
std::size_t countFromEnvironment(const char* name, std::size_t fallback) {
  const double x = fromEnvironment(name, static_cast<double>(fallback), "a particle count", [](double v) { return v >= 0; });
  return static_cast<std::size_t>(std::min(x, 1e18));
}

/// A switch: 1 or 0 where set, -1 where unset (LAVA_CUDA_SHARED_STEP, LAVA_CUDA_BOUNDED_PASSES,
/// LAVA_CUDA_FOLDED_LIMITS).
int switchFromEnvironment(const char* name) {
  return static_cast<int>(fromEnvironment(name, -1, "0 or 1", [](double x) { return x == 0 || x == 1; }));
}

}  // namespace

// ================================================================== Impl ====================================
struct KedadryCordonnier2024Cuda::Impl {
  BufferRegistry buffers;  // first: every buffer below registers with it
  Numerics num;
  NumParams np{};
  DevTerrain dterrain;
  DBuf<double> d_z{&buffers};
  Periodicity per;

  ParticleBuffers d_p{&buffers}, d_alt{&buffers};  // current state and the gather / compaction target
  DBuf<double> d_rsu{&buffers}, d_area{&buffers}, d_s{&buffers}, d_cgx{&buffers}, d_cgy{&buffers};
  DBuf<double> d_gsx{&buffers}, d_gsy{&buffers}, d_q0x{&buffers}, d_q0y{&buffers}, d_dtp{&buffers}, d_mob{&buffers};
  DBuf<double> d_pgx{&buffers}, d_pgy{&buffers};
  // Semi-implicit surface: D_i, the raised-floor limit, the Jacobi iterates.
  DBuf<double> d_dif{&buffers}, d_dti{&buffers};
  DBuf<double> d_relax[2]{DBuf<double>{&buffers}, DBuf<double>{&buffers}};
  // The sweeps' stored couplings (Couplings): rows of `coupling_slots` slots, grown after a batch to the longest
  // row that did not fit (a captured graph cannot allocate), up to kMaxCouplingSlots.
  static constexpr unsigned kInitialCouplingSlots = 8, kMaxCouplingSlots = 512;
  DBuf<unsigned> d_cj{&buffers}, d_ccount{&buffers}, d_clongest{&buffers};
  DBuf<double> d_ca{&buffers}, d_cdiag{&buffers};
  long coupling_override = -1;  // LAVA_CUDA_COUPLING_SLOTS; -1: grown
  unsigned coupling_slots = kInitialCouplingSlots;
  DBuf<unsigned> d_partner{&buffers};             // merging: nearest over-stacked neighbour
  DBuf<double> d_pdx{&buffers}, d_pdy{&buffers};  // merging: displacement from it [m]
  DBuf<float4> d_conv{&buffers};
  DBuf<float2> d_off{&buffers};
  DBuf<int> d_cx{&buffers};
  DBuf<unsigned> d_key{&buffers}, d_key_sorted{&buffers}, d_iota{&buffers}, d_order{&buffers};
  DBuf<unsigned> d_cstart{&buffers}, d_cend{&buffers};
  DBuf<unsigned char> d_temp{&buffers};
  DBuf<unsigned long long> d_box{&buffers};  // bounding box xmin xmax ymin ymax as orderedKey
  DBuf<double> d_dtmin{&buffers};  // reduced step limits: kAdvectionLimit, kExplicitLimit, kImplicitLimit
  DBuf<double> d_sum{&buffers};    // resident volume
  DBuf<GridParams> d_grid{&buffers};
  DBuf<StepState> d_state{&buffers};
  DBuf<unsigned long long> d_pairs{&buffers};
  DBuf<int> d_nsel{&buffers};
  // Batched ensembles (setMembers): per-member mobility factor, outflow, count and volume.
  Tiling tiles;
  DBuf<double> d_member_mobility{&buffers}, d_member_outflow{&buffers}, d_member_volume{&buffers};
  DBuf<unsigned> d_member_count{&buffers};

  std::size_t n = 0;           // particles in the arrays (live ones, outside advance)
  double t = 0.0;
  double h_outflow = 0.0;      // mirror of d_state->outflow outside advance
  double dt_last = 0.0;        // last step taken, to size the next batch
  std::vector<StepStats> member_stats;  // each member's steps in the last advance
  // Mirror of each member's d_state[m].dt_prev outside advance (the semi-implicit step's growth); one without a
  // batch.
  std::vector<double> dt_prev = std::vector<double>(1, 0.0);
  unsigned cap_cells = 0;
  std::size_t iota_n = 0;

  // Every launch and copy of this solver goes to its own stream, so that a batch of steps can be captured as a
  // CUDA graph (the legacy default stream cannot be captured). Non-blocking, and nothing here touches the
  // legacy stream: solvers driven from other threads (ensemble members) then share the device without
  // implicit dependencies, which would invalidate one another's graph captures.
  int device = 0;
  cudaStream_t stream = nullptr;
  bool use_graphs = true;
  cudaGraphExec_t graph = nullptr;
  std::vector<const void*> graph_key;  // what the captured launches baked in: every buffer address, sizes
  unsigned terrain_generation = 0;
  unsigned numerics_generation = 0;  // NumParams are baked into the graph's launches too

  int multiprocessors = 1;
  unsigned lanes_override = 0;  // LAVA_CUDA_LANES; 0: lanesPerParticle() chooses
  unsigned sweep_lanes_override = 0;  // LAVA_CUDA_SWEEP_LANES; 0: the passes' lanes

  // The persistent step loop (persistent_step.cuh): its own sort buffers and block partials.
  bool cooperative = false;  // the device can launch cooperative kernels
  std::size_t persistent_max = KedadryCordonnier2024Cuda::kPersistentMaxParticles;
  bool last_persistent = false;
  // The step loop on one thread-block cluster (sm_90): up to cluster_max particles, where the device can.
  bool cluster_launch = false;
  std::size_t cluster_max = KedadryCordonnier2024Cuda::kClusterMaxParticles;
  unsigned cluster_blocks[2] = {0, 0};  // the largest cluster of the isothermal and thermal loops (0: not yet read)
  bool last_cluster = false;
  // The launch-per-pass path's Jacobi sweeps on one cluster (clusterSweepsDevice), up to cluster_sweeps_max
  // particles: its largest cluster for that many (0: not yet read; 1: none) and whether the last steps took it.
  std::size_t cluster_sweeps_max = KedadryCordonnier2024Cuda::kClusterSweepsMaxParticles;
  unsigned sweep_blocks = 0;
  bool last_swept_on_cluster = false;
  // The launch-per-pass path's Jacobi sweeps in one cooperative launch over their own grid (gridSweepsDevice):
  // up to grid_sweeps_max particles, where the device holds the grid at once. Blocks an SM holds with rows of
  // grid_sweep_slots slots in shared memory (0: not read for them, or none fit).
  std::size_t grid_sweeps_max = KedadryCordonnier2024Cuda::kGridSweepsMaxParticles;
  unsigned grid_sweep_slots = 0;
  int grid_sweep_per_sm = 0;
  bool last_swept_on_grid = false;
  // The passes fold the step limits in as they find them (Pass::fold); LAVA_CUDA_FOLDED_LIMITS=0: a reduction
  // launched after each pass instead.
  bool folded_limits = true;
  DBuf<unsigned> d_fold_done{&buffers};  // Pass::fold_done
  // LAVA_CUDA_SHARED_STEP=1: a batch's members share the least stable step of any, to compare with their own.
  bool shared_step = false;
  // LAVA_CUDA_BOUNDED_PASSES: 1 always launches the register-bounded builds of the passes, 0 never, -1 (unset) where
  // the launch fills the device (fillsDevice).
  int bounded_passes = -1;
  // Up to this many particles (and kSmallSortCapacity) the launch-per-pass path sorts in one block (smallSortDevice).
  std::size_t small_sort_max = KedadryCordonnier2024Cuda::kSmallSortMaxParticles;
  int persistent_blocks_per_sm[2] = {0, 0};  // occupancy of the isothermal and thermal loops (0: not yet read)
  DBuf<unsigned> d_cursor{&buffers}, d_block_sums{&buffers};
  DBuf<double> d_partials{&buffers};

  // Split forecasts (core/split_solver.hpp): the strips beside this one, and this step's send and ghost slots
  // in sorted order.
  Halo* halo = nullptr;
  DBuf<unsigned> d_send_pos{&buffers}, d_ghost_pos{&buffers};
  DBuf<double> d_halo_send{&buffers}, d_halo_recv{&buffers};
  DBuf<unsigned char> d_flags[2]{DBuf<unsigned char>{&buffers}, DBuf<unsigned char>{&buffers}};  // interior, not
  std::vector<double> h_send, h_recv;
  std::vector<unsigned> h_pos;
  DBuf<unsigned> d_inv{&buffers};  // sorted position of each local slot (the inverse of d_order)

  bool profiling = false;
  std::array<double, kPhaseCount> ms{};
  cudaEvent_t ev[kPhaseCount + 1]{};
  unsigned long long h_pairs = 0;

  explicit Impl(int dev)  // with `dev` current (DeviceScope)
      : device(dev), lanes_override(lanesFromEnvironment()),
        persistent_max(countFromEnvironment("LAVA_CUDA_PERSISTENT_MAX", KedadryCordonnier2024Cuda::kPersistentMaxParticles)) {
    coupling_override = couplingSlotsFromEnvironment();
    sweep_lanes_override = lanesFromEnvironment("LAVA_CUDA_SWEEP_LANES");
    small_sort_max = countFromEnvironment("LAVA_CUDA_SMALL_SORT_MAX", small_sort_max);
    cluster_max = countFromEnvironment("LAVA_CUDA_CLUSTER_MAX", cluster_max);
    cluster_sweeps_max = countFromEnvironment("LAVA_CUDA_CLUSTER_SWEEPS_MAX", cluster_sweeps_max);
    grid_sweeps_max = countFromEnvironment("LAVA_CUDA_GRID_SWEEPS_MAX", grid_sweeps_max);
    folded_limits = switchFromEnvironment("LAVA_CUDA_FOLDED_LIMITS") != 0;
    shared_step = switchFromEnvironment("LAVA_CUDA_SHARED_STEP") == 1;
    bounded_passes = switchFromEnvironment("LAVA_CUDA_BOUNDED_PASSES");
    if (coupling_override >= 0) coupling_slots = static_cast<unsigned>(coupling_override);
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&multiprocessors, cudaDevAttrMultiProcessorCount, dev));
    int coop = 0;
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&coop, cudaDevAttrCooperativeLaunch, dev));
    cooperative = coop != 0;
    int clusters = 0;
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&clusters, cudaDevAttrClusterLaunch, dev));
    cluster_launch = clusters != 0;
    LAVA_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
    d_box.reserve(4, stream);
    d_dtmin.reserve(3, stream);
    d_sum.reserve(1, stream);
    d_grid.reserve(1, stream);
    d_state.reserve(1, stream);
    d_pairs.reserve(1, stream);
    d_nsel.reserve(1, stream);
    d_clongest.reserve(1, stream);
    d_fold_done.reserve(1, stream);
    zero(d_fold_done.p, 1);
    for (auto& e : ev) LAVA_CUDA_CHECK(cudaEventCreate(&e));
    zero(d_pairs.p, 1);
    zero(d_clongest.p, 1);
    const unsigned long long empty[4] = {emptyBoxKey(0), emptyBoxKey(1), emptyBoxKey(2), emptyBoxKey(3)};
    toDevice(d_box.p, empty, 4);
  }
  // Copies in the stream's order. From the host: returns once the (pageable) source is staged. To the host:
  // returns once the copy is done.
  template <class T>
  void toDevice(T* dst, const T* src, std::size_t count) {
    if (count) LAVA_CUDA_CHECK(cudaMemcpyAsync(dst, src, count * sizeof(T), cudaMemcpyHostToDevice, stream));
  }
  template <class T>
  void toHost(T* dst, const T* src, std::size_t count) {
    if (!count) return;
    LAVA_CUDA_CHECK(cudaMemcpyAsync(dst, src, count * sizeof(T), cudaMemcpyDeviceToHost, stream));
    LAVA_CUDA_CHECK(cudaStreamSynchronize(stream));
  }
  template <class T>
  void fill(T* dst, int byte, std::size_t count) {
    if (count) LAVA_CUDA_CHECK(cudaMemsetAsync(dst, byte, count * sizeof(T), stream));
  }
  template <class T>
  void zero(T* dst, std::size_t count) { fill(dst, 0, count); }
  ~Impl() {
    if (graph) cudaGraphExecDestroy(graph);
    if (stream) cudaStreamDestroy(stream);
    for (auto& e : ev)
      if (e) cudaEventDestroy(e);
  }

  void setNumerics(const Numerics& nm) {
    num = nm;
    ++numerics_generation;
    np.support = nm.support;
    np.eta = nm.support / nm.spacing;
    np.quadrature = nm.thickness_quadrature;
    np.min_support = nm.min_support;
    np.max_support = nm.max_support;
    np.mobility = nm.lava.mobility();
    np.sqa = std::sqrt(nm.alpha);
    np.kernel_extent = nm.kernel_extent;
    np.max_green_radius = nm.max_green_radius;
    np.hmin = nm.min_thickness;
    np.cfl = nm.cfl;
    np.diffusion_number = nm.diffusion_number;
    np.relaxation_floor = nm.relaxation_floor;
    np.implicit_gain = nm.implicit_gain;
    np.merge_spacing = nm.merge_spacing;
    np.shifting = nm.shifting;
    np.kernel = nm.kernel;
    np.green = nm.velocity == VelocityModel::Green ? 1 : 0;
    np.rho_g = nm.lava.density * nm.lava.gravity;
    np.density = nm.lava.density;
    np.viscosity = nm.thermal.viscosity;
    np.yield = nm.thermal.yield;
    np.cooling = nm.thermal.cooling;
    applyTiling();
  }
  void applyTiling() {
    ++numerics_generation;
    np.tiles = tiles;
    const bool batch = tiles.members > 1;
    np.member_mobility = batch ? d_member_mobility.p : nullptr;
    np.member_outflow = batch ? d_member_outflow.p : nullptr;
    np.member_steps = batch && !shared_step ? 1 : 0;
  }
  std::size_t members() const { return static_cast<std::size_t>(tiles.members); }
  bool thermal() const { return num.thermal.enabled; }

  /// Threads per particle in the neighbour loops (Lane): the fewest, a power of two up to a warp, that give every
  /// multiprocessor kThreadsPerSm threads. A million particles get one each, as before; the deep crater pond's
  /// few hundred, or a batch of 100 small members, get 8 to 32. n is in the graph key, so a captured graph keeps
  /// the lanes it was captured with.
  static constexpr std::size_t kThreadsPerSm = 1024;
  unsigned lanesPerParticle() const { return lanesFor(n); }
  unsigned lanesFor(std::size_t count) const {
    return lanesFor(count, static_cast<std::size_t>(multiprocessors) * kThreadsPerSm);
  }
  /// Threads per particle of the Jacobi sweeps: the passes' lanes, or fewer where LAVA_CUDA_SWEEP_LANES asks (the
  /// couplings' rows are allocated for the passes' threads). A stored sweep's term is a few loads and a
  /// multiply-add, so where the passes give a particle many lanes, each lane's fixed share (its state, the group's
  /// sums, the write) outweighs its few terms: a batch of 50 members' hour takes 8 lanes for the passes at its
  /// end, and its sweeps on 2 or 4 made the 100 members' hour 11% faster on an H200; the default scene's 1371
  /// particles on 8 or 4 lanes instead of 32 made its 6 h 10% and 14% slower (docs/benchmarks/gpu.md).
  unsigned sweepLanes() const {
    const unsigned lanes = lanesPerParticle();
    return sweep_lanes_override && sweep_lanes_override < lanes ? sweep_lanes_override : lanes;
  }
  /// The fewest lanes that give `count` particles `threads` threads (LAVA_CUDA_LANES where set).
  unsigned lanesFor(std::size_t count, std::size_t threads) const {
    if (lanes_override) return lanes_override;
    unsigned lanes = 1;
    while (lanes < 32 && count * lanes < threads) lanes *= 2;
    return lanes;
  }

  /// Whether a launch of `blocks` gives every multiprocessor kThreadsPerSm threads: such launches take the
  /// register-bounded builds of the passes (interaction_kernels.cuh), unless LAVA_CUDA_BOUNDED_PASSES says.
  bool fillsDevice(unsigned blocks) const {
    if (bounded_passes >= 0) return bounded_passes == 1;
    return static_cast<std::size_t>(blocks) * kBlock >= static_cast<std::size_t>(multiprocessors) * kThreadsPerSm;
  }

  void uploadTerrain(const Terrain& t) {
    const RasterGeometry& g = t.geometry();
    d_z.reserve(g.size(), stream);
    toDevice(d_z.p, t.elevation().data.data(), g.size());
    dterrain.z = d_z.p;
    ++terrain_generation;
    dterrain.cols = g.cols;
    dterrain.rows = g.rows;
    dterrain.x_min = g.x_min;
    dterrain.y_max = g.y_max;
    dterrain.dx = g.dx;
    dterrain.dy = g.dy;
    dterrain.px = t.periodicX();
    dterrain.py = t.periodicY();
    per.x = t.periodicX();
    per.y = t.periodicY();
    per.x_min = g.x_min;
    per.y_min = g.yMin();
    per.lx = g.cols * g.dx;
    per.ly = g.rows * g.dy;
  }

  void reserveParticles(std::size_t m) {
    d_p.reserve(m, n, thermal(), stream);
    d_alt.reserve(m, 0, thermal(), stream);
  }

  void reserveScratch(std::size_t m) {
    for (DBuf<double>* b : {&d_rsu, &d_area, &d_s, &d_cgx, &d_cgy, &d_gsx, &d_gsy, &d_q0x, &d_q0y, &d_dtp, &d_dif, &d_dti})
      b->reserve(m, stream);
    if (num.implicit_gain > 1) {
      for (DBuf<double>* b : {&d_relax[0], &d_relax[1], &d_pgx, &d_pgy}) b->reserve(m, stream);
      if (coupling_slots > 0) {  // a row per (particle, lane) thread of m particles
        const std::size_t threads = m * lanesFor(m);
        d_ccount.reserve(threads, stream);
        d_cdiag.reserve(threads, stream);
        d_cj.reserve(d_ccount.cap * coupling_slots, stream);
        d_ca.reserve(d_ccount.cap * coupling_slots, stream);
      }
    }
    if (thermal()) d_mob.reserve(m, stream);
    if (num.merge_spacing > 0) {
      d_partner.reserve(m, stream);
      d_pdx.reserve(m, stream);
      d_pdy.reserve(m, stream);
    }
    d_conv.reserve(m, stream);
    d_off.reserve(m, stream);
    d_cx.reserve(m, stream);
    d_key.reserve(m, stream);
    d_key_sorted.reserve(m, stream);
    d_order.reserve(m, stream);
    d_iota.reserve(m, stream);
    if (iota_n < m) {
      iotaDevice<<<blocksFor(d_iota.cap), kBlock, 0, stream>>>(d_iota.cap, d_iota.p);
      LAVA_CUDA_LAUNCH_CHECK();
      iota_n = d_iota.cap;
    }
    // Cells: the CPU's bound, 4n + 1024 (per member).
    const double want = 4.0 * static_cast<double>(m) + 1024.0 * tiles.members;
    cap_cells = static_cast<unsigned>(std::min(want, 2.0e9));
    d_cstart.reserve(cap_cells + 1, stream);
    d_cend.reserve(cap_cells + 1, stream);
    // CUB temporary storage: the largest of the calls made with m items.
    std::size_t bytes = 0, b = 0;
    const unsigned bits = bitsFor(cap_cells);
    LAVA_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, b, d_key.p, d_key_sorted.p, d_iota.p, d_order.p,
                                                    static_cast<int>(m), 0, bits));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(nullptr, b, d_p.x.p, d_dtmin.p, static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceReduce::Sum(nullptr, b, d_p.vol.p, d_sum.p, static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, b, d_p.x.p, d_p.alive.p, d_alt.x.p, d_nsel.p,
                                               static_cast<int>(m)));
    bytes = std::max(bytes, b);
    LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(nullptr, b, d_p.alive.p, d_p.alive.p, d_alt.alive.p, d_nsel.p,
                                               static_cast<int>(m)));
    bytes = std::max(bytes, b);
    d_temp.reserve(bytes + 256, stream);
  }

  void mark(int phase) {
    if (profiling) LAVA_CUDA_CHECK(cudaEventRecord(ev[phase], stream));
  }
  void collect(int first, int last) {  // events first..last bound phases first..last-1
    if (!profiling) return;
    LAVA_CUDA_CHECK(cudaEventSynchronize(ev[last]));
    for (int k = first; k < last; ++k) {
      float m = 0;
      LAVA_CUDA_CHECK(cudaEventElapsedTime(&m, ev[k], ev[k + 1]));
      ms[k] += m;
    }
  }
  unsigned long long* pairsPtr() { return profiling ? d_pairs.p : nullptr; }

  GridSpec gridSpec() const {
    GridSpec s;
    s.cell = num.support;
    s.px = per.x;
    s.py = per.y;
    s.x0 = per.x_min;
    s.y0 = per.y_min;
    s.lx = per.lx;
    s.ly = per.ly;
    s.cap = cap_cells;
    s.tiles = tiles;
    return s;
  }

  /// Grid, sort by cell key, gather into sorted order, cell ranges.
  template <bool kThermal>
  void sortStep() {
    if (n <= std::min(small_sort_max, kSmallSortCapacity)) {
      constexpr int kQuarter = kSmallSortThreads / 4;
      const bool quarter = n <= kSmallSortCapacity / 4;
      const auto sort = quarter ? smallSortDevice<kThermal, kQuarter> : smallSortDevice<kThermal, kSmallSortThreads>;
      sort<<<1, quarter ? kQuarter : kSmallSortThreads, 0, stream>>>(n, d_p.arrays(), d_alt.arrays(), gridSpec(),
                                                                    d_grid.p, d_order.p, d_cstart.p, d_cend.p);
      LAVA_CUDA_LAUNCH_CHECK();
      d_p.swap(d_alt);
      return;
    }
    const int m = static_cast<int>(n);
    boxDevice<<<std::clamp(blocksFor(n), 1u, 4u * static_cast<unsigned>(multiprocessors)), kBlock, 0, stream>>>(
        n, d_p.x.p, d_p.y.p, tiles, d_box.p);
    LAVA_CUDA_LAUNCH_CHECK();
    gridSetupDevice<<<1, 1, 0, stream>>>(d_box.p, n, gridSpec(), d_grid.p);
    LAVA_CUDA_LAUNCH_CHECK();
    keysDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.x.p, d_p.y.p, d_p.alive.p, d_grid.p, cap_cells, d_key.p);
    LAVA_CUDA_LAUNCH_CHECK();
    std::size_t bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(d_temp.p, bytes, d_key.p, d_key_sorted.p, d_iota.p, d_order.p,
                                                    m, 0, bitsFor(cap_cells), stream));
    gatherDevice<kThermal><<<blocksFor(n), kBlock, 0, stream>>>(n, d_order.p, d_p.arrays(), d_alt.arrays());
    LAVA_CUDA_LAUNCH_CHECK();
    d_p.swap(d_alt);
    cellStartsDevice<<<blocksFor(cap_cells + 1), kBlock, 0, stream>>>(n, d_key_sorted.p, d_grid.p, d_cstart.p,
                                                                     d_cend.p);
    LAVA_CUDA_LAUNCH_CHECK();
  }

  /// The stored couplings' rows as the buffers now hold them (none on explicit forecasts).
  Couplings couplings() {
    Couplings cp;
    if (num.implicit_gain <= 1 || coupling_slots == 0 || d_ccount.cap == 0) return cp;
    cp.j = d_cj.p;
    cp.a = d_ca.p;
    cp.count = d_ccount.p;
    cp.diag = d_cdiag.p;
    cp.longest = d_clongest.p;
    cp.stride = d_ccount.cap;
    cp.slots = static_cast<unsigned>(std::min(d_cj.cap, d_ca.cap) / d_ccount.cap);
    return cp;
  }
  /// After a batch: rows that did not fit grow the next batch's to the longest of them and a quarter more, for the
  /// supports that keep growing.
  void growCouplings() {
    if (coupling_override >= 0 || num.implicit_gain <= 1) return;
    unsigned longest = 0;
    toHost(&longest, d_clongest.p, 1);
    if (longest > coupling_slots) coupling_slots = std::min(kMaxCouplingSlots, longest + longest / 4);
  }

  Scratch scratch() {
    return {d_rsu.p, d_area.p, d_s.p, d_cgx.p, d_cgy.p, d_gsx.p, d_gsy.p, d_q0x.p, d_q0y.p, d_dtp.p,
            d_dif.p, d_dti.p, d_conv.p, d_mob.p, d_off.p, d_cx.p, d_pgx.p, d_pgy.p};
  }

  /// The step limit `slot` over `in`: each member's, where members take their own steps (resetLimits first),
  /// else the least of all into member 0's slots.
  void reduceMin(const double* in, int slot) {
    if (np.member_steps) {
      memberMinDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, in, d_p.x.p, tiles, d_dtmin.p, slot);
      LAVA_CUDA_LAUNCH_CHECK();
      return;
    }
    std::size_t bytes = d_temp.cap;
    LAVA_CUDA_CHECK(cub::DeviceReduce::Min(d_temp.p, bytes, in, d_dtmin.p + slot, static_cast<int>(n), stream));
  }
  void resetLimits() {
    if (!np.member_steps) return;
    resetLimitsDevice<<<blocksFor(kLimits * members()), kBlock, 0, stream>>>(d_dtmin.p, kLimits * tiles.members);
    LAVA_CUDA_LAUNCH_CHECK();
  }
  /// The step controllers: one thread a member.
  unsigned controllerBlocks() const { return blocksFor(members()); }

  /// What every pass of this step reads, over the current (sorted) arrays.
  Pass pass(StepState* st) {
    Pass c;
    c.n = n;
    c.p = d_p.arrays();
    c.f = scratch();
    c.grid = d_grid.p;
    c.cstart = d_cstart.p;
    c.cend = d_cend.p;
    c.terrain = dterrain;
    c.np = np;
    c.st = st;
    c.pairs = pairsPtr();
    c.lanes = lanesPerParticle();
    c.cp = couplings();
    c.partner = d_partner.p;
    c.pdx = d_pdx.p;
    c.pdy = d_pdy.p;
    return c;
  }

  /// Sort + thickness + gradient (+ the relaxed surface's, on semi-implicit steps) + convolution, with the step
  /// limits reduced into d_dtmin and the semi-implicit decision in `st`; with `control`, the step's controller too.
  /// Folding (folded_limits): the passes fold the limits in and their last blocks run the controllers.
  template <bool kThermal>
  void fields(StepState* st, bool control) {
    mark(kSort);
    sortStep<kThermal>();
    mark(kThickness);
    if (!folded_limits) resetLimits();
    Pass c = pass(st);
    if (folded_limits) {
      c.fold = d_dtmin.p;
      c.fold_done = d_fold_done.p;
    }
    const unsigned grid = blocksFor(n * c.lanes);
    const bool full = fillsDevice(grid);
    (full ? thicknessFullDevice : thicknessDevice)<<<grid, kBlock, 0, stream>>>(c);
    LAVA_CUDA_LAUNCH_CHECK();
    mark(kGradient);
    const auto gradient = full ? gradientFullDevice<kThermal> : gradientDevice<kThermal>;
    gradient<<<grid, kBlock, 0, stream>>>(c, nullptr);
    LAVA_CUDA_LAUNCH_CHECK();
    if (!folded_limits) {
      reduceMin(d_dtp.p, kExplicitLimit);
      reduceMin(d_dti.p, kImplicitLimit);
    }
    mark(kSurface);
    if (!folded_limits) {
      implicitControlDevice<<<controllerBlocks(), kBlock, 0, stream>>>(d_dtmin.p, np, st);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    if (num.implicit_gain > 1) {  // every launch returns at once on a step that does not relax the surface
      double* last = d_relax[(num.implicit_sweeps - 1) % 2].p;  // where every way of sweeping leaves the iterate
      Pass sweep = c;
      sweep.lanes = sweepLanes();
      const unsigned sweep_grid = blocksFor(n * sweep.lanes);
      if (sweepsOnCluster()) {
        clusterSweeps(c, last);
      } else if (sweepsOnGrid(sweep_grid)) {
        gridSweeps(sweep, sweep_grid);
      } else {
        const double* in = nullptr;  // the first sweep starts from the surface itself
        for (int k = 0; k < num.implicit_sweeps; ++k) {
          double* out = d_relax[k % 2].p;
          relaxDevice<<<sweep_grid, kBlock, 0, stream>>>(sweep, in, out);
          LAVA_CUDA_LAUNCH_CHECK();
          in = out;
        }
      }
      gradient<<<grid, kBlock, 0, stream>>>(c, last);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    mark(kConvolution);
    if (!control) c.fold_done = nullptr;
    velocityDevice<kThermal><<<grid, kBlock, 0, stream>>>(c);
    LAVA_CUDA_LAUNCH_CHECK();
    if (folded_limits) return;
    reduceMin(d_dtp.p, kAdvectionLimit);
    if (control) {
      stepControlDevice<<<controllerBlocks(), kBlock, 0, stream>>>(d_dtmin.p, np, st);
      LAVA_CUDA_LAUNCH_CHECK();
    }
  }

  /// One step of the device state machine: fields, dt on the device, advection. No host synchronisation.
  template <bool kThermal>
  void step() {
    fields<kThermal>(d_state.p, true);
    mark(kAdvection);
    const Pass c = pass(d_state.p);
    if (num.merge_spacing > 0) {
      mergeFindDevice<<<blocksFor(n * c.lanes), kBlock, 0, stream>>>(c);
      LAVA_CUDA_LAUNCH_CHECK();
      mergeApplyDevice<<<blocksFor(n), kBlock, 0, stream>>>(c);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    advectDevice<kThermal><<<blocksFor(n), kBlock, 0, stream>>>(c);
    LAVA_CUDA_LAUNCH_CHECK();
    mark(kCompaction);
    collect(kSort, kCompaction);
  }
  void step() { thermal() ? step<true>() : step<false>(); }

  /// A CUDA graph of two steps (two, so that the gather's buffer swaps bring d_p back to where the capture
  /// found it), captured again whenever the particle count, a buffer or the terrain changed. Replaying it costs
  /// one launch instead of about twenty per step, which is what bounds small forecasts (the default scene has
  /// a few hundred particles).
  void ensureGraph() {
    std::vector<const void*> key = buffers.addresses();
    for (std::size_t v : {n, static_cast<std::size_t>(terrain_generation), static_cast<std::size_t>(numerics_generation)})
      key.push_back(reinterpret_cast<const void*>(v));
    if (graph && key == graph_key) return;
    if (graph) LAVA_CUDA_CHECK(cudaGraphExecDestroy(graph));
    graph = nullptr;
    cudaGraph_t g = nullptr;
    LAVA_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
    step();
    step();
    LAVA_CUDA_CHECK(cudaStreamEndCapture(stream, &g));
    LAVA_CUDA_CHECK(cudaGraphInstantiate(&graph, g, 0));
    LAVA_CUDA_CHECK(cudaGraphDestroy(g));
    graph_key = key;
  }

  /// `count` steps in one cooperative launch (the persistent loop), rounded up to even as the graph path.
  template <bool kThermal>
  void persistentSteps(std::size_t count) {
    int& per_sm = persistent_blocks_per_sm[kThermal ? 1 : 0];
    if (!per_sm)
      LAVA_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, persistentStepsDevice<kThermal>, kBlock, 0));
    if (per_sm < 1) throw std::runtime_error("cuda: the persistent step loop does not fit on a multiprocessor");
    const Pass c = pass(d_state.p);
    const unsigned want = blocksFor(std::max<std::size_t>(1, n * c.lanes));
    const unsigned blocks = std::min<unsigned>(want, static_cast<unsigned>(per_sm * multiprocessors));
    reservePersistent(blocks);
    Persistent a = stepLoopArgs(c, count);
    void* args[] = {&a};
    LAVA_CUDA_CHECK(cudaLaunchCooperativeKernel(reinterpret_cast<const void*>(&persistentStepsDevice<kThermal>),
                                                dim3(blocks), dim3(kBlock), args, 0, stream));
    LAVA_CUDA_LAUNCH_CHECK();
    // An even step count gathers back into the set it started from: d_p is current again.
  }
  /// `count` steps in one launch of one cluster of blocks, the largest the device co-schedules (at most 16). The
  /// lanes fill the cluster's threads (fewer than the whole device's), so they differ from the other paths' unless
  /// LAVA_CUDA_LANES fixes them.
  template <bool kThermal>
  void clusterSteps(std::size_t count) {
    const void* kernel = reinterpret_cast<const void*>(&clusterStepsDevice<kThermal>);
    unsigned& blocks = cluster_blocks[kThermal ? 1 : 0];
    if (!blocks) {
      blocks = largestCluster(kernel, 0);
      if (!blocks) throw std::runtime_error("cuda: the step loop's cluster does not fit on this device");
    }
    Pass c = pass(d_state.p);
    c.lanes = lanesFor(n, static_cast<std::size_t>(blocks) * kClusterBlock);
    reservePersistent(blocks);
    Persistent a = stepLoopArgs(c, count);
    void* args[] = {&a};
    launchCluster(kernel, blocks, 0, args);
  }
  /// The most blocks of kClusterBlock threads and `smem` bytes of dynamic shared memory each that the device
  /// co-schedules as one cluster of `kernel`, at most 16 (0: none). Non-portable sizes (over 8) are allowed.
  static unsigned largestCluster(const void* kernel, std::size_t smem) {
    LAVA_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeNonPortableClusterSizeAllowed, 1));
    cudaLaunchConfig_t cfg = {};
    cfg.gridDim = dim3(16);
    cfg.blockDim = dim3(kClusterBlock);
    cfg.dynamicSmemBytes = smem;
    int most = 0;
    LAVA_CUDA_CHECK(cudaOccupancyMaxPotentialClusterSize(&most, kernel, &cfg));
    return static_cast<unsigned>(std::clamp(most, 0, 16));
  }
  /// One launch of `kernel` as one cluster of `blocks` blocks of kClusterBlock threads on the stream.
  void launchCluster(const void* kernel, unsigned blocks, std::size_t smem, void** args) {
    cudaLaunchAttribute attr[1];
    attr[0].id = cudaLaunchAttributeClusterDimension;
    attr[0].val.clusterDim.x = blocks;
    attr[0].val.clusterDim.y = 1;
    attr[0].val.clusterDim.z = 1;
    launchEx(kernel, blocks, kClusterBlock, smem, args, attr);
  }
  /// One launch of `kernel` on the stream with one launch attribute (capturable into a graph).
  void launchEx(const void* kernel, unsigned blocks, unsigned threads, std::size_t smem, void** args,
                cudaLaunchAttribute* attr) {
    cudaLaunchConfig_t cfg = {};
    cfg.gridDim = dim3(blocks);
    cfg.blockDim = dim3(threads);
    cfg.dynamicSmemBytes = smem;
    cfg.stream = stream;
    cfg.attrs = attr;
    cfg.numAttrs = 1;
    LAVA_CUDA_CHECK(cudaLaunchKernelExC(&cfg, kernel, args));
    LAVA_CUDA_LAUNCH_CHECK();
  }
  /// The sweeps' cluster for up to cluster_sweeps_max particles, read once, outside any graph capture: the largest
  /// the device co-schedules (at most 16 blocks) with their shared memory, 3 doubles a particle.
  void prepareClusterSweeps() {
    if (sweep_blocks || !cluster_launch || cluster_sweeps_max == 0) return;
    sweep_blocks = 1;
    int optin = 0;
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&optin, cudaDevAttrMaxSharedMemoryPerBlockOptin, device));
    cluster_sweeps_max = std::min(cluster_sweeps_max, static_cast<std::size_t>(optin) / sweepBytesPerParticle());
    if (cluster_sweeps_max == 0) return;
    const void* kernel = reinterpret_cast<const void*>(&clusterSweepsDevice);
    const std::size_t bytes = cluster_sweeps_max * sweepBytesPerParticle();
    LAVA_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(bytes)));
    sweep_blocks = std::max(1u, largestCluster(kernel, bytes));
  }
  static constexpr std::size_t sweepBytesPerParticle() { return 3 * sizeof(double); }
  bool sweepsOnCluster() const {
    return sweep_blocks > 1 && n > 0 && n <= cluster_sweeps_max && num.implicit_sweeps > 0;
  }
  /// The step's Jacobi sweeps in one launch of one cluster (clusterSweepsDevice), the last into `out`, with the
  /// lanes that fill the cluster's threads (LAVA_CUDA_LANES where set, as everywhere).
  void clusterSweeps(Pass c, double* out) {
    c.lanes = lanesFor(n, static_cast<std::size_t>(sweep_blocks) * kClusterBlock);
    int sweeps = num.implicit_sweeps;
    void* args[] = {&c, &sweeps, &out};
    launchCluster(reinterpret_cast<const void*>(&clusterSweepsDevice), sweep_blocks, n * sweepBytesPerParticle(), args);
  }
  /// Reads, outside any graph capture, how many blocks of gridSweepsDevice an SM holds with the rows the couplings
  /// now have, and lets the kernel take their shared memory.
  void prepareGridSweeps() {
    const Couplings cp = couplings();
    if (!cooperative || grid_sweeps_max == 0 || (grid_sweep_per_sm && cp.slots == grid_sweep_slots)) return;
    const void* kernel = reinterpret_cast<const void*>(&gridSweepsDevice);
    const std::size_t bytes = gridSweepBytes(cp.slots);
    int optin = 0;
    LAVA_CUDA_CHECK(cudaDeviceGetAttribute(&optin, cudaDevAttrMaxSharedMemoryPerBlockOptin, device));
    grid_sweep_slots = cp.slots;
    grid_sweep_per_sm = 0;
    if (bytes > static_cast<std::size_t>(optin)) return;
    // The device's most, not this solver's: the attribute is the kernel's, shared by every solver on the device.
    LAVA_CUDA_CHECK(cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, optin));
    LAVA_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&grid_sweep_per_sm, kernel, kBlock, bytes));
  }
  /// Whether the sweeps of a pass over `blocks` blocks run as one cooperative launch: the device holds them all at
  /// once with their rows (prepareGridSweeps read it for the rows the couplings now have).
  bool sweepsOnGrid(unsigned blocks) {
    return cooperative && n <= grid_sweeps_max && num.implicit_gain > 1 && num.implicit_sweeps > 1 &&
           couplings().slots == grid_sweep_slots &&
           blocks <= static_cast<unsigned>(grid_sweep_per_sm) * static_cast<unsigned>(multiprocessors);
  }
  /// The step's Jacobi sweeps in one cooperative launch of `blocks` blocks (gridSweepsDevice), sweep k into
  /// d_relax[k % 2] as the launches.
  void gridSweeps(Pass c, unsigned blocks) {
    int sweeps = num.implicit_sweeps;
    double* even = d_relax[0].p;
    double* odd = d_relax[1].p;
    void* args[] = {&c, &sweeps, &even, &odd};
    cudaLaunchAttribute attr[1];
    attr[0].id = cudaLaunchAttributeCooperative;
    attr[0].val.cooperative = 1;
    launchEx(reinterpret_cast<const void*>(&gridSweepsDevice), blocks, kBlock, gridSweepBytes(c.cp.slots), args, attr);
  }
  /// The step loop's arguments for `count` steps (rounded up to even, as the graph path) over the pass `c`.
  Persistent stepLoopArgs(const Pass& c, std::size_t count) {
    Persistent a = persistentArgs(c);
    a.dt_min = d_dtmin.p;
    a.relax[0] = d_relax[0].p;
    a.relax[1] = d_relax[1].p;
    a.sweeps = num.implicit_gain > 1 ? num.implicit_sweeps : 0;
    a.merge = num.merge_spacing > 0;
    a.steps = static_cast<unsigned>((count + 1) & ~static_cast<std::size_t>(1));
    return a;
  }
  /// The persistent loop's sort buffers for `blocks` blocks (never within a graph capture: they allocate).
  void reservePersistent(unsigned blocks) {
    d_partials.reserve(4 * static_cast<std::size_t>(blocks), stream);
    d_block_sums.reserve(blocks, stream);
    d_cursor.reserve(static_cast<std::size_t>(cap_cells) + 2, stream);
  }
  /// The persistent loop's sort over the pass `c` (set 0: d_p) into d_alt (set 1), in the buffers reserved.
  Persistent persistentArgs(const Pass& c) {
    Persistent a;
    a.pass[0] = c;
    a.pass[1] = c;
    a.pass[1].p = d_alt.arrays();
    a.pass[0].pairs = a.pass[1].pairs = nullptr;
    a.spec = gridSpec();
    a.grid = d_grid.p;
    a.cstart = d_cstart.p;
    a.cend = d_cend.p;
    a.key = d_key.p;
    a.order = d_order.p;
    a.cursor = d_cursor.p;
    a.block_sums = d_block_sums.p;
    a.partials = d_partials.p;
    return a;
  }
  // The device loops keep one step state: a batch takes the graph path.
  bool persistentPath() const { return cooperative && !profiling && n <= persistent_max && tiles.members == 1; }
  bool clusterPath() const { return cluster_launch && !profiling && n <= cluster_max && tiles.members == 1; }

  /// `count` steps (rounded up to even when replaying the graph: steps past t_target do nothing).
  void steps(std::size_t count) {
    last_cluster = clusterPath();
    last_persistent = !last_cluster && persistentPath();
    prepareClusterSweeps();
    prepareGridSweeps();
    last_swept_on_cluster = !last_cluster && !last_persistent && sweepsOnCluster();
    last_swept_on_grid = !last_cluster && !last_persistent && !last_swept_on_cluster &&
                         sweepsOnGrid(blocksFor(n * sweepLanes()));
    if (last_cluster) {
      thermal() ? clusterSteps<true>(count) : clusterSteps<false>(count);
      return;
    }
    if (last_persistent) {
      thermal() ? persistentSteps<true>(count) : persistentSteps<false>(count);
      return;
    }
#ifdef LAVA_CUDA_SYNC_CHECK
    const bool graphs = false;  // a synchronising launch check cannot be captured
#else
    const bool graphs = use_graphs && !profiling;
#endif
    if (!graphs) {
      for (std::size_t k = 0; k < count; ++k) step();
      return;
    }
    ensureGraph();
    for (std::size_t k = 0; k < count; k += 2) LAVA_CUDA_CHECK(cudaGraphLaunch(graph, stream));
  }

  /// Removes dead particles (cub::DeviceSelect::Flagged) and returns the survivors' count (synchronises).
  void compact() {
    if (n == 0) return;
    const int m = static_cast<int>(n);
    Arrays a = d_p.arrays(), b = d_alt.arrays();
    double* src[] = {a.x, a.y, a.vol, a.h, a.ux, a.uy, a.rs, a.T};
    double* dst[] = {b.x, b.y, b.vol, b.h, b.ux, b.uy, b.rs, b.T};
    for (int k = 0; k < (thermal() ? 8 : 7); ++k) {
      std::size_t bytes = d_temp.cap;
      LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(d_temp.p, bytes, src[k], a.alive, dst[k], d_nsel.p, m, stream));
    }
    int kept = 0;
    toHost(&kept, d_nsel.p, 1);
    fill(b.alive, 1, d_alt.alive.cap);
    d_p.swap(d_alt);
    n = static_cast<std::size_t>(kept);
  }

  /// Member 0's state (the only one without a batch).
  StepState hostState() {
    StepState s{};
    toHost(&s, d_state.p, 1);
    return s;
  }
  std::vector<StepState> hostStates() {
    std::vector<StepState> s(members());
    toHost(s.data(), d_state.p, s.size());
    return s;
  }
  /// `s` as every member's state.
  void putState(const StepState& s) { putStates(std::vector<StepState>(members(), s)); }
  void putStates(const std::vector<StepState>& s) { toDevice(d_state.p, s.data(), s.size()); }

  /// The CPU's removeOutflow: flag, count into the outflow, compact.
  void removeOutflow() {
    if (n == 0) return;
    StepState s{};
    s.outflow = h_outflow;
    s.t = t;
    s.t_target = t;
    putState(s);
    validateDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.arrays(), dterrain, np, d_state.p);
    LAVA_CUDA_LAUNCH_CHECK();
    reserveScratch(n);
    compact();
    h_outflow = hostState().outflow;
  }

  static constexpr int kFields = ParticleSet::kFields;  // x, y, vol, h, ux, uy, rs, T (thermal only)
  static void fieldsOf(Arrays a, double* f[kFields]) {
    double* v[kFields] = {a.x, a.y, a.vol, a.h, a.ux, a.uy, a.rs, a.T};
    std::copy(v, v + kFields, f);
  }
  int fieldCount() const { return thermal() ? kFields : kFields - 1; }

  /// Slots [from, from + count) of `src` into the host set `ps`, whose storage is reused.
  void downloadRange(Arrays src, std::size_t from, std::size_t count, ParticleSet& ps) {
    ps.T.clear();
    if (thermal()) ps.T.resize(count);
    ps.resize(count);
    double* d[kFields];
    fieldsOf(src, d);
    const auto h = ps.fields();
    for (int k = 0; k < fieldCount(); ++k) toHost(h[k]->data(), d[k] + from, count);
  }
  /// Host particles [from, from + count) of `ps` into slots [at, at + count) of `dst`, alive; fields missing from
  /// `ps` start at zero, temperatures at eruption.
  void uploadRange(const ParticleSet& ps, std::size_t from, std::size_t count, Arrays dst, std::size_t at) {
    double* d[kFields];
    fieldsOf(dst, d);
    const auto h = ps.fields();
    std::vector<double> v;
    for (int k = 0; k < fieldCount(); ++k) {
      const std::vector<double>& src = *h[k];
      const double fill_value = k == kFields - 1 ? num.thermal.eruption_temperature : 0.0;
      v.assign(count, fill_value);
      for (std::size_t i = 0; i < count && from + i < src.size(); ++i) v[i] = src[from + i];
      toDevice(d[k] + at, v.data(), count);
    }
    fill(dst.alive + at, 1, count);
  }
  /// The host copy of the particles, in slot order.
  void download(ParticleSet& ps) { downloadRange(d_p.arrays(), 0, n, ps); }
  /// Replaces the particles by `ps`, all alive; the step controller's memory stays.
  void upload(const ParticleSet& ps) {
    const std::size_t m = ps.x.size();
    n = 0;
    reserveParticles(std::max<std::size_t>(m, 1));
    uploadRange(ps, 0, m, d_p.arrays(), 0);
    n = m;
  }

  /// The start of a strip's step (Halo::beginStep): interior particles stay on the device; the others (near an
  /// edge, or leaving) go through the host's exchange and come back with the ghosts. The local slots are then
  /// [left ghosts][interior][the other own particles][right ghosts]; `first`, `last` bound the own ones, and
  /// `slot_shift` maps the halo's slots (counted without the interior) onto them.
  void haloBegin(std::size_t& first, std::size_t& last) {
    const Halo::Bounds b = halo->bounds();
    std::size_t interior = 0;
    ParticleSet edge;
    if (n > 0) {
      reserveScratch(n);
      d_flags[0].reserve(n, stream);
      d_flags[1].reserve(n, stream);
      interiorFlagsDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_p.x.p, b.lo + b.width, b.hi - b.width,
                                                               d_flags[0].p, d_flags[1].p);
      LAVA_CUDA_LAUNCH_CHECK();
      double* src[kFields];
      double* dst[kFields];
      fieldsOf(d_p.arrays(), src);
      fieldsOf(d_alt.arrays(), dst);
      int count[2] = {0, 0};
      for (int side = 0; side < 2; ++side) {  // interior first, then the rest after it, both in slot order
        for (int k = 0; k < fieldCount(); ++k) {
          std::size_t bytes = d_temp.cap;
          LAVA_CUDA_CHECK(cub::DeviceSelect::Flagged(d_temp.p, bytes, src[k], d_flags[side].p,
                                                     dst[k] + (side ? interior : 0), d_nsel.p, static_cast<int>(n), stream));
        }
        toHost(&count[side], d_nsel.p, 1);
        if (side == 0) interior = static_cast<std::size_t>(count[0]);
      }
      downloadRange(d_alt.arrays(), interior, static_cast<std::size_t>(count[1]), edge);
      d_p.swap(d_alt);  // the interior is d_p[0, interior)
    }
    std::size_t f = 0, l = 0;
    halo->beginStep(edge, f, l);
    const std::size_t m = interior + edge.size();
    n = interior;
    reserveParticles(std::max<std::size_t>(m, 1));  // keeps the interior
    Arrays from = d_p.arrays(), to = d_alt.arrays();
    double* src[kFields];
    double* dst[kFields];
    fieldsOf(from, src);
    fieldsOf(to, dst);
    for (int k = 0; k < fieldCount(); ++k)
      if (interior)
        LAVA_CUDA_CHECK(cudaMemcpyAsync(dst[k] + f, src[k], interior * sizeof(double), cudaMemcpyDeviceToDevice, stream));
    fill(to.alive + f, 1, interior);
    uploadRange(edge, 0, f, to, 0);
    uploadRange(edge, f, edge.size() - f, to, f + interior);
    d_p.swap(d_alt);
    n = m;
    first = f;
    last = interior + l;
    slot_shift_at = f;
    slot_shift = interior;
  }
  std::size_t slot_shift_at = 0, slot_shift = 0;  // halo slot s is local slot s + (s >= slot_shift_at ? shift : 0)

  /// The sorted positions of the halo's slots `slots` (counted without the interior), into `to`: shifted past
  /// the interior here, mapped through d_inv on the device (only the O(boundary) slots cross the bus).
  void sortedPositions(const std::vector<std::uint32_t>& slots, DBuf<unsigned>& to) {
    h_pos.resize(slots.size());
    for (std::size_t k = 0; k < slots.size(); ++k) h_pos[k] = slots[k] + (slots[k] >= slot_shift_at ? slot_shift : 0);
    to.reserve(std::max<std::size_t>(h_pos.size(), 1), stream);
    toDevice(to.p, h_pos.data(), h_pos.size());
    if (h_pos.empty()) return;
    sortedSlotsDevice<<<blocksFor(h_pos.size()), kBlock, 0, stream>>>(h_pos.size(), d_inv.p, to.p);
    LAVA_CUDA_LAUNCH_CHECK();
  }

  /// Ghosts take their owners' values of `f` (halo.hpp): one pack, copy, exchange, copy and unpack.
  void haloExchange(const HaloFields& f) {
    const std::size_t ns = halo->sendSlots().size(), ng = halo->ghostSlots().size(), nf = f.count;
    h_send.resize(nf * ns);
    h_recv.resize(nf * ng);
    if (n > 0 && ns > 0) {
      d_halo_send.reserve(nf * ns, stream);
      haloPackDevice<<<blocksFor(ns), kBlock, 0, stream>>>(ns, d_send_pos.p, f, d_halo_send.p);
      LAVA_CUDA_LAUNCH_CHECK();
      toHost(h_send.data(), d_halo_send.p, nf * ns);
    }
    halo->exchangePacked(f.count, h_send.data(), h_recv.data());
    if (n > 0 && ng > 0) {
      d_halo_recv.reserve(nf * ng, stream);
      toDevice(d_halo_recv.p, h_recv.data(), nf * ng);
      haloUnpackDevice<<<blocksFor(ng), kBlock, 0, stream>>>(ng, d_ghost_pos.p, f, d_halo_recv.p);
      LAVA_CUDA_LAUNCH_CHECK();
    }
  }

  /// The step limit in d_dtmin[slot] reduced over `in` and then over all strips, back on the device.
  double haloMin(const double* in, int slot) {
    double v = kInf;
    if (n > 0) {
      reduceMin(in, slot);
      toHost(&v, d_dtmin.p + slot, 1);
    }
    v = halo->min(v);
    toDevice(d_dtmin.p + slot, &v, 1);
    return v;
  }

  /// One step of a strip of a split forecast: the launch-per-pass step with the halo's meeting points between
  /// the passes, and the step controller on the host (`hs`), where the limits of all strips meet. An empty strip
  /// launches nothing but meets the others all the same.
  template <bool kThermal>
  void haloStep(StepState& hs) {
    std::size_t first = 0, last = 0;
    haloBegin(first, last);
    reserveScratch(std::max<std::size_t>(n, 1));
    hs.active = 0;
    putState(hs);
    if (n > 0) {
      sortStep<kThermal>();
      d_inv.reserve(n, stream);
      inverseOrderDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_order.p, d_inv.p);
      LAVA_CUDA_LAUNCH_CHECK();
      sortedPositions(halo->sendSlots(), d_send_pos);
      sortedPositions(halo->ghostSlots(), d_ghost_pos);
    }
    Pass c = pass(d_state.p);
    c.rank = d_order.p;
    const unsigned grid = blocksFor(std::max<std::size_t>(n, 1) * c.lanes);
    auto launch = [&](auto kernel, auto... args) {
      if (n == 0) return;
      kernel<<<grid, kBlock, 0, stream>>>(c, args...);
      LAVA_CUDA_LAUNCH_CHECK();
    };
    HaloFields thickness, gradient, flux;
    thickness.add(d_rsu.p);
    thickness.add(d_area.p);
    thickness.add(d_s.p);
    gradient.add(d_dif.p);
    flux.add(d_q0x.p);
    flux.add(d_q0y.p);
    flux.addRecord(d_conv.p);
    for (int k = 0; k < flux.count; ++k) gradient.add(flux.base[k], flux.stride[k], flux.word[k]);

    const bool full = fillsDevice(grid);
    launch(full ? thicknessFullDevice : thicknessDevice);
    haloExchange(thickness);
    const auto gradientPass = full ? gradientFullDevice<kThermal> : gradientDevice<kThermal>;
    launch(gradientPass, static_cast<const double*>(nullptr));
    haloExchange(gradient);
    const auto maskGhosts = [&](double* a, double* b) {
      if (n == 0) return;
      maskGhostLimitsDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_order.p, static_cast<unsigned>(first),
                                                                 static_cast<unsigned>(last), a, b);
      LAVA_CUDA_LAUNCH_CHECK();
    };
    maskGhosts(d_dtp.p, d_dti.p);
    double lim[3];
    lim[kExplicitLimit] = haloMin(d_dtp.p, kExplicitLimit);
    lim[kImplicitLimit] = haloMin(d_dti.p, kImplicitLimit);
    implicitControl(lim, np, &hs);
    putState(hs);
    if (hs.solve) {
      const double* in = nullptr;
      for (int k = 0; k < num.implicit_sweeps; ++k) {
        double* out = d_relax[k % 2].p;
        launch(relaxDevice, in, out);
        HaloFields sweep;
        sweep.add(out);
        haloExchange(sweep);
        in = out;
      }
      launch(gradientPass, in);
      haloExchange(flux);
    }
    launch(velocityDevice<kThermal>);
    maskGhosts(d_dtp.p, nullptr);
    lim[kAdvectionLimit] = haloMin(d_dtp.p, kAdvectionLimit);
    stepControl(lim, np, &hs);
    putState(hs);
    if (n == 0) return;
    if (hs.active && num.merge_spacing > 0) {
      mergeFindDevice<<<blocksFor(n * c.lanes), kBlock, 0, stream>>>(c);
      LAVA_CUDA_LAUNCH_CHECK();
      mergeApplyDevice<<<blocksFor(n), kBlock, 0, stream>>>(c);
      LAVA_CUDA_LAUNCH_CHECK();
    }
    dropGhostsDevice<<<blocksFor(n), kBlock, 0, stream>>>(n, d_order.p, static_cast<unsigned>(first),
                                                           static_cast<unsigned>(last), d_p.alive.p);
    LAVA_CUDA_LAUNCH_CHECK();
    advectDevice<kThermal><<<blocksFor(n), kBlock, 0, stream>>>(c);
    LAVA_CUDA_LAUNCH_CHECK();
    compact();
    hs.outflow = hostState().outflow;
    growCouplings();
  }

  /// advance() of a strip: one host-driven step after another (the limits of all strips meet on the host).
  StepStats haloAdvance(double t_target) {
    removeOutflow();
    StepState hs{};
    hs.t = t;
    hs.t_target = t_target;
    hs.dt_min = kInf;
    hs.dt_max = 0.0;
    hs.outflow = h_outflow;
    hs.dt_prev = dt_prev[0];
    while (hs.t < t_target) {
      thermal() ? haloStep<true>(hs) : haloStep<false>(hs);
      if (hs.error) throw std::runtime_error("solver: non-positive or NaN time step at t = " + std::to_string(hs.error_t));
    }
    t = hs.t;
    h_outflow = hs.outflow;
    dt_prev[0] = hs.dt_prev;
    StepStats st;
    st.steps = static_cast<std::size_t>(hs.steps);
    st.dt_min = hs.dt_min == kInf ? 0.0 : hs.dt_min;
    st.dt_max = hs.dt_max;
    return st;
  }
};

// ================================================================== public API ==============================
bool cudaDeviceUsable(std::string* why) {
  static int cached = -1;
  static std::string cached_why;
  if (cached < 0) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess) {
      cached = 0;
      cached_why = std::string("cudaGetDeviceCount failed: error ") + std::to_string(static_cast<int>(e)) + " " +
                   cudaGetErrorName(e) + " (" + cudaGetErrorString(e) + ")";
      cudaGetLastError();
    } else if (count == 0) {
      cached = 0;
      cached_why = "no CUDA device";
    } else {
      // A kernel of this build must run on device 0 (catches architectures the build has no code for).
      int* d = nullptr;
      int h = 0;
      cudaError_t r = cudaMalloc(&d, sizeof(int));
      if (r == cudaSuccess) {
        probeDevice<<<1, 1>>>(d);
        r = cudaGetLastError();
        if (r == cudaSuccess) r = cudaMemcpy(&h, d, sizeof(int), cudaMemcpyDeviceToHost);
        cudaFree(d);
      }
      if (r != cudaSuccess || h != 42) {
        cached = 0;
        cached_why = std::string("a CUDA device is present but a probe kernel failed: ") + cudaGetErrorName(r) +
                     " (" + cudaGetErrorString(r) + ")";
        cudaGetLastError();
      } else {
        cached = 1;
        cudaDeviceProp prop{};
        if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess) cached_why = prop.name;
      }
    }
  }
  if (why) *why = cached_why;
  return cached == 1;
}

std::unique_ptr<Solver> makeCudaSolver(const Numerics& num, std::shared_ptr<const Terrain> terrain) {
  return std::make_unique<KedadryCordonnier2024Cuda>(num, std::move(terrain));
}

std::shared_ptr<SolverBatch> makeCudaTiledBatch(int members, const Numerics& num, int device) {
  return makeTiledBatch(members, num, [device](const Numerics& n, std::shared_ptr<const Terrain> t) {
    return std::make_unique<KedadryCordonnier2024Cuda>(n, std::move(t), device);
  }, "cuda");
}

int cudaDeviceCount() {
  int count = 0;
  if (!cudaDeviceUsable(nullptr) || cudaGetDeviceCount(&count) != cudaSuccess) return 0;
  return count;
}

KedadryCordonnier2024Cuda::KedadryCordonnier2024Cuda(const Numerics& num, std::shared_ptr<const Terrain> terrain,
                                                     int device)
    : TiledSolver(num), terrain_(std::move(terrain)) {
  if (!terrain_) throw std::invalid_argument("KedadryCordonnier2024Cuda: no terrain");
  const DeviceScope scope(device);
  d_ = std::make_unique<Impl>(device);
  d_->setNumerics(num);
  d_->uploadTerrain(*terrain_);
}

KedadryCordonnier2024Cuda::~KedadryCordonnier2024Cuda() {
  const DeviceScope scope(d_->device);  // the buffers and stream are freed on their own device
  d_.reset();
}

void KedadryCordonnier2024Cuda::setTerrain(std::shared_ptr<const Terrain> terrain) {
  const DeviceScope scope(d_->device);
  terrain_ = std::move(terrain);
  d_->uploadTerrain(*terrain_);
  d_->removeOutflow();
}

void KedadryCordonnier2024Cuda::addParticles(const std::vector<Vec2>& pos, const std::vector<double>& vol,
                                             double temperature) {
  const DeviceScope scope(d_->device);
  const std::size_t add = std::min(pos.size(), vol.size());
  if (add == 0) return;
  Impl& d = *d_;
  const std::size_t n0 = d.n, n1 = n0 + add;
  d.reserveParticles(n1);
  std::vector<double> hx(add), hy(add);
  for (std::size_t i = 0; i < add; ++i) {
    hx[i] = pos[i].x;
    hy[i] = pos[i].y;
  }
  d.toDevice(d.d_p.x.p + n0, hx.data(), add);
  d.toDevice(d.d_p.y.p + n0, hy.data(), add);
  d.toDevice(d.d_p.vol.p + n0, vol.data(), add);
  for (double* p : {d.d_p.h.p, d.d_p.ux.p, d.d_p.uy.p, d.d_p.rs.p}) d.zero(p + n0, add);
  d.fill(d.d_p.alive.p + n0, 1, add);
  if (d.thermal()) {
    const std::vector<double> hT(add, std::isnan(temperature) ? num_.thermal.eruption_temperature : temperature);
    d.toDevice(d.d_p.T.p + n0, hT.data(), add);
  }
  d.n = n1;
}

void KedadryCordonnier2024Cuda::setParticles(const ParticleSet& ps) {
  const DeviceScope scope(d_->device);
  d_->upload(ps);
  d_->dt_prev.assign(d_->members(), 0.0);
}

ParticleSet KedadryCordonnier2024Cuda::particles() const {
  const DeviceScope scope(d_->device);
  ParticleSet ps;
  d_->download(ps);
  return ps;
}

void KedadryCordonnier2024Cuda::copyParticles(ParticleSet& out) const {
  const DeviceScope scope(d_->device);
  d_->download(out);
}

void KedadryCordonnier2024Cuda::setHalo(Halo* halo) {
  if (halo && d_->tiles.members > 1) throw std::logic_error("cuda: a batched ensemble cannot be a strip of a split forecast");
  d_->halo = halo;
}

std::size_t KedadryCordonnier2024Cuda::size() const { return d_->n; }
double KedadryCordonnier2024Cuda::time() const { return d_->t; }
void KedadryCordonnier2024Cuda::setTime(double t) { d_->t = t; }
double KedadryCordonnier2024Cuda::outflowVolume() const { return d_->h_outflow; }
void KedadryCordonnier2024Cuda::setOutflowVolume(double v) { d_->h_outflow = v; }

double KedadryCordonnier2024Cuda::residentVolume() const {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return 0.0;
  d.reserveScratch(d.n);
  std::size_t bytes = d.d_temp.cap;
  LAVA_CUDA_CHECK(
      cub::DeviceReduce::Sum(d.d_temp.p, bytes, d.d_p.vol.p, d.d_sum.p, static_cast<int>(d.n), d.stream));
  double s = 0.0;
  d.toHost(&s, d.d_sum.p, 1);
  return s;
}

double KedadryCordonnier2024Cuda::computeFields() {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return kInf;
  d.reserveScratch(d.n);
  d.prepareClusterSweeps();
  StepState s{};  // no target: the fields of a step of any length, as the CPU's computeFields()
  s.t = d.t;
  s.t_target = kInf;
  s.outflow = d.h_outflow;
  s.dt_prev = d.dt_prev[0];
  d.putState(s);
  d.thermal() ? d.fields<true>(d.d_state.p, false) : d.fields<false>(d.d_state.p, false);
  d.mark(kAdvection);
  d.collect(kSort, kAdvection);
  double lim[3];
  d.toHost(lim, d.d_dtmin.p, 3);
  s = d.hostState();
  if (d.num.implicit_gain > 1) d.dt_prev[0] = std::min(s.dt_free, lim[kAdvectionLimit]);
  return std::min(s.solve ? s.dt_solve : lim[kExplicitLimit], lim[kAdvectionLimit]);
}

StepStats KedadryCordonnier2024Cuda::advance(double t_target) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.halo) return d.haloAdvance(t_target);
  StepStats st;
  st.dt_min = kInf;
  d.removeOutflow();
  if (!(d.t < t_target) || d.n == 0) {  // with no particles the CPU takes one step of the whole remainder
    st.steps = d.t < t_target ? 1 : 0;
    st.dt_min = 0.0;
    d.t = std::max(d.t, t_target);
    d.member_stats.assign(d.members(), st);
    return st;
  }
  // One state per member of a batch; each steps on its own to t_target, and the batch is there when the last is.
  std::vector<StepState> s(d.members());
  for (std::size_t m = 0; m < s.size(); ++m) {
    s[m].t = d.t;
    s[m].t_target = t_target;
    s[m].dt_min = kInf;
    s[m].dt_max = 0.0;
    s[m].outflow = m == 0 ? d.h_outflow : 0.0;  // the total is the sum of the members'
    s[m].dt_prev = d.dt_prev[m];
  }
  d.putStates(s);
  std::size_t batch = 4, extra_steps = 0;
  if (d.dt_last > 0) batch = static_cast<std::size_t>(std::ceil((t_target - d.t) / d.dt_last * 1.05)) + 1;
  for (;;) {
    batch = std::clamp<std::size_t>(batch, 1, 128);
    d.reserveScratch(d.n);
    d.steps(batch);
    d.mark(kCompaction);
    d.compact();  // synchronises
    d.mark(kPhaseCount);
    d.collect(kCompaction, kPhaseCount);
    s = d.hostStates();
    d.growCouplings();
    // The next batch: the most steps any unfinished member needs at its last step. Steps past t_target are
    // wasted work, one batch too few costs only a host round trip.
    double t_least = kInf, outflow = 0.0;
    std::size_t next = 0;
    for (std::size_t m = 0; m < s.size(); ++m) {
      if (s[m].error) throw std::runtime_error("solver: non-positive or NaN time step at t = " + std::to_string(s[m].error_t));
      t_least = std::min(t_least, s[m].t);
      outflow += s[m].outflow;
      d.dt_prev[m] = s[m].dt_prev;
      if (s[m].t < t_target && s[m].steps > 0 && s[m].dt > 0)
        next = std::max(next, static_cast<std::size_t>(std::ceil((t_target - s[m].t) / s[m].dt)) + 1);
    }
    d.t = t_least;
    d.h_outflow = outflow;
    if (!(t_least < t_target)) break;
    if (d.n == 0) {  // everything left the map: the remainder in one step, as the CPU
      extra_steps = 1;
      d.t = t_target;
      break;
    }
    batch = next > 0 ? next : 4;
  }
  d.member_stats.assign(s.size(), StepStats{});
  for (std::size_t m = 0; m < s.size(); ++m) {
    StepStats& ms = d.member_stats[m];
    ms.steps = static_cast<std::size_t>(s[m].steps) + extra_steps;
    ms.dt_min = s[m].dt_min == kInf ? 0.0 : s[m].dt_min;
    ms.dt_max = s[m].dt_max;
    st.steps = std::max(st.steps, ms.steps);
    if (ms.dt_max > 0) st.dt_min = std::min(st.dt_min, ms.dt_min);
    st.dt_max = std::max(st.dt_max, ms.dt_max);
  }
  if (st.dt_min == kInf) st.dt_min = 0.0;
  if (st.dt_max > 0) d.dt_last = st.dt_max;
  return st;
}

std::vector<double> KedadryCordonnier2024Cuda::clearance(const std::vector<Vec2>& points, double radius) const {
  const DeviceScope scope(d_->device);
  // Brute force on the device over all particles for the few query points (vent sites): no grid to build, and
  // only the answers cross the bus. Same distances as the CPU's grid query (minimum image on periodic axes).
  std::vector<double> out(points.size(), kInf);
  Impl& d = *d_;
  if (d.n == 0 || points.empty()) return out;
  const std::size_t nq = points.size();
  std::vector<double> hq(2 * nq);
  for (std::size_t q = 0; q < nq; ++q) {
    hq[q] = points[q].x;
    hq[nq + q] = points[q].y;
  }
  std::vector<unsigned long long> best(nq);
  const double inf = kInf;
  unsigned long long inf_bits;
  std::memcpy(&inf_bits, &inf, sizeof inf);
  std::fill(best.begin(), best.end(), inf_bits);
  DBuf<double> d_q;
  DBuf<unsigned long long> d_best;
  d_q.reserve(2 * nq, d.stream);
  d_best.reserve(nq, d.stream);
  d.toDevice(d_q.p, hq.data(), 2 * nq);
  d.toDevice(d_best.p, best.data(), nq);
  clearanceDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.x.p, d.d_p.y.p, d_q.p, d_q.p + nq, static_cast<int>(nq),
                                              radius, d.per.x, d.per.y, d.per.lx, d.per.ly, d_best.p);
  LAVA_CUDA_LAUNCH_CHECK();
  d.toHost(best.data(), d_best.p, nq);
  for (std::size_t q = 0; q < nq; ++q) {
    double r2;
    std::memcpy(&r2, &best[q], sizeof r2);
    out[q] = std::sqrt(r2);
  }
  return out;
}

void KedadryCordonnier2024Cuda::setMembers(int members, double x0, double stride) {
  const DeviceScope scope(d_->device);
  if (members < 1 || (members > 1 && !(stride > 0)))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMembers: members >= 1 and stride > 0");
  if (members > 1 && (terrain_->periodicX() || terrain_->periodicY()))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMembers: tiles need a terrain without periodic axes");
  Impl& d = *d_;
  d.tiles = {x0, members > 1 ? stride : 0.0, members};
  const std::size_t m = static_cast<std::size_t>(members);
  d.d_member_mobility.reserve(m, d.stream);
  d.d_member_outflow.reserve(m, d.stream);
  d.d_member_volume.reserve(m, d.stream);
  d.d_member_count.reserve(m, d.stream);
  d.d_state.reserve(m, d.stream);
  d.d_dtmin.reserve(kLimits * m, d.stream);
  d.dt_prev.assign(m, 0.0);
  setMemberMobility(std::vector<double>(m, 1.0));
  d.zero(d.d_member_outflow.p, m);
  d.applyTiling();
}

void KedadryCordonnier2024Cuda::setMemberMobility(const std::vector<double>& factor) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (factor.size() != static_cast<std::size_t>(d.tiles.members))
    throw std::invalid_argument("KedadryCordonnier2024Cuda::setMemberMobility: one factor per member");
  d.toDevice(d.d_member_mobility.p, factor.data(), factor.size());
}

KedadryCordonnier2024Cuda::MemberTotals KedadryCordonnier2024Cuda::memberTotals() const {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  const std::size_t m = static_cast<std::size_t>(d.tiles.members);
  MemberTotals t;
  t.count.assign(m, 0);
  t.outflow.assign(m, 0.0);
  t.resident.assign(m, 0.0);
  t.steps = d.member_stats;
  if (m == 1) {
    t.count[0] = d.n;
    t.outflow[0] = d.h_outflow;
    t.resident[0] = residentVolume();
    return t;
  }
  d.zero(d.d_member_count.p, m);
  d.zero(d.d_member_volume.p, m);
  if (d.n) {
    memberTotalsDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.arrays(), d.tiles, d.d_member_count.p,
                                                                 d.d_member_volume.p);
    LAVA_CUDA_LAUNCH_CHECK();
  }
  std::vector<unsigned> c(m);
  d.toHost(c.data(), d.d_member_count.p, m);
  d.toHost(t.resident.data(), d.d_member_volume.p, m);
  d.toHost(t.outflow.data(), d.d_member_outflow.p, m);
  std::copy(c.begin(), c.end(), t.count.begin());
  return t;
}

void KedadryCordonnier2024Cuda::dropMember(int member) {
  const DeviceScope scope(d_->device);
  Impl& d = *d_;
  if (d.n == 0) return;
  dropMemberDevice<<<blocksFor(d.n), kBlock, 0, d.stream>>>(d.n, d.d_p.arrays(), d.tiles, member);
  LAVA_CUDA_LAUNCH_CHECK();
  d.reserveScratch(d.n);
  d.compact();
}

const char* KedadryCordonnier2024Cuda::phaseName(int phase) {
  static const char* names[] = {"sort", "thickness", "gradient", "surface", "convolution", "advection", "compaction"};
  return phase >= 0 && phase < kPhaseCount ? names[phase] : "?";
}

void KedadryCordonnier2024Cuda::setProfiling(bool on) { d_->profiling = on; }
void KedadryCordonnier2024Cuda::numericsChanged() {
  const DeviceScope scope(d_->device);
  d_->setNumerics(num_);
}
void KedadryCordonnier2024Cuda::setGraphs(bool on) { d_->use_graphs = on; }
void KedadryCordonnier2024Cuda::setPersistentMaxParticles(std::size_t n) { d_->persistent_max = n; }
bool KedadryCordonnier2024Cuda::lastAdvancePersistent() const { return d_->last_persistent; }
bool KedadryCordonnier2024Cuda::lastAdvanceCluster() const { return d_->last_cluster; }
bool KedadryCordonnier2024Cuda::lastAdvanceSweptOnCluster() const { return d_->last_swept_on_cluster; }
bool KedadryCordonnier2024Cuda::lastAdvanceSweptOnGrid() const { return d_->last_swept_on_grid; }
unsigned KedadryCordonnier2024Cuda::couplingSlots() const { return d_->coupling_slots; }

std::array<double, KedadryCordonnier2024Cuda::kPhaseCount> KedadryCordonnier2024Cuda::phaseMilliseconds() const {
  return d_->ms;
}

std::uint64_t KedadryCordonnier2024Cuda::pairInteractions() const {
  const DeviceScope scope(d_->device);
  unsigned long long v = 0;
  d_->toHost(&v, d_->d_pairs.p, 1);
  return v;
}

void KedadryCordonnier2024Cuda::resetProfile() {
  const DeviceScope scope(d_->device);
  d_->ms.fill(0.0);
  d_->zero(d_->d_pairs.p, 1);
}

std::string KedadryCordonnier2024Cuda::deviceName() const {
  cudaDeviceProp prop{};
  LAVA_CUDA_CHECK(cudaGetDeviceProperties(&prop, d_->device));
  return prop.name;
}

}  // namespace lava
