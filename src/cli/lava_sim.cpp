// lava_sim: the offline forecast. Scene YAML in; GeoTIFF layers, maps, GIS vectors and a JSON summary out.
//
//   lava_sim --scene FILE.yaml --out DIR [--backend auto|cpu|cuda] [--wall-budget S] [--start UTC]
//            [--archive [--keep N]] [--quiet]
//
// Exit status: 0 done; 2 unusable input (scene, terrain, vents, output folder) or bad usage; 1 anything else.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "lava_forecast/core/log.hpp"
#include "lava_forecast/core/types.hpp"
#include "lava_forecast/driver/ensemble.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/driver/resolution.hpp"
#include "lava_forecast/formats/summary_json.hpp"
#include "lava_forecast/formats/utc_time.hpp"
#include "lava_forecast/io/dem_crs.hpp"
#include "lava_forecast/io/forecast_archive.hpp"
#include "lava_forecast/io/gdal_raster.hpp"
#include "lava_forecast/io/forecast_products.hpp"
#include "lava_forecast/io/scene_yaml.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* kUsage =
    "usage: lava_sim --scene FILE.yaml --out DIR [--backend auto|cpu|cuda] [--wall-budget S] [--start UTC]\n"
    "                [--archive [--keep N]] [--quiet]\n"
    "  --scene FILE   scene to simulate (terrain, vents, lava, duration, solver, output)\n"
    "  --out DIR      folder for thickness.tif, max_thickness.tif, arrival_time.tif (Cloud-Optimized GeoTIFFs),\n"
    "                 forecast.png (+ .pgw world file), forecast.gpkg (inundation polygons, isochrones, vents),\n"
    "                 forecast.kmz (the same in WGS 84) and summary.json (created; a thermal scene adds\n"
    "                 surface_temperature.tif [K], solidified_thickness.tif [m]; an ensemble adds\n"
    "                 inundation_probability, arrival_time_p10/p50/p90, thickness_mean/p90 .tif and\n"
    "                 inundation_probability.png)\n"
    "  --backend B    overrides the scene's solver.backend\n"
    "  --wall-budget S  overrides the scene's solver.wall_budget: the finest particle spacing that finishes in\n"
    "                 about S seconds of wall time (probe runs included; the spacing and its expected error go to\n"
    "                 summary.json)\n"
    "  --start UTC    the forecast's start, the time 0 of the scene, e.g. 2026-12-17T14:05:00Z (default: now);\n"
    "                 titles, metadata and arrival times (seconds since it) refer to it\n"
    "  --archive      write into DIR/<UTC start>/ (e.g. DIR/2026-12-17T14-05-00Z) and point DIR/latest at it,\n"
    "                 keeping earlier forecasts\n"
    "  --keep N       with --archive: keep the N newest forecast folders (default 0: all)\n"
    "  --quiet        print errors only\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  std::string scene, out;
  std::optional<lava::Backend> backend;
  std::optional<double> wall_budget;
  std::optional<double> start;  ///< [s since the Unix epoch]
  bool archive = false;
  int keep = 0;
  bool quiet = false;
  bool help = false;
};

Args parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool has_value = false;
    if (auto eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      has_value = true;
    }
    auto takeValue = [&]() {
      if (has_value) return value;
      if (i + 1 >= argc) throw UsageError("option '" + arg + "' needs a value");
      return std::string(argv[++i]);
    };
    if (arg == "--scene") {
      a.scene = takeValue();
    } else if (arg == "--out") {
      a.out = takeValue();
    } else if (arg == "--wall-budget") {
      const std::string v = takeValue();
      char* end = nullptr;
      const double b = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(b) || b < 0)
        throw UsageError("--wall-budget needs a number of seconds >= 0 (got '" + v + "')");
      a.wall_budget = b;
    } else if (arg == "--backend") {
      const std::string b = takeValue();
      if (b == "auto") a.backend = lava::Backend::Auto;
      else if (b == "cpu") a.backend = lava::Backend::Cpu;
      else if (b == "cuda") a.backend = lava::Backend::Cuda;
      else throw UsageError("unknown backend '" + b + "' (expected auto, cpu or cuda)");
    } else if (arg == "--start") {
      try {
        a.start = lava::parseIsoUtc(takeValue());
      } catch (const lava::InputError& e) {
        throw UsageError(std::string("--start: ") + e.what());
      }
    } else if (arg == "--archive" && !has_value) {
      a.archive = true;
    } else if (arg == "--keep") {
      const std::string v = takeValue();
      char* end = nullptr;
      const long k = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || k < 0 || k > 1000000)
        throw UsageError("--keep needs a number of forecasts >= 0 (got '" + v + "')");
      a.keep = static_cast<int>(k);
    } else if (arg == "--quiet" && !has_value) {
      a.quiet = true;
    } else if ((arg == "--help" || arg == "-h") && !has_value) {
      a.help = true;
    } else {
      throw UsageError("unknown argument '" + std::string(argv[i]) + "'");
    }
  }
  if (a.help) return a;
  if (a.scene.empty()) throw UsageError("--scene is required");
  if (a.out.empty()) throw UsageError("--out is required");
  if (a.keep > 0 && !a.archive) throw UsageError("--keep needs --archive");
  return a;
}

