// The analytic cases of the validation suite. Every case builds its world from formulas (no files), runs the
// product's own solver (makeSolver / ForecastDriver, the same code paths as a forecast) and measures against
// validation/reference_solutions. Error definitions are in docs/benchmarks/accuracy.md.
#include "lava_forecast/validation/cases.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>

#include "lava_forecast/backends/solver_factory.hpp"
#include "lava_forecast/core/numerics.hpp"
#include "lava_forecast/core/solver.hpp"
#include "lava_forecast/core/terrain.hpp"
#include "lava_forecast/driver/forecast_driver.hpp"
#include "lava_forecast/validation/reference_solutions.hpp"

namespace lava {
namespace validation {
namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

Scene scene(const Variant& v, double density, double viscosity, double spacing, double h_ref, double duration) {
  Scene s;
  s.lava.density = density;
  s.lava.viscosity = viscosity;
  s.duration = duration;
  s.solver.backend = v.backend;
  s.solver.velocity = v.velocity;
  s.solver.kernel = v.kernel;
  s.solver.particle_spacing = spacing;
  s.solver.reference_thickness = h_ref;
  if (v.kernel_cap > 0) s.solver.max_kernel_ratio = v.kernel_cap;
  s.solver.cfl *= v.step_scale;
  s.solver.diffusion_number *= v.step_scale;
  // The cases' figures (docs/benchmarks/accuracy.md) were measured with the driver's events every duration/1000.
  // The particles' noise depends on where steps are clipped (case 4's profile NRMSE moves from 1.5% to 3% with
  // 10 s events), so the cases keep that interval, which is theirs to choose: they read particles, not rasters.
  s.output.monitor_interval = std::max(1.0, duration / 1000.0);
  return s;
}

/// Root mean square of (got - want) over samples, normalised by `scale`.
double nrmse(const std::vector<double>& got, const std::vector<double>& want, double scale) {
  double s = 0;
  for (std::size_t i = 0; i < got.size(); ++i) s += (got[i] - want[i]) * (got[i] - want[i]);
  return got.empty() ? NAN : std::sqrt(s / got.size()) / scale;
}

}  // namespace

double momentFront(const ParticleSet& p, double cx, double cy, double m2, bool planar) {
  double m = 0, v = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = p.x[i] - cx, dy = planar ? 0.0 : p.y[i] - cy;
    m += p.volume[i] * (dx * dx + dy * dy);
    v += p.volume[i];
  }
  return std::sqrt(m / v / m2);
}

namespace {

/// The run's size and cost; the case fills in its errors and detail.
CaseResult sized(double spacing, std::size_t particles, std::size_t steps, double wall) {
  CaseResult r;
  r.spacing = spacing;
  r.particles = particles;
  r.steps = steps;
  r.wall_s = wall;
  return r;
}

/// A run that starts from particles (no vents): the solver built exactly as the ForecastDriver builds it.
struct Run {
  std::unique_ptr<Solver> solver;
  double wall = 0;
  std::size_t steps = 0;
  Run(const Scene& s, std::shared_ptr<const Terrain> t) {
    solver = makeSolver(s.solver.backend, deriveNumerics(s, *t), t);
  }
  void advance(double t) {
    const auto t0 = Clock::now();
    steps += solver->advance(t).steps;
    wall += seconds(t0);
  }
};

/// Square lattice of spacing a over [x0, x0 + nx a) x [y0, y0 + ny a), volumes a^2 h(x, y), kept where h > 0.
void lattice(Solver& s, double x0, double y0, int nx, int ny, double a, const std::function<double(double, double)>& h) {
  std::vector<Vec2> pos;
  std::vector<double> vol;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + (i + 0.5) * a, y = y0 + (j + 0.5) * a, hh = h(x, y);
      if (hh > 0) {
        pos.push_back({x, y});
        vol.push_back(hh * a * a);
      }
    }
  s.addParticles(pos, vol);
}

double levelFactor(int level) { return std::pow(2.0, 0.5 * level); }  // refinement of the spacing

