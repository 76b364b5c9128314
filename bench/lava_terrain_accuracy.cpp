// Refinement ladders on real terrain (docs/benchmarks/terrain_accuracy.md): each case of validation/terrain_cases
// run at a ladder of particle spacings on one backend and velocity model, its rasters written for scoring. Reads
// the bundled ESRI ASCII DEM, so it needs neither GDAL nor ROS. A benchmark: it measures and asserts nothing.
//
//   lava_terrain_accuracy run --case ID --spacings 60,30,15 [--backend cpu|cuda] [--velocity green|local]
//                             [--duration S] [--relaxation-floor S] --out DIR
//   lava_terrain_accuracy reference --case ID --refine 1,2,4 [--duration S] --out DIR
//   lava_terrain_accuracy score --out DIR     (scores.csv: every run against its case's reference)
//
// `reference` runs the finite-volume solver of validation/grid_lubrication (0-th order lubrication, isothermal) on
// the DEM refined 1, 2, 4 ... times, its vents spread over kGridVentRadius; model "grid", spacing = its cell.
// `run` appends one line per spacing to DIR/runs.csv (case, model, backend, spacing, particles, steps, wall time,
// volume error, card or host) and writes DIR/<case>_<model>_<backend>_<spacing>_{max,arrival}.asc. `score` takes
// as each case's reference its finest Green run (any backend) for Green runs, and its finest grid run, where there
// is one, for local runs and grid runs (the local model is the 0-th order equation the grid solver solves), and
// writes DIR/scores.csv.
#include <chrono>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/formats/ascii_grid.hpp"
#include "lava_forecast/validation/grid_lubrication.hpp"
#include "lava_forecast/validation/terrain_cases.hpp"

using namespace lava;
using namespace lava::validation;
namespace fs = std::filesystem;

namespace {

std::shared_ptr<const Terrain> bundledDem() {
  return std::make_shared<const Terrain>(readAsciiGrid(
      std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.asc"));
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream in(s);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::atof(item.c_str()));
  return out;
}

std::string stem(const std::string& id, const std::string& model, const std::string& backend, double spacing) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s_%s_%s_%g", id.c_str(), model.c_str(), backend.c_str(), spacing);
  return buf;
}

std::string host() {
  char buf[128] = "host";
  gethostname(buf, sizeof buf - 1);
  return buf;
}

struct Run {
  std::string id, model, backend, where;
  double spacing = 0, wall = 0, volume_error = 0;
  long particles = 0, steps = 0;
};

std::vector<Run> readRuns(const fs::path& csv) {
  std::vector<Run> runs;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream f(line);
    Run r;
    std::string cell;
    std::getline(f, r.id, ',');
    std::getline(f, r.model, ',');
    std::getline(f, r.backend, ',');
    std::getline(f, cell, ','); r.spacing = std::atof(cell.c_str());
    std::getline(f, cell, ','); r.particles = std::atol(cell.c_str());
    std::getline(f, cell, ','); r.steps = std::atol(cell.c_str());
    std::getline(f, cell, ','); r.wall = std::atof(cell.c_str());
    std::getline(f, cell, ','); r.volume_error = std::atof(cell.c_str());
    std::getline(f, r.where, ',');
    runs.push_back(r);
  }
  return runs;
}

std::ofstream openRuns(const fs::path& out) {
  fs::create_directories(out);
  const fs::path csv = out / "runs.csv";
  const bool fresh = !fs::exists(csv);
  std::ofstream runs(csv, std::ios::app);
  if (fresh) runs << "case,model,backend,spacing_m,particles,steps,wall_s,volume_error,where\n";
  return runs;
}

std::string where() {
  const char* card = std::getenv("LAVA_CARD");
  return card ? card : host();
}