/// hh:mm:ss; hours grow past 99 rather than wrap.
std::string clock(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long long s = std::llround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld", s / 3600, s / 60 % 60, s % 60);
  return buf;
}

std::string progressLine(const lava::Progress& p) {
  const double span = p.end_time - p.start_time;
  const double frac = span > 0 ? (p.sim_time - p.start_time) / span : 1.0;
  const double speed = p.speedup();
  const double eta = speed > 0 ? (p.end_time - p.sim_time) / speed : NAN;
  char speed_txt[32];
  if (speed >= 10 || speed <= 0)
    std::snprintf(speed_txt, sizeof speed_txt, "%.0f", speed);
  else
    std::snprintf(speed_txt, sizeof speed_txt, "%.2g", speed);
  constexpr int kBar = 20;
  const int filled = static_cast<int>(std::lround(kBar * std::clamp(frac, 0.0, 1.0)));
  const std::string bar = std::string(filled, '#') + std::string(kBar - filled, '.');
  char buf[256];
  std::snprintf(buf, sizeof buf, "[lava_sim] [%s] sim %s / %s  %3.0f%%  particles %zu  speed %sx real time  ETA %s",
                bar.c_str(), clock(p.sim_time - p.start_time).c_str(), clock(span).c_str(), 100.0 * frac, p.particles,
                speed_txt, clock(eta).c_str());
  return buf;
}

void printLog(const std::string& log) {
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) std::cout << "[lava_sim] " << line << "\n";
}