// ---- C1: Huppert's constant-volume current, started on its own similarity profile at t0.
CaseResult spreadingVolume(int level, const Variant& v) {
  const double V = 1000, mu = 1000, rho = 2600, c = rho * 9.81 / (3 * mu), t0 = 500, t1 = 5000;
  const SimilarityCurrent ref(Geometry::Axisymmetric, 0.0);
  const double r0 = ref.front(c, V, t0), r1 = ref.front(c, V, t1);
  const double np = 250 * std::pow(2.0, level), a = r0 * std::sqrt(M_PI / np);
  const double ext = 1.5 * r1;
  const int n = static_cast<int>(std::ceil(2 * ext / 2.0));
  Run run(scene(v, rho, mu, a, ref.thickness(c, V, t0, 0.5 * r0), t1),
          analyticTerrain(n, n, 2.0, -n, -n, [](double, double) { return 0.0; }));
  const int m = static_cast<int>(std::ceil(r0 / a)) + 1;
  lattice(*run.solver, -m * a, -m * a, 2 * m, 2 * m, a, [&](double x, double y) {
    return ref.thickness(c, V, t0, std::hypot(x, y));
  });
  ParticleSet p = run.solver->particles();
  const double scale = V / p.totalVolume();  // the lattice sum of the profile misses a little volume
  for (double& vol : p.volume) vol *= scale;
  run.solver->setParticles(p);
  run.solver->setTime(t0);
  std::vector<double> got, want;
  for (int k = 1; k <= 10; ++k) {
    const double t = t0 * std::pow(10.0, k / 10.0);
    run.advance(t);
    got.push_back(momentFront(run.solver->particles(), 0, 0, ref.secondMomentRatio(), false));
    want.push_back(ref.front(c, V, t));
  }
  p = run.solver->particles();
  std::vector<double> h, hr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    h.push_back(p.h[i]);
    hr.push_back(ref.thickness(c, V, t1, std::hypot(p.x[i], p.y[i])));
  }
  CaseResult r = sized(a, p.size(), run.steps, run.wall);
  r.front_error = nrmse(got, want, want.back());
  r.profile_error = nrmse(h, hr, ref.thickness(c, V, t1, 0));
  r.detail = format("r_N(t1) %.3f m, ref %.3f m; volume drift %.1e", got.back(), want.back(),
                    run.solver->residentVolume() / V - 1);
  return r;
}

// ---- C2: constant flux from a point vent (through the ForecastDriver, as a forecast erupts).
CaseResult spreadingFlux(int level, const Variant& v) {
  const double Q = 1, mu = 1000, rho = 2600, c = rho * 9.81 / (3 * mu), t1 = 1000;
  const SimilarityCurrent ref(Geometry::Axisymmetric, 1.0);
  const double h_ref = 0.8 * std::pow(Q / c, 0.25), np = 250 * std::pow(2.0, level);
  const double a = std::sqrt(Q * t1 / (h_ref * np));
  const double ext = 1.6 * ref.front(c, Q, t1);
  const int n = static_cast<int>(std::ceil(ext));
  auto t = analyticTerrain(n, n, 2.0, -n, -n, [](double, double) { return 0.0; });
  Scene s = scene(v, rho, mu, a, h_ref, t1);
  s.vents.push_back({"v", {0.0, 0.0}, RateSchedule::constant(Q)});
  ForecastDriver d(t, s);
  std::vector<double> got, want;
  double wall = 0;
  for (int k = 2; k <= 10; ++k) {
    const double tk = 0.1 * k * t1;
    const auto w0 = Clock::now();
    d.run(tk);
    wall += seconds(w0);
    got.push_back(momentFront(d.particles(), 0, 0, ref.secondMomentRatio(), false));
    want.push_back(ref.front(c, Q, tk));
  }
  const ParticleSet p = d.particles();
  std::vector<double> h, hr;
  const double rN = ref.front(c, Q, t1);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = std::hypot(p.x[i], p.y[i]);
    if (r < 0.15 * rN) continue;  // the point source's log singularity is not a resolvable target
    h.push_back(p.h[i]);
    hr.push_back(ref.thickness(c, Q, t1, r));
  }
  CaseResult r = sized(a, p.size(), d.summary().steps, wall);
  r.front_error = nrmse(got, want, want.back());
  r.profile_error = nrmse(h, hr, ref.thickness(c, Q, t1, 0.15 * rN));
  r.detail = format("r_N(t1) %.3f m, ref %.3f m", got.back(), want.back());
  return r;
}

