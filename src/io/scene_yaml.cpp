#include "lava_forecast/io/scene_yaml.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

namespace fs = std::filesystem;

/// One parse of one document. Every message names the key's path ('solver.cfl', 'vents[1].rate'), the source
/// and, where yaml-cpp knows it, the line.
class SceneParser {
 public:
  SceneParser(std::string base_dir, std::string source, std::vector<std::string>* unknown = nullptr)
      : base_dir_(std::move(base_dir)), source_(std::move(source)), unknown_(unknown) {}

  Scene parse(const std::string& text) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw InputError("invalid YAML: " + e.msg + where(e.mark));
    }
    if (root.IsNull()) throw InputError("empty scene (it needs terrain, vents and duration)" + where(YAML::Mark::null_mark()));

    Scene s;
    const Children top = children(root, "", {"terrain", "vents", "lava", "thermal", "duration", "solver", "output",
                                                    "ensemble"});
    terrain(require(top, root, "", "terrain"), s);
    vents(require(top, root, "", "vents"), s);
    s.duration = number(require(top, root, "", "duration"), "duration");
    if (const YAML::Node* n = find(top, "lava")) lava(*n, s.lava);
    if (const YAML::Node* n = find(top, "thermal")) thermal(*n, s.thermal);
    if (const YAML::Node* n = find(top, "solver")) solver(*n, s.solver);
    if (const YAML::Node* n = find(top, "output")) output(*n, s.output);
    if (const YAML::Node* n = find(top, "ensemble")) ensemble(*n, s.ensemble);

    try {
      validateScene(s);
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) + " in " + source_);
    }
    return s;
  }

  /// The option sections alone, onto `s`, not validated.
  void options(const YAML::Node& root, Scene& s) {
    if (root.IsNull()) return;
    const Children top = children(root, "", {"lava", "thermal", "solver", "output", "ensemble"});
    if (const YAML::Node* n = find(top, "lava")) lava(*n, s.lava);
    if (const YAML::Node* n = find(top, "thermal")) thermal(*n, s.thermal);
    if (const YAML::Node* n = find(top, "solver")) solver(*n, s.solver);
    if (const YAML::Node* n = find(top, "output")) output(*n, s.output);
    if (const YAML::Node* n = find(top, "ensemble")) ensemble(*n, s.ensemble);
  }

 private:
  using Children = std::map<std::string, YAML::Node>;

  static std::string join(const std::string& parent, const std::string& key) {
    return parent.empty() ? key : parent + "." + key;
  }

  /// " in <source> (line N; <hint>)", the parenthesis only with something in it.
  std::string where(const YAML::Mark& m, const std::string& hint = "") const {
    std::string w = " in " + source_, note;
    if (!m.is_null()) note = "line " + std::to_string(m.line + 1);
    if (!hint.empty()) note += (note.empty() ? "" : "; ") + hint;
    if (!note.empty()) w += " (" + note + ")";
    return w;
  }
  [[noreturn]] void fail(const std::string& problem, const YAML::Node& at, const std::string& hint = "") const {
    throw InputError(problem + where(at.Mark(), hint));
  }

  /// The entries of a map, refusing non-maps, duplicate keys and keys not in `known` (or, with unknown_, listing
  /// those there and skipping them).
  Children children(const YAML::Node& n, const std::string& path, std::initializer_list<const char*> known) const {
    if (!n.IsMap()) fail((path.empty() ? std::string("the scene") : "'" + path + "'") + " must be a mapping", n);
    Children out;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail("a key under '" + path + "' is not a plain name", kv.first);
      const std::string key = kv.first.Scalar();
      bool ok = false;
      for (const char* k : known) ok = ok || key == k;
      if (!ok && unknown_) {
        unknown_->push_back(join(path, key));
        continue;
      }
      if (!ok) {
        std::string list;
        for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
        fail("unknown key '" + join(path, key) + "'", kv.first, "known keys: " + list);
      }
      if (!out.emplace(key, kv.second).second) fail("duplicate key '" + join(path, key) + "'", kv.first);
    }
    return out;
  }
  static const YAML::Node* find(const Children& c, const char* key) {
    auto it = c.find(key);
    return it == c.end() ? nullptr : &it->second;
  }
  const YAML::Node& require(const Children& c, const YAML::Node& parent, const std::string& path,
                            const char* key) const {
    const YAML::Node* n = find(c, key);
    if (!n) fail("missing required key '" + join(path, key) + "'", parent);
    return *n;
  }

  double number(const YAML::Node& n, const std::string& path) const {
    if (n.IsScalar()) {
      try {
        return n.as<double>();
      } catch (const YAML::Exception&) {
      }
      fail("'" + path + "' must be a number, got '" + n.Scalar() + "'", n);
    }
    fail("'" + path + "' must be a number", n);
  }
  /// `auto` means 0 for the options whose 0 asks the solver to derive the value.
  double numberOrAuto(const YAML::Node& n, const std::string& path) const {
    if (n.IsScalar() && n.Scalar() == "auto") return 0.0;
    return number(n, path);
  }
  long long integer(const YAML::Node& n, const std::string& path, long long lo, long long hi) const {
    if (n.IsScalar()) {
      long long v = 0;
      bool ok = true;
      try {
        v = n.as<long long>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
      if (!ok) {  // 1e6 is a fine way to write a count
        try {
          const double d = n.as<double>();
          ok = d == std::floor(d) && std::abs(d) < 9e18;
          v = ok ? static_cast<long long>(d) : 0;
        } catch (const YAML::Exception&) {
        }
      }
      if (!ok) fail("'" + path + "' must be an integer, got '" + n.Scalar() + "'", n);
      if (v < lo || v > hi)
        fail("'" + path + "' must be between " + std::to_string(lo) + " and " + std::to_string(hi), n);
      return v;
    }
    fail("'" + path + "' must be an integer", n);
  }
  std::string text(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail("'" + path + "' must be a string", n);
    return n.Scalar();
  }
  template <class E>
  E choice(const YAML::Node& n, const std::string& path, std::initializer_list<std::pair<const char*, E>> options) const {
    const std::string v = text(n, path);
    std::string list;
    for (const auto& [name, value] : options) {
      if (v == name) return value;
      list += (list.empty() ? "" : ", ") + std::string(name);
    }
    fail("'" + path + "' has unknown value '" + v + "' (expected one of: " + list + ")", n);
  }

  Backend backend(const YAML::Node& n, const std::string& path) const {
    return choice<Backend>(n, path, {{"auto", Backend::Auto}, {"cpu", Backend::Cpu}, {"cuda", Backend::Cuda}});
  }

  void terrain(const YAML::Node& n, Scene& s) const {
    const Children c = children(n, "terrain", {"file"});
    const YAML::Node& file = require(c, n, "terrain", "file");
    fs::path p = text(file, "terrain.file");
    if (p.empty()) fail("'terrain.file' is empty", file);
    if (p.is_relative()) p = (base_dir_.empty() ? fs::current_path() : fs::path(base_dir_)) / p;
    p = fs::absolute(p).lexically_normal();
    std::error_code ec;
    if (!fs::exists(p, ec)) fail("terrain file not found: " + p.string(), file);
    s.terrain_file = p.string();
  }

  void vents(const YAML::Node& n, Scene& s) const {
    if (!n.IsSequence()) fail("'vents' must be a list of vents", n);
    if (n.size() == 0) fail("'vents' is empty: a scene needs at least one vent", n);
    std::set<std::string> ids;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const YAML::Node& v = n[i];
      const std::string path = "vents[" + std::to_string(i) + "]";
      const Children c = children(v, path, {"id", "x", "y", "lat", "lon", "rate", "start", "end", "temperature",
                                            "rate_stddev"});
      Vent vent;
      const YAML::Node* id = find(c, "id");
      vent.id = id ? text(*id, path + ".id") : "vent" + std::to_string(i);
      if (!ids.insert(vent.id).second) fail("duplicate vent id '" + vent.id + "' at '" + path + "'", v);
      position(c, v, path, vent);
      if (const YAML::Node* T = find(c, "temperature")) vent.temperature = number(*T, path + ".temperature");
      if (const YAML::Node* q = find(c, "rate_stddev")) vent.rate_stddev = number(*q, path + ".rate_stddev");
      const YAML::Node* start = find(c, "start");
      const YAML::Node* end = find(c, "end");
      const double t0 = start ? number(*start, path + ".start") : 0.0;
      const double t1 = end ? number(*end, path + ".end") : 1e300;
      const YAML::Node& rate = require(c, v, path, "rate");
      if (rate.IsSequence()) {
        vent.rate.points = schedule(rate, path + ".rate");
        vent.rate.start = t0;
        vent.rate.end = t1;
      } else {
        vent.rate = RateSchedule::constant(number(rate, path + ".rate"), t0, t1);
      }
      s.vents.push_back(std::move(vent));
    }
  }

  /// x and y [m] in the DEM's CRS, or lat and lon [deg] in WGS 84 (placed on the DEM once it is loaded).
  void position(const Children& c, const YAML::Node& v, const std::string& path, Vent& vent) const {
    const YAML::Node* x = find(c, "x");
    const YAML::Node* y = find(c, "y");
    const YAML::Node* lat = find(c, "lat");
    const YAML::Node* lon = find(c, "lon");
    if ((x || y) && (lat || lon))
      fail("'" + path + "' gives both x/y and lat/lon: give its position one way", v);
    if (!x && !y && !lat && !lon)
      fail("'" + path + "' has no position: give x and y [m] in the DEM's CRS, or lat and lon [deg] (WGS 84)", v);
    if (x || y) {
      vent.position.x = number(require(c, v, path, "x"), path + ".x");
      vent.position.y = number(require(c, v, path, "y"), path + ".y");
      return;
    }
    const double la = number(require(c, v, path, "lat"), path + ".lat");
    const double lo = number(require(c, v, path, "lon"), path + ".lon");
    if (!(la >= -90.0 && la <= 90.0)) fail("'" + path + ".lat' must lie in [-90, 90] degrees", *lat);
    if (!(lo >= -180.0 && lo <= 180.0)) fail("'" + path + ".lon' must lie in [-180, 180] degrees", *lon);
    vent.lonlat = {lo, la};
    vent.position = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  }

  std::vector<std::pair<double, double>> schedule(const YAML::Node& n, const std::string& path) const {
    if (n.size() == 0) fail("'" + path + "' needs at least one [time, rate] pair", n);
    std::vector<std::pair<double, double>> pts;
    for (std::size_t j = 0; j < n.size(); ++j) {
      const YAML::Node& p = n[j];
      const std::string pp = path + "[" + std::to_string(j) + "]";
      if (!p.IsSequence() || p.size() != 2) fail("'" + pp + "' must be a [time s, rate m3/s] pair", p);
      const double t = number(p[0], pp + "[0]");
      const double r = number(p[1], pp + "[1]");
      if (!pts.empty() && !(t > pts.back().first))
        fail("'" + path + "': schedule times must be strictly increasing (" + std::to_string(t) + " s after " +
                 std::to_string(pts.back().first) + " s)",
             p);
      pts.emplace_back(t, r);
    }
    return pts;
  }

  void lava(const YAML::Node& n, LavaProperties& l) const {
    const Children c = children(n, "lava", {"density", "viscosity", "gravity"});
    if (const YAML::Node* v = find(c, "density")) l.density = number(*v, "lava.density");
    if (const YAML::Node* v = find(c, "viscosity")) l.viscosity = number(*v, "lava.viscosity");
    if (const YAML::Node* v = find(c, "gravity")) l.gravity = number(*v, "lava.gravity");
  }

  /// Reads the listed (key, member) reals of one block; `block` names it in errors.
  template <class T, std::size_t N>
  void reals(const Children& c, const char* block, T& out, const std::pair<const char*, double T::*> (&keys)[N]) const {
    for (const auto& [key, member] : keys)
      if (const YAML::Node* v = find(c, key)) out.*member = number(*v, join(block, key));
  }

  /// The block's presence turns thermal physics on (ThermalOptions), unless it says `enabled: false`.
  void thermal(const YAML::Node& n, ThermalOptions& th) const {
    const Children c = children(n, "thermal", {"enabled", "eruption_temperature", "solidus", "stop_speed",
                                                       "viscosity", "yield", "cooling"});
    th.enabled = true;
    if (const YAML::Node* v = find(c, "enabled")) th.enabled = choice<bool>(*v, "thermal.enabled", {{"true", true}, {"false", false}});
    reals(c, "thermal", th, {{"eruption_temperature", &ThermalOptions::eruption_temperature},
                             {"solidus", &ThermalOptions::solidus}, {"stop_speed", &ThermalOptions::stop_speed}});
    using namespace rheology;
    if (const YAML::Node* v = find(c, "viscosity")) {
      const Children m = children(*v, "thermal.viscosity", {"law", "mu0", "reference_temperature", "b", "A", "B", "C"});
      if (const YAML::Node* l = find(m, "law"))
        th.viscosity.law = choice<ViscosityLaw>(*l, "thermal.viscosity.law", {{"constant", ViscosityLaw::Constant},
                                                {"exponential", ViscosityLaw::Exponential}, {"vft", ViscosityLaw::Vft}});
      reals(m, "thermal.viscosity", th.viscosity,
            {{"mu0", &ViscosityModel::mu0}, {"reference_temperature", &ViscosityModel::t_ref}, {"b", &ViscosityModel::b},
             {"A", &ViscosityModel::A}, {"B", &ViscosityModel::B}, {"C", &ViscosityModel::C}});
    }
    if (const YAML::Node* v = find(c, "yield")) {
      const Children m = children(*v, "thermal.yield", {"law", "tau0", "liquidus"});
      if (const YAML::Node* l = find(m, "law"))
        th.yield.law = choice<YieldLaw>(*l, "thermal.yield.law", {{"none", YieldLaw::None}, {"constant", YieldLaw::Constant},
                                        {"dragoni", YieldLaw::Dragoni}, {"magflow", YieldLaw::Magflow}});
      reals(m, "thermal.yield", th.yield, {{"tau0", &YieldModel::tau0}, {"liquidus", &YieldModel::t_liquidus}});
    }
    if (const YAML::Node* v = find(c, "cooling")) {
      const Children m = children(*v, "thermal.cooling",
                                  {"emissivity", "ambient", "crust_fraction", "crust_temperature", "convection",
                                   "ground_conductivity", "basal_layer", "heat_capacity"});
      reals(m, "thermal.cooling", th.cooling,
            {{"emissivity", &CoolingModel::emissivity}, {"ambient", &CoolingModel::ambient},
             {"crust_fraction", &CoolingModel::crust_fraction}, {"crust_temperature", &CoolingModel::crust_temperature},
             {"convection", &CoolingModel::convection}, {"ground_conductivity", &CoolingModel::ground_conductivity},
             {"basal_layer", &CoolingModel::basal_layer}, {"heat_capacity", &CoolingModel::heat_capacity}});
    }
  }

  void solver(const YAML::Node& n, SolverOptions& o) const {
    const Children c = children(n, "solver",
                                {"backend", "velocity", "kernel", "alpha", "particle_spacing", "reference_thickness",
                                 "smoothing_ratio", "kernel_tail", "max_kernel_ratio", "cfl", "diffusion_number",
                                 "min_thickness", "shifting", "relaxation_floor", "implicit_gain", "implicit_sweeps",
                                 "merge_ratio", "max_particles", "threads", "wall_budget", "strips"});
    if (const YAML::Node* v = find(c, "backend")) o.backend = backend(*v, "solver.backend");
    if (const YAML::Node* v = find(c, "velocity"))
      o.velocity = choice<VelocityModel>(*v, "solver.velocity",
                                         {{"green", VelocityModel::Green}, {"local", VelocityModel::Local}});
    if (const YAML::Node* v = find(c, "kernel"))
      o.kernel = choice<KernelKind>(*v, "solver.kernel", {{"exact", KernelKind::Exact}, {"series", KernelKind::Series}});
    reals(c, "solver", o,
          {{"alpha", &SolverOptions::alpha},
           {"smoothing_ratio", &SolverOptions::smoothing_ratio},
           {"kernel_tail", &SolverOptions::kernel_tail},
           {"max_kernel_ratio", &SolverOptions::max_kernel_ratio},
           {"cfl", &SolverOptions::cfl},
           {"diffusion_number", &SolverOptions::diffusion_number},
           {"min_thickness", &SolverOptions::min_thickness},
           {"shifting", &SolverOptions::shifting},
           {"implicit_gain", &SolverOptions::implicit_gain},
           {"merge_ratio", &SolverOptions::merge_ratio}});
    if (const YAML::Node* v = find(c, "implicit_sweeps"))
      o.implicit_sweeps = static_cast<int>(integer(*v, "solver.implicit_sweeps", 1, 200));
    if (const YAML::Node* v = find(c, "strips")) o.strips = static_cast<int>(integer(*v, "solver.strips", 1, 64));
    if (const YAML::Node* v = find(c, "relaxation_floor")) {
      o.relaxation_floor = v->IsScalar() && v->Scalar() == "auto" ? -1.0 : number(*v, "solver.relaxation_floor");
    }
    if (const YAML::Node* v = find(c, "particle_spacing"))
      o.particle_spacing = numberOrAuto(*v, "solver.particle_spacing");
    if (const YAML::Node* v = find(c, "reference_thickness"))
      o.reference_thickness = numberOrAuto(*v, "solver.reference_thickness");
    if (const YAML::Node* v = find(c, "wall_budget")) o.wall_budget = numberOrAuto(*v, "solver.wall_budget");
    if (const YAML::Node* v = find(c, "max_particles"))
      o.max_particles = static_cast<std::size_t>(
          integer(*v, "solver.max_particles", 1, std::numeric_limits<long long>::max()));
    if (const YAML::Node* v = find(c, "threads")) {
      o.threads = (v->IsScalar() && v->Scalar() == "auto")
                      ? 0
                      : static_cast<int>(integer(*v, "solver.threads", 0, std::numeric_limits<int>::max()));
    }
  }

  void output(const YAML::Node& n, OutputOptions& o) const {
    const Children c = children(n, "output", {"arrival_threshold", "monitor_interval"});
    if (const YAML::Node* v = find(c, "arrival_threshold")) o.arrival_threshold = number(*v, "output.arrival_threshold");
    if (const YAML::Node* v = find(c, "monitor_interval")) o.monitor_interval = numberOrAuto(*v, "output.monitor_interval");
  }

  void ensemble(const YAML::Node& n, EnsembleOptions& e) const {
    const Children c = children(n, "ensemble", {"members", "seed", "vent_position_stddev", "viscosity_log10_stddev",
                                                "dem_noise", "threads", "backend", "batch", "gpus",
                                                "batches_per_gpu"});
    if (const YAML::Node* v = find(c, "members")) e.members = static_cast<int>(integer(*v, "ensemble.members", 0, 10000));
    if (const YAML::Node* v = find(c, "seed"))
      e.seed = static_cast<std::uint64_t>(integer(*v, "ensemble.seed", 0, std::numeric_limits<long long>::max()));
    if (const YAML::Node* v = find(c, "threads")) e.threads = static_cast<int>(integer(*v, "ensemble.threads", 0, 4096));
    if (const YAML::Node* v = find(c, "gpus")) e.gpus = static_cast<int>(integer(*v, "ensemble.gpus", 0, 64));
    if (const YAML::Node* v = find(c, "batches_per_gpu"))
      e.batches_per_gpu = static_cast<int>(integer(*v, "ensemble.batches_per_gpu", 0, 64));
    if (const YAML::Node* v = find(c, "backend")) e.backend = backend(*v, "ensemble.backend");
    if (const YAML::Node* v = find(c, "batch")) e.batch = choice<bool>(*v, "ensemble.batch", {{"true", true}, {"false", false}});
    reals(c, "ensemble", e, {{"vent_position_stddev", &EnsembleOptions::vent_position_stddev},
                             {"viscosity_log10_stddev", &EnsembleOptions::viscosity_log10_stddev}});
    if (const YAML::Node* v = find(c, "dem_noise")) {
      const Children m = children(*v, "ensemble.dem_noise", {"amplitude", "correlation_length"});
      reals(m, "ensemble.dem_noise", e, {{"amplitude", &EnsembleOptions::dem_noise_amplitude},
                                         {"correlation_length", &EnsembleOptions::dem_noise_correlation}});
    }
  }

  std::string base_dir_;
  std::string source_;
  std::vector<std::string>* unknown_;
};

}  // namespace

Scene parseScene(const std::string& yaml_text, const std::string& base_dir, const std::string& source) {
  return SceneParser(base_dir, source).parse(yaml_text);
}

void parseSceneOptions(const YAML::Node& sections, Scene& s, const std::string& source,
                       std::vector<std::string>* unknown) {
  SceneParser(std::string(), source, unknown).options(sections, s);
}

Scene loadScene(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError("scene file not found: " + path);
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw InputError("cannot read scene file: " + path);
  return parseScene(text.str(), fs::absolute(path).parent_path().string(), path);
}

}  // namespace lava
