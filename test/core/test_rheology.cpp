// The rheology and cooling laws of docs/physics.md E against its tables, closed forms and a quadrature.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/core/rheology.hpp"

using namespace lava::rheology;

namespace {
constexpr double kC = 273.15;  // [K] at 0 C

/// RK4 of dT/dt = model.coolingRate(T, h, rho) from T0 until T falls to `until`; returns that time [s].
double timeToCool(const CoolingModel& m, double T0, double until, double h, double rho, double dt = 0.5) {
  double T = T0, t = 0;
  while (true) {
    const auto f = [&](double x) { return m.coolingRate(x, h, rho); };
    const double k1 = f(T), k2 = f(T + 0.5 * dt * k1), k3 = f(T + 0.5 * dt * k2), k4 = f(T + dt * k3);
    const double next = T + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (next <= until) return t + dt * (T - until) / (T - next);  // linear within the last step
    T = next;
    t += dt;
  }
}
}  // namespace

TEST(Rheology, VftMatchesTheMaunaUluTable) {
  const ViscosityModel mu{ViscosityLaw::Vft};  // A, B, C default to Mauna Ulu 1974 (docs/physics.md E1)
  const double table[][2] = {{1200, 31}, {1165, 55}, {1150, 73}, {1100, 192}, {1050, 578}, {1000, 2050}, {950, 8900}};
  for (const auto& row : table) EXPECT_NEAR(mu.viscosity(row[0] + kC), row[1], 0.015 * row[1]) << row[0] << " C";
  ViscosityModel morb{ViscosityLaw::Vft};  // GRD 2008, dry N-MORB
  morb.A = -4.55;
  morb.B = 5406;
  morb.C = 615.7;
  EXPECT_NEAR(morb.viscosity(1150 + kC), 140, 1.0);
  EXPECT_NEAR(morb.viscosity(1200 + kC), 57, 0.5);
  EXPECT_TRUE(std::isinf(mu.viscosity(mu.C)));  // not a melt
}

TEST(Rheology, ExponentialLawIsDragonis) {
  ViscosityModel mu{ViscosityLaw::Exponential};
  mu.mu0 = 1000;
  mu.t_ref = 1150 + kC;
  EXPECT_DOUBLE_EQ(mu.viscosity(mu.t_ref), 1000);
  EXPECT_NEAR(mu.viscosity(mu.t_ref - 100) / 1000, 54.6, 0.1);  // "a 100 K drop multiplies mu by 55"
  EXPECT_DOUBLE_EQ(ViscosityModel{}.viscosity(500), 1000);     // constant
}

TEST(Rheology, YieldStrengthLawsMatchTheirTables) {
  YieldModel dragoni{YieldLaw::Dragoni};
  const double tl = dragoni.t_liquidus;
  const double table[][2] = {{50, 0.54}, {100, 30}, {150, 1630}, {200, 8.9e4}};
  for (const auto& row : table)
    EXPECT_NEAR(dragoni.yieldStrength(tl - row[0]), row[1], 0.01 * row[1] + 0.005) << "dT " << row[0];
  EXPECT_EQ(dragoni.yieldStrength(tl + 10), 0.0);
  const YieldModel magflow{YieldLaw::Magflow};
  EXPECT_NEAR(magflow.yieldStrength(1360), 8, 0.1);
  EXPECT_NEAR(magflow.yieldStrength(1273), 48, 0.5);
  EXPECT_NEAR(magflow.yieldStrength(1143), 690, 5);
  EXPECT_EQ(YieldModel{}.yieldStrength(300), 0.0);
}

