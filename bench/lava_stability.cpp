// Stability map: the largest stable time step of the explicit solver, as a multiple of the step the
// default controller takes, of the CFL step dx/ubar and of the 5-point diffusive step 3 mu dx^2 / (4 rho g h^3)
// (docs/physics.md D), for both velocity models over thickness, viscosity, particle spacing and slope.
// A benchmark: it measures and prints CSV, it asserts nothing.
//   lava_stability [--quick] [--cfl C] [--csv FILE]   (--cfl: the controller's advective factor, default 0.25)
//
// Probe: fixed steps, f times the controller's first one, on a jittered lattice of thickness h (volumes +-1%, positions +-5% of dx) on a plane of slope theta, 200 x 16
// spacings, periodic across the slope (and along it when flat). A run of 40 steps is unstable when anything turns non-finite, when the
// particle-scale thickness roughness grows fivefold (see roughness()), when the fastest particle speeds up tenfold,
// on a slope. A flat map is periodic both ways, so the sheet has no edges. f is bisected on a log scale over [1/8, 128], or [1/8, 11.3] on a slope (see kMaxLog2FactorSloped).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/validation/cases.hpp"

using namespace lava;

namespace {

struct Config {
  VelocityModel model;
  double h, mu, dx, slope_deg;
};

struct Probe {
  bool stable = false;
  double dt = 0;  // the fixed step [s]
};

constexpr int kNx = 200, kNy = 16, kSteps = 40;
// On a slope the sheet moves f x cfl x dx per step: 40 steps stay on the 200-spacing map up to f = 11.3.
constexpr double kMaxLog2FactorSloped = 3.5, kMaxLog2Factor = 7;

/// Particle-scale roughness: RMS of h_i against the mean h within 2 dx, relative, over the particles at least
/// 5 dx inside the cloud's ends. A high-pass, so the smooth rarefaction that runs in from the sheet's upslope
/// edge does not count; a growing particle-scale mode, the signature of an explicit instability, does.
double roughness(const ParticleSet& p, double dx) {
  double xmin = INFINITY, xmax = -INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p.h[i]) || !std::isfinite(p.x[i])) return INFINITY;
    xmin = std::min(xmin, p.x[i]);
    xmax = std::max(xmax, p.x[i]);
  }
  double s2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] < xmin + 5 * dx || p.x[i] > xmax - 5 * dx) continue;
    double m = 0;
    int k = 0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      double dy = std::abs(p.y[j] - p.y[i]);
      dy = std::min(dy, kNy * dx - dy);  // periodic across the slope
      if (std::hypot(p.x[j] - p.x[i], dy) < 2 * dx) m += p.h[j], ++k;
    }
    m /= k;
    s2 += (p.h[i] - m) * (p.h[i] - m) / (m * m);
    ++n;
  }
  return n < 100 ? NAN : std::sqrt(s2 / n);
}

double maxSpeed(const ParticleSet& p) {
  double m = 0;
  for (std::size_t i = 0; i < p.size(); ++i) m = std::max(m, std::hypot(p.ux[i], p.uy[i]));
  return std::isfinite(m) ? m : INFINITY;
}

double g_cfl = SolverOptions{}.cfl;

Probe probe(const Config& c, double f, unsigned seed) {
  const double tanb = std::tan(c.slope_deg * M_PI / 180);
  // Periodic across the slope, and along it too when flat, so that a flat sheet has no edges at all.
  auto terrain = validation::analyticTerrain(kNx / 2, kNy / 2, 2 * c.dx, 0.0, 0.0,
                                             [&](double x, double) { return tanb * x; }, c.slope_deg == 0, true);
  Scene s;
  s.lava.viscosity = c.mu;
  s.duration = 1.0;
  s.solver.backend = Backend::Cpu;
  s.solver.velocity = c.model;
  s.solver.particle_spacing = c.dx;
  s.solver.reference_thickness = c.h;
  s.solver.relaxation_floor = 0;  // the raw explicit scheme
  s.solver.cfl = g_cfl;
  Numerics num = deriveNumerics(s, *terrain);
  // The controller's step for the initial sheet, from the default numerics; then fixed steps of f times it, with
  // the controller itself switched off (its factors x 1e6) so that advance() takes exactly one step each time.
  KedadryCordonnier2024Cpu reference(num, terrain);
  num.cfl *= 1e6;
  num.diffusion_number *= 1e6;
  // The CPU class directly: computeFields() returns the controller's step without taking it. The scheme is the
  // same on both backends, so its stability map is too.
  KedadryCordonnier2024Cpu solver(num, terrain);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (int j = 0; j < kNy; ++j)
    for (int i = 0; i < kNx; ++i) {
      pos.push_back({(i + 0.5 + 0.05 * u(rng)) * c.dx, (j + 0.5 + 0.05 * u(rng)) * c.dx});
      vol.push_back(c.h * c.dx * c.dx * (1 + 0.01 * u(rng)));
    }
  solver.addParticles(pos, vol);
  reference.addParticles(pos, vol);
  Probe out;
  try {
    for (int k = 0; k < 3; ++k) solver.computeFields(), reference.computeFields();  // let the supports settle
    out.dt = f * reference.computeFields();
    const double r0 = std::max(roughness(solver.particles(), c.dx), 1e-3), u0 = maxSpeed(solver.particles());
    for (int k = 0; k < kSteps; ++k) solver.advance(solver.time() + out.dt);
    solver.computeFields();
    const double r1 = roughness(solver.particles(), c.dx);
    // An instability can also throw particles off a sloped map and leave a smooth remainder: no particle may run
    // ten times faster than the fastest did at the start (the sheet's own speed). A flat map is periodic and
    // keeps every particle.
    const bool tame = c.slope_deg == 0 || maxSpeed(solver.particles()) < 10 * u0;
    out.stable = r1 < 5 * r0 && tame;  // false for NaN too
  } catch (const std::exception&) {
  }
  return out;
}

