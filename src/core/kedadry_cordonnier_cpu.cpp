#include "lava_forecast/core/kedadry_cordonnier_cpu.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "lava_forecast/core/corrected_gradient.hpp"
#include "lava_forecast/core/fixed_point.hpp"
#include "lava_forecast/core/green_kernel.hpp"
#include "lava_forecast/core/sph_kernel.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace lava {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// A step's loops fork OpenMP threads only when its pair work outweighs a fork and join. Below it (small flows,
// ponds of a few hundred particles that take 1e5 steps) each fork costs more than it saves, and ruinously more
// when other processes share the cores, as a spinning OpenMP thread then takes a whole time slice to wake.
constexpr std::size_t kMinPairsToFork = 8000;
constexpr int kMinNeighbours = 7;  // self included; a well-spread interior particle has about pi eta^2 = 20

/// Central-difference bed slope over +-d [m]; one-sided or the point slope where the stencil leaves the data.
Vec2 smoothedBedGradient(const Terrain& t, double x, double y, double d) {
  const double h0 = t.height(x, y);
  auto axis = [&](double ax, double ay, double point) {
    const double hp = t.height(x + ax * d, y + ay * d), hm = t.height(x - ax * d, y - ay * d);
    if (!std::isnan(hp) && !std::isnan(hm)) return (hp - hm) / (2 * d);
    if (!std::isnan(hp)) return (hp - h0) / d;
    if (!std::isnan(hm)) return (h0 - hm) / d;
    return point;
  };
  const Vec2 g = t.gradient(x, y);
  return {axis(1, 0, g.x), axis(0, 1, g.y)};
}
}

KedadryCordonnier2024Cpu::KedadryCordonnier2024Cpu(const Numerics& num, std::shared_ptr<const Terrain> terrain)
    : Solver(num), terrain_(std::move(terrain)) {
#ifdef _OPENMP
  if (num_.threads > 0) omp_set_num_threads(num_.threads);
#endif
}

void KedadryCordonnier2024Cpu::setTerrain(std::shared_ptr<const Terrain> terrain) {
  terrain_ = std::move(terrain);
  removeOutflow();
}

void KedadryCordonnier2024Cpu::addParticles(const std::vector<Vec2>& pos, const std::vector<double>& vol,
                                            double temperature) {
  const double T = std::isnan(temperature) ? num_.thermal.eruption_temperature : temperature;
  for (std::size_t i = 0; i < pos.size(); ++i) {
    p_.push(pos[i].x, pos[i].y, vol[i]);
    if (num_.thermal.enabled) p_.T.push_back(T);
  }
}

void KedadryCordonnier2024Cpu::setParticles(const ParticleSet& particles) {
  p_ = particles;
  dt_prev_ = 0.0;
  pairs_ = 0;
  p_.resize(p_.x.size());  // diagnostics missing from the caller's set start at zero
  if (!num_.thermal.enabled) p_.T.clear();
  else if (p_.T.size() != p_.x.size()) p_.T.resize(p_.x.size(), num_.thermal.eruption_temperature);
}

NeighborGrid::Periodicity KedadryCordonnier2024Cpu::periodicity() const {
  NeighborGrid::Periodicity per;
  const RasterGeometry& g = terrain_->geometry();
  per.x = terrain_->periodicX();
  per.y = terrain_->periodicY();
  per.x_min = g.x_min;
  per.y_min = g.yMin();
  per.lx = g.cols * g.dx;
  per.ly = g.rows * g.dy;
  return per;
}

double KedadryCordonnier2024Cpu::computeFields(double horizon) {
  return num_.thermal.enabled ? fields<true>(horizon) : fields<false>(horizon);
}

