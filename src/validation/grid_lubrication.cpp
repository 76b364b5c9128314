// Finite volumes for h_t = div(c h^3 grad S) + sources, S = H + h, on the DEM's cells refined `refine` times
// (docs/method.md, "Reference solver on the DEM grid (validation/grid_lubrication)").
//
// Face flux: F = c h_f^3 (S_donor - S_acceptor) x face length / centre distance [m3/s], from the side of higher S
// (the donor). h_f is the donor's thickness moved towards the acceptor's by the van Leer slope of the donor-side
// pair, h_f = h_d + a b / (a + b) when a = h_d - h_behind and b = h_acc - h_d share a sign, else h_d: an
// upwind-in-S, TVD-limited (MUSCL) reconstruction of the thickness at the face. Why this one:
//  - A lake at rest is exact: S_L == S_R gives a zero flux to the bit, whatever h_f.
//  - A dry donor has h_f = 0 (a <= 0 <= b), so a dry cell above a neighbour's lake surface neither loses nor gains.
//  - h_f lies between h_d and h_acc and below 2 h_d, so the outflow of a cell vanishes with its lava, and with
//    the step limits below no cell is ever drained past empty on the test worlds; a donor-volume limiter (a cell
//    sends at most its lava in a step, every outgoing face scaled alike) guarantees h >= 0 regardless and
//    conserves volume, since each face's transfer is one number given to one side and taken from the other.
//  - Where h is smooth h_f is second-order (the mean of the two cells). Huppert's current spread from r_N = 20 to
//    40 m converges as with the mean of h^3 (moment-front error 1.35%, 0.53%, 0.21% on 4, 2, 1 m cells, against
//    1.24%, 0.49%, 0.20%) and 3-6x better than with the donor's h^3 (4.4%, 2.4%, 1.3%).
//  - Down a slope, where the flux is advective (cell Peclet 3 |grad H| dx / h >> 1), the mean of h^3 is a central
//    scheme and oscillates under forward Euler: a vent on a 20% plane at 8, 4, 2 m cells left 5, 3, 2 spurious
//    maxima along the centreline and needed the limiter on 1138-61088 cell-steps; this reconstruction left none
//    and never limited. It is TVD under forward Euler for a kinematic-wave Courant number up to 1/2, hence kCfl.
// Step: dt = min(kSafety / (2 c h_max^3 (1/dx^2 + 1/dy^2)), kCfl d / max(3 c h_f^2 |dS| / d)), the diffusive
// limit dx^2 / (4 D) of D = c h^3 and the kinematic-wave CFL, clipped to t_end and to the vents' schedule points;
// a vent also keeps the layer it adds in one step within the diffusive limit.
#include "lava_forecast/validation/grid_lubrication.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "lava_forecast/core/number_text.hpp"
#include "lava_forecast/core/terrain.hpp"