// ---- C3: the benchmark's BM1 dam break, symmetric about x = 0 on a strip periodic in y, against a fine 1-D
// finite-volume solution of the same equation from the same column.
CaseResult damBreak(int level, const Variant& v) {
  const double rho = 2700, mu = 1e4, c = rho * 9.81 / (3 * mu), h0 = 1, x0 = 6.6, t1 = 550;
  const double m2 = SimilarityCurrent(Geometry::Planar, 0.0).secondMomentRatio();
  const int nx = static_cast<int>(std::lround(8 * levelFactor(level)));
  const double a = x0 / nx, cell = 4 * a;  // the strip is 16 a wide: four cells
  const int cols = static_cast<int>(std::ceil(2 * 22.0 / cell));
  Run run(scene(v, rho, mu, a, h0, t1),
          analyticTerrain(cols, 4, cell, -0.5 * cols * cell, 0.0, [](double, double) { return 0.0; }, false, true));
  lattice(*run.solver, -x0, 0.0, 2 * nx, 16, a, [&](double, double) { return h0; });
  PlanarDamBreak1d fv(c, h0, x0, 22.0, 880);
  std::vector<double> got, want;
  for (int k = 1; k <= 10; ++k) {
    const double t = 0.1 * k * t1;
    run.advance(t);
    fv.advance(t);
    got.push_back(momentFront(run.solver->particles(), 0, 0, m2, true));
    want.push_back(fv.momentFront(m2));
  }
  const ParticleSet p = run.solver->particles();
  std::vector<double> h, hr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    h.push_back(p.h[i]);
    hr.push_back(fv.thickness(std::abs(p.x[i])));
  }
  const SimilarityCurrent sim(Geometry::Planar, 0.0);
  CaseResult r = sized(a, p.size(), run.steps, run.wall);
  r.front_error = nrmse(got, want, want.back());
  r.profile_error = nrmse(h, hr, fv.thickness(0));
  r.detail = format("moment front(550 s) %.3f m, FV %.3f m; FV edge %.2f m, similarity front %.2f m", got.back(),
                    want.back(), fv.edge(), sim.front(c, x0 * h0, t1));
  return r;
}

// ---- C4: Nusselt flow fed by a row of vents across a strip periodic in y, measured mid-slope at steady state.
CaseResult nusselt(int level, const Variant& v) {
  const double rho = 2600, mu = 1000, c = rho * 9.81 / (3 * mu), tanb = std::tan(10 * M_PI / 180), q = 0.5;
  const double hn = nusseltThickness(c, q, tanb), un = q / hn, t1 = 300;
  const double a = 2.0 / levelFactor(level), cell = 4 * a, W = 16 * a;
  const int cols = static_cast<int>(std::ceil(100.0 / cell));
  const double L = cols * cell;
  auto t = analyticTerrain(cols, 4, cell, 0.0, 0.0, [&](double x, double) { return tanb * x; }, false, true);
  Scene s = scene(v, rho, mu, a, hn, t1);
  for (int j = 0; j < 16; ++j)
    s.vents.push_back({"v" + std::to_string(j), {L - 5.0, (j + 0.5) * a}, RateSchedule::constant(q * a)});
  ForecastDriver d(t, s);
  const auto w0 = Clock::now();
  d.run(t1);
  const double wall = seconds(w0);
  const ParticleSet p = d.particles();
  std::vector<double> h, hr;
  double su = 0, band_volume = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] < 0.3 * L || p.x[i] > 0.7 * L) continue;
    band_volume += p.volume[i];
    h.push_back(p.h[i]);
    hr.push_back(hn);
    su += -p.ux[i];
  }
  double hm = 0;
  for (double x : h) hm += x / h.size();
  const double um = su / h.size(), u_ref = c * hm * hm * tanb;  // the lubrication speed of the thickness found
  CaseResult r = sized(a, p.size(), d.summary().steps, wall);
  r.front_error = std::abs(um / u_ref - 1);
  r.profile_error = nrmse(h, hr, hn);
  r.detail = format("h %.4f m (Nusselt %.4f; volume/area %.4f), ubar %.4f m/s (lubrication %.4f, q/h %.4f)", hm, hn,
                    band_volume / (0.4 * L * W), um, u_ref, un);
  return r;
}

