#include "lava_forecast/core/colour_map.hpp"

#include <algorithm>
#include <cmath>

namespace lava {

Rgb thicknessColour(double h, double h_max) {
  struct Stop {
    double t, r, g, b;
  };
  static const Stop kStops[] = {{0.0, 150, 10, 0}, {0.3, 205, 40, 0}, {0.6, 245, 110, 0}, {0.85, 255, 180, 30},
                                {1.0, 255, 235, 120}};
  const double t = h_max > 0 && std::isfinite(h) ? std::clamp(h / h_max, 0.0, 1.0) : 0.0;
  int k = 0;
  while (k < 3 && t > kStops[k + 1].t) ++k;
  const Stop &a = kStops[k], &b = kStops[k + 1];
  const double f = (t - a.t) / (b.t - a.t);
  auto mix = [f](double u, double v) { return static_cast<std::uint8_t>(std::lround(u + f * (v - u))); };
  return {mix(a.r, b.r), mix(a.g, b.g), mix(a.b, b.b)};
}

double niceScaleTop(double h) {
  if (!(h > 0) || !std::isfinite(h)) return 1.0;
  const double decade = std::pow(10.0, std::floor(std::log10(h)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= h * (1 - 1e-12)) return m * decade;
  return 10 * decade;
}

double thicknessScaleTop(const Grid<float>& thickness) {
  float h_max = 0;
  for (float h : thickness.data)
    if (std::isfinite(h)) h_max = std::max(h_max, h);
  return niceScaleTop(h_max);
}

double hillshade(const Grid<double>& z, int c, int r) {
  const double z0 = z.at(c, r);
  if (std::isnan(z0)) return NAN;
  auto at = [&](int dc, int dr) {
    const int cc = c + dc, rr = r + dr;
    if (cc < 0 || rr < 0 || cc >= z.geo.cols || rr >= z.geo.rows) return z0;
    const double v = z.at(cc, rr);
    return std::isnan(v) ? z0 : v;
  };
  // Horn (1981): x to the east, y to the north (row 0 is the northern row).
  const double dzdx = ((at(1, -1) + 2 * at(1, 0) + at(1, 1)) - (at(-1, -1) + 2 * at(-1, 0) + at(-1, 1))) / (8 * z.geo.dx);
  const double dzdy = ((at(-1, -1) + 2 * at(0, -1) + at(1, -1)) - (at(-1, 1) + 2 * at(0, 1) + at(1, 1))) / (8 * z.geo.dy);
  constexpr double kAzimuth = 315.0 * M_PI / 180.0, kAltitude = 45.0 * M_PI / 180.0;
  // Unit normal (-dz/dx, -dz/dy, 1)/n against the light (sin az cos alt, cos az cos alt, sin alt), azimuth from north.
  const double lx = std::sin(kAzimuth) * std::cos(kAltitude), ly = std::cos(kAzimuth) * std::cos(kAltitude);
  const double lz = std::sin(kAltitude);
  const double n = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1);
  return std::max(0.0, (-dzdx * lx - dzdy * ly + lz) / n);
}

}  // namespace lava