namespace lava {
namespace validation {
namespace {

constexpr int kMargin = 2;                      // dry cells kept around the wet ones; lava moves <= 1 cell a step
constexpr std::size_t kMinCellsToFork = 16384;  // window cells below which a step stays on one thread
constexpr std::uint8_t kValid = 1, kVentCell = 2, kBorder = 4;  // kBorder: beside nodata or the grid's edge

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}
/// Face thickness h_f [m] (mobility h_f^3) of lava leaving `donor` (the side of higher S) towards `acceptor`;
/// `behind` is the cell beyond the donor. Upwind-biased, van Leer limited: between donor and acceptor, 0 for a
/// dry donor. All thicknesses [m], >= 0.
inline double faceThickness(double behind, double donor, double acceptor) {
  const double a = donor - behind, b = acceptor - donor;
  if (!(a * b > 0)) return donor;
  // The clamp keeps rounding from carrying h_f past the acceptor (below zero at a dry one).
  return std::clamp(donor + a * b / (a + b), std::min(donor, acceptor), std::max(donor, acceptor));
}

}  // namespace

double GridBudget::relativeError() const {
  const double total = placed + erupted, miss = std::abs(total - resident - outflow());
  if (total > 0) return miss / total;
  return miss == 0 ? 0.0 : std::numeric_limits<double>::infinity();
}

GridLubrication::GridLubrication(std::shared_ptr<const Terrain> dem, int refine, const LavaProperties& lava,
                                 std::vector<GridVent> vents, double arrival_threshold)
    : dem_(std::move(dem)), refine_(refine), c_(lava.mobility()), threshold_(arrival_threshold) {
  require(dem_ != nullptr, "grid lubrication: no terrain");
  require(refine_ >= 1, "grid lubrication: refine must be at least 1 (got " + std::to_string(refine_) + ")");
  require(std::isfinite(lava.density) && lava.density > 0,
          "grid lubrication: lava density must be positive [kg/m3] (got " + numberText(lava.density) + ")");
  require(std::isfinite(lava.viscosity) && lava.viscosity > 0,
          "grid lubrication: lava viscosity must be positive [Pa s] (got " + numberText(lava.viscosity) + ")");
  require(std::isfinite(lava.gravity) && lava.gravity > 0,
          "grid lubrication: gravity must be positive [m/s2] (got " + numberText(lava.gravity) + ")");
  require(std::isfinite(threshold_) && threshold_ > 0,
          "grid lubrication: arrival threshold must be positive [m] (got " + numberText(threshold_) + ")");

  const RasterGeometry& d = dem_->geometry();
  geo_ = d;
  geo_.cols = d.cols * refine_;
  geo_.rows = d.rows * refine_;
  geo_.dx = d.dx / refine_;
  geo_.dy = d.dy / refine_;
  nx_ = geo_.cols;
  ny_ = geo_.rows;
  dx_ = geo_.dx;
  dy_ = geo_.dy;
  area_ = dx_ * dy_;

  const std::size_t n = geo_.size();
  h_.assign(n, 0.0);
  bed_.assign(n, 0.0);
  hmax_.assign(n, 0.0);
  arrival_.assign(n, std::numeric_limits<double>::quiet_NaN());
  valid_.assign(n, 0);
  for (int r = 0; r < ny_; ++r)
    for (int c = 0; c < nx_; ++c) {
      const double z = dem_->height(geo_.cellCentreX(c), geo_.cellCentreY(r));
      const std::size_t i = static_cast<std::size_t>(r) * nx_ + c;
      if (std::isnan(z)) continue;
      bed_[i] = z;
      valid_[i] = kValid;
    }
  for (int r = 0; r < ny_; ++r)
    for (int c = 0; c < nx_; ++c) {
      std::uint8_t& v = valid_[static_cast<std::size_t>(r) * nx_ + c];
      auto hole = [&](int cc, int rr) {
        return cc < 0 || cc >= nx_ || rr < 0 || rr >= ny_ ||
               !(valid_[static_cast<std::size_t>(rr) * nx_ + cc] & kValid);
      };
      if ((v & kValid) && (hole(c - 1, r) || hole(c + 1, r) || hole(c, r - 1) || hole(c, r + 1))) v |= kBorder;
    }

  for (std::size_t k = 0; k < vents.size(); ++k) {
    const GridVent& v = vents[k];
    const std::string who =
        "grid vent " + std::to_string(k) + " at (" + numberText(v.position.x) + ", " + numberText(v.position.y) + ")";
    require(std::isfinite(v.position.x) && std::isfinite(v.position.y), who + ": position is not finite");
    require(d.contains(v.position.x, v.position.y), who + " is outside the map (x " + numberText(d.x_min) + " .. " +
                                                        numberText(d.xMax()) + ", y " + numberText(d.yMin()) + " .. " +
                                                        numberText(d.y_max) + ")");
    require(dem_->valid(v.position.x, v.position.y), who + " is on a nodata cell of the map");
    require(std::isfinite(v.radius) && v.radius >= 0,
            who + ": radius must be finite and >= 0 [m] (got " + numberText(v.radius) + ")");
    const RateSchedule& s = v.rate;
    require(!s.points.empty(), who + ": no effusion rate given");
    require(std::isfinite(s.start) && !std::isnan(s.end) && s.end > s.start, who + ": end must come after start");
    double last = -std::numeric_limits<double>::infinity();
    for (const auto& p : s.points) {
      require(std::isfinite(p.first) && p.first > last, who + ": schedule times must be finite and increase strictly");
      require(std::isfinite(p.second) && p.second >= 0,
              who + ": effusion rate must be finite and >= 0 [m3/s] (got " + numberText(p.second) + ")");
      last = p.first;
    }

    Source src{s, {}};
    const int cc = std::clamp(geo_.colOf(v.position.x), 0, nx_ - 1);
    const int cr = std::clamp(geo_.rowOf(v.position.y), 0, ny_ - 1);
    const int reach_c = static_cast<int>(std::ceil(v.radius / dx_)) + 1;
    const int reach_r = static_cast<int>(std::ceil(v.radius / dy_)) + 1;
    for (int r = std::max(0, cr - reach_r); r <= std::min(ny_ - 1, cr + reach_r); ++r)
      for (int c = std::max(0, cc - reach_c); c <= std::min(nx_ - 1, cc + reach_c); ++c) {
        const std::size_t i = static_cast<std::size_t>(r) * nx_ + c;
        const bool own = c == cc && r == cr;
        const double ddx = geo_.cellCentreX(c) - v.position.x, ddy = geo_.cellCentreY(r) - v.position.y;
        if ((valid_[i] & kValid) && (own || ddx * ddx + ddy * ddy <= v.radius * v.radius)) src.cells.push_back(i);
      }
    require(!src.cells.empty(), who + " is on a nodata cell of the map");
    for (std::size_t i : src.cells) valid_[i] |= kVentCell;
    for (double t : s.breakpoints(-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()))
      events_.push_back(t);
    sources_.push_back(std::move(src));
  }
  std::sort(events_.begin(), events_.end());
  events_.erase(std::unique(events_.begin(), events_.end()), events_.end());
  for (const Source& s : sources_) vent_cells_.insert(vent_cells_.end(), s.cells.begin(), s.cells.end());
  std::sort(vent_cells_.begin(), vent_cells_.end());
  vent_cells_.erase(std::unique(vent_cells_.begin(), vent_cells_.end()), vent_cells_.end());
}

void GridLubrication::resetWindow() {
  wc0_ = nx_;
  wc1_ = -1;
  wr0_ = ny_;
  wr1_ = -1;
  for (int r = 0; r < ny_; ++r)
    for (int c = 0; c < nx_; ++c)
      if (h_[static_cast<std::size_t>(r) * nx_ + c] > 0) addWet(c, r);
  setWindowFromWet();
}

void GridLubrication::addWet(int c, int r) {
  wc0_ = std::min(wc0_, c);
  wc1_ = std::max(wc1_, c);
  wr0_ = std::min(wr0_, r);
  wr1_ = std::max(wr1_, r);
}

void GridLubrication::setWindowFromWet() {
  if (wc1_ < wc0_) {
    win_ = Window{};
    return;
  }
  win_.c0 = std::max(0, wc0_ - kMargin);
  win_.c1 = std::min(nx_ - 1, wc1_ + kMargin);
  win_.r0 = std::max(0, wr0_ - kMargin);
  win_.r1 = std::min(ny_ - 1, wr1_ + kMargin);
}

void GridLubrication::setThickness(const Grid<double>& h) {
  require(h.geo.sameGrid(geo_) && h.data.size() == geo_.size(),
          "grid lubrication: setThickness needs the solver's fine geometry (" + std::to_string(nx_) + " x " +
              std::to_string(ny_) + " cells of " + numberText(dx_) + " m)");
  for (std::size_t i = 0; i < h_.size(); ++i)
    if ((valid_[i] & kValid) && !(std::isfinite(h.data[i]) && h.data[i] >= 0))
      throw InputError("grid lubrication: thickness must be finite and >= 0 [m] (got " + numberText(h.data[i]) + ")");
  double before = 0, after = 0;
  for (std::size_t i = 0; i < h_.size(); ++i) {
    if (!(valid_[i] & kValid)) continue;
    before += h_[i];
    after += h.data[i];
    h_[i] = h.data[i];
    hmax_[i] = std::max(hmax_[i], h_[i]);
    if (std::isnan(arrival_[i]) && h_[i] >= threshold_) arrival_[i] = t_;
  }
  placed_ += (after - before) * area_;
  resetWindow();
}

double GridLubrication::sourceStep(double t, double dt) const {
  // A fresh layer q dt / A [m] at a vent of area A must itself meet the diffusive limit:
  // dt (q dt / A)^3 <= kSafety / (2 c (1/dx^2 + 1/dy^2)).
  double out = std::numeric_limits<double>::infinity();
  const double k = kSafety / (2 * c_ * (1 / (dx_ * dx_) + 1 / (dy_ * dy_)));
  for (const Source& s : sources_) {
    double q = s.rate.rate(t);
    if (std::isfinite(dt)) q = std::max(q, s.rate.volume(t, t + dt) / dt);
    if (!(q > 0)) continue;
    const double A = static_cast<double>(s.cells.size()) * area_;
    out = std::min(out, std::pow(k * A * A * A / (q * q * q), 0.25));
  }
  return out;
}

void GridLubrication::advance(double t_end) {
  require(!std::isnan(t_end), "grid lubrication: advance to NaN");
  while (t_ < t_end) {
    const auto ev = std::upper_bound(events_.begin(), events_.end(), t_);
    const double t_next = ev != events_.end() ? std::min(t_end, *ev) : t_end;
    if (win_.empty()) {
      bool erupting = false;
      for (const Source& s : sources_) erupting = erupting || s.rate.volume(t_, t_next) > 0;
      if (!erupting) {  // nothing to move and nothing to add before the next event
        t_ = t_next;
        continue;
      }
    }
    double dt = win_.empty() ? std::numeric_limits<double>::infinity() : rawFluxes();
    dt = std::min(dt, t_next - t_);
    dt = std::min(dt, sourceStep(t_, dt));
    if (!(dt > 0) || t_ + dt == t_)
      throw std::runtime_error("grid lubrication: the time step collapsed at t = " + numberText(t_) + " s");
    const bool clipped = t_ + dt >= t_next;
    step(clipped ? t_next - t_ : dt);
    t_ = clipped ? t_next : t_ + dt;
  }
}

void GridLubrication::step(double dt) {
  // The vent cells' thickness before the step, for their arrival times once the sources are in.
  vent_h0_.resize(vent_cells_.size());
  for (std::size_t k = 0; k < vent_cells_.size(); ++k) vent_h0_[k] = h_[vent_cells_[k]];

  wc0_ = nx_;
  wc1_ = -1;
  wr0_ = ny_;
  wr1_ = -1;
  if (!win_.empty()) applyFluxes(dt);

  for (const Source& s : sources_) {
    const double v = s.rate.volume(t_, t_ + dt);
    if (!(v > 0)) continue;
    erupted_ += v;
    const double dh = v / (static_cast<double>(s.cells.size()) * area_);
    for (std::size_t i : s.cells) h_[i] += dh;
  }
  for (std::size_t k = 0; k < vent_cells_.size(); ++k) {
    const std::size_t i = vent_cells_[k];
    const double h0 = vent_h0_[k], h1 = h_[i];
    hmax_[i] = std::max(hmax_[i], h1);
    if (std::isnan(arrival_[i]) && h1 >= threshold_) arrival_[i] = t_ + dt * (threshold_ - h0) / (h1 - h0);
    if (h1 > 0) addWet(static_cast<int>(i % nx_), static_cast<int>(i / nx_));
  }
  setWindowFromWet();
  last_dt_ = dt;
  ++steps_;
}

double GridLubrication::rawFluxes() {
  const int c0 = win_.c0, c1 = win_.c1, r0 = win_.r0, r1 = win_.r1;
  const int nwc = c1 - c0 + 1, nwr = r1 - r0 + 1;
  const bool fork = static_cast<std::size_t>(nwc) * nwr >= kMinCellsToFork;
  fx_.resize(static_cast<std::size_t>(nwr) * (nwc + 1));
  fy_.resize(static_cast<std::size_t>(nwr + 1) * nwc);

  auto idx = [&](int c, int r) { return static_cast<std::size_t>(r) * nx_ + c; };
  auto inside = [&](int c, int r) { return c >= 0 && c < nx_ && r >= 0 && r < ny_; };
  auto valid = [&](int c, int r) { return inside(c, r) && (valid_[idx(c, r)] & kValid); };
  auto hOf = [&](int c, int r) { return inside(c, r) ? h_[idx(c, r)] : 0.0; };  // h is 0 on nodata
  const double kx = c_ * dy_ / dx_, ky = c_ * dx_ / dy_;  // c x face length / centre distance [1/(m s)]
  const double wx = 1 / (dx_ * dx_), wy = 1 / (dy_ * dy_);

  // Flux [m3/s] between two cells with data, positive from a to b; ba and bb are the thicknesses behind a and b,
  // `wave` gathers the largest h_f^2 |dS| / d^2 [m/s / c].
  auto between = [](double ba, double ha, double sa, double hb, double sb, double bb, double k, double w,
                    double& wave) -> double {
    if (sa > sb) {
      const double hf = faceThickness(ba, ha, hb);
      wave = std::max(wave, hf * hf * (sa - sb) * w);
      return k * hf * hf * hf * (sa - sb);
    }
    if (sb > sa) {
      const double hf = faceThickness(bb, hb, ha);
      wave = std::max(wave, hf * hf * (sb - sa) * w);
      return -k * hf * hf * hf * (sb - sa);
    }
    return 0.0;  // a lake at rest, to the bit
  };
  // Flux [m3/s] between cell a and cell b = a + (dc, dr) where one is off the grid or nodata: a ghost of h = 0
  // that only receives. Off the grid its bed is extrapolated from the two edge cells; on nodata it is the
  // donor's own bed.
  auto ghost = [&](int ca, int ra, int dc, int dr, double k, double w, double& wave) -> double {
    const int cb = ca + dc, rb = ra + dr;
    const bool va = valid(ca, ra);
    if (va == valid(cb, rb)) return 0.0;  // two ghosts
    const int cv = va ? ca : cb, rv = va ? ra : rb, oc = va ? dc : -dc, orr = va ? dr : -dr;
    const double hv = h_[idx(cv, rv)];
    if (!(hv > 0)) return 0.0;
    double drop = hv;  // S_v - S_ghost [m]
    if (!inside(cv + oc, rv + orr)) {
      const double z = bed_[idx(cv, rv)], inner = valid(cv - oc, rv - orr) ? bed_[idx(cv - oc, rv - orr)] : z;
      drop = z + hv - (2 * z - inner);
      if (!(drop > 0)) return 0.0;
    }
    const double hf = faceThickness(hOf(cv - oc, rv - orr), hv, 0.0);
    wave = std::max(wave, hf * hf * drop * w);
    return (va ? k : -k) * hf * hf * hf * drop;
  };

  // Iteration j fills row j's x-faces and the y-faces between rows j - 1 and j (and the last row's southern
  // ones). Faces on the window's border are zero (both sides dry) unless on the grid's edge.
  double hmax = 0, wave = 0;
#pragma omp parallel for schedule(static) reduction(max : hmax, wave) if (fork)
  for (int j = 0; j < nwr; ++j) {
    const int r = r0 + j;
    const double* h = &h_[idx(0, r)];
    const double* z = &bed_[idx(0, r)];
    const std::uint8_t* v = &valid_[idx(0, r)];
    double* f = &fx_[static_cast<std::size_t>(j) * (nwc + 1)];
    f[0] = c0 == 0 ? ghost(-1, r, 1, 0, kx, wx, wave) : 0.0;
    f[nwc] = c1 == nx_ - 1 ? ghost(nx_ - 1, r, 1, 0, kx, wx, wave) : 0.0;
    for (int k = 1; k < nwc; ++k) {
      const int c = c0 + k;  // the face between c - 1 and c
      if (!(v[c - 1] & v[c] & kValid)) {
        f[k] = ghost(c - 1, r, 1, 0, kx, wx, wave);
      } else if (h[c - 1] == 0 && h[c] == 0) {
        f[k] = 0.0;
      } else {
        f[k] = between(c > 1 ? h[c - 2] : 0.0, h[c - 1], z[c - 1] + h[c - 1], h[c], z[c] + h[c],
                       c + 1 < nx_ ? h[c + 1] : 0.0, kx, wx, wave);
      }
    }
    for (int i = 0; i < nwc; ++i) hmax = std::max(hmax, h[c0 + i]);

    for (int k = j; k <= (j == nwr - 1 ? nwr : j); ++k) {
      const int rr = r0 + k;  // the faces between rows rr - 1 (north) and rr
      double* g = &fy_[static_cast<std::size_t>(k) * nwc];
      if ((k == 0 && rr > 0) || (k == nwr && rr < ny_)) {
        std::fill(g, g + nwc, 0.0);
      } else if (rr == 0 || rr == ny_) {
        for (int i = 0; i < nwc; ++i) g[i] = ghost(c0 + i, rr - 1, 0, 1, ky, wy, wave);
      } else {
        const double* ha = &h_[idx(0, rr - 1)];
        const double* hb = &h_[idx(0, rr)];
        const double* za = &bed_[idx(0, rr - 1)];
        const double* zb = &bed_[idx(0, rr)];
        const std::uint8_t* va = &valid_[idx(0, rr - 1)];
        const std::uint8_t* vb = &valid_[idx(0, rr)];
        const double* hba = rr > 1 ? &h_[idx(0, rr - 2)] : nullptr;
        const double* hbb = rr + 1 < ny_ ? &h_[idx(0, rr + 1)] : nullptr;
        for (int i = 0; i < nwc; ++i) {
          const int c = c0 + i;
          if (!(va[c] & vb[c] & kValid)) {
            g[i] = ghost(c, rr - 1, 0, 1, ky, wy, wave);
          } else if (ha[c] == 0 && hb[c] == 0) {
            g[i] = 0.0;
          } else {
            g[i] = between(hba ? hba[c] : 0.0, ha[c], za[c] + ha[c], hb[c], zb[c] + hb[c], hbb ? hbb[c] : 0.0, ky, wy,
                           wave);
          }
        }
      }
    }
  }

  double dt = std::numeric_limits<double>::infinity();
  // Diffusion: forward Euler on D = c h^3 is stable for dt 2 D (1/dx^2 + 1/dy^2) <= 1 (dx^2 / (4 D) on squares).
  if (hmax > 0) dt = kSafety / (2 * c_ * hmax * hmax * hmax * (wx + wy));
  // Advection down the bed: the kinematic wave 3 c h_f^2 |dS| / d crosses at most kCfl of a cell per step.
  if (wave > 0) dt = std::min(dt, kCfl / (3 * c_ * wave));
  return dt;
}

void GridLubrication::applyFluxes(double dt) {
  const int c0 = win_.c0, c1 = win_.c1, r0 = win_.r0, r1 = win_.r1;
  const int nwc = c1 - c0 + 1, nwr = r1 - r0 + 1;
  const bool fork = static_cast<std::size_t>(nwc) * nwr >= kMinCellsToFork;
  // Each cell's outflow scale, with a border of ones so that a ghost or a cell beyond the window reads 1.
  const int sw = nwc + 2;
  scale_.assign(static_cast<std::size_t>(sw) * (nwr + 2), 1.0);
  row_edge_.assign(static_cast<std::size_t>(nwr), 0.0);
  row_nodata_.assign(static_cast<std::size_t>(nwr), 0.0);
  auto idx = [&](int c, int r) { return static_cast<std::size_t>(r) * nx_ + c; };

  // Donor-volume limiter: a cell whose outflow over dt would exceed its lava sends only its lava.
  std::size_t limited = 0;
#pragma omp parallel for schedule(static) reduction(+ : limited) if (fork)
  for (int j = 0; j < nwr; ++j) {
    const double* f = &fx_[static_cast<std::size_t>(j) * (nwc + 1)];
    const double* n = &fy_[static_cast<std::size_t>(j) * nwc];
    const double* s = &fy_[static_cast<std::size_t>(j + 1) * nwc];
    const double* h = &h_[idx(c0, r0 + j)];
    for (int i = 0; i < nwc; ++i) {
      const double out = std::max(0.0, -f[i]) + std::max(0.0, f[i + 1]) + std::max(0.0, -n[i]) + std::max(0.0, s[i]);
      const double have = h[i] * area_;
      if (out * dt > have) {
        scale_[static_cast<std::size_t>(j + 1) * sw + i + 1] = have / (out * dt);
        ++limited;
      }
    }
  }
  limited_ += limited;

  // Transfer [m3] through a face = flux x the donor's scale x dt, the same expression from either side, so what
  // one cell loses its neighbour gains. Cells beside a ghost add what they send it to the row's outflow.
  int bc0 = nx_, bc1 = -1, br0 = ny_, br1 = -1;
  const double t0 = t_;
#pragma omp parallel for schedule(static) reduction(min : bc0, br0) reduction(max : bc1, br1) if (fork)
  for (int j = 0; j < nwr; ++j) {
    const int r = r0 + j;
    const double* f = &fx_[static_cast<std::size_t>(j) * (nwc + 1)];
    const double* n = &fy_[static_cast<std::size_t>(j) * nwc];
    const double* s = &fy_[static_cast<std::size_t>(j + 1) * nwc];
    const double* sn = &scale_[static_cast<std::size_t>(j) * sw + 1];  // the row to the north
    const double* sc = &scale_[static_cast<std::size_t>(j + 1) * sw + 1];
    const double* ss = &scale_[static_cast<std::size_t>(j + 2) * sw + 1];
    double edge = 0, sink = 0;
    for (int i = 0; i < nwc; ++i) {
      const std::size_t p = idx(c0 + i, r);
      const std::uint8_t flags = valid_[p];
      if (!(flags & kValid)) continue;
      const double qw = f[i] * (f[i] > 0 ? sc[i - 1] : sc[i]) * dt;
      const double qe = f[i + 1] * (f[i + 1] > 0 ? sc[i] : sc[i + 1]) * dt;
      const double qn = n[i] * (n[i] > 0 ? sn[i] : sc[i]) * dt;
      const double qs = s[i] * (s[i] > 0 ? sc[i] : ss[i]) * dt;
      const double h0 = h_[p];
      // A limited cell can land a rounding error below zero; the clip adds at most that to the budget.
      const double h1 = std::max(0.0, h0 + ((qw - qe) + (qn - qs)) / area_);
      h_[p] = h1;
      if (flags & kBorder) {
        const int c = c0 + i;
        auto gone = [&](int gc, int gr, double q) {
          if (!(q > 0)) return;
          if (gc < 0 || gc >= nx_ || gr < 0 || gr >= ny_)
            edge += q;
          else if (!(valid_[idx(gc, gr)] & kValid))
            sink += q;
        };
        gone(c - 1, r, -qw);
        gone(c + 1, r, qe);
        gone(c, r - 1, -qn);
        gone(c, r + 1, qs);
      }
      if (h1 > 0) {
        bc0 = std::min(bc0, c0 + i);
        bc1 = std::max(bc1, c0 + i);
        br0 = std::min(br0, r);
        br1 = std::max(br1, r);
      }
      if (flags & kVentCell) continue;  // done once the sources are in
      if (h1 > hmax_[p]) hmax_[p] = h1;
      if (std::isnan(arrival_[p]) && h1 >= threshold_) arrival_[p] = t0 + dt * (threshold_ - h0) / (h1 - h0);
    }
    row_edge_[j] = edge;
    row_nodata_[j] = sink;
  }
  for (int j = 0; j < nwr; ++j) {  // in order, so the sums do not depend on the threads
    out_edge_ += row_edge_[j];
    out_nodata_ += row_nodata_[j];
  }
  if (bc1 >= 0) {
    addWet(bc0, br0);
    addWet(bc1, br1);
  }
}

namespace {
Grid<double> masked(const RasterGeometry& g, const std::vector<double>& v, const std::vector<std::uint8_t>& valid) {
  Grid<double> out = Grid<double>::filledNaN(g);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (valid[i] & kValid) out.data[i] = v[i];
  return out;
}
}  // namespace

Grid<double> GridLubrication::thickness() const { return masked(geo_, h_, valid_); }
Grid<double> GridLubrication::maxThickness() const { return masked(geo_, hmax_, valid_); }
Grid<double> GridLubrication::arrivalTime() const { return masked(geo_, arrival_, valid_); }
Grid<double> GridLubrication::bed() const { return masked(geo_, bed_, valid_); }

Grid<double> GridLubrication::onDemGrid(const Grid<double>& fine) const {
  require(fine.geo.sameGrid(geo_) && fine.data.size() == geo_.size(),
          "grid lubrication: onDemGrid needs a field on the solver's fine geometry");
  const RasterGeometry& d = dem_->geometry();
  Grid<double> out(d);
  const double n = static_cast<double>(refine_) * refine_;
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) {
      double s = 0;
      for (int j = 0; j < refine_; ++j)
        for (int i = 0; i < refine_; ++i) {
          const double v = fine.at(c * refine_ + i, r * refine_ + j);
          s = i == 0 && j == 0 ? v : s + v;
        }
      out.at(c, r) = s / n;
    }
  return out;
}

GridBudget GridLubrication::budget() const {
  GridBudget b;
  b.placed = placed_;
  b.erupted = erupted_;
  b.outflow_edge = out_edge_;
  b.outflow_nodata = out_nodata_;
  double v = 0;
  if (!win_.empty())
    for (int r = win_.r0; r <= win_.r1; ++r)
      for (int c = win_.c0; c <= win_.c1; ++c) v += h_[static_cast<std::size_t>(r) * nx_ + c];
  b.resident = v * area_;
  return b;
}

}  // namespace validation
}  // namespace lava
