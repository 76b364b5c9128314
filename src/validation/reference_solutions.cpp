#include "lava_forecast/validation/reference_solutions.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lava {
namespace validation {

SimilarityCurrent::SimilarityCurrent(Geometry g, double a) : geometry_(g), a_(a) {
  const bool axi = g == Geometry::Axisymmetric;
  const int m = axi ? 1 : 0;
  delta_ = axi ? (3 * a + 1) / 8 : (3 * a + 1) / 5;
  beta_ = axi ? (a - 1) / 4 : (2 * a - 1) / 5;
  // State (f, g) with g = xi^m f^3 f': f' = g / (xi^m f^3), g' = xi^m (beta f - delta xi f').
  auto rhs = [&](double xi, double f, double gg, double& df, double& dg) {
    const double w = std::pow(xi, m);
    df = gg / (w * f * f * f);
    dg = w * (beta_ * f - delta_ * xi * df);
  };
  // Start just behind the front, where f^2 f' = -delta xi to leading order.
  double s = 1e-10, xi = 1 - s;
  double f = std::cbrt(3 * delta_ * s), gg = std::pow(xi, m) * f * f * f * (-delta_ * xi / (f * f));
  const double xi_end = axi ? 1e-7 : 0.0;
  xi_.push_back(1.0);
  f_.push_back(0.0);
  xi_.push_back(xi);
  f_.push_back(f);
  while (xi > xi_end) {
    // Steps shrink toward the front (f ~ s^(1/3)) and, for a point source, toward xi = 0 (log singularity).
    double step = std::clamp(0.004 * std::min(1 - xi, axi ? xi : 1.0), 1e-12, 2e-4);
    step = std::min(step, xi - xi_end);
    double k1f, k1g, k2f, k2g, k3f, k3g, k4f, k4g;
    rhs(xi, f, gg, k1f, k1g);
    rhs(xi - 0.5 * step, f - 0.5 * step * k1f, gg - 0.5 * step * k1g, k2f, k2g);
    rhs(xi - 0.5 * step, f - 0.5 * step * k2f, gg - 0.5 * step * k2g, k3f, k3g);
    rhs(xi - step, f - step * k3f, gg - step * k3g, k4f, k4g);
    f -= step / 6 * (k1f + 2 * k2f + 2 * k3f + k4f);
    gg -= step / 6 * (k1g + 2 * k2g + 2 * k3g + k4g);
    xi -= step;
    if (!(f > 0) || !std::isfinite(f)) throw std::runtime_error("similarity ODE left the positive branch");
    xi_.push_back(xi);
    f_.push_back(f);
  }
  std::reverse(xi_.begin(), xi_.end());
  std::reverse(f_.begin(), f_.end());
  double I = 0, J = 0;  // int xi^m f, int xi^(m+2) f
  for (std::size_t i = 1; i < xi_.size(); ++i) {
    const double d = xi_[i] - xi_[i - 1];
    const double w0 = std::pow(xi_[i - 1], m) * f_[i - 1], w1 = std::pow(xi_[i], m) * f_[i];
    I += 0.5 * d * (w0 + w1);
    J += 0.5 * d * (w0 * xi_[i - 1] * xi_[i - 1] + w1 * xi_[i] * xi_[i]);
  }
  m2_ = J / I;
  eta_ = axi ? std::pow(2 * M_PI * I, -3.0 / 8) : std::pow(I, -3.0 / 5);
}

double SimilarityCurrent::f(double xi) const {
  if (xi >= 1) return 0.0;
  if (xi <= xi_.front()) return f_.front();
  const auto it = std::upper_bound(xi_.begin(), xi_.end(), xi);
  const std::size_t i = static_cast<std::size_t>(it - xi_.begin());
  const double w = (xi - xi_[i - 1]) / (xi_[i] - xi_[i - 1]);
  return f_[i - 1] + w * (f_[i] - f_[i - 1]);
}

double SimilarityCurrent::front(double c, double Q, double t) const {
  const double n = geometry_ == Geometry::Axisymmetric ? 8.0 : 5.0;
  return eta_ * std::pow(c * Q * Q * Q, 1.0 / n) * std::pow(t, delta_);
}

double SimilarityCurrent::thickness(double c, double Q, double t, double r) const {
  const double rN = front(c, Q, t), b0 = rN / std::pow(t, delta_);
  const double a0 = std::cbrt(b0 * b0 / c);  // the scales obey c a0^3 = b0^2
  return a0 * std::pow(t, beta_) * f(std::abs(r) / rN);
}

PlanarDamBreak1d::PlanarDamBreak1d(double c, double h0, double x0, double L, int cells)
    : c_(c), dx_(L / cells), h_(static_cast<std::size_t>(cells), 0.0) {
  for (int i = 0; i < cells; ++i) {
    const double lo = i * dx_, hi = lo + dx_;  // cell-average of the column, so the volume is exact
    h_[static_cast<std::size_t>(i)] = h0 * std::clamp((x0 - lo) / (hi - lo), 0.0, 1.0);
  }
}

void PlanarDamBreak1d::advance(double t_end) {
  const std::size_t n = h_.size();
  std::vector<double> flux(n + 1, 0.0);
  while (t_ < t_end) {
    const double hmax = *std::max_element(h_.begin(), h_.end());
    double dt = 0.4 * dx_ * dx_ / (c_ * hmax * hmax * hmax);
    dt = std::min(dt, t_end - t_);
    for (std::size_t i = 1; i < n; ++i) {
      const double a = h_[i - 1], b = h_[i];
      flux[i] = -c_ * 0.5 * (a * a * a + b * b * b) * (b - a) / dx_;
    }
    for (std::size_t i = 0; i < n; ++i) h_[i] -= dt / dx_ * (flux[i + 1] - flux[i]);
    t_ += dt;
  }
}

double PlanarDamBreak1d::momentFront(double m2) const {
  double m = 0, v = 0;
  for (std::size_t i = 0; i < h_.size(); ++i) {
    const double x = (i + 0.5) * dx_;
    v += h_[i];
    m += h_[i] * (x * x + dx_ * dx_ / 12);
  }
  return std::sqrt(m / v / m2);
}

double PlanarDamBreak1d::edge(double eps) const {
  for (std::size_t i = h_.size(); i-- > 0;)
    if (h_[i] >= eps) return (i + 1) * dx_;
  return 0.0;
}

double PlanarDamBreak1d::thickness(double x) const {
  const double u = x / dx_ - 0.5;
  if (u <= 0) return h_.front();
  const std::size_t i = static_cast<std::size_t>(u);
  if (i + 1 >= h_.size()) return i < h_.size() ? h_[i] : 0.0;
  const double w = u - i;
  return (1 - w) * h_[i] + w * h_[i + 1];
}

double PlanarDamBreak1d::volume() const {
  double v = 0;
  for (double h : h_) v += h * dx_;
  return v;
}

double ListerCurrent::front(double t) const {
  const double cs = c * tan_beta, cc = c;
  return kEtaL * std::pow(std::pow(cs, 5) * std::pow(Q, 4) / (cc * cc), 1.0 / 9) * std::pow(t, 7.0 / 9);
}

double ListerCurrent::halfWidth(double t) const { return kZetaL * std::cbrt(Q * t / tan_beta); }

double ListerCurrent::smithThickness(double x, double y) const {
  const double cs = c * tan_beta, cc = c;
  const double A = std::pow(35 * Q / (32 * cs) * std::sqrt(3 * cs / (14 * cc)), 2.0 / 7);
  const double B = std::sqrt(14 * cc * A / (3 * cs));
  return std::max(0.0, A * std::pow(x, -1.0 / 7) * (1 - y * y / (B * B * std::pow(x, 6.0 / 7))));
}

double relaxationRate(double c, double h0, double kappa, double alpha) {
  const double kh = kappa * h0;
  return c * kappa * kappa * h0 * h0 * h0 / (1 + (std::isinf(alpha) ? 0.0 : kh * kh / alpha));
}

double nusseltThickness(double c, double q, double tan_beta) { return std::cbrt(q / (c * tan_beta)); }

double paraboloidLakeLevel(double V, double Rc) { return std::sqrt(V / (M_PI * Rc)); }

}  // namespace validation
}  // namespace lava
