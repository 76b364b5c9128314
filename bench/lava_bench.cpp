// Throughput of the solver backends: particle-steps per second on a flat plane and on a steep cone,
// GPU and CPU in the same run, with the GPU's time per step split by phase (cudaEvents, in a separate profiled
// pass so the timed pass carries no extra synchronisation). A benchmark, not a test: prints a markdown table.
//
//   lava_bench [--sizes 1e4,1e5,1e6,4e6] [--gpu-steps 20] [--cpu-steps 3] [--cpu-max 1e5] [--thermal]
//              [--strips 2,4]
// --thermal runs every world with the thermal terms on (exponential viscosity, Dragoni yield strength, cooling),
// to measure what they cost per step. --strips adds rows of each world split over that many CUDA strips
// (core/split_solver.hpp), one per GPU round the usable ones: the split forecast's throughput against one GPU.
//
// Builds without GDAL or ROS; without CUDA it runs the CPU rows and prints 'skipped' for the GPU.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"
#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/split_solver.hpp"
#include "lava_forecast/core/terrain.hpp"
#ifdef LAVA_HAVE_CUDA
#include "lava_forecast/cuda/cuda_solver.hpp"
#endif
#ifdef _OPENMP
#include <omp.h>
#endif

using namespace lava;

namespace {

struct World {
  std::string name;
  std::shared_ptr<Terrain> terrain;
  Numerics num;
  std::vector<Vec2> pos;
  std::vector<double> vol;
};

/// N particles of spacing 1 m and thickness 1 m: a square patch on a flat plane, or a disc around the summit of
/// a cone of slope 0.4 (22 degrees), on a 2 m DEM with 100 m of margin.
World makeWorld(const std::string& kind, std::size_t n, bool thermal) {
  World w;
  w.name = kind;
  const double a = 1.0, h = 1.0;
  const double side = std::ceil(std::sqrt(static_cast<double>(n)));
  const double half = 0.5 * side * a + 100.0;
  const double dx = 2.0;
  const int cells = static_cast<int>(std::ceil(2 * half / dx));
  Grid<double> g;
  g.geo.cols = g.geo.rows = cells;
  g.geo.dx = g.geo.dy = dx;
  g.geo.x_min = -half;
  g.geo.y_max = -half + cells * dx;
  g.data.resize(g.geo.size());
  const bool cone = kind == "cone";
  for (int r = 0; r < cells; ++r)
    for (int c = 0; c < cells; ++c) {
      const double x = g.geo.cellCentreX(c), y = g.geo.cellCentreY(r);
      g.at(c, r) = cone ? 2000.0 - 0.4 * std::hypot(x, y) : 0.0;
    }
  w.terrain = std::make_shared<Terrain>(std::move(g));
  Scene s;
  s.lava.viscosity = 1000.0;
  s.duration = 1.0;
  s.solver.particle_spacing = a;
  s.solver.reference_thickness = h;
  if (thermal) {
    s.thermal.enabled = true;
    s.thermal.viscosity.law = rheology::ViscosityLaw::Exponential;
    s.thermal.viscosity.mu0 = s.lava.viscosity;
    s.thermal.yield.law = rheology::YieldLaw::Dragoni;
  }
  w.num = deriveNumerics(s, *w.terrain);
  // Particles: lattice over the patch (flat) or the disc of the same area (cone), exactly n of them.
  const double rd = std::sqrt(static_cast<double>(n) / M_PI) * a;
  const int m = static_cast<int>(std::ceil((cone ? rd : 0.5 * side) / a)) + 1;
  for (int j = -m; j <= m && w.pos.size() < n; ++j)
    for (int i = -m; i <= m && w.pos.size() < n; ++i) {
      const double x = (i + 0.5) * a, y = (j + 0.5) * a;
      if (cone ? std::hypot(x, y) > rd : (std::abs(x) > 0.5 * side || std::abs(y) > 0.5 * side)) continue;
      w.pos.push_back({x, y});
      w.vol.push_back(h * a * a);
    }
  return w;
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Row {
  std::string scene, backend;
  std::size_t n = 0, steps = 0;
  double ms_per_step = 0, ms_per_step_launched = 0, psps = 0, pairs_per_step = 0;
  double ms_per_step_graph = 0, ms_per_step_persistent = 0;  // GPU: each step loop forced
  bool persistent = false;                                    // GPU: the loop the solver chose
  std::vector<double> phase_ms;  // per step
  std::string note;
};

/// Runs about `steps` steps: the target time is steps x the stable step of the first evaluation.
template <class S>
std::pair<std::size_t, double> timeSteps(S& s, int steps, double dt0, void (*sync)()) {
  const double target = s.time() + steps * dt0 * 0.999;
  sync();
  const double t0 = now();
  const StepStats st = s.advance(target);
  sync();
  return {st.steps, now() - t0};
}

void noSync() {}

std::vector<double> parseList(const char* s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> sizes = {1e4, 1e5, 1e6, 4e6};
  std::vector<double> strips;
  int gpu_steps = 20, cpu_steps = 3;
  double cpu_max = 1e5;
  bool thermal = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) sizes = parseList(argv[++i]);
    else if (!std::strcmp(argv[i], "--gpu-steps") && i + 1 < argc) gpu_steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--cpu-steps") && i + 1 < argc) cpu_steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--cpu-max") && i + 1 < argc) cpu_max = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--thermal")) thermal = true;
    else if (!std::strcmp(argv[i], "--strips") && i + 1 < argc) strips = parseList(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--sizes 1e4,1e5,...] [--gpu-steps K] [--cpu-steps K] [--cpu-max N] [--thermal] [--strips 2,4]\n",
                   argv[0]);
      return 2;
    }
  }
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::string why;
  const bool gpu = cudaAvailable(&why);
  std::printf("# lava_bench: GPU %s; CPU backend with %d OpenMP threads; %s\n",
              gpu ? why.c_str() : ("none: " + why).c_str(), threads, thermal ? "thermal terms on" : "isothermal");

  std::vector<Row> rows;
  for (const std::string kind : {"flat", "cone"}) {
    for (double nd : sizes) {
      const std::size_t n = static_cast<std::size_t>(nd);
      const World w = makeWorld(kind, n, thermal);
      double dt_gpu = 0;
      // ---- GPU
      Row g;
      g.scene = kind;
      g.backend = "cuda";
      g.n = w.pos.size();
#ifdef LAVA_HAVE_CUDA
      if (gpu) {
        try {
          KedadryCordonnier2024Cuda s(w.num, w.terrain);
          s.addParticles(w.pos, w.vol);
          for (int k = 0; k < 3; ++k) dt_gpu = s.computeFields();  // warm-up, supports settle
          const auto [steps, secs] = timeSteps(s, gpu_steps, dt_gpu, noSync);  // advance() ends synchronised
          g.steps = steps;
          g.ms_per_step = 1e3 * secs / std::max<std::size_t>(steps, 1);
          g.psps = static_cast<double>(g.n) * steps / secs;
          g.persistent = s.lastAdvancePersistent();
          auto forced = [&](std::size_t persistent_max) {  // the same steps on one loop
            s.setPersistentMaxParticles(persistent_max);
            const auto [fsteps, fsecs] = timeSteps(s, gpu_steps, dt_gpu, noSync);
            return 1e3 * fsecs / std::max<std::size_t>(fsteps, 1);
          };
          g.ms_per_step_graph = forced(0);
          g.ms_per_step_persistent = forced(~std::size_t(0));
          s.setPersistentMaxParticles(0);
          s.setGraphs(false);  // the same steps launched one by one: what the CUDA graph saves
          const auto [lsteps, lsecs] = timeSteps(s, gpu_steps, dt_gpu, noSync);
          g.ms_per_step_launched = 1e3 * lsecs / std::max<std::size_t>(lsteps, 1);
          s.setGraphs(true);
          // Profiled pass: phase split and pair count.
          s.setProfiling(true);
          s.resetProfile();
          const double dt1 = s.computeFields();
          s.resetProfile();
          const auto [psteps, psecs] = timeSteps(s, std::max(2, gpu_steps / 2), dt1, noSync);
          (void)psecs;
          const auto ms = s.phaseMilliseconds();
          for (double v : ms) g.phase_ms.push_back(v / std::max<std::size_t>(psteps, 1));
          g.pairs_per_step = static_cast<double>(s.pairInteractions()) / std::max<std::size_t>(psteps, 1);
          g.note = s.deviceName();
        } catch (const std::exception& e) {
          g.note = std::string("failed: ") + e.what();
        }
      } else {
        g.note = "skipped (" + why + ")";
      }
#else
      g.note = "skipped (no CUDA in this build)";
#endif
      rows.push_back(g);
#ifdef LAVA_HAVE_CUDA
      // ---- GPU, split into strips
      for (double sd : strips) {
        Row r;
        r.scene = kind;
        r.n = w.pos.size();
        const int k = static_cast<int>(sd);
        r.backend = "cuda/" + std::to_string(k);
        if (!gpu || k < 1) continue;
        try {
          const int gpus = std::max(1, cudaDeviceCount());
          SplitSolver s(k, w.num, w.terrain, makeStripMaker(Backend::Cuda));
          s.addParticles(w.pos, w.vol);
          s.advance(std::max(dt_gpu, 1e-6));  // places the edges, supports settle
          const auto [steps, secs] = timeSteps(s, gpu_steps, dt_gpu > 0 ? dt_gpu : 1e-3, noSync);
          r.steps = steps;
          r.ms_per_step = 1e3 * secs / std::max<std::size_t>(steps, 1);
          r.psps = static_cast<double>(r.n) * steps / secs;
          std::string sizes;
          for (std::size_t c : s.stripSizes()) sizes += (sizes.empty() ? "" : "/") + std::to_string(c);
          r.note = std::to_string(k) + " strips on " + std::to_string(std::min(k, gpus)) + " GPU(s), " + sizes;
        } catch (const std::exception& e) {
          r.note = std::string("failed: ") + e.what();
        }
        rows.push_back(r);
      }
#endif
      // ---- CPU
      Row c;
      c.scene = kind;
      c.backend = "cpu";
      c.n = w.pos.size();
      if (nd <= cpu_max) {
        KedadryCordonnier2024Cpu s(w.num, w.terrain);
        s.addParticles(w.pos, w.vol);
        double dt = 0;
        for (int k = 0; k < 3; ++k) dt = s.computeFields();
        const auto [steps, secs] = timeSteps(s, cpu_steps, dt, noSync);
        c.steps = steps;
        c.ms_per_step = 1e3 * secs / std::max<std::size_t>(steps, 1);
        c.psps = static_cast<double>(c.n) * steps / secs;
        c.pairs_per_step = g.pairs_per_step;  // the same loops visit the same pairs (GPU count)
        if (dt_gpu > 0) {
          char buf[96];
          std::snprintf(buf, sizeof buf, "first stable dt cpu/gpu = %.12f", dt / dt_gpu);
          c.note = buf;
        }
      } else {
        c.note = "skipped (N > --cpu-max)";
      }
      rows.push_back(c);
      std::fflush(stdout);
    }
  }

  std::printf("\n| scene | N | backend | steps | ms/step | ms/step graph | ms/step persistent | ms/step no graph | "
              "particle-steps/s | interactions/step | interactions/s |"
              " sort | thickness | gradient | surface | convolution | advection | compaction | note |\n");
  std::printf("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  auto cell = [](double ms) { return ms > 0 ? std::to_string(ms).substr(0, 6) : std::string(); };
  for (const Row& r : rows) {
    if (r.steps == 0) {
      std::printf("| %s | %zu | %s | skipped | | | | | | | | | | | | | | | %s |\n", r.scene.c_str(), r.n,
                  r.backend.c_str(), r.note.c_str());
      continue;
    }
    std::printf("| %s | %zu | %s | %zu | %.3f%s | %s | %s | %s | %.3g | %.3g | %.3g |", r.scene.c_str(), r.n,
                r.backend.c_str(), r.steps, r.ms_per_step, r.backend == "cuda" ? (r.persistent ? " (p)" : " (g)") : "",
                cell(r.ms_per_step_graph).c_str(), cell(r.ms_per_step_persistent).c_str(),
                cell(r.ms_per_step_launched).c_str(),
                r.psps, r.pairs_per_step,
                r.pairs_per_step > 0 ? r.pairs_per_step / (r.ms_per_step * 1e-3) : 0.0);
    for (int k = 0; k < 7; ++k) {
      if (k < static_cast<int>(r.phase_ms.size())) std::printf(" %.3f |", r.phase_ms[k]);
      else std::printf(" |");
    }
    std::printf(" %s |\n", r.note.c_str());
  }
  std::printf("\nms/step: with the step loop the solver chose, (p) persistent or (g) graph replay; the graph and "
              "persistent columns force one loop, no graph launches each pass (src/cuda/persistent_step.cuh).\n");
  std::printf("phase columns: GPU ms per step from cudaEvents in a separate profiled pass (sort = bbox + keys + "
              "radix sort + gather + cell ranges; surface = the semi-implicit step's Jacobi sweeps and second gradient, "
              "empty launches on explicit steps; convolution includes the dt reduction and step control); "
              "interactions = neighbour pairs within the kernel radius visited by the thickness, gradient and "
              "convolution loops (counted on the GPU; the CPU visits the same pairs).\n");
  return 0;
}
