// The default scene (Mount St Helens crater, 50 m3/s for 6 h, config/scenes/st_helens.yaml) forecast with each
// backend in the same run: wall time, particles, steps, speed-up over real time, and how far the GPU's rasters
// lie from the CPU's. Reads the bundled ESRI ASCII copy of the DEM, so it needs neither GDAL nor ROS (the GPU
// machine has neither). A benchmark: it prints what it measured and asserts nothing.
//
//   lava_scene_bench [--duration S] [--spacing M] [--max-kernel-ratio R] [--implicit-gain G (1: explicit)]
//                    [--merge-ratio R (0: no merging)] [--reference-thickness H]
//                    [--backends cuda,cpu] [--dem FILE.asc] [--profile]
//                    [--ensemble N [--ensemble-threads K] [--ensemble-streams] [--ensemble-only] [--ensemble-host]
//                    [--gpus G] [--batches K]]
// --ensemble N: after each backend's deterministic run, an ensemble of N members of the same scene (rate 20%,
// viscosity 0.2 in log10, vent position 30 m, DEM noise 1 m over 90 m): its wall time and members per second.
// CUDA members run as one batch, or with --ensemble-streams each on its own solver and stream, K at once (0: one
// per core). --ensemble-only skips the deterministic runs. --gpus G spreads a batch over G GPUs (0: every usable
// one; ensemble.gpus), its members dealt by cost; --batches K runs K batches on each GPU (0: automatic;
// ensemble.batches_per_gpu). --profile times the CUDA run's phases with events (no graphs, a host wait per step,
// so its wall time is not the benchmark's) and prints ms per step by phase and pairs per step.
// --ensemble-host: the ensemble's batch on a stand-in whose particles stay where they erupted and which takes no
// steps, on any machine: what a batch of N members costs the host beyond its steps (the members' releases,
// samples and rounds).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/solver_batch.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"
#ifdef LAVA_HAVE_CUDA
#include "lava_forecast/cuda/cuda_solver.hpp"
#endif

using namespace lava;

namespace {

struct Result {
  std::string backend;
  ForecastSummary summary;
  ForecastFields fields;
};

/// The default scene's vent and lava (config/scenes/st_helens.yaml), built in code: the YAML reader is in the
/// GDAL-side I/O library.
struct Overrides {  // 0 (or below): the scene's default
  double spacing = 0, kernel_ratio = 0, implicit_gain = 0, merge_ratio = -1, reference_thickness = 0;
};

Scene defaultScene(double duration, const Overrides& o, Backend backend) {
  Scene s;
  s.lava.density = 2600.0;
  s.lava.viscosity = 1000.0;
  s.duration = duration;
  s.vents.push_back({"crater_floor", {562650.0, 5116370.0}, RateSchedule::constant(50.0, 0.0, 21600.0)});
  s.solver.backend = backend;
  s.solver.particle_spacing = o.spacing;
  s.solver.reference_thickness = o.reference_thickness;
  if (o.kernel_ratio > 0) s.solver.max_kernel_ratio = o.kernel_ratio;
  if (o.implicit_gain > 0) s.solver.implicit_gain = o.implicit_gain;
  if (o.merge_ratio >= 0) s.solver.merge_ratio = o.merge_ratio;
  s.output.arrival_threshold = 0.1;
  return s;
}

/// A TiledSolver that keeps its particles still and takes no steps (--ensemble-host).
class StillTiles final : public TiledSolver {
 public:
  StillTiles(const Numerics& num, std::shared_ptr<const Terrain> t) : TiledSolver(num), terrain_(std::move(t)) {}
  const char* name() const override { return "still"; }
  void setTerrain(std::shared_ptr<const Terrain> t) override { terrain_ = std::move(t); }
  void addParticles(const std::vector<Vec2>& pos, const std::vector<double>& vol, double) override {
    for (std::size_t i = 0; i < pos.size() && i < vol.size(); ++i) p_.push(pos[i].x, pos[i].y, vol[i]);
  }
  void setParticles(const ParticleSet& p) override { p_ = p; }
  ParticleSet particles() const override { return p_; }
  void copyParticles(ParticleSet& out) const override { out = p_; }
  std::size_t size() const override { return p_.size(); }
  double time() const override { return t_; }
  void setTime(double t) override { t_ = t; }
  StepStats advance(double t) override {
    ++rounds_;
    t_ = t;
    return {1, 1.0, 1.0};
  }
  double residentVolume() const override { return p_.totalVolume(); }
  double outflowVolume() const override { return 0.0; }
  void setOutflowVolume(double) override {}
  std::vector<double> clearance(const std::vector<Vec2>& q, double r) const override {
    std::vector<double> out(q.size(), std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < q.size(); ++k)
      for (std::size_t i = 0; i < p_.size(); ++i) {
        const double d = std::hypot(q[k].x - p_.x[i], q[k].y - p_.y[i]);
        if (d < r) out[k] = std::min(out[k], d);
      }
    return out;
  }
  void setMembers(int members, double x0, double stride) override {
    members_ = members;
    x0_ = x0;
    stride_ = stride;
  }
  void setMemberMobility(const std::vector<double>&) override {}
  MemberTotals memberTotals() const override {
    MemberTotals m;
    m.count.assign(members_, 0);
    m.resident.assign(members_, 0.0);
    m.outflow.assign(members_, 0.0);
    for (std::size_t i = 0; i < p_.size(); ++i) {
      const int k = std::clamp(static_cast<int>(std::floor((p_.x[i] - x0_) / stride_)), 0, members_ - 1);
      ++m.count[k];
      m.resident[k] += p_.volume[i];
    }
    return m;
  }
  void dropMember(int) override {}
  long rounds() const { return rounds_; }