int reference(const std::string& id, const std::vector<double>& refines, double duration, const fs::path& out) {
  const auto dem = bundledDem();
  std::ofstream runs = openRuns(out);
  const TerrainCase c = terrainCase(id, duration);
  for (double r : refines) {
    const auto t0 = std::chrono::steady_clock::now();
    GridLubrication g(dem, static_cast<int>(r), c.scene.lava, gridVents(c), c.scene.output.arrival_threshold);
    g.advance(c.scene.duration);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const FlowMaps m = flowMapsOnDem(g);
    const double cell = g.geometry().dx;
    const std::string name = stem(id, "grid", "cpu", cell);
    writeAsciiGrid((out / (name + "_max.asc")).string(), m.max_thickness);
    writeAsciiGrid((out / (name + "_arrival.asc")).string(), m.arrival_time);
    runs << id << ",grid,cpu," << cell << ",0," << g.steps() << ',' << wall << ',' << g.budget().relativeError() << ','
         << where() << '\n';
    runs.flush();
    std::printf("%s: %zu steps, %.1f s, volume error %.1e\n", name.c_str(), g.steps(), wall, g.budget().relativeError());
    std::fflush(stdout);
  }
  return 0;
}

/// --relaxation-floor F (>= 0) runs the solver with that floor instead of the automatic one and labels the
/// model "<model>-floorF", for measuring what the floor changes where it binds.
int run(const std::string& id, const std::vector<double>& spacings, Backend backend, VelocityModel velocity,
        double duration, double floor, const fs::path& out) {
  const auto dem = bundledDem();
  std::ofstream runs = openRuns(out);
  char label[64];
  std::snprintf(label, sizeof label, floor >= 0 ? "%s-floor%g" : "%s", velocity == VelocityModel::Green ? "green" : "local",
                floor);
  const std::string model = label;
  for (double dx : spacings) {
    TerrainCase c = terrainCase(id, duration);
    c.scene.solver.backend = backend;
    c.scene.solver.velocity = velocity;
    c.scene.solver.particle_spacing = dx;
    if (floor >= 0) c.scene.solver.relaxation_floor = floor;
    ForecastDriver d(dem, c.scene);
    d.run(c.scene.duration);
    const ForecastSummary s = d.summary();
    const ForecastFields f = d.fields();
    const std::string name = stem(id, model, s.backend, dx);
    writeAsciiGrid((out / (name + "_max.asc")).string(), f.max_thickness);
    writeAsciiGrid((out / (name + "_arrival.asc")).string(), f.arrival_time);
    runs << id << ',' << model << ',' << s.backend << ',' << dx << ',' << s.particles << ',' << s.steps << ','
         << s.wall_time << ',' << s.budget.relativeError() << ',' << where() << '\n';
    runs.flush();
    std::printf("%s: %zu particles, %zu steps, %.1f s, area %.4f km2, volume error %.1e\n", name.c_str(),
                s.particles, s.steps, s.wall_time, s.inundated_area * 1e-6, s.budget.relativeError());
    std::fflush(stdout);
  }
  return 0;
}

FlowMaps readMaps(const fs::path& dir, const std::string& name) {
  FlowMaps m;
  auto asFloat = [](const Grid<double>& g) {
    Grid<float> f(g.geo);
    for (std::size_t i = 0; i < g.data.size(); ++i) f.data[i] = static_cast<float>(g.data[i]);
    return f;
  };
  m.max_thickness = asFloat(readAsciiGrid((dir / (name + "_max.asc")).string()));
  m.arrival_time = asFloat(readAsciiGrid((dir / (name + "_arrival.asc")).string()));
  return m;
}

/// One scores.csv row: run `r` (labelled `model`) against the rasters named `ref_name`.
void writeScore(std::ostream& csv, const fs::path& out, const Run& r, const std::string& model,
                const std::string& ref_name) {
  const FlowScore s = scoreFlow(readMaps(out, stem(r.id, r.model, r.backend, r.spacing)), readMaps(out, ref_name),
                                terrainCase(r.id).scene.vents);
  csv << r.id << ',' << model << ',' << r.backend << ',' << r.spacing << ',' << r.particles << ',' << r.steps << ','
      << r.wall << ',' << r.volume_error << ',' << r.where << ',' << ref_name << ',' << s.jaccard_01 << ','
      << s.jaccard_1 << ',' << s.l1 << ',' << s.runout << ',' << s.runout_ref;
  for (double e : s.arrival_error) csv << ',' << e;
  for (double a : s.arrival_ref) csv << ',' << a;
  csv << '\n';
}

