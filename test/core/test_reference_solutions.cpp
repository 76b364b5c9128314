// The validation suite's references (docs/physics.md C) against the sheet's own numbers: a wrong reference would
// make every accuracy figure wrong.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/validation/reference_solutions.hpp"

using namespace lava::validation;

TEST(SimilarityCurrent, FrontCoefficientsMatchPhysicsSheet) {
  // eta from the ODEs [docs/physics.md C1, C2: 0.893914, 0.715016, 1.411245, 1.00101].
  EXPECT_NEAR(SimilarityCurrent(Geometry::Axisymmetric, 0).eta(), 0.893914, 2e-6);
  EXPECT_NEAR(SimilarityCurrent(Geometry::Axisymmetric, 1).eta(), 0.715016, 2e-5);
  EXPECT_NEAR(SimilarityCurrent(Geometry::Planar, 0).eta(), 1.411245, 2e-6);
  EXPECT_NEAR(SimilarityCurrent(Geometry::Planar, 1).eta(), 1.00101, 2e-5);
}

TEST(SimilarityCurrent, ConstantVolumeProfilesAreTheClosedForms) {
  const SimilarityCurrent axi(Geometry::Axisymmetric, 0), pla(Geometry::Planar, 0);
  for (double xi : {0.0, 0.3, 0.6, 0.9, 0.99}) {
    EXPECT_NEAR(axi.f(xi), std::cbrt(3.0 / 16 * (1 - xi * xi)), 1e-6) << "xi " << xi;
    EXPECT_NEAR(pla.f(xi), std::cbrt(3.0 / 10 * (1 - xi * xi)), 1e-6) << "xi " << xi;
  }
  EXPECT_NEAR(axi.secondMomentRatio(), 3.0 / 7, 1e-6);
  // Huppert's thickness: h = 4V / (3 pi r_N^2) (1 - r^2/r_N^2)^(1/3).
  const double c = 8.5, V = 1000, t = 2000, rN = axi.front(c, V, t);
  EXPECT_NEAR(axi.thickness(c, V, t, 0.5 * rN), 4 * V / (3 * M_PI * rN * rN) * std::cbrt(0.75), 1e-6);
}

TEST(SimilarityCurrent, ConstantFluxProfileMatchesTable) {
  // Phi(s) of docs/physics.md C1 with f = Phi (h = (Q/c)^(1/4) Phi when c a0^3 = b0^2).
  const SimilarityCurrent s(Geometry::Axisymmetric, 1);
  const double c = 8.5, Q = 2, t = 300, rN = s.front(c, Q, t), scale = std::pow(Q / c, 0.25);
  const double xi[] = {0.05, 0.2, 0.5, 0.8, 0.95}, phi[] = {1.1601, 0.9820, 0.7728, 0.5456, 0.3387};
  for (int k = 0; k < 5; ++k)
    EXPECT_NEAR(s.thickness(c, Q, t, xi[k] * rN) / scale, phi[k], 2e-4) << "s " << xi[k];
}

TEST(PlanarDamBreak1d, ConservesVolumeAndApproachesSimilarity) {
  // BM1 (rho 2700, mu 1e4): 6.6 m2 per width; the similarity front at 550 s is 15.09 m, reached from a finite
  // column a little later (virtual origin), so the 1-D solution must sit just above it.
  const double c = 2700 * 9.81 / 3e4;
  PlanarDamBreak1d fv(c, 1.0, 6.6, 22.0, 880);
  fv.advance(550);
  EXPECT_NEAR(fv.volume(), 6.6, 1e-12);
  const SimilarityCurrent sim(Geometry::Planar, 0);
  const double x_sim = sim.front(c, 6.6, 550);
  EXPECT_NEAR(x_sim, 15.09, 0.01);
  EXPECT_GT(fv.momentFront(sim.secondMomentRatio()), x_sim);
  EXPECT_LT(fv.momentFront(sim.secondMomentRatio()), 1.01 * x_sim);
  EXPECT_NEAR(fv.edge(), x_sim, 0.02 * x_sim);
}

TEST(ClosedForms, RelaxationNusseltLakeLister) {
  EXPECT_NEAR(relaxationRate(2.0, 1.0, 1.0, 2.5), 2.0 / 1.4, 1e-12);
  EXPECT_NEAR(relaxationRate(2.0, 1.0, 1.0, INFINITY), 2.0, 1e-12);
  EXPECT_NEAR(nusseltThickness(2.0, 0.5, 0.25), 1.0, 1e-12);
  EXPECT_NEAR(paraboloidLakeLevel(M_PI * 50 * 4, 50), 2.0, 1e-12);  // V = pi Rc S^2
  // Smith's body carries the source flux: int c_s h^3 dy over a cross-section = Q (docs/physics.md C4).
  const ListerCurrent l{8.5, 1.0, 0.1};
  const double x = 20;
  double q = 0, y = 0;
  for (int i = 0; i < 200000; ++i, y += 1e-4) q += 2 * 1e-4 * l.c * l.tan_beta * std::pow(l.smithThickness(x, y), 3);
  EXPECT_NEAR(q, 1.0, 2e-3);
}
