// Reference solutions of the lubrication equation h_t = div(c h^3 grad S) (docs/physics.md C) for the validation
// suite: similarity currents from their ODEs, a 1-D finite-volume solution for the dam break, closed forms.
#pragma once

#include <vector>

namespace lava {
namespace validation {

/// Planar (per unit width, x > 0 with symmetry at 0) or axisymmetric.
enum class Geometry { Planar, Axisymmetric };

/// Similarity current of volume Q t^a [m3, or m2 per width]: h = a0 t^beta f(xi), xi = r / r_N,
/// r_N = eta (c Q^3)^(1/n) t^delta with n = 8 (axisymmetric) or 5 (planar) (docs/physics.md C1, C2).
/// f is integrated backward from the front f ~ (3 delta (1 - xi))^(1/3) with RK4 on a grid refined there.
class SimilarityCurrent {
 public:
  SimilarityCurrent(Geometry g, double a);

  double eta() const { return eta_; }  ///< front coefficient [-]
  double delta() const { return delta_; }
  double beta() const { return beta_; }
  /// <r^2> / r_N^2 of the volume distribution [-] (3/7 for Huppert's constant-volume current).
  double secondMomentRatio() const { return m2_; }
  /// f(xi) by linear interpolation; 0 for xi >= 1 [-].
  double f(double xi) const;

  /// Front position [m] at time t [s] for mobility c = rho g / (3 mu) [1/(m s)] and source strength Q.
  double front(double c, double Q, double t) const;
  /// Thickness [m] at distance r [m] from the source (or the symmetry line) at time t [s].
  double thickness(double c, double Q, double t, double r) const;

 private:
  Geometry geometry_;
  double a_, delta_, beta_, eta_ = 0, m2_ = 0;
  std::vector<double> xi_, f_;  // increasing xi
};

/// Explicit finite-volume solution of the planar h_t = (c h^3 h_x)_x on [0, L] with no flux at both ends
/// (a wall or symmetry at 0), started from a column of height h0 [m] over [0, x0) [m].
class PlanarDamBreak1d {
 public:
  PlanarDamBreak1d(double c, double h0, double x0, double L, int cells);
  void advance(double t_end);  ///< [s]
  double time() const { return t_; }
  /// sqrt(<x^2> / m2): the front a similarity profile with second-moment ratio m2 would have [m].
  double momentFront(double m2) const;
  /// The leading edge: the first face beyond which h < eps [m].
  double edge(double eps = 1e-3) const;
  double thickness(double x) const;  ///< [m], linear between cell centres, 0 beyond L
  double volume() const;             ///< per unit width [m2]

 private:
  double c_, dx_, t_ = 0;
  std::vector<double> h_;
};

/// Lister (1992) current from a point source Q [m3/s] on a bed of slope tan_beta: its long-time front
/// x_N = eta_L (c_s^5 Q^4 / c_c^2)^(1/9) t^(7/9) and half-width Y = zeta_L (Q t / tan_beta)^(1/3), and
/// Smith's (1973) steady near-source body (docs/physics.md C4), in the solver's horizontal form c_s = c tan_beta,
/// c_c = c. eta_L = 0.81 and zeta_L = 1.0 carry the sheet's stated +-2%.
struct ListerCurrent {
  double c, Q, tan_beta;
  static constexpr double kEtaL = 0.81, kZetaL = 1.0;
  double front(double t) const;                 ///< [m] downslope of the vent
  double halfWidth(double t) const;             ///< [m]
  double smithThickness(double x, double y) const;  ///< [m], x downslope of the vent (> 0)
};

/// Decay rate [1/s] of a surface wave h0 + eps cos(kappa x) on a flat bed (docs/physics.md C6):
/// sigma = c kappa^2 h0^3 / (1 + (kappa h0)^2 / alpha); alpha = +inf gives the local model's rate.
double relaxationRate(double c, double h0, double kappa, double alpha);

/// Nusselt thickness [m] of a uniform flow of flux q [m2/s] down a bed of slope tan_beta in the solver's
/// vertical-thickness form h = (q / (c tan_beta))^(1/3) (docs/physics.md C3).
double nusseltThickness(double c, double q, double tan_beta);

/// Free-surface level [m] of a lake of volume V [m3] at rest in the paraboloid H = r^2 / (2 Rc) (docs/physics.md C5).
double paraboloidLakeLevel(double V, double Rc);

}  // namespace validation
}  // namespace lava
