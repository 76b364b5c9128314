// Rheology and cooling laws of basaltic lava (docs/physics.md E). Pure functions of temperature, shared by
// the CPU and CUDA backends (LAVA_HD). Temperatures in kelvin throughout: [K].
#pragma once

#include <cmath>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace rheology {

constexpr double kStefanBoltzmann = 5.670e-8;  ///< sigma_SB [W/m2/K4]

/// How viscosity depends on temperature.
///  - Constant: mu = mu0.
///  - Exponential (Dragoni 1989, as coded in PyFLOWGO): mu = mu0 exp(b (T_ref - T)); it lumps crystallisation, so
///    it is steeper than the melt's VFT law (b = 0.04 /K multiplies mu by 55 per 100 K).
///  - Vft (Vogel-Fulcher-Tammann; Giordano, Russell & Dingwell 2008 give A, B, C per melt):
///    log10 mu = A + B / (T - C).
enum class ViscosityLaw { Constant, Exponential, Vft };

struct ViscosityModel {
  ViscosityLaw law = ViscosityLaw::Constant;
  double mu0 = 1000.0;    ///< Constant and Exponential: viscosity at T_ref [Pa s]
  double t_ref = 1423.15; ///< Exponential: reference (eruption) temperature [K]
  double b = 0.04;        ///< Exponential: log-slope [1/K]
  double A = -4.7, B = 5429.7, C = 595.5;  ///< Vft: [log10 Pa s], [K], [K] (Mauna Ulu 1974, PyFLOWGO input)

  /// mu(T) [Pa s]. Vft at or below C is not a melt: +inf (the lava does not move).
  LAVA_HD double viscosity(double T) const {
    switch (law) {
      case ViscosityLaw::Exponential: return mu0 * std::exp(b * (t_ref - T));
      case ViscosityLaw::Vft: return T > C ? std::pow(10.0, A + B / (T - C)) : INFINITY;
      default: return mu0;
    }
  }
};

/// How the Bingham yield strength depends on temperature.
///  - None: Newtonian.
///  - Constant: tau = tau0.
///  - Dragoni (1989, via PyFLOWGO): tau = 0.01 [exp(0.08 (T_liq - T)) - 1] Pa, zero above the liquidus. PyFLOWGO's
///    code puts the -1 inside the exponential, which looks like a typo; this follows the paper's form.
///  - Magflow (public MAGFLOW re-implementation): tau = 10^(13.00997 - 0.0089 T) Pa.
enum class YieldLaw { None, Constant, Dragoni, Magflow };

struct YieldModel {
  YieldLaw law = YieldLaw::None;
  double tau0 = 0.0;        ///< Constant [Pa]
  double t_liquidus = 1473.15;  ///< Dragoni [K]

  /// tau_y(T) [Pa], >= 0.
  LAVA_HD double yieldStrength(double T) const {
    switch (law) {
      case YieldLaw::Constant: return tau0;
      case YieldLaw::Dragoni: return T < t_liquidus ? 0.01 * (std::exp(0.08 * (t_liquidus - T)) - 1.0) : 0.0;
      case YieldLaw::Magflow: return std::pow(10.0, 13.00997 - 0.0089 * T);
      default: return 0.0;
    }
  }
};

/// Plug fraction zeta = tau_y / (rho g h |grad S|) [-] of a Bingham layer of thickness h [m] under the surface
/// slope |grad S| [-] (docs/physics.md E4). rho_g = rho g [Pa/m].
LAVA_HD double plugFraction(double tau_y, double rho_g, double h, double slope) {
  const double drive = rho_g * h * slope;
  return drive > 0 ? tau_y / drive : (tau_y > 0 ? INFINITY : 0.0);
}

/// Flux of a Bingham layer over the Newtonian flux c h^3 |grad S| (the same ratio for the mean velocity): the
/// plug factor (2 - 3 zeta + zeta^3) / 2 for zeta < 1, 0 from the critical thickness h_c = tau_y/(rho g |grad S|)
/// down (docs/physics.md E4). The Green model scales q0 by it.
LAVA_HD double plugFactor(double zeta) { return zeta < 1.0 ? 0.5 * (2.0 - 3.0 * zeta + zeta * zeta * zeta) : 0.0; }

