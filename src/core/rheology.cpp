#include "lava_forecast/core/rheology.hpp"

#include <cmath>

namespace lava {
namespace rheology {

double radiativeCoolingTime(double T0, double T, double ambient, double a) {
  if (ambient <= 0) return (1.0 / (T * T * T) - 1.0 / (T0 * T0 * T0)) / (3.0 * a);
  const double ta3 = ambient * ambient * ambient;
  // F' = 1 / (T^4 - T_a^4), so F(T0) - F(T) is the integral of dT'/(T'^4 - T_a^4) from T to T0.
  const auto F = [&](double x) { return (std::log((x - ambient) / (x + ambient)) - 2.0 * std::atan(x / ambient)) / (4.0 * ta3); };
  return (F(T0) - F(T)) / a;
}

}  // namespace rheology
}  // namespace lava