 private:
  std::shared_ptr<const Terrain> terrain_;
  ParticleSet p_;
  double t_ = 0.0, x0_ = 0.0, stride_ = 1.0;
  int members_ = 1;
  long rounds_ = 0;
};

double maxAbsDiff(const Grid<float>& a, const Grid<float>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const double d = std::abs(double(a.data[i]) - double(b.data[i]));
    if (std::isfinite(d)) m = std::max(m, d);
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 21600.0;
  Overrides o;
  int members = 0, ensemble_threads = 0, gpus = 0, batches = 0;
  bool ensemble_only = false, batch = true, profile = false, host_only = false;
  std::string backends = "cuda,cpu";
  std::string dem = std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.asc";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--duration") && i + 1 < argc) duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--spacing") && i + 1 < argc) o.spacing = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--max-kernel-ratio") && i + 1 < argc) o.kernel_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--merge-ratio") && i + 1 < argc) o.merge_ratio = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--reference-thickness") && i + 1 < argc) o.reference_thickness = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--backends") && i + 1 < argc) backends = argv[++i];
    else if (!std::strcmp(argv[i], "--implicit-gain") && i + 1 < argc) o.implicit_gain = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--dem") && i + 1 < argc) dem = argv[++i];
    else if (!std::strcmp(argv[i], "--ensemble") && i + 1 < argc) members = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--ensemble-threads") && i + 1 < argc) ensemble_threads = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--ensemble-only")) ensemble_only = true;
    else if (!std::strcmp(argv[i], "--profile")) profile = true;
    else if (!std::strcmp(argv[i], "--ensemble-streams")) batch = false;
    else if (!std::strcmp(argv[i], "--ensemble-host")) host_only = true;
    else if (!std::strcmp(argv[i], "--gpus") && i + 1 < argc) gpus = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--batches") && i + 1 < argc) batches = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--duration S] [--spacing M] [--max-kernel-ratio R] [--implicit-gain G] [--merge-ratio R] "
                   "[--reference-thickness H] [--backends cuda,cpu] "
                   "[--dem FILE.asc] [--profile] [--ensemble N [--ensemble-threads K] [--ensemble-streams] [--ensemble-only] [--ensemble-host] [--gpus G] [--batches K]]\n",
                   argv[0]);
      return 2;
    }
  }
  auto terrain = std::make_shared<const Terrain>(readAsciiGrid(dem));
  std::vector<Result> results;
  std::stringstream list(backends);
  std::string name;
  while (std::getline(list, name, ',')) {
    const Backend b = name == "cuda" ? Backend::Cuda : Backend::Cpu;
    std::string why;
    if (b == Backend::Cuda && !cudaAvailable(&why)) {
      std::printf("# cuda: skipped (%s)\n", why.c_str());
      continue;
    }
    ForecastDriver d(terrain, defaultScene(duration, o, b));
    const Numerics& nm = d.summary().numerics;
    std::printf("# %s: spacing %.2f m, particle volume %.4g m3, support %.2f m, Green support cap %.2f m, relaxation "
                "floor %.3g s, merge spacing %.2f m\n", d.solver().name(), nm.spacing, nm.particle_volume, nm.support,
                nm.max_green_radius, nm.relaxation_floor, nm.merge_spacing);
    std::fflush(stdout);
    if (!ensemble_only) {
#ifdef LAVA_HAVE_CUDA
      auto* cuda = profile ? dynamic_cast<KedadryCordonnier2024Cuda*>(&d.solver()) : nullptr;
      if (cuda) cuda->setProfiling(true);
#endif
      d.run(duration, [](const Progress& p) {
        std::printf("#   sim %7.0f s  particles %zu  speed %.0fx\n", p.sim_time, p.particles, p.speedup());
        std::fflush(stdout);
      }, 30.0);
      results.push_back({d.solver().name(), d.summary(), d.fields()});
#ifdef LAVA_HAVE_CUDA
      if (cuda) {
        const double steps = std::max<double>(1.0, static_cast<double>(d.summary().steps));
        std::printf("# %s profile, ms per step:", cuda->deviceName().c_str());
        const auto ms = cuda->phaseMilliseconds();
        for (int k = 0; k < KedadryCordonnier2024Cuda::kPhaseCount; ++k)
          std::printf(" %s %.4f", KedadryCordonnier2024Cuda::phaseName(k), ms[k] / steps);
        std::printf("; neighbour pairs per step %.0f\n", static_cast<double>(cuda->pairInteractions()) / steps);
      }
#endif
    }
    if (members > 0) {
      Scene es = defaultScene(duration, o, b);
      es.ensemble.members = members;
      es.ensemble.threads = ensemble_threads;
      es.ensemble.batch = batch;
      es.ensemble.gpus = gpus;
      es.ensemble.batches_per_gpu = batches;
      es.ensemble.viscosity_log10_stddev = 0.2;
      es.ensemble.vent_position_stddev = 30.0;
      es.ensemble.dem_noise_amplitude = 1.0;
      es.ensemble.dem_noise_correlation = 90.0;
      es.vents[0].rate_stddev = 10.0;
      const ForecastDriver base(terrain, es);
      const auto t0 = std::chrono::steady_clock::now();
      auto since = [&t0]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
      std::mutex mu;
      double last = 0.0;
      std::shared_ptr<SolverBatch> still;
      const StillTiles* tiles = nullptr;
      if (host_only)
        still = makeTiledBatch(members, base.solver().numerics(), [&tiles](const Numerics& n, std::shared_ptr<const Terrain> t) {
          auto s = std::make_unique<StillTiles>(n, std::move(t));
          tiles = s.get();
          return s;
        }, "still");
      const EnsembleResult e = runEnsemble(base, duration, [&](int done, int total) {
        std::printf("#   ensemble: %d / %d members at %.1f s\n", done, total, since());
        std::fflush(stdout);
      }, [&](const Progress& p) {  // every 20 s of wall time, one member's: batched members keep one time
        std::lock_guard<std::mutex> lk(mu);
        if (since() - last < 20.0) return;
        last = since();
        std::printf("#   ensemble at %.0f s: a member at sim %.0f s, %zu particles\n", last, p.sim_time, p.particles);
        std::fflush(stdout);
      }, still);
      if (tiles)
        std::printf("# still batch of %d members: %ld rounds, %.3f ms of host time a round, %.1f us a member and round\n",
                    members, tiles->rounds(), 1e3 * e.wall_time / std::max(1L, tiles->rounds()),
                    1e6 * e.wall_time / std::max(1L, tiles->rounds()) / members);
      std::size_t steps = 0, steps_max = 0;
      for (const ForecastSummary& m : e.summaries) {
        steps += m.steps;
        steps_max = std::max(steps_max, m.steps);
      }
      std::printf("# %s ensemble steps: %zu in all, %zu in the longest member\n", d.solver().name(), steps,
                  steps_max);
      double p50_cells = 0;
      for (float p : e.fields.inundation_probability.data) p50_cells += p >= 0.5f ? 1 : 0;
      std::printf("# %s ensemble (%s): %d members, %d at once, seed %llu: wall %.2f s (%.2f members/s, %.0fx real time "
                  "per member), P50 inundated area %.4f km2\n", d.solver().name(), e.batched ? "batched" : "threads", members,
                  e.threads,
                  static_cast<unsigned long long>(e.seed), e.wall_time, members / e.wall_time,
                  members * duration / e.wall_time, p50_cells * terrain->geometry().cellArea() * 1e-6);
      std::fflush(stdout);
    }
  }
  std::printf("\n| backend | sim [s] | wall [s] | speed-up | particles | steps | steps/s | dt min..max [s] | erupted [m3] |"
              " volume error | inundated [km2] | max h [m] |\n|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|\n");
  for (const Result& r : results) {
    const ForecastSummary& s = r.summary;
    std::printf("| %s | %.0f | %.2f | %.0f | %zu | %zu | %.0f | %.3g..%.3g | %.6g | %.1e | %.4f | %.2f |\n",
                r.backend.c_str(), s.sim_time, s.wall_time, s.sim_time / s.wall_time, s.particles, s.steps,
                s.steps / s.wall_time, s.dt_min, s.dt_max, s.budget.erupted, s.budget.relativeError(),
                s.inundated_area * 1e-6, s.max_thickness);
  }
  if (results.size() == 2) {
    const Result &a = results[0], &b = results[1];
    std::printf("\n%s vs %s: max |thickness diff| %.3f m, max |max-thickness diff| %.3f m, inundated area ratio "
                "%.4f, resident volume ratio %.9f\n", a.backend.c_str(), b.backend.c_str(),
                maxAbsDiff(a.fields.thickness, b.fields.thickness),
                maxAbsDiff(a.fields.max_thickness, b.fields.max_thickness),
                a.summary.inundated_area / b.summary.inundated_area,
                a.summary.budget.resident / b.summary.budget.resident);
  }
  return 0;
}