TEST(Rheology, PlugFactorIsTheBinghamFluxRatio) {
  // Flux of a Bingham layer on a slope against the Newtonian one, by quadrature of its velocity profile:
  // shear stress rho g S (h - z); sheared below the plug, du/dz = (tau - tau_y)/mu, the plug rides on top.
  const double rho_g = 2600 * 9.81, S = 0.05, h = 2.0, mu = 1000;
  const auto flux = [&](double tau_y) {
    const int n = 200000;
    const double dz = h / n;
    double u = 0, q = 0;
    for (int i = 0; i < n; ++i) {
      const double z = (i + 0.5) * dz, tau = rho_g * S * (h - z);
      u += (tau > tau_y ? (tau - tau_y) / mu : 0.0) * dz;
      q += u * dz;
    }
    return q;
  };
  const double q_newton = flux(0.0);
  for (double zeta : {0.0, 0.1, 0.3, 0.6, 0.9}) {
    const double tau_y = zeta * rho_g * h * S;
    EXPECT_NEAR(plugFraction(tau_y, rho_g, h, S), zeta, 1e-12);
    EXPECT_NEAR(plugFactor(zeta), flux(tau_y) / q_newton, 1e-4) << "zeta " << zeta;
  }
  EXPECT_EQ(plugFactor(1.0), 0.0);  // at and below the critical thickness the lava stands still
  EXPECT_EQ(plugFactor(3.0), 0.0);
  const double tau_y = 500, h_c = tau_y / (rho_g * S);  // critical thickness
  EXPECT_NEAR(plugFraction(tau_y, rho_g, h_c, S), 1.0, 1e-12);
  EXPECT_GT(plugFactor(plugFraction(tau_y, rho_g, 1.01 * h_c, S)), 0.0);
  EXPECT_EQ(plugFactor(plugFraction(tau_y, rho_g, 0.99 * h_c, S)), 0.0);
}

TEST(Cooling, RadiationAloneFollowsTheClosedForm) {
  // docs/physics.md E3: h = 1 m, T0 = 1150 C, T_a = 300 K, eps = 0.95, rho 2600, c_p 1150: 1100 / 1000 / 900 C at
  // 729 / 2553 / 5056 s; with h_c = 10 W/m2/K, 1100 and 1000 C at 692 and 2409 s.
  CoolingModel m;
  m.convection = 0;
  const double rho = 2600, h = 1.0, T0 = 1150 + kC, a = m.emissivity * kStefanBoltzmann / (rho * m.heat_capacity * h);
  const double want[][2] = {{1100, 729}, {1000, 2553}, {900, 5056}};
  for (const auto& row : want) {
    EXPECT_NEAR(radiativeCoolingTime(T0, row[0] + kC, m.ambient, a), row[1], 1.0) << row[0] << " C";
    EXPECT_NEAR(timeToCool(m, T0, row[0] + kC, h, rho), row[1], 1.0) << row[0] << " C";
  }
  m.convection = 10;
  EXPECT_NEAR(timeToCool(m, T0, 1100 + kC, h, rho), 692, 1.5);
  EXPECT_NEAR(timeToCool(m, T0, 1000 + kC, h, rho), 2409, 2.5);
  // T_a -> 0: T = T0 (1 + 3 a T0^3 t)^(-1/3)
  const double t = radiativeCoolingTime(T0, 1000 + kC, 0.0, a);
  EXPECT_NEAR(T0 * std::pow(1 + 3 * a * T0 * T0 * T0 * t, -1.0 / 3), 1000 + kC, 1e-9);
}

TEST(Cooling, CrustAndGroundChangeTheLossAsTheyShould) {
  CoolingModel bare;
  const double T = 1150 + kC;
  EXPECT_NEAR(bare.heatLoss(T), 2.2e5 + 1.1e4, 0.01 * 2.3e5);  // docs/physics.md E3: radiation + convection at h_c 10
  CoolingModel crusted = bare;
  crusted.crust_fraction = 0.9;
  // The crusted share loses what a bare surface at T_crust would, the rest what a bare one at T does.
  const double mixed = 0.9 * bare.heatLoss(crusted.crust_temperature) + 0.1 * bare.heatLoss(T);
  EXPECT_NEAR(crusted.heatLoss(T), mixed, 1e-9 * mixed);
  EXPECT_LT(crusted.heatLoss(T), 0.7 * bare.heatLoss(T));  // 1000 C crust on 1150 C lava: (1273/1423)^4 = 0.64
  crusted.crust_temperature = T + 100;  // a crust hotter than its core is read as the core's temperature
  EXPECT_DOUBLE_EQ(crusted.heatLoss(T), bare.heatLoss(T));
  CoolingModel grounded = bare;
  grounded.ground_conductivity = 2.0;
  grounded.basal_layer = 0.5;
  EXPECT_NEAR(grounded.heatLoss(T) - bare.heatLoss(T), 2.0 * (T - bare.ambient) / 0.5, 1e-6);
  EXPECT_EQ(bare.heatLoss(bare.ambient), 0.0);  // nothing left to lose at ambient
  EXPECT_LT(bare.coolingRate(T, 1.0, 2600), 0.0);
  EXPECT_NEAR(bare.coolingRate(T, 1.0, 2600), -0.078, 0.003);  // "dT/dt = -0.078 K/s for h = 1 m"
}