// ---- C5: Lister's current from a point vent on a 1:10 slope: front and half-width against the long-time
// laws, the body against Smith's steady near-source solution on the centre line.
CaseResult inclineSource(int level, const Variant& v) {
  const double rho = 2600, mu = 1000, c = rho * 9.81 / (3 * mu), tanb = 0.1, Q = 1, t1 = 1000;
  const ListerCurrent ref{c, Q, tanb};
  const double h_ref = 0.35, np = 250 * std::pow(2.0, level), a = std::sqrt(Q * t1 / (h_ref * np));
  const double xv = 130;
  auto t = analyticTerrain(80, 45, 2.0, 0.0, -45.0, [&](double x, double) { return tanb * x; });
  Scene s = scene(v, rho, mu, a, h_ref, t1);
  s.vents.push_back({"v", {xv, 0.0}, RateSchedule::constant(Q)});
  ForecastDriver d(t, s);
  std::vector<double> got, want;
  double wall = 0, y_half = 0;
  for (int k = 3; k <= 10; ++k) {
    const double tk = 0.1 * k * t1;
    const auto w0 = Clock::now();
    d.run(tk);
    wall += seconds(w0);
    const ParticleSet p = d.particles();
    double x_front = 0;
    y_half = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!(p.h[i] > 0)) continue;  // released since the last step: no thickness yet, and still at the vent
      const double half = 0.5 * std::sqrt(p.volume[i] / p.h[i]);  // half the side of the area it covers
      x_front = std::max(x_front, xv - p.x[i] + half);
      y_half = std::max(y_half, std::abs(p.y[i]) + half);
    }
    got.push_back(x_front);
    want.push_back(ref.front(tk));
  }
  const ParticleSet p = d.particles();
  const double xN = ref.front(t1);
  const double A = std::pow(35 * Q / (32 * c * tanb) * std::sqrt(3 * tanb / 14), 2.0 / 7);
  const double B = std::sqrt(14 * A / (3 * tanb));
  std::vector<double> h, hr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = xv - p.x[i];
    if (x < 0.15 * xN || x > 0.6 * xN || std::abs(p.y[i]) > 0.25 * B * std::pow(x, 3.0 / 7)) continue;
    h.push_back(p.h[i]);
    hr.push_back(ref.smithThickness(x, p.y[i]));
  }
  CaseResult r = sized(a, p.size(), d.summary().steps, wall);
  r.front_error = nrmse(got, want, want.back());
  r.profile_error = nrmse(h, hr, ref.smithThickness(0.15 * xN, 0));
  r.detail = format("x_N(t1) %.2f m (Lister %.2f +-2%%), half-width %.2f m (%.2f), %zu centre-line particles",
                    got.back(), want.back(), y_half, ref.halfWidth(t1), h.size());
  return r;
}

// ---- C6: linear relaxation of h0 + eps cos(kappa x) in a periodic box; the amplitude is the exact Fourier
// projection of the particle volumes, so no kernel smoothing enters the measurement.
CaseResult relaxation(double kh, int level, const Variant& v) {
  const double rho = 2600, mu = 1000, c = rho * 9.81 / (3 * mu), h0 = 1, eps = 0.02, alpha = 2.5;
  const double kappa = kh / h0, lambda = 2 * M_PI / kappa;
  // The box holds whole wavelengths and spans two untruncated Green-kernel radii (kR = 8.23 at the default
  // tail) each way: a shorter period would cut the kernel at its minimum image.
  const double span = 2 * kernelExtentForTail(1e-3) * h0 / std::sqrt(alpha);
  const int waves = static_cast<int>(std::ceil(span / lambda));
  const int per_wave = static_cast<int>(std::lround(8 * levelFactor(level)));
  const double a = lambda / per_wave, L = waves * lambda, W = L;
  const int nx = waves * per_wave, ny = nx;
  const double sigma = relaxationRate(c, h0, kappa, alpha), t1 = 1 / sigma;
  Run run(scene(v, rho, mu, a, h0, 10 * t1),
          analyticTerrain(nx, ny, a, 0.0, 0.0, [](double, double) { return 0.0; }, true, true));
  lattice(*run.solver, 0, 0, nx, ny, a, [&](double x, double) { return h0 + eps * std::cos(kappa * x); });
  auto amplitude = [&] {
    const ParticleSet p = run.solver->particles();
    double cs = 0, sn = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      cs += p.volume[i] * std::cos(kappa * p.x[i]);
      sn += p.volume[i] * std::sin(kappa * p.x[i]);
    }
    return 2 / (L * W) * std::hypot(cs, sn);
  };
  std::vector<double> tt{0}, la{std::log(amplitude())};
  for (int k = 1; k <= 10; ++k) {
    run.advance(0.1 * k * t1);
    tt.push_back(0.1 * k * t1);
    la.push_back(std::log(amplitude()));
  }
  double mt = 0, ml = 0, stt = 0, stl = 0;  // least-squares slope of ln A(t)
  for (std::size_t i = 0; i < tt.size(); ++i) mt += tt[i] / tt.size(), ml += la[i] / tt.size();
  for (std::size_t i = 0; i < tt.size(); ++i) stt += (tt[i] - mt) * (tt[i] - mt), stl += (tt[i] - mt) * (la[i] - ml);
  const double sigma_sim = -stl / stt;
  CaseResult r = sized(a, run.solver->size(), run.steps, run.wall);
  r.front_error = std::abs(sigma_sim / sigma - 1);
  r.profile_error = std::abs(std::exp(la.back() - la.front()) / std::exp(-1.0) - 1);
  r.detail = format("sigma %.4g 1/s, Green-model theory %.4g, local theory %.4g; k dx %.2f", sigma_sim, sigma,
                    relaxationRate(c, h0, kappa, INFINITY), std::sqrt(alpha) / h0 * a);
  return r;
}