template <bool kThermal>
double KedadryCordonnier2024Cpu::fields(double horizon) {
  const std::size_t n = p_.size();
  if (n == 0 && !halo_) return kInf;  // a strip runs every pass, empty or not: each exchange is a meeting point
  area_.resize(n); rs_.resize(n); s_.resize(n); cgx_.resize(n); cgy_.resize(n); gsx_.resize(n); gsy_.resize(n); q0x_.resize(n); q0y_.resize(n); u0_.resize(n); dif_.resize(n);
  if constexpr (kThermal) mob_.resize(n);
  grid_.build(p_.x.data(), p_.y.data(), n, num_.support, periodicity());
  const Terrain& terrain = *terrain_;
  const double* X = p_.x.data();
  const double* Y = p_.y.data();
  const double* V = p_.volume.data();
  double* H = p_.h.data();

  // 1. Thickness by SPH summation (the particle's own volume included) with the support radius R_i found at the
  //    previous step; then R_i = eta sqrt(V_i/h_i) for the next one, so each particle keeps about pi eta^2
  //    neighbours as the flow thickens or thins. That rule assumes well-spread particles: a particle with fewer
  //    than kMinNeighbours (an isolated one, or a clump) widens its support instead, else a clump would measure
  //    itself ever thicker and run away (docs/method.md, "Supports").
  double* RS = p_.support.data();
  const double eta = num_.support / num_.spacing;
  fork_ = (pairs_ > 0 ? pairs_ : n * 20) >= kMinPairsToFork;  // before the first pass: pi eta^2 each
  std::size_t pairs = 0;
#ifdef _OPENMP
  nbr_.resize(static_cast<std::size_t>(omp_get_max_threads()));
#else
  nbr_.resize(1);
#endif
  nbr_thread_.resize(n);
  nbr_count_.resize(n);
  nbr_first_.resize(n);
  nbr_radius_.resize(n);
#pragma omp parallel if (fork_) reduction(+ : pairs)
  {
#ifdef _OPENMP
    const auto thread = static_cast<std::uint32_t>(omp_get_thread_num());
#else
    const std::uint32_t thread = 0;
#endif
    std::vector<std::uint32_t>& list = nbr_[thread];
    list.clear();
#pragma omp for schedule(static)
    for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
      const double R = RS[i] > 0 ? RS[i] : num_.support;
      std::int64_t acc = 0;
      int count = 0;
      const double distinct2 = 0.0025 * R * R;  // neighbours closer than R/20 count as the same place
      nbr_thread_[i] = thread;
      nbr_first_[i] = list.size();
      nbr_radius_[i] = R;
      grid_.forEach(X[i], Y[i], R, [&](std::uint32_t j, double, double, double r2) {
        acc += fixedpoint::toFixed(V[j] * wendland::value(std::sqrt(r2), R));
        count += (r2 > distinct2 || j == static_cast<std::uint32_t>(i)) ? 1 : 0;
        list.push_back(j);
      });
      nbr_count_[i] = static_cast<std::uint32_t>(list.size() - nbr_first_[i]);
      pairs += nbr_count_[i];
      const double h = fixedpoint::toDouble(acc) / num_.thickness_quadrature;
      H[i] = h;
      rs_[i] = R;
      area_[i] = V[i] / h;
      s_[i] = terrain.height(X[i], Y[i]) + h;
      double next = eta * std::sqrt(area_[i]);
      if (count < kMinNeighbours) next = std::max(next, 1.3 * R);
      RS[i] = std::clamp(next, num_.min_support, num_.max_support);
    }
  }
  if (halo_) halo_->exchange({rs_.data(), area_.data(), s_.data()});

  // 2. Surface gradient and flux; a step longer than the explicit diffusive limit takes them from the
  //    backward-Euler surface instead (docs/method.md, "Semi-implicit surface step").
  DiffusiveLimits lim = gradients<kThermal>(s_.data(), true);
  if (halo_) {
    halo_->exchange({dif_.data(), q0x_.data(), q0y_.data(), u0_.data()});
    lim.explicit_step = halo_->min(lim.explicit_step);
    lim.implicit_step = halo_->min(lim.implicit_step);
  }
  const double dt_diff = lim.explicit_step;
  const bool implicit = num_.implicit_gain > 1;
  const double dt_free = implicit ? lim.semiImplicitStep(dt_prev_) : dt_diff;
  const double dt_solve = std::min(dt_free, horizon);
  const bool solve = implicit && dt_solve > dt_diff;
  if (solve) {
    relaxSurface(dt_solve);
    gradients<kThermal>(sstar_.data(), false);
    if (halo_) halo_->exchange({q0x_.data(), q0y_.data(), u0_.data()});
  }

  // 3. Velocity. Green: the flux is the Shepard-normalised Green-kernel average of q0 (docs/method.md), with
  //    k = sqrt(alpha)/h of the receiving particle; ubar = q/h, bounded by the fastest 0-th order speed around.
  const bool green = num_.velocity == VelocityModel::Green;
  const double hmin = num_.min_thickness;
  const double sqa = std::sqrt(num_.alpha);
  double dt_adv = kInf;