int run(const Args& a) {
  lava::Scene scene = lava::loadScene(a.scene);
  if (a.backend) scene.solver.backend = *a.backend;
  if (a.wall_budget) scene.solver.wall_budget = *a.wall_budget;
  lava::MetricDem dem = lava::readMetricDem(scene.terrain_file);
  if (!a.quiet && !dem.note.empty()) std::cout << "[lava_sim] " << dem.note << "\n";
  auto terrain = std::make_shared<const lava::Terrain>(std::move(dem.grid));
  const lava::RasterGeometry& geo = terrain->geometry();
  lava::placeVents(scene.vents, geo);
  for (const lava::Vent& v : scene.vents)
    if (!a.quiet && v.givenByLonLat()) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "[lava_sim] vent '%s' at latitude %.6f, longitude %.6f lies at (%.1f, %.1f)\n",
                    v.id.c_str(), v.lonlat.y, v.lonlat.x, v.position.x, v.position.y);
      std::cout << buf;
    }
  if (!a.quiet)
    std::cout << "[lava_sim] terrain " << scene.terrain_file << ": " << geo.cols << " x " << geo.rows << " cells of "
              << geo.dx << " m, " << scene.vents.size() << " vent(s), " << scene.duration << " s to simulate\n";

  // A wall budget picks the spacing before the driver derives its numerics from it.
  std::optional<lava::ResolutionChoice> resolution;
  if (scene.solver.wall_budget > 0) {
    lava::validateScene(scene);
    if (!a.quiet) std::cout << "[lava_sim] probing the cost of this forecast for a " << scene.solver.wall_budget
                            << " s wall budget" << std::endl;
    resolution = lava::chooseResolution(scene, terrain, scene.solver.wall_budget);
    scene.solver.particle_spacing = resolution->spacing;
    scene.solver.wall_budget = 0.0;
    if (!a.quiet) std::cout << "[lava_sim] " << resolution->describe() << "\n";
  }
  // The finest probe's forecast, when the choice is its spacing and no ensemble needs the start, is the forecast.
  const bool reuse = resolution && resolution->forecast && scene.ensemble.members == 0;
  std::string log;
  const std::shared_ptr<lava::ForecastDriver> run_driver =
      reuse ? resolution->forecast : std::make_shared<lava::ForecastDriver>(terrain, scene, &log);
  lava::ForecastDriver& driver = *run_driver;
  if (!a.quiet) printLog(log);
  if (reuse && !a.quiet) std::cout << "[lava_sim] the finest probe ran at the chosen spacing: it is the forecast\n";

  // The scene's time 0 on the calendar: what titles, metadata and arrival times refer to.
  const double start_unix = a.start ? *a.start : std::floor(static_cast<double>(std::time(nullptr)));
  if (!a.quiet)
    std::cout << "[lava_sim] forecast from " << lava::isoUtc(start_unix) << (a.start ? "" : " (now; --start sets it)")
              << " over " << lava::spanText(scene.duration) << "\n";

  // Made before the run so that an unusable folder fails in seconds, not after the forecast.
  const fs::path out(a.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out))
    throw lava::InputError("cannot create output folder '" + out.string() + "': " +
                           (ec ? ec.message() : "not a directory"));

  const bool tty = isatty(fileno(stderr));
  bool progress_shown = false;
  auto progress = [&](const lava::Progress& p) {
    if (a.quiet) return;
    if (tty)
      std::fprintf(stderr, "\r%s\033[K", progressLine(p).c_str());
    else
      std::fprintf(stderr, "%s\n", progressLine(p).c_str());
    std::fflush(stderr);
    progress_shown = true;
  };
  std::cout.flush();
  // An ensemble's members are forks of the driver before it runs: the deterministic run and the members share
  // the start.
  const std::unique_ptr<lava::ForecastDriver> start = scene.ensemble.members > 0 ? driver.fork() : nullptr;
  const double t_end = reuse ? driver.time() : driver.time() + scene.duration;
  if (!reuse) driver.run(t_end, progress, 1.0);
  if (tty && progress_shown) std::fputc('\n', stderr);
  std::optional<lava::EnsembleResult> ensemble;
  if (start) {
    ensemble = lava::runEnsemble(*start, t_end, [&](int done, int total) {
      if (a.quiet) return;
      std::fprintf(stderr, tty ? "\r[lava_sim] ensemble: %d / %d members\033[K"
                               : "[lava_sim] ensemble: %d / %d members\n", done, total);
      if (tty && done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    });
  }

  const lava::ForecastFields fields = driver.fields();
  const lava::ForecastSummary summary = driver.summary();
  lava::ForecastProducts products;
  products.terrain = terrain.get();
  products.fields = &fields;
  products.ensemble = ensemble ? &*ensemble : nullptr;
  products.summary = &summary;
  products.resolution = resolution ? &*resolution : nullptr;
  products.vents = scene.vents;
  products.label = fs::path(a.scene).stem().string();
  products.start_unix = start_unix;
  products.horizon = scene.duration;
  products.threshold = scene.output.arrival_threshold;
  products.dem_file = scene.terrain_file;
  std::string written, folder = out.string();
  auto write = [&](const std::string& dir) {
    for (const std::string& name : lava::writeForecastProducts(dir, products).written)
      written += (written.empty() ? "" : ", ") + name;
  };
  if (a.archive) folder = lava::archiveForecast(out.string(), start_unix, a.keep, write);
  else write(out.string());

  if (!a.quiet) {
    const lava::VolumeBudget& b = summary.budget;
    std::cout << "[lava_sim] wrote " << written << " to " << folder << "\n";
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "[lava_sim] volume: erupted %.6g m3 = resident %.6g m3 + outflow %.6g m3 + solidified %.6g m3 "
                  "(relative error %.2g)\n", b.erupted, b.resident, b.outflow, b.solidified, b.relativeError());
    std::cout << buf;
    if (ensemble)
      std::cout << "[lava_sim] ensemble: " << scene.ensemble.members << " members, seed " << ensemble->seed << ", "
                << (ensemble->batched ? "stepped together as one batch, " : "")
                << ensemble->threads << " at a time, " << ensemble->wall_time << " s\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // The core's messages (e.g. a full particle budget) on stderr, under the CLI's prefix like its own errors.
  lava::setLogSink([](lava::LogLevel level, const std::string& m) {
    std::cerr << (level == lava::LogLevel::Info ? "lava_sim: " : "lava_sim: warning: ") << m << "\n";
  });
  Args args;
  try {
    args = parseArgs(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "lava_sim: error: " << e.what() << "\n" << kUsage;
    return 2;
  }
  if (args.help) {
    std::cout << kUsage;
    return 0;
  }
  try {
    return run(args);
  } catch (const lava::InputError& e) {
    std::cerr << "lava_sim: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lava_sim: internal error: " << e.what() << "\n";
    return 1;
  } catch (...) {
    std::cerr << "lava_sim: internal error: unknown exception\n";
    return 1;
  }
}