// ---- C7: lake at rest: an off-centre column released into a paraboloid basin settles to a level surface.
CaseResult lake(int level, const Variant& v) {
  const double rho = 2600, mu = 1e4, c = rho * 9.81 / (3 * mu), Rc = 50, V = 2000, r_col = 10, x_col = 3;
  const double S = paraboloidLakeLevel(V, Rc), r0 = std::sqrt(2 * Rc * S);
  const double np = 250 * std::pow(2.0, level), a = r0 * std::sqrt(M_PI / np);
  const double t1 = 3 * r0 * r0 / (c * S * S * S);  // a few relaxation times of the basin's slowest mode
  const double hc = V / (M_PI * r_col * r_col);
  auto bed = [&](double x, double y) { return (x * x + y * y) / (2 * Rc); };
  Run run(scene(v, rho, mu, a, S, t1), analyticTerrain(50, 50, 1.0, -25.0, -25.0, bed));
  const int m = static_cast<int>(std::ceil(r_col / a)) + 1;
  lattice(*run.solver, x_col - m * a, -m * a, 2 * m, 2 * m, a,
          [&](double x, double y) { return std::hypot(x - x_col, y) < r_col ? hc : 0.0; });
  ParticleSet p = run.solver->particles();
  const double scale = V / p.totalVolume();
  for (double& vol : p.volume) vol *= scale;
  run.solver->setParticles(p);
  run.advance(t1);
  p = run.solver->particles();
  double sv = 0, ss = 0, umax = 0;
  std::vector<double> h, hr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double H = bed(p.x[i], p.y[i]);
    sv += p.volume[i];
    ss += p.volume[i] * (H + p.h[i]);
    umax = std::max(umax, std::hypot(p.ux[i], p.uy[i]));
    h.push_back(p.h[i]);
    hr.push_back(std::max(0.0, S - H));
  }
  CaseResult r = sized(a, p.size(), run.steps, run.wall);
  r.front_error = std::abs(ss / sv / S - 1);
  r.profile_error = nrmse(h, hr, S);
  r.detail = format("level %.4f m (exact %.4f), max speed %.2e m/s after %.0f s", ss / sv, S, umax, t1);
  return r;
}

}  // namespace

std::shared_ptr<Terrain> analyticTerrain(int cols, int rows, double cell, double x0, double y0,
                                         const std::function<double(double, double)>& f, bool px, bool py) {
  Grid<double> g;
  g.geo.cols = cols;
  g.geo.rows = rows;
  g.geo.dx = g.geo.dy = cell;
  g.geo.x_min = x0;
  g.geo.y_max = y0 + rows * cell;
  g.data.resize(g.geo.size());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) g.at(c, r) = f(g.geo.cellCentreX(c), g.geo.cellCentreY(r));
  auto t = std::make_shared<Terrain>(std::move(g));
  t->setPeriodic(px, py);
  return t;
}