/// Largest stable factor f on [1/8, 128] (flat) or [1/8, 11.3] (sloped), bisected in log2 to 1/8 octave, with its
/// mean step. `capped` when the top of the range was stable: f_max is then a lower bound.
Probe largestStable(const Config& c, double& f_out, bool& capped) {
  double lo = -3, hi = c.slope_deg > 0 ? kMaxLog2FactorSloped : kMaxLog2Factor;
  capped = false;
  Probe best = probe(c, std::pow(2.0, lo), 1);
  if (!best.stable) {
    f_out = 0;
    return best;
  }
  const Probe top = probe(c, std::pow(2.0, hi), 1);
  if (top.stable) {
    capped = true;
    f_out = std::pow(2.0, hi);
    return top;
  }
  while (hi - lo > 0.125) {
    const double mid = 0.5 * (lo + hi);
    const Probe p = probe(c, std::pow(2.0, mid), 1);
    if (p.stable) lo = mid, best = p;
    else hi = mid;
  }
  f_out = std::pow(2.0, lo);
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string csv_path;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv_path = argv[++i];
    else if (!std::strcmp(argv[i], "--cfl") && i + 1 < argc) g_cfl = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--quick] [--cfl C] [--csv FILE]\n", argv[0]);
      return 2;
    }
  }
  std::vector<Config> configs;
  const std::vector<double> hs = quick ? std::vector<double>{0.5, 10} : std::vector<double>{0.1, 0.5, 2, 10, 20};
  const std::vector<double> dxs = quick ? std::vector<double>{5} : std::vector<double>{1, 5, 20};
  const std::vector<double> slopes = quick ? std::vector<double>{0, 30} : std::vector<double>{0, 10, 30, 60};
  for (VelocityModel m : {VelocityModel::Green, VelocityModel::Local}) {
    for (double h : hs)
      for (double dx : dxs)
        for (double th : slopes) configs.push_back({m, h, 1e3, dx, th});
    // Every step scales with mu (docs/physics.md D): check it at the ends of the lava range.
    for (double mu : {10.0, 1e9}) configs.push_back({m, 2, mu, 5, 10});
  }
  std::ofstream csv;
  if (!csv_path.empty()) csv.open(csv_path);
  const char* header = "model,h_m,mu_pa_s,dx_m,slope_deg,f_max,dt_max_s,dt_controller_s,dt_cfl_s,dt_diff_s,"
                       "x_controller,x_cfl,x_diff,k_dx,lower_bound,wall_s";
  std::printf("%s\n", header);
  if (csv) csv << header << "\n";
  for (const Config& c : configs) {
    const auto t0 = std::chrono::steady_clock::now();
    double f = 0;
    bool capped = false;
    const Probe best = largestStable(c, f, capped);
    const Probe dflt = probe(c, 1.0, 1);
    const double rho = 2600, g = 9.81, tanb = std::tan(c.slope_deg * M_PI / 180);
    const double ubar = rho * g * c.h * c.h * tanb / (3 * c.mu);
    const double dt_cfl = ubar > 0 ? c.dx / ubar : INFINITY;
    const double dt_diff = 3 * c.mu * c.dx * c.dx / (4 * rho * g * c.h * c.h * c.h);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char line[512];
    std::snprintf(line, sizeof line, "%s,%g,%g,%g,%g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.3g,%d,%.3g",
                  toString(c.model), c.h, c.mu, c.dx, c.slope_deg, f, best.dt, dflt.dt, dt_cfl, dt_diff,
                  dflt.dt > 0 ? best.dt / dflt.dt : NAN, best.dt / dt_cfl, best.dt / dt_diff,
                  std::sqrt(2.5) / c.h * c.dx, capped ? 1 : 0, wall);
    std::printf("%s\n", line);
    std::fflush(stdout);
    if (csv) csv << line << "\n" << std::flush;
  }
  return 0;
}