#pragma omp parallel for schedule(static) if (fork_) reduction(min : dt_adv) reduction(+ : pairs)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    const double h = std::max(H[i], hmin);
    double ux, uy;
    if (green) {
      const double k = sqa / h;
      const double Rg = greenSupportRadius(k, num_.kernel_extent, num_.max_green_radius,
                                           num_.kernel == KernelKind::Series);
      const green::TruncatedWeights<double> w(k, Rg, num_.kernel);
      double sum = w.self(area_[i]);
      double qx = sum * q0x_[i], qy = sum * q0y_[i], umax = u0_[i];
      grid_.forEach(X[i], Y[i], Rg, [&](std::uint32_t j, double, double, double r2) {
        ++pairs;
        if (j == static_cast<std::uint32_t>(i)) return;
        const double wij = w.neighbour(std::sqrt(r2), area_[j]);
        if (wij <= 0) return;
        sum += wij;
        qx += wij * q0x_[j];
        qy += wij * q0y_[j];
        umax = std::max(umax, u0_[j]);
      });
      if (!(sum > 0)) {  // nothing resolves the kernel: the local limit
        sum = 1.0;
        qx = q0x_[i];
        qy = q0y_[i];
      }
      ux = qx / (sum * h);
      uy = qy / (sum * h);
      capSpeed(ux, uy, umax);
    } else {
      ux = q0x_[i] / h;
      uy = q0y_[i] / h;
    }
    p_.ux[i] = ux;
    p_.uy[i] = uy;
    if (ownsLimits(i)) dt_adv = std::min(dt_adv, advectionStep(num_.cfl, area_[i], std::hypot(ux, uy)));
  }
  pairs_ = pairs;
  if (halo_) dt_adv = halo_->min(dt_adv);
  if (implicit) dt_prev_ = std::min(dt_free, dt_adv);
  return std::min(solve ? dt_solve : dt_diff, dt_adv);
}

template <class F>
void KedadryCordonnier2024Cpu::forEachWithin(std::size_t i, double R, F&& f) const {
  if (i < nbr_radius_.size() && nbr_radius_[i] == R)
    grid_.forEachOf(p_.x[i], p_.y[i], nbr_[nbr_thread_[i]].data() + nbr_first_[i], nbr_count_[i], f);
  else
    grid_.forEach(p_.x[i], p_.y[i], R, f);
}

