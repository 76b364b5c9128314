// Spreading on a flat bed: Huppert's constant-volume current (docs/physics.md C1) and isotropy of a point source.
#include <gtest/gtest.h>

#include <cmath>

#include "lava_forecast/driver/forecast_driver.hpp"
#include "test_worlds.hpp"

using namespace lava;
using namespace lava::testing_worlds;

class Huppert : public ::testing::TestWithParam<VelocityModel> {};
INSTANTIATE_TEST_SUITE_P(Velocity, Huppert, ::testing::Values(VelocityModel::Green, VelocityModel::Local),
                         [](const auto& info) { return std::string(toString(info.param)); });

TEST_P(Huppert, ConstantVolumeFrontRadiusOverADecade) {
  const double V = 1000.0, mu = 1000.0, c = 2600.0 * 9.81 / (3 * mu);
  const double r0 = 12.0, h0 = V / (M_PI * r0 * r0), a = 1.0;
  auto t = makeTerrain(100, 100, 2.0, -100.0, -100.0, [](double, double) { return 0.0; });
  KedadryCordonnier2024Cpu s(makeNumerics(a, h0, GetParam(), mu), t);
  fillLattice(s, -r0, r0, -r0, r0, a, h0, [&](double x, double y) { return x * x + y * y < r0 * r0; });
  // Rescale volumes so the released volume is exactly V.
  ParticleSet p = s.particles();
  const double scale = V / p.totalVolume();
  for (double& v : p.volume) v *= scale;
  s.setParticles(p);
  const double eta = 0.893914;
  for (double time : {1e3, 2e3, 5e3, 1e4}) {
    s.advance(time);
    const double expect = eta * std::pow(c * V * V * V * time, 0.125);
    const double got = frontRadius(s.particles(), 0, 0);
    EXPECT_NEAR(got / expect, 1.0, 0.05) << "t = " << time << " s: r_N " << got << " m, Huppert " << expect << " m";
  }
  EXPECT_NEAR(s.residentVolume(), V, 1e-9 * V);
}

TEST(Spreading, PointSourceIsIsotropicAlongEightDirections) {
  auto t = makeTerrain(100, 100, 2.0, -100.0, -100.0, [](double, double) { return 50.0; });
  Scene scene;
  scene.duration = 600.0;
  scene.solver.particle_spacing = 1.0;
  scene.lava.viscosity = 1000.0;
  scene.solver.backend = Backend::Cpu;
  scene.vents.push_back({"v", {0.3, -0.2}, RateSchedule::constant(1.0)});
  ForecastDriver d(t, scene);
  d.run(scene.duration);
  const ParticleSet p = d.particles();
  double m[8] = {}, v[8] = {};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double dx = p.x[i] - 0.3, dy = p.y[i] + 0.2;
    const int k = static_cast<int>(std::floor((std::atan2(dy, dx) + M_PI + M_PI / 8) / (M_PI / 4))) % 8;
    m[k] += p.volume[i] * (dx * dx + dy * dy);
    v[k] += p.volume[i];
  }
  double r[8], mean = 0;
  for (int k = 0; k < 8; ++k) mean += (r[k] = std::sqrt(m[k] / v[k])) / 8;
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(r[k] / mean, 1.0, 0.03) << "direction " << k * 45 - 180 << " deg";
}