/// The lubrication mobility rho g / (3 mu(T)) times the Bingham plug factor of tau_y(T) [1/(m s)], of a layer of
/// thickness h [m] under the surface slope |grad S| [-]; rho_g = rho g [Pa/m]. What both backends put in place of
/// the isothermal mobility c (docs/physics.md A, E4).
LAVA_HD double binghamMobility(const ViscosityModel& v, const YieldModel& y, double rho_g, double T, double h,
                               double slope) {
  return rho_g / (3.0 * v.viscosity(T)) * plugFactor(plugFraction(y.yieldStrength(T), rho_g, h, slope));
}

/// What cools a column of lava (docs/physics.md E3).
struct CoolingModel {
  double emissivity = 0.95;         ///< eps [-] (PyFLOWGO default)
  double ambient = 300.0;           ///< T_a, air and far-field ground [K]
  double crust_fraction = 0.0;      ///< f [-]: share of the surface covered by crust at T_crust
  double crust_temperature = 1273.15;  ///< T_crust [K] (Mauna Ulu: 1000 C)
  double convection = 10.0;         ///< h_c [W/m2/K]: C_H rho_air c_p,air U, 9 W/m2/K at Mauna Ulu
  /// Basal conduction into the ground: k_g (T - T_a) / delta [W/m2], with the ground's conductivity k_g
  /// [W/m/K] over a thermal boundary layer delta [m]. 0 = insulated base.
  double ground_conductivity = 0.0;
  double basal_layer = 1.0;         ///< delta [m]
  double heat_capacity = 1150.0;    ///< c_p [J/kg/K] (MAGFLOW)

  /// Heat lost through the top and the base of the column per unit area [W/m2] at core temperature T [K]. The
  /// crusted share radiates and convects at T_crust, the rest at T: the effective-temperature form of
  /// PyFLOWGO after Pieri & Baloga (1986).
  LAVA_HD double heatLoss(double T) const {
    const double Ta4 = ambient * ambient * ambient * ambient;
    const double Tc = crustTemperature(T);
    const double f = crust_fraction;
    const double rad = emissivity * kStefanBoltzmann *
                       (f * (Tc * Tc * Tc * Tc - Ta4) + (1.0 - f) * (T * T * T * T - Ta4));
    const double conv = convection * (f * (Tc - ambient) + (1.0 - f) * (T - ambient));
    const double base = basal_layer > 0 ? ground_conductivity * (T - ambient) / basal_layer : 0.0;
    return rad + conv + base;
  }
  /// The crust's temperature over a core at T [K]: T_crust, but a crust is never hotter than its core.
  LAVA_HD double crustTemperature(double T) const { return crust_temperature < T ? crust_temperature : T; }
  /// The radiating surface temperature [K] over a core at T: (f T_crust^4 + (1 - f) T^4)^(1/4), what a thermal
  /// camera reads.
  LAVA_HD double surfaceTemperature(double T) const {
    const double Tc = crustTemperature(T);
    return std::pow(crust_fraction * Tc * Tc * Tc * Tc + (1.0 - crust_fraction) * T * T * T * T, 0.25);
  }
  /// dT/dt [K/s] of a column of thickness h [m] and density rho [kg/m3]: rho c_p h dT/dt = -heatLoss(T).
  LAVA_HD double coolingRate(double T, double h, double rho) const {
    return h > 0 ? -heatLoss(T) / (rho * heat_capacity * h) : 0.0;
  }
  /// T [K] after an explicit step dt [s] of a column h [m], never below the ambient. Explicit is enough: the
  /// cooling time of a column (thousands of seconds for a metre, docs/physics.md E3) is far longer than any stable
  /// step of the flow.
  LAVA_HD double cooled(double T, double h, double rho, double dt) const {
    const double next = T + dt * coolingRate(T, h, rho);
    return next > ambient ? next : ambient;
  }
};

/// Closed form of radiative cooling alone (docs/physics.md E3): the time [s] a column takes from T0 to T [K] when
/// rho c_p h dT/dt = -eps sigma (T^4 - T_a^4), with a = eps sigma / (rho c_p h) [1/(K3 s)].
/// t(T) = [F(T0) - F(T)] / a, F(T) = [ln((T - T_a)/(T + T_a)) - 2 atan(T / T_a)] / (4 T_a^3); for T_a -> 0,
/// T = T0 (1 + 3 a T0^3 t)^(-1/3).
double radiativeCoolingTime(double T0, double T, double ambient, double a);

}  // namespace rheology
}  // namespace lava
