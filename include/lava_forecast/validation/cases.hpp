// The validation suite: the analytic cases of docs/physics.md C run through the product's solvers at a
// ladder of resolutions, each returning its errors against the reference and its wall time.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lava_forecast/core/types.hpp"

namespace lava {
class Terrain;
struct ParticleSet;
namespace validation {

/// sqrt(<r^2> / m2) [m]: the front of a similarity current whose profile has second-moment ratio m2 (3/7 for
/// Huppert's), from the particles' volume-weighted second moment about (cx, cy); r along x only when `planar`.
double momentFront(const ParticleSet& p, double cx, double cy, double m2, bool planar);

/// An analytic terrain z = f(x, y) [m] sampled at the centres of cols x rows square cells of side `cell` [m],
/// lower-left corner (x0, y0) [m], wrapping along x and/or y when px / py (shared with the core tests).
std::shared_ptr<Terrain> analyticTerrain(int cols, int rows, double cell, double x0, double y0,
                                         const std::function<double(double, double)>& f, bool px = false,
                                         bool py = false);

/// One way of running the solver: what the sweep compares.
struct Variant {
  VelocityModel velocity = VelocityModel::Green;
  KernelKind kernel = KernelKind::Exact;
  Backend backend = Backend::Cpu;
  /// solver.max_kernel_ratio [-]; 0 keeps the product's default. kFullKernel (the largest allowed) leaves the
  /// Green support cut only by the tail tolerance ("-full"); other values are named "-capN".
  double kernel_cap = 0;
  static constexpr double kFullKernel = 100;
  /// Multiplies the step controller's cfl and diffusion number [-], to measure the time-stepping error.
  double step_scale = 1.0;
  /// e.g. "green-exact-cpu", "green-exact-full-cpu", "green-exact-cap6-cpu", "local-cpu", "local-dt0.25-cpu"
  std::string name() const;
};
/// Parses "green-exact-cpu", "green-series-full-cuda", "local-cpu", ... Throws std::invalid_argument.
Variant parseVariant(const std::string& s);

/// The errors of one run. Each case fills the two error slots with the metrics named in its CaseInfo.
struct CaseResult {
  std::string case_id;
  Variant variant;
  int level = 0;
  double spacing = 0;         ///< particle spacing [m]
  std::size_t particles = 0;  ///< at the end
  std::size_t steps = 0;
  double wall_s = 0;          ///< solver time only, set-up and reference excluded [s]
  double front_error = 0;     ///< see CaseInfo::front_metric [-]
  double profile_error = 0;   ///< see CaseInfo::profile_metric [-]
  std::string detail;         ///< key numbers for a person, e.g. "r_N 49.1 m (ref 49.3)"
};

struct CaseInfo {
  std::string id;              ///< "1" ... "7"; case 6 is split by kappa h0: "6a" (0.3), "6b" (1), "6c" (2)
  std::string title;
  std::string front_metric;    ///< what front_error measures
  std::string profile_metric;  ///< what profile_error measures
};

/// All cases, in the order of their numbers.
const std::vector<CaseInfo>& cases();
const CaseInfo& caseInfo(const std::string& id);  ///< throws std::invalid_argument

/// Resolution levels 0 .. kLevels-1: each halves the area per particle (about 250 * 2^level particles for the
/// cases with a volume; the planar cases refine their spacing by sqrt(2)). kDefaultLevel is the resolution the
/// product picks by itself (deriveNumerics aims at about 1000 particles per flow). The sweep runs 0 .. kLevels-1;
/// levels up to kMaxLevel can be asked for (lava_validate --levels) to look at the asymptotic range.
constexpr int kLevels = 5;
constexpr int kMaxLevel = 8;
constexpr int kDefaultLevel = 2;

/// Runs one case. Throws std::invalid_argument for an unknown case or level, InputError when the variant's
/// backend is not usable.
CaseResult runCase(const std::string& id, int level, const Variant& v);

}  // namespace validation
}  // namespace lava