std::string Variant::name() const {
  std::string s = toString(velocity);
  char buf[32];
  if (velocity == VelocityModel::Green) {
    s += std::string("-") + toString(kernel);
    if (kernel_cap == kFullKernel) s += "-full";
    else if (kernel_cap > 0) s += (std::snprintf(buf, sizeof buf, "-cap%g", kernel_cap), buf);
  }
  if (step_scale != 1.0) s += (std::snprintf(buf, sizeof buf, "-dt%g", step_scale), buf);
  return s + "-" + toString(backend);
}

Variant parseVariant(const std::string& s) {
  Variant v;
  auto has = [&](const char* w) { return s.find(w) != std::string::npos; };
  if (has("local")) v.velocity = VelocityModel::Local;
  else if (!has("green")) throw std::invalid_argument("variant '" + s + "': say green or local");
  v.kernel = has("series") ? KernelKind::Series : KernelKind::Exact;
  v.backend = has("cuda") ? Backend::Cuda : Backend::Cpu;
  // The number after `key` in s, when s has it; `ok` says which values the key takes.
  const auto number = [&](const char* key, double& out, bool (*ok)(double), const char* which) {
    const std::size_t at = s.find(key);
    if (at == std::string::npos) return;
    const char* from = s.c_str() + at + std::strlen(key);
    char* end = nullptr;
    out = std::strtod(from, &end);
    if (end == from || !ok(out)) throw std::invalid_argument("variant '" + s + "': " + key + "X needs " + which);
  };
  number("-dt", v.step_scale, [](double x) { return x > 0 && x <= 1; }, "0 < X <= 1 (a fraction of the controller's step)");
  number("-cap", v.kernel_cap, [](double x) { return x >= 1 && x <= Variant::kFullKernel; }, "1 <= X <= 100 (solver.max_kernel_ratio)");
  if (has("full")) v.kernel_cap = Variant::kFullKernel;
  if (v.velocity == VelocityModel::Local && (has("series") || v.kernel_cap > 0))
    throw std::invalid_argument("variant '" + s + "': the local model has no kernel to choose");
  return v;
}

const std::vector<CaseInfo>& cases() {
  static const std::vector<CaseInfo> all = {
      {"1", "Axisymmetric constant-volume spreading (Huppert 1982)", "moment front NRMSE over t0..10 t0",
       "thickness NRMSE at 10 t0"},
      {"2", "Axisymmetric constant-flux spreading", "moment front NRMSE over 0.2..1 t1",
       "thickness NRMSE at t1 beyond 0.15 r_N"},
      {"3", "Planar dam break, benchmark BM1", "moment front NRMSE over 55..550 s",
       "thickness NRMSE at 550 s"},
      {"4", "Uniform flow down a 10 deg incline (Nusselt)", "mean-velocity error against lubrication",
       "thickness NRMSE against Nusselt"},
      {"5", "Point source on a 1:10 incline (Lister 1992)", "leading-edge NRMSE over 0.3..1 t1",
       "centre-line thickness NRMSE against Smith 1973"},
      {"6a", "Linear relaxation, kappa h0 = 0.3", "decay-rate error", "amplitude error at 1/sigma"},
      {"6b", "Linear relaxation, kappa h0 = 1", "decay-rate error", "amplitude error at 1/sigma"},
      {"6c", "Linear relaxation, kappa h0 = 2", "decay-rate error", "amplitude error at 1/sigma"},
      {"7", "Lake at rest in a paraboloid basin", "level error", "depth NRMSE against the level lake"},
  };
  return all;
}

const CaseInfo& caseInfo(const std::string& id) {
  for (const CaseInfo& c : cases())
    if (c.id == id) return c;
  throw std::invalid_argument("unknown validation case '" + id + "'");
}

CaseResult runCase(const std::string& id, int level, const Variant& v) {
  caseInfo(id);
  if (level < 0 || level > kMaxLevel) throw std::invalid_argument("level must be 0.." + std::to_string(kMaxLevel));
  CaseResult r = id == "1"    ? spreadingVolume(level, v)
                 : id == "2"  ? spreadingFlux(level, v)
                 : id == "3"  ? damBreak(level, v)
                 : id == "4"  ? nusselt(level, v)
                 : id == "5"  ? inclineSource(level, v)
                 : id == "6a" ? relaxation(0.3, level, v)
                 : id == "6b" ? relaxation(1.0, level, v)
                 : id == "6c" ? relaxation(2.0, level, v)
                              : lake(level, v);
  r.case_id = id;
  r.variant = v;
  r.level = level;
  return r;
}

}  // namespace validation
}  // namespace lava