template <bool kThermal>
DiffusiveLimits KedadryCordonnier2024Cpu::gradients(const double* S, bool first) {
  // Zero-order consistent (exactly zero where S_j == S_i) and corrected to be exact for linear surfaces; where
  // the neighbourhood is too sparse to fix a plane the terrain slope fills in.
  const std::size_t n = p_.size();
  const Terrain& terrain = *terrain_;
  const double* X = p_.x.data();
  const double* Y = p_.y.data();
  const double* V = p_.volume.data();
  const double* H = p_.h.data();
  const double c = num_.lava.mobility();
  const double sqa = std::sqrt(num_.alpha);
  const bool green = num_.velocity == VelocityModel::Green, series = num_.kernel == KernelKind::Series;
  const double floor = num_.relaxation_floor;
  double dt_explicit = kInf, dt_implicit = kInf;
#pragma omp parallel for schedule(static) if (fork_) reduction(min : dt_explicit, dt_implicit)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    CorrectedGradient cg;
    double cx = 0, cy = 0;
    const double si = S[i], R = rs_[i];
    const auto ui = static_cast<std::uint32_t>(i);
    forEachWithin(static_cast<std::size_t>(i), R, [&](std::uint32_t j, double dx, double dy, double r2) {
      if (j == ui) return;
      const double r = std::sqrt(r2);
      cg.add(area_[j] * wendland::derivOverR(r, R), dx, dy, S[j] - si);
      if (first) addConcentration(area_[j], r, R, dx, dy, ui, j, cx, cy);
    });
    const double lmin = cg.smallestEigenvalue();
    double sx, sy;
    if (lmin >= CorrectedGradient::kTrusted) {
      cg.solve(sx, sy);
    } else {
      // Prior for directions the neighbourhood cannot resolve: the bed slope averaged over the support (a
      // point slope would pull particles onto the kinks of the bilinear DEM) plus the slope of the
      // reconstructed lava thickness, sum_j V_j grad W_ij, which pushes away from piled-up lava.
      Vec2 gh = smoothedBedGradient(terrain, X[i], Y[i], 0.5 * R);
      forEachWithin(static_cast<std::size_t>(i), R, [&](std::uint32_t j, double dx, double dy, double r2) {
        const double w = V[j] * wendland::derivOverR(std::sqrt(r2), R);
        gh.x += w * dx;
        gh.y += w * dy;
      });
      cg.solveAroundPrior(lmin, gh.x, gh.y, sx, sy);
    }
    gsx_[i] = sx;
    gsy_[i] = sy;
    const double h = H[i];
    if (first) {
      cgx_[i] = cx;
      cgy_[i] = cy;
      // Thermal: the mobility at the particle's temperature, times the Bingham plug factor (docs/physics.md E4). With
      // a constant law and no yield strength this is c times 1.0, bit-identical to the isothermal one.
      double ci = c;
      if constexpr (kThermal) {
        const ThermalOptions& th = num_.thermal;
        ci = rheology::binghamMobility(th.viscosity, th.yield, num_.lava.density * num_.lava.gravity, p_.T[i], h,
                                       std::hypot(sx, sy));
        mob_[i] = ci;
      }
      // D = c h^3 capped by the relaxation floor (docs/method.md, "Time step"), held for the step: a
      // semi-implicit step lags it, and the Bingham factor, at the explicit surface.
      dif_[i] = cappedDiffusivity(ci * h * h * h, R, floor);
      // The explicit limit of the SPH lubrication operator, widened where the Green kernel smooths short waves.
      const double hk = std::max(h, num_.min_thickness);
      const double l_eff = greenSmoothingLength(green, hk, sqa, num_.kernel_extent, num_.max_green_radius, series);
      const double Dk = (kThermal ? mob_[i] : c) * hk * hk * hk;
      const DiffusiveLimits li = particleDiffusiveLimits(num_.diffusion_number, R, l_eff, Dk, floor, num_.implicit_gain);
      if (ownsLimits(i)) {
        dt_explicit = std::min(dt_explicit, li.explicit_step);
        dt_implicit = std::min(dt_implicit, li.implicit_step);
      }
    }
    // 0-th order lubrication flux q0 = -D grad S and speed |ubar0| = D/h |grad S| (docs/physics.md A).
    const double D = dif_[i];
    q0x_[i] = -D * sx;
    q0y_[i] = -D * sy;
    u0_[i] = h > 0 ? D / h * std::hypot(sx, sy) : 0.0;
  }
  DiffusiveLimits lim;
  lim.explicit_step = dt_explicit;
  lim.implicit_step = dt_implicit;
  return lim;
}

void KedadryCordonnier2024Cpu::relaxSurface(double dt) {
  // Jacobi on (1 + dt sum_j a_ij) d_i = dt sum_j a_ij (S_j + d_j - S_i), d = S* - S, from d = 0. The matrix is
  // diagonally dominant, so every sweep contracts; the stiff short waves, which limit the explicit step, are
  // the ones the first sweeps settle. The couplings a_ij do not change between sweeps: they are found once, in
  // the grid's visiting order, and every sweep sums the same terms in the same order as a sweep that searched
  // the neighbours itself would, without the search and the kernel derivatives (12 bytes a coupling).
  const std::size_t n = p_.size();
  // f(j, r2, Rm) for the neighbours j that particle i couples to: within the smaller of the two supports.
  auto eachCoupled = [&](std::ptrdiff_t i, auto&& f) {
    const double Ri = rs_[i];
    forEachWithin(static_cast<std::size_t>(i), Ri, [&](std::uint32_t j, double, double, double r2) {
      const double Rm = std::min(Ri, rs_[j]);
      if (j != static_cast<std::uint32_t>(i) && r2 < Rm * Rm) f(j, r2, Rm);
    });
  };
  row_.assign(n + 1, 0);
#pragma omp parallel for schedule(static) if (fork_)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    std::size_t count = 0;
    eachCoupled(i, [&](std::uint32_t, double, double) { ++count; });
    row_[i + 1] = count;
  }
  for (std::size_t i = 0; i < n; ++i) row_[i + 1] += row_[i];
  col_.resize(row_[n]);
  a_.resize(row_[n]);
  diag_.resize(n);