int score(const fs::path& out) {
  const std::vector<Run> runs = readRuns(out / "runs.csv");
  // The finest Green run of each case, and its finest grid run.
  std::map<std::string, const Run*> green, grid;
  for (const Run& r : runs) {
    std::map<std::string, const Run*>* finest = r.model == "green" ? &green : r.model == "grid" ? &grid : nullptr;
    if (finest && (!finest->count(r.id) || r.spacing < (*finest)[r.id]->spacing)) (*finest)[r.id] = &r;
  }
  std::ofstream csv(out / "scores.csv");
  csv << "case,model,backend,spacing_m,particles,steps,wall_s,volume_error,where,reference,jaccard_01,jaccard_1,l1,"
         "runout_m,runout_ref_m,arrival_err_q1_s,arrival_err_q2_s,arrival_err_q3_s,arrival_ref_q1_s,arrival_ref_q2_s,"
         "arrival_ref_q3_s\n";
  std::size_t scored = 0;
  for (const Run& r : runs) {
    const bool zeroth_order = r.model == "local" || r.model == "grid";
    const std::map<std::string, const Run*>& by = zeroth_order && grid.count(r.id) ? grid : green;
    if (!by.count(r.id)) continue;
    const Run& ref = *by.at(r.id);
    ++scored;
    const std::string ref_name = stem(ref.id, ref.model, ref.backend, ref.spacing);
    writeScore(csv, out, r, r.model, ref_name);
  }
  // Pairs at the same spacing: what the paper's horizontal viscosity changes (Green against local), and what the
  // relaxation floor changes where it binds (no floor against the automatic one).
  const struct { const char *model, *against, *label; } pairs[] = {{"green", "local", "green_vs_local"},
                                                                   {"green-floor0", "green", "floor0_vs_auto"}};
  for (const auto& pair : pairs)
    for (const Run& a : runs) {
      if (a.model != pair.model) continue;
      for (const Run& b : runs)
        if (b.model == pair.against && b.id == a.id && b.spacing == a.spacing && b.backend == a.backend)
          writeScore(csv, out, a, pair.label, stem(b.id, b.model, b.backend, b.spacing));
    }
  std::printf("scored %zu of %zu runs: %s\n", scored, runs.size(), (out / "scores.csv").c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s run --case ID --spacings 60,30 [--backend cpu|cuda] [--velocity green|local] "
                 "[--duration S] --out DIR | reference --case ID --refine 1,2 [--duration S] --out DIR | "
                 "score --out DIR\n", argv[0]);
    return 2;
  }
  const std::string mode = argv[1];
  std::string id = "flank", out;
  std::vector<double> spacings = {60, 30}, refines = {1, 2};
  Backend backend = Backend::Cpu;
  VelocityModel velocity = VelocityModel::Green;
  double duration = 0.0, floor = -1.0;
  for (int i = 2; i < argc; ++i) {
    const bool more = i + 1 < argc;
    if (!std::strcmp(argv[i], "--case") && more) id = argv[++i];
    else if (!std::strcmp(argv[i], "--spacings") && more) spacings = parseList(argv[++i]);
    else if (!std::strcmp(argv[i], "--refine") && more) refines = parseList(argv[++i]);
    else if (!std::strcmp(argv[i], "--backend") && more) backend = !std::strcmp(argv[++i], "cuda") ? Backend::Cuda : Backend::Cpu;
    else if (!std::strcmp(argv[i], "--velocity") && more)
      velocity = !std::strcmp(argv[++i], "local") ? VelocityModel::Local : VelocityModel::Green;
    else if (!std::strcmp(argv[i], "--duration") && more) duration = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--relaxation-floor") && more) floor = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && more) out = argv[++i];
    else {
      std::fprintf(stderr, "unknown argument '%s'\n", argv[i]);
      return 2;
    }
  }
  if (out.empty()) {
    std::fprintf(stderr, "--out DIR is required\n");
    return 2;
  }
  if (mode == "run") return run(id, spacings, backend, velocity, duration, floor, out);
  if (mode == "score") return score(out);
  if (mode == "reference") return reference(id, refines, duration, out);
  std::fprintf(stderr, "unknown mode '%s' (run, reference or score)\n", mode.c_str());
  return 2;
}