#pragma omp parallel for schedule(static) if (fork_)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    const double Di = dif_[i];
    std::size_t k = row_[i];
    double diag = 0.0;
    eachCoupled(i, [&](std::uint32_t j, double r2, double Rm) {
      const double a = surfaceCoupling(area_[j], Di, dif_[j], wendland::derivOverR(std::sqrt(r2), Rm));
      col_[k] = j;
      a_[k++] = a;
      diag += a;
    });
    diag_[i] = diag;
  }
  da_.assign(n, 0.0);
  db_.resize(n);
  sstar_.resize(n);
  for (int sweep = 0; sweep < num_.implicit_sweeps; ++sweep) {
    const double* d_in = da_.data();
    double* d_out = db_.data();
#pragma omp parallel for schedule(static) if (fork_)
    for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
      const double si = s_[i];
      double sum = 0.0;
      for (std::size_t k = row_[i]; k < row_[i + 1]; ++k) sum += a_[k] * (s_[col_[k]] + d_in[col_[k]] - si);
      d_out[i] = dt * sum / (1.0 + dt * diag_[i]);
    }
    if (halo_) halo_->exchange({d_out});
    da_.swap(db_);
  }
  for (std::size_t i = 0; i < n; ++i) sstar_[i] = s_[i] + da_[i];
}

void KedadryCordonnier2024Cpu::mergeOverStacked() {
  const std::size_t n = p_.size();
  const double m = num_.merge_spacing;
  if (!(m > 0) || n < 2) return;
  constexpr std::uint32_t kNoPartner = ~std::uint32_t{0};
  const double* X = p_.x.data();
  const double* Y = p_.y.data();
  partner_.assign(n, kNoPartner);
  pdx_.resize(n);
  pdy_.resize(n);
#pragma omp parallel for schedule(static) if (fork_)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    if (!overStacked(area_[i], m)) continue;
    std::uint32_t best = kNoPartner;
    double best_r2 = m * m;
    grid_.forEach(X[i], Y[i], m, [&](std::uint32_t j, double dx, double dy, double r2) {
      if (j == static_cast<std::uint32_t>(i) || !overStacked(area_[j], m) || !nearerPartner(r2, j, best_r2, best)) return;
      best = j;
      best_r2 = r2;
      pdx_[i] = dx;
      pdy_[i] = dy;
    });
    partner_[i] = best;
  }
  // Mutual nearest pairs are disjoint, so each is merged by its lower index without a race.
  const double eta = num_.support / num_.spacing;
#pragma omp parallel for schedule(static) if (fork_)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    const std::uint32_t j = partner_[i];
    if (j == kNoPartner || j <= static_cast<std::uint32_t>(i) || partner_[j] != static_cast<std::uint32_t>(i)) continue;
    const double vi = p_.volume[i], vj = p_.volume[j];
    const Vec2 w = terrain_->wrap({X[i] - volumeMean(vi, 0.0, vj, pdx_[i]), Y[i] - volumeMean(vi, 0.0, vj, pdy_[i])});
    p_.x[i] = w.x;
    p_.y[i] = w.y;
    p_.ux[i] = volumeMean(vi, p_.ux[i], vj, p_.ux[j]);
    p_.uy[i] = volumeMean(vi, p_.uy[i], vj, p_.uy[j]);
    if (!p_.T.empty()) p_.T[i] = volumeMean(vi, p_.T[i], vj, p_.T[j]);
    p_.support[i] = std::clamp(eta * std::sqrt(area_[i] + area_[j]), num_.min_support, num_.max_support);
    p_.volume[i] = vi + vj;
    p_.volume[j] = 0.0;
  }
}

void KedadryCordonnier2024Cpu::removeOutflow() {
  std::size_t n = p_.size();
  for (std::size_t i = 0; i < n;) {
    if (p_.volume[i] > 0 && terrain_->valid(p_.x[i], p_.y[i])) {  // volume 0: absorbed by a merge
      ++i;
      continue;
    }
    outflow_ += p_.volume[i];
    --n;
    p_.x[i] = p_.x[n]; p_.y[i] = p_.y[n]; p_.volume[i] = p_.volume[n];
    p_.h[i] = p_.h[n]; p_.ux[i] = p_.ux[n]; p_.uy[i] = p_.uy[n]; p_.support[i] = p_.support[n];
    if (!p_.T.empty()) p_.T[i] = p_.T[n];
  }
  p_.resize(n);
}

void KedadryCordonnier2024Cpu::keepOwn() {
  auto keep = [&](std::vector<double>& v) {
    if (v.empty()) return;
    v.erase(v.begin() + own_last_, v.end());
    v.erase(v.begin(), v.begin() + own_first_);
  };
  for (auto* v : {&p_.x, &p_.y, &p_.volume, &p_.h, &p_.ux, &p_.uy, &p_.support, &p_.T}) keep(*v);
}

StepStats KedadryCordonnier2024Cpu::advance(double t_target) {
  StepStats st;
  st.dt_min = kInf;
  removeOutflow();
  if (halo_ && observer_) throw std::logic_error("solver: a strip of a split forecast has no step observer");
  while (t_ < t_target) {
    if (halo_) halo_->beginStep(p_, own_first_, own_last_);
    const double remaining = t_target - t_;
    const double dt_stable = computeFields(remaining);
    if (!(dt_stable > 0)) throw std::runtime_error("solver: non-positive or NaN time step at t = " + std::to_string(t_));
    // Take the remainder in one go when it is within 1% of a stable step, so no sliver steps are left.
    const double dt = remaining <= 1.01 * dt_stable ? remaining : dt_stable;
    mergeOverStacked();
    const std::size_t n = p_.size();
    const double cs = num_.shifting;
    const double u0_max = observer_ && n > 0 ? *std::max_element(u0_.begin(), u0_.begin() + n) : 0.0;
    const double total_before = observer_ ? p_.totalVolume() + outflow_ : 0.0;
#pragma omp parallel for schedule(static) if (fork_)
    for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
      // Shifting scales with the step's own displacement, so resting lava is never shifted.
      double sx, sy;
      shiftDisplacement(cs, rs_[i], std::hypot(p_.ux[i], p_.uy[i]) * dt, cgx_[i], cgy_[i], sx, sy);
      const Vec2 w = terrain_->wrap({p_.x[i] + p_.ux[i] * dt + sx, p_.y[i] + p_.uy[i] * dt + sy});
      p_.x[i] = w.x;
      p_.y[i] = w.y;
    }
    if (num_.thermal.enabled) cool(dt);
    if (halo_) keepOwn();
    removeOutflow();
    t_ = dt == remaining ? t_target : t_ + dt;
    ++st.steps;
    if (n > 0) {
      st.dt_min = std::min(st.dt_min, dt);
      st.dt_max = std::max(st.dt_max, dt);
    }
    if (observer_) observer_({t_, dt, dt_stable, &p_, u0_max, p_.totalVolume(), outflow_, total_before});
  }
  if (st.dt_min == kInf) st.dt_min = 0.0;
  return st;
}

void KedadryCordonnier2024Cpu::cool(double dt) {
  // A film at the front, thinner than min_thickness, cools as that thickness.
  const rheology::CoolingModel& m = num_.thermal.cooling;
  const double rho = num_.lava.density, hmin = num_.min_thickness;
#pragma omp parallel for schedule(static) if (fork_)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(p_.size()); ++i)
    p_.T[i] = m.cooled(p_.T[i], std::max(p_.h[i], hmin), rho, dt);
}

std::vector<double> KedadryCordonnier2024Cpu::clearance(const std::vector<Vec2>& points, double radius) const {
  std::vector<double> out(points.size(), kInf);
  if (p_.size() == 0) return out;
  NeighborGrid g;
  g.build(p_.x.data(), p_.y.data(), p_.size(), radius, periodicity());
  for (std::size_t q = 0; q < points.size(); ++q) {
    double best = kInf;
    g.forEach(points[q].x, points[q].y, radius, [&](std::uint32_t, double, double, double r2) {
      best = std::min(best, r2);
    });
    out[q] = std::sqrt(best);
  }
  return out;
}

}  // namespace lava
